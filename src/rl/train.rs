//! Training one learned action in one configuration: rollouts with the tree in the loop, PPO
//! updates, per-rollout CSV logs, the best policy (by the mean reward of the last 100 episodes)
//! and a checkpoint to resume from, all written atomically.

use super::env::{Env, TrainEnv};
use super::gae::gae;
use super::policy::{fingerprint, policy_path, Policy, PolicyMeta, WORLD_VERSION};
use super::ppo::{Ppo, Rollout};
use crate::eval::{episode_seed, Mission};
use crate::ir::{ActionId, PpoParams, RlConfig};
use crate::spec::RlSpec;
use crate::world::minecraft::sim::Rng;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One (action, configuration) to train.
pub struct Job<'m> {
    pub mission: &'m Mission,
    pub action: ActionId,
    pub cfg: RlConfig,
    pub spec: RlSpec,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LogRow {
    pub rollout: u64,
    pub timesteps: u64,
    pub episodes: u64,
    pub ep_rew_mean: f64,
    pub ep_len_mean: f64,
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
    pub steps_per_s: f64,
}

pub const CSV_HEADER: &str =
    "rollout,timesteps,episodes,ep_rew_mean,ep_len_mean,policy_loss,value_loss,entropy,approx_kl,clip_fraction,steps_per_s";

impl LogRow {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{:.4},{:.2},{:.6},{:.4},{:.5},{:.6},{:.5},{:.0}",
            self.rollout,
            self.timesteps,
            self.episodes,
            self.ep_rew_mean,
            self.ep_len_mean,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction,
            self.steps_per_s
        )
    }

    fn parse(line: &str) -> Option<LogRow> {
        let f: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (f.len() == 11).then(|| LogRow {
            rollout: f[0] as u64,
            timesteps: f[1] as u64,
            episodes: f[2] as u64,
            ep_rew_mean: f[3],
            ep_len_mean: f[4],
            policy_loss: f[5],
            value_loss: f[6],
            entropy: f[7],
            approx_kl: f[8],
            clip_fraction: f[9],
            steps_per_s: f[10],
        })
    }
}

pub fn read_log(path: &Path) -> Vec<LogRow> {
    std::fs::read_to_string(path)
        .map(|t| t.lines().skip(1).filter_map(LogRow::parse).collect())
        .unwrap_or_default()
}

pub fn checkpoint_path(dir: &Path, action: &str, config: &str) -> PathBuf {
    dir.join(format!("{action}.{config}.checkpoint.btp"))
}

pub fn log_path(dir: &Path, action: &str, config: &str) -> PathBuf {
    dir.join(format!("{action}.{config}.csv"))
}

#[derive(Clone, Debug)]
pub struct Summary {
    pub timesteps: u64,
    pub episodes: u64,
    pub best_mean_reward: f64,
    pub steps_per_s: f64,
    pub resumed_from: u64,
}

/// Trains `job` for `timesteps` environment steps with `seed`, writing under `dir`. A checkpoint
/// there for the same spec and seed is resumed. `progress` is told the steps done after each rollout.
pub fn train(
    job: &Job,
    timesteps: u64,
    seed: u64,
    dir: &Path,
    progress: &mut dyn FnMut(u64, &LogRow),
) -> Result<Summary, String> {
    let (action, config) = (job.spec.action.as_str(), job.spec.config.as_str());
    let p = &job.cfg.ppo;
    let n_actions = job.spec.action_space.discrete;
    let obs_len = job.spec.observation.size;
    let fp = fingerprint(&job.spec);
    let meta = |timesteps: u64, mean_reward: f64| PolicyMeta {
        action: action.to_string(),
        config: config.to_string(),
        fingerprint: fp.clone(),
        world_version: WORLD_VERSION.to_string(),
        seed,
        timesteps,
        actor_sizes: vec![obs_len, 64, 64, n_actions],
        critic_sizes: vec![obs_len, 64, 64, 1],
        mean_reward,
    };
    let ckpt = checkpoint_path(dir, action, config);
    let log = log_path(dir, action, config);
    let best_path = policy_path(dir, action, config);
    let mut ppo = Ppo::new(obs_len, n_actions, p, seed);
    let mut done = 0u64;
    let mut rows = Vec::new();
    let mut best = f64::NEG_INFINITY;
    if let Ok(c) = Policy::load(&ckpt) {
        if c.meta.fingerprint == fp && c.meta.seed == seed && c.meta.timesteps <= timesteps {
            ppo.load(&c)?;
            done = c.meta.timesteps;
            rows = read_log(&log)
                .into_iter()
                .filter(|r| r.timesteps <= done)
                .collect();
            best = Policy::load(&best_path)
                .ok()
                .filter(|b| b.meta.fingerprint == fp)
                .map_or(f64::NEG_INFINITY, |b| b.meta.mean_reward);
        }
    }
    let resumed_from = done;
    // Everything random after a resume is drawn from the resume point, so a given checkpoint always
    // continues the same way.
    let mut rng = Rng::new(episode_seed(seed, done as usize));
    let mut env = TrainEnv::new(
        job.mission,
        job.action,
        job.cfg.clone(),
        episode_seed(seed ^ 0x5EED, done as usize),
    )?;
    let mut episodes = rows.last().map_or(0, |r: &LogRow| r.episodes);
    let start = Instant::now();
    let first_rollout = rows.len() as u64;
    let mut on_rollout = |ppo: &Ppo, row: LogRow| -> Result<(), String> {
        let done = row.timesteps;
        if row.episodes > 0 && row.ep_rew_mean > best {
            best = row.ep_rew_mean;
            ppo.policy(meta(done, best)).save(&best_path)?;
        }
        rows.push(row.clone());
        if done >= timesteps || rows.len() % 10 == 0 {
            let mut text = String::from(CSV_HEADER);
            text.push('\n');
            for r in &rows {
                text.push_str(&r.csv());
                text.push('\n');
            }
            crate::atomic_write(&log, text.as_bytes())
                .map_err(|e| format!("cannot write `{}`: {e}", log.display()))?;
            ppo.policy(meta(done, best)).save(&ckpt)?;
        }
        progress(done, &row);
        Ok(())
    };
    done = learn(
        &mut env,
        &mut ppo,
        p,
        done,
        timesteps,
        first_rollout,
        &mut episodes,
        &mut rng,
        &mut on_rollout,
    )?;
    if !best_path.exists() {
        // No episode finished: keep the last networks so that the configuration can still be run.
        ppo.policy(meta(done, best)).save(&best_path)?;
    }
    Ok(Summary {
        timesteps: done,
        episodes,
        best_mean_reward: best,
        steps_per_s: (done - resumed_from) as f64 / start.elapsed().as_secs_f64().max(1e-9),
        resumed_from,
    })
}

