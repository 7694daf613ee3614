//! The PPO loop: learners side by side in one lane, each collecting its own rollout, those that
//! group updated together.

use super::{FlushDenormals, LogRow, REWARD_WINDOW};
use crate::rl::env::{Env, ResumePoint};
use crate::rl::gae::gae;
use crate::rl::ppo::{update_group, Batch, Ppo, Rollout};
use crate::rng::Rng;
use crate::runtime::policy::PolicyMeta;
use std::collections::VecDeque;
use std::time::Instant;

/// What a checkpoint keeps of a learner besides its model: with it and the environment's resume
/// point a run goes on exactly as if it had never stopped.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnerState {
    /// The generator's state (action sampling and minibatch shuffles).
    pub rng: u64,
    pub done: u64,
    pub rollouts: u64,
    pub episodes: u64,
    /// The last 100 finished episodes' (reward, length), oldest first.
    pub recent: Vec<(f64, u64)>,
    /// With shaping: the same episodes' rewards without it (absent from unshaped runs' files).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub recent_unshaped: Vec<f64>,
    /// The episode in progress: its reward and length so far.
    pub ep_reward: f64,
    pub ep_len: u64,
    /// With shaping: the episode's reward so far without it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ep_unshaped: f64,
    /// The mean reward of the kept policy's rollout (with `keep = "reward"`, the best so far), if
    /// a policy was kept.
    pub best: Option<f64>,
    /// With evaluations: the best so far (absent from the files of runs without them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_eval: Option<super::EvalFigures>,
    pub env: Option<ResumePoint>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// One PPO run in progress: its environment, networks, generator and episode statistics.
pub struct Learner<'e> {
    pub(super) env: &'e mut dyn Env,
    pub ppo: Ppo,
    pub(super) rng: Rng,
    /// Environment steps done, and to do in all.
    pub done: u64,
    pub timesteps: u64,
    pub rollouts: u64,
    pub episodes: u64,
    pub(super) obs: Vec<f32>,
    pub(super) recent: VecDeque<(f64, u64)>,
    pub(super) ep_reward: f64,
    pub(super) ep_len: u64,
    /// The environment's rewards are shaped: the unshaped returns are kept apart as well.
    shaped: bool,
    recent_unshaped: VecDeque<f64>,
    ep_unshaped: f64,
    pub(super) roll: Rollout,
    pub(super) adv: Vec<f32>,
    pub(super) returns: Vec<f32>,
    pub(super) row: LogRow,
}

impl<'e> Learner<'e> {
    pub fn new(
        env: &'e mut dyn Env,
        ppo: Ppo,
        rng: Rng,
        done: u64,
        timesteps: u64,
        rollouts: u64,
        episodes: u64,
    ) -> Learner<'e> {
        let obs = env.observe();
        let shaped = env.shaped();
        Learner {
            env,
            ppo,
            rng,
            done,
            timesteps,
            rollouts,
            episodes,
            obs,
            recent: VecDeque::with_capacity(REWARD_WINDOW),
            ep_reward: 0.0,
            ep_len: 0,
            shaped,
            recent_unshaped: VecDeque::new(),
            ep_unshaped: 0.0,
            roll: Rollout::default(),
            adv: Vec::new(),
            returns: Vec::new(),
            row: LogRow::default(),
        }
    }

    /// A learner that goes on from a checkpoint's state, its environment already where it was.
    pub fn resume(env: &'e mut dyn Env, ppo: Ppo, timesteps: u64, st: LearnerState) -> Learner<'e> {
        let mut l = Learner::new(
            env,
            ppo,
            Rng::from_state(st.rng),
            st.done,
            timesteps,
            st.rollouts,
            st.episodes,
        );
        l.recent = st.recent.into_iter().collect();
        l.recent_unshaped = st.recent_unshaped.into_iter().collect();
        l.ep_reward = st.ep_reward;
        l.ep_len = st.ep_len;
        l.ep_unshaped = st.ep_unshaped;
        l
    }

    /// The learner's state at a rollout's end, to checkpoint (with the best mean reward so far).
    pub fn state(&self, best: Option<f64>) -> LearnerState {
        LearnerState {
            rng: self.rng.state(),
            done: self.done,
            rollouts: self.rollouts,
            episodes: self.episodes,
            recent: self.recent.iter().copied().collect(),
            recent_unshaped: self.recent_unshaped.iter().copied().collect(),
            ep_reward: self.ep_reward,
            ep_len: self.ep_len,
            ep_unshaped: self.ep_unshaped,
            best,
            best_eval: None,
            env: self.env.resume_point(),
        }
    }

    /// The last rollout's log row.
    pub fn row(&self) -> &LogRow {
        &self.row
    }

    fn active(&self) -> bool {
        self.done < self.timesteps
    }

    /// Collects the next rollout with the current networks, and its advantages and returns.
    fn collect(&mut self) -> Result<(), String> {
        let p = self.ppo.params().clone();
        let gamma = p.gamma as f32;
        let scale = p.reward_scale as f32;
        let policy = self.ppo.policy(PolicyMeta {
            action: String::new(),
            config: String::new(),
            fingerprint: String::new(),
            world_version: String::new(),
            seed: 0,
            timesteps: 0,
            actor_sizes: Vec::new(),
            critic_sizes: Vec::new(),
            mean_reward: 0.0,
        });
        self.roll.clear();
        let n = (p.n_steps as u64).min(self.timesteps - self.done) as usize;
        for _ in 0..n {
            let (a, logp) = policy.sample(&self.obs, &mut self.rng);
            let value = policy.value(&self.obs);
            let step = self.env.step(a)?;
            let mut reward = step.reward * scale;
            if let (true, Some(f)) = (step.truncated, &step.final_obs) {
                reward += gamma * policy.value(f);
            }
            let r = &mut self.roll;
            r.obs.extend_from_slice(&self.obs);
            r.actions.push(a as i64);
            r.logp.push(logp);
            r.values.push(value);
            r.rewards.push(reward);
            r.dones.push(step.terminated || step.truncated);
            self.ep_reward += step.reward as f64;
            self.ep_len += 1;
            if self.shaped {
                self.ep_unshaped += (step.reward - step.shaping) as f64;
            }
            if step.terminated || step.truncated {
                if self.recent.len() == REWARD_WINDOW {
                    self.recent.pop_front();
                }
                self.recent.push_back((self.ep_reward, self.ep_len));
                if self.shaped {
                    if self.recent_unshaped.len() == REWARD_WINDOW {
                        self.recent_unshaped.pop_front();
                    }
                    self.recent_unshaped.push_back(self.ep_unshaped);
                }
                self.episodes += 1;
                self.ep_reward = 0.0;
                self.ep_len = 0;
                self.ep_unshaped = 0.0;
            }
            self.obs = step.obs;
        }
        let last_value = policy.value(&self.obs);
        let r = &self.roll;
        (self.adv, self.returns) = gae(
            &r.rewards,
            &r.values,
            &r.dones,
            last_value,
            gamma,
            p.gae_lambda as f32,
        );
        Ok(())
    }
}

