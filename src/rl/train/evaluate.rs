//! Evaluation during training (`eval_every`, `eval_episodes`, `eval_decisions`, `keep`): the
//! policy as it stands runs whole-tree episodes of the action's training scenarios, the tree's other
//! actions on their scripted skills as in training, and the figures go into the log; with `keep =
//! "eval"` the best of them chooses the policy kept.
//!
//! Every evaluation of a run plays the same episodes (the same worlds, the same controller seeds),
//! drawn from a stream apart from training's, so that two evaluations differ only by the policy:
//! what SB3's `EvalCallback` does with a separately seeded environment, made exact.

use super::Ppo;
use crate::eval::{run_episode, Episode};
use crate::ir::{ActionId, Keep};
use crate::options::Pick;
use crate::rng::episode_seed;
use crate::runtime::policy::PolicyMeta;
use crate::runtime::{Learned, Mission};
use crate::world::{Scenario, World};

/// What one evaluation measured, over its episodes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EvalFigures {
    /// The share of episodes in which the tree reached its goals.
    pub success_rate: f64,
    /// The share of episodes with at least one ACC violation.
    pub acc_violation_rate: f64,
    /// The mean ticks of an episode (a failed one counts its scenario's limit, or the tick it died).
    pub ep_len_mean: f64,
}

impl EvalFigures {
    /// Better: more successes, then fewer violations, then fewer ticks.
    pub fn better_than(&self, other: &EvalFigures) -> bool {
        let key = |f: &EvalFigures| (f.success_rate, -f.acc_violation_rate, -f.ep_len_mean);
        key(self) > key(other)
    }

    /// The figures of `episodes`, each as the log prints it (shares to 4 decimals, ticks to 2), so
    /// that a run resumed from its log has, and compares, the figures an uninterrupted one has.
    fn of(episodes: &[Episode]) -> EvalFigures {
        let n = episodes.len().max(1) as f64;
        let share =
            |f: fn(&Episode) -> bool| round(episodes.iter().filter(|e| f(e)).count() as f64 / n, 4);
        EvalFigures {
            success_rate: share(|e| e.success),
            acc_violation_rate: share(|e| e.violated),
            ep_len_mean: round(episodes.iter().map(|e| e.steps as f64).sum::<f64>() / n, 2),
        }
    }
}

/// `x` as printed with `digits` decimals, read back.
fn round(x: f64, digits: usize) -> f64 {
    format!("{x:.digits$}").parse().unwrap_or(x)
}

/// What a run is judged by when one of its policies, or one of its restarts, is kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Merit {
    /// The best mean training reward (`keep = "reward"`).
    Reward(f64),
    /// The best evaluation (`keep = "eval"`).
    Eval(EvalFigures),
}

impl Merit {
    pub fn better_than(&self, other: &Merit) -> bool {
        match (self, other) {
            (Merit::Reward(a), Merit::Reward(b)) => a > b,
            (Merit::Eval(a), Merit::Eval(b)) => a.better_than(b),
            // Restarts of one (action, configuration) are all judged one way.
            _ => false,
        }
    }
}

/// A run's evaluations: which episodes, how often, how decided.
pub struct Evaluator<'m, W: World> {
    missions: Vec<&'m Mission<W>>,
    action: ActionId,
    every: u64,
    episodes: usize,
    pick: Pick,
    pub keep: Keep,
    seed: u64,
}

impl<'m, W: World> Evaluator<'m, W> {
    /// The evaluator of a job seeded `seed` training `action` in `missions`, if its settings ask
    /// for evaluations.
    pub fn of(
        missions: &[&'m Mission<W>],
        action: ActionId,
        cfg: &crate::ir::RlConfig,
        seed: u64,
    ) -> Option<Evaluator<'m, W>> {
        Some(Evaluator {
            missions: missions.to_vec(),
            action,
            every: cfg.eval.every()?,
            episodes: cfg.eval.episodes as usize,
            pick: cfg.eval.pick,
            keep: cfg.eval.keep,
            seed: episode_seed(seed ^ 0xE7A1_0A7E, 0),
        })
    }

    /// Whether the rollout that took the run from `before` to `after` steps ends with an
    /// evaluation: it reached a multiple of `every`. Not the run's last rollout as such, so that a
    /// run trained further later has the log of one trained that far at once.
    pub fn due(&self, before: u64, after: u64) -> bool {
        after / self.every > before / self.every
    }

    /// A run of `timesteps` that keeps its policy by evaluation must be evaluated at least once.
    pub fn check(&self, timesteps: u64) -> Result<(), String> {
        if self.keep == Keep::Eval && timesteps < self.every {
            return Err(format!(
                "`keep = \"eval\"` keeps the policy evaluated best, and a run of {timesteps} steps is never evaluated (`eval_every = {}`); give a smaller `eval_every`, or more steps",
                self.every
            ));
        }
        Ok(())
    }

    /// The policy of `ppo` evaluated: episode `i` is a world of the `i % n`-th training scenario
    /// (an equal share of each), seeded from the evaluator's stream. A request to stop (which cuts
    /// episodes short) is an error, so that no cut evaluation is logged.
    pub fn run(&self, ppo: &Ppo) -> Result<EvalFigures, String> {
        let policy = ppo.policy(PolicyMeta {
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
        let episodes: Vec<Episode> = (0..self.episodes)
            .map(|i| {
                let m = self.missions[i % self.missions.len()];
                let mut policies = vec![None; m.action_names.len()];
                policies[self.action.0 as usize] = Some(&policy);
                let mut ctl = Learned::new(policies, self.pick, episode_seed(self.seed ^ 0xC0, i));
                let world = m.world(episode_seed(self.seed, i));
                run_episode(m, world, &mut ctl, m.scenario.max_steps(), &mut ())
            })
            .collect();
        if crate::interrupt::requested() {
            return Err(crate::interrupt::MESSAGE.to_string());
        }
        Ok(EvalFigures::of(&episodes))
    }
}
