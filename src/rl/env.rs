//! The RL problem of Definition 6 with the whole tree in the loop: the world runs under the compiled
//! tree, and only while the tree's running leaf is the learned action does the policy act.
//!
//! Reward after each of the action's steps: `m_p` when its postcondition holds, else `m_acc` when any
//! of its ACCs is false, else `m_t`; plus `m_damage` per point of damage dealt to hostiles and `m_death`
//! on death (extensions from the paper's public code; both default to 0). When the episode goes on
//! while the rest of the tree runs (an ACC was violated without `end_on_acc`), every world tick until
//! the action runs again adds Definition 6's reward for that tick (`m_acc` while an ACC is false, else
//! `m_t`; `m_death` if the agent dies) to the step that handed over: the repair is the consequence of
//! that step, and the paper gives `M_ACC` "for every timestep in which the ACC is violated". The
//! policy sees the repair as one (long) transition, a semi-MDP step. The action's episode ends
//! when the postcondition holds, the agent dies, or `max_steps` of its steps pass (a truncation), and,
//! with `end_on_acc`, when an ACC is violated: then the world is *not* reset; the rest of the tree
//! repairs the ACC and the next episode starts when the action runs again.

use crate::eval::{episode_seed, Mission};
use crate::ir::{ActionId, RlConfig};
use crate::tick::{Status, Ticker};
use crate::world::minecraft::sim::{Control, Outcome};
use crate::world::minecraft::{Act, Kind, World};

/// What one step of the learned action led to.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub reward: f32,
    /// The episode ended for good (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut by a step limit: bootstrap from `final_obs`.
    pub truncated: bool,
    /// With `truncated`: the observation the episode was cut at.
    pub final_obs: Option<Vec<f32>>,
    /// The observation at which the policy acts next (the next episode's first, after an end).
    pub obs: Vec<f32>,
    /// An ACC of the action was false after the step.
    pub acc_violated: bool,
    /// The postcondition held after the step.
    pub post: bool,
}

/// What PPO trains against: a discrete-action environment that keeps running across episodes.
pub trait Env {
    fn obs_len(&self) -> usize;
    fn n_actions(&self) -> usize;
    /// The observation the policy acts on now.
    fn observe(&self) -> Vec<f32>;
    fn step(&mut self, action: usize) -> Result<Step, String>;
}

/// A training environment for one learned action in one scenario.
pub struct TrainEnv<'m> {
    m: &'m Mission,
    pub action: ActionId,
    pub cfg: RlConfig,
    target: Kind,
    pub world: World,
    ticker: Ticker,
    frame: Vec<f64>,
    seed: u64,
    /// Worlds started so far (for seeding each start).
    worlds: usize,
    /// The action's steps in the current episode.
    pub episode_steps: u32,
    /// Set when the world was reset since the action last acted.
    reset_since_step: bool,
    obs_len: usize,
}

/// Worlds started in a row without the learned action ever running: the scenario cannot train it.
const MAX_IDLE_WORLDS: usize = 50;