/// The PPO loop for learners side by side: each collects a rollout of `n_steps` (fewer at its end),
/// then those whose networks group and whose rollouts are equally long are updated together, and
/// `on_rollout` gets each learner's index and the learner, its networks updated and its log row
/// written. Runs until every learner has done its timesteps.
pub fn learn(
    learners: &mut [Learner],
    on_rollout: &mut dyn FnMut(usize, &Learner) -> Result<(), String>,
) -> Result<(), String> {
    // The updates run on this thread alone (libtorch's own operations; for MKL's matrix products see
    // `MKL_NUM_THREADS` in the binary's `main`).
    tch::set_num_threads(1);
    let _flush = FlushDenormals::on_this_thread();
    loop {
        let t0 = Instant::now();
        let active: Vec<usize> = (0..learners.len())
            .filter(|&i| learners[i].active())
            .collect();
        if active.is_empty() {
            return Ok(());
        }
        for &i in &active {
            learners[i].collect()?;
        }
        // Groups in order of their first member, so the order of updates is fixed.
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for &i in &active {
            let fits = |g: &Vec<usize>| {
                let first = &learners[g[0]];
                first.ppo.groups_with(&learners[i].ppo)
                    && first.roll.len() == learners[i].roll.len()
            };
            match groups.iter_mut().find(|g| fits(g)) {
                Some(g) => g.push(i),
                None => groups.push(vec![i]),
            }
        }
        for g in &groups {
            let mut members: Vec<&mut Learner> = learners
                .iter_mut()
                .enumerate()
                .filter(|(i, _)| g.contains(i))
                .map(|(_, l)| l)
                .collect();
            let mut ppos = Vec::with_capacity(members.len());
            let mut batches = Vec::with_capacity(members.len());
            for l in members.iter_mut() {
                let l: &mut Learner = l;
                ppos.push(&mut l.ppo);
                batches.push(Batch {
                    rollout: &l.roll,
                    adv: &l.adv,
                    returns: &l.returns,
                    rng: &mut l.rng,
                });
            }
            let stats = update_group(&mut ppos, batches);
            for (l, stats) in members.iter_mut().zip(stats) {
                let n = l.roll.len() as u64;
                l.done += n;
                l.rollouts += 1;
                let k = l.recent.len().max(1) as f64;
                l.row = LogRow {
                    rollout: l.rollouts,
                    timesteps: l.done,
                    episodes: l.episodes,
                    ep_rew_mean: l.recent.iter().map(|e| e.0).sum::<f64>() / k,
                    ep_len_mean: l.recent.iter().map(|e| e.1 as f64).sum::<f64>() / k,
                    ep_rew_unshaped_mean: l.shaped.then(|| {
                        l.recent_unshaped.iter().sum::<f64>()
                            / l.recent_unshaped.len().max(1) as f64
                    }),
                    policy_loss: stats.policy_loss,
                    value_loss: stats.value_loss,
                    entropy: stats.entropy,
                    approx_kl: stats.approx_kl,
                    clip_fraction: stats.clip_fraction,
                    steps_per_s: 0.0,
                    eval: None,
                };
            }
        }
        // Per job, per second of the lane's wall time: the jobs of a lane share its thread.
        let secs = t0.elapsed().as_secs_f64().max(1e-9);
        for &i in &active {
            let l = &mut learners[i];
            l.row.steps_per_s = l.roll.len() as f64 / secs;
        }
        for &i in &active {
            on_rollout(i, &learners[i])?;
        }
    }
}