/// The PPO loop: rollouts of `n_steps` from `env` with the current policy, GAE, an update, and
/// `on_rollout` with the new networks and the rollout's log row. Runs from step `done` to
/// `timesteps`; returns the steps done.
#[allow(clippy::too_many_arguments)]
pub fn learn(
    env: &mut dyn Env,
    ppo: &mut Ppo,
    p: &PpoParams,
    mut done: u64,
    timesteps: u64,
    first_rollout: u64,
    episodes: &mut u64,
    rng: &mut Rng,
    on_rollout: &mut dyn FnMut(&Ppo, LogRow) -> Result<(), String>,
) -> Result<u64, String> {
    let meta = PolicyMeta {
        action: String::new(),
        config: String::new(),
        fingerprint: String::new(),
        world_version: WORLD_VERSION.to_string(),
        seed: 0,
        timesteps: 0,
        actor_sizes: Vec::new(),
        critic_sizes: Vec::new(),
        mean_reward: 0.0,
    };
    let mut obs = env.observe();
    let mut recent: VecDeque<(f64, u64)> = VecDeque::with_capacity(100);
    let (mut ep_reward, mut ep_len) = (0.0f64, 0u64);
    let mut roll = Rollout::default();
    let gamma = p.gamma as f32;
    let mut rollout = first_rollout;
    while done < timesteps {
        let t0 = Instant::now();
        let policy = ppo.policy(meta.clone());
        roll.clear();
        let n = (p.n_steps as u64).min(timesteps - done) as usize;
        for _ in 0..n {
            let (a, logp) = policy.sample(&obs, rng);
            let value = policy.value(&obs);
            let step = env.step(a)?;
            let mut reward = step.reward;
            if let Some(f) = &step.final_obs {
                reward += gamma * policy.value(f);
            }
            roll.obs.extend_from_slice(&obs);
            roll.actions.push(a as i64);
            roll.logp.push(logp);
            roll.values.push(value);
            roll.rewards.push(reward);
            roll.dones.push(step.terminated || step.truncated);
            ep_reward += step.reward as f64;
            ep_len += 1;
            if step.terminated || step.truncated {
                if recent.len() == 100 {
                    recent.pop_front();
                }
                recent.push_back((ep_reward, ep_len));
                *episodes += 1;
                ep_reward = 0.0;
                ep_len = 0;
            }
            obs = step.obs;
        }
        let last_value = policy.value(&obs);
        let (adv, ret) = gae(
            &roll.rewards,
            &roll.values,
            &roll.dones,
            last_value,
            gamma,
            p.gae_lambda as f32,
        );
        let stats = ppo.update(&roll, &adv, &ret, rng);
        done += n as u64;
        rollout += 1;
        let k = recent.len().max(1) as f64;
        let row = LogRow {
            rollout,
            timesteps: done,
            episodes: *episodes,
            ep_rew_mean: recent.iter().map(|e| e.0).sum::<f64>() / k,
            ep_len_mean: recent.iter().map(|e| e.1 as f64).sum::<f64>() / k,
            policy_loss: stats.policy_loss,
            value_loss: stats.value_loss,
            entropy: stats.entropy,
            approx_kl: stats.approx_kl,
            clip_fraction: stats.clip_fraction,
            steps_per_s: n as f64 / t0.elapsed().as_secs_f64(),
        };
        on_rollout(ppo, row)?;
    }
    Ok(done)
}