impl<'m> TrainEnv<'m> {
    pub fn new(
        m: &'m Mission,
        action: ActionId,
        cfg: RlConfig,
        seed: u64,
    ) -> Result<TrainEnv<'m>, String> {
        let obs_len = crate::world::minecraft::VOCABULARY.observation_size;
        let mut env = TrainEnv {
            m,
            action,
            target: m.skills[action.0 as usize].target(),
            cfg,
            world: m.world(episode_seed(seed, 0)),
            ticker: Ticker::new(),
            frame: Vec::new(),
            seed,
            worlds: 1,
            episode_steps: 0,
            reset_since_step: false,
            obs_len,
        };
        env.advance(false)?;
        Ok(env)
    }

    fn observation(&self) -> Vec<f32> {
        let mut o = vec![0.0; self.obs_len];
        self.world.observe(self.target, &mut o);
        o
    }

    fn new_world(&mut self) {
        self.world = self.m.world(episode_seed(self.seed, self.worlds));
        self.worlds += 1;
        self.reset_since_step = true;
    }

    /// Runs the tree (other actions on their scripted skills) until the learned action is the
    /// running leaf. A new world starts when the mission completes, the agent dies, or the scenario's
    /// step limit passes. With `charge`, returns the reward the world ticks on the way earn the learned
    /// action (until the first new world); else 0.
    fn advance(&mut self, mut charge: bool) -> Result<f64, String> {
        let start_worlds = self.worlds;
        let mut reward = 0.0;
        loop {
            if self.worlds - start_worlds > MAX_IDLE_WORLDS {
                return Err(format!(
                    "`{}` never ran in {MAX_IDLE_WORLDS} episodes of scenario `{}`: it cannot be trained there",
                    self.m.action_names[self.action.0 as usize], self.m.scenario.name
                ));
            }
            self.frame.clear();
            self.frame.extend_from_slice(self.world.sensors());
            let me = self.action;
            let (m, world) = (self.m, &mut self.world);
            let mut chosen: Option<(ActionId, Option<Control>)> = None;
            let root = self.ticker.tick(&m.tree, &m.conditions, &self.frame, |a| {
                if a == me {
                    chosen = Some((a, None));
                    return Status::Running;
                }
                match m.skills[a.0 as usize].act(world) {
                    Act::Do(c) => {
                        chosen = Some((a, Some(c)));
                        Status::Running
                    }
                    Act::Fail => Status::Failure,
                }
            });
            match chosen {
                Some((_, None)) => return Ok(reward),
                _ if root == Status::Success => {
                    charge = false;
                    self.new_world();
                    continue;
                }
                Some((_, Some(c))) => self.world.step(c),
                None => self.world.step(Control::Stay),
            }
            let died = self.world.outcome == Some(Outcome::Died);
            if charge {
                reward += if self.acc_violated() {
                    self.cfg.m_acc
                } else {
                    self.cfg.m_t
                };
                if died {
                    reward += self.cfg.m_death;
                }
            }
            if died || self.world.tick >= self.m.scenario.max_steps {
                charge = false;
                self.new_world();
            }
        }
    }

    /// Applies the policy's primitive action (an index into the Discrete action space).
    fn step_action(&mut self, action: usize) -> Result<Step, String> {
        self.reset_since_step = false;
        self.world.step(Control::PRIMITIVES[action]);
        self.episode_steps += 1;
        let m = self.m;
        let post = self.post_holds();
        let acc_violated = self.acc_violated();
        let died = self.world.outcome == Some(Outcome::Died);
        let cfg = &self.cfg;
        let mut reward = if post {
            cfg.m_p
        } else if acc_violated {
            cfg.m_acc
        } else {
            cfg.m_t
        };
        reward += cfg.m_damage * self.world.damage_dealt as f64;
        if died {
            reward += cfg.m_death;
        }
        let terminated = post || died || (cfg.end_on_acc && acc_violated);
        let truncated = !terminated
            && (self.episode_steps >= cfg.max_steps || self.world.tick >= m.scenario.max_steps);
        let final_obs = truncated.then(|| self.observation());
        if terminated || truncated {
            self.episode_steps = 0;
            if died || post || self.world.tick >= m.scenario.max_steps {
                // After success the rest of the tree would finish the mission; a fresh start trains more.
                self.new_world();
            }
        }
        let handed_over = self.advance(!(terminated || truncated))?;
        reward += handed_over;
        // The world ended under other actions before the learned one ran again: the episode is over.
        let ended_between = !(terminated || truncated) && self.reset_since_step;
        if ended_between {
            self.episode_steps = 0;
        }
        Ok(Step {
            reward: reward as f32,
            terminated: terminated || ended_between,
            truncated,
            final_obs,
            obs: self.observation(),
            acc_violated,
            post,
        })
    }

    fn acc_violated(&self) -> bool {
        let s = self.world.sensors();
        self.m.accs[self.action.0 as usize]
            .iter()
            .any(|c| !self.m.conditions[c.0 as usize].holds(s))
    }

    fn post_holds(&self) -> bool {
        let s = self.world.sensors();
        self.m.post[self.action.0 as usize]
            .iter()
            .all(|c| self.m.conditions[c.0 as usize].holds(s))
    }
}

impl Env for TrainEnv<'_> {
    fn obs_len(&self) -> usize {
        self.obs_len
    }
    fn n_actions(&self) -> usize {
        Control::PRIMITIVES.len()
    }
    fn observe(&self) -> Vec<f32> {
        self.observation()
    }
    fn step(&mut self, action: usize) -> Result<Step, String> {
        self.step_action(action)
    }
}
