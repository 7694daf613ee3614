//! Training learned actions: rollouts with the tree in the loop, PPO updates, per-rollout CSV logs,
//! the best policy (by the mean reward of the last 100 episodes, or with `keep = "eval"` by the
//! evaluations `evaluate` runs) and a checkpoint to resume from, all written atomically.
//!
//! Several (action, configuration) jobs can train in one lane, on one thread: each collects its own
//! rollout in its own world, then the jobs whose networks and hyperparameters agree are updated
//! together (`ppo::update_group`), which pays libtorch's per-op overhead once for all of them.
//!
//! By concern: `log` (the CSV rows), `checkpoint` (what a resumed run goes on from), `learner` (the
//! PPO loop), `evaluate` (whole-tree episodes of the policy as it stands), `denormal` (subnormals flushed on a lane's thread); here, a lane's jobs trained with
//! their files kept (`train`), what a folder already holds of a job (`held`), and `keep_best`.

mod checkpoint;
mod denormal;
pub mod evaluate;
mod learner;
mod log;
pub mod tensorboard;

use checkpoint::{checkpoint_from_bytes, save_checkpoint};
pub use checkpoint::{checkpoint_path, read_checkpoint, Checkpoint};
use denormal::FlushDenormals;
use evaluate::{EvalFigures, Evaluator, Merit};
pub use learner::{learn, Learner, LearnerState};
use log::check_log;
pub use log::{log_path, read_log, LogRow, CSV_HEADER};

/// The episodes the mean training reward is taken over.
const REWARD_WINDOW: usize = 100;

use super::env::TrainEnv;
use super::ppo::Ppo;
use crate::files::{self, Kind};
use crate::ir::{ActionId, Keep, RlConfig};
use crate::rng::{episode_seed, Rng};
use crate::runtime::policy::{fingerprint, PolicyMeta};
use crate::runtime::Mission;
use crate::spec::RlSpec;
use crate::world::{Scenario, World};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One (action, configuration) to train, from one seed.
pub struct Job<'m, W: World> {
    /// The missions of the action's training scenarios, in the order listed (not empty).
    pub missions: Vec<&'m Mission<W>>,
    pub action: ActionId,
    pub cfg: RlConfig,
    pub spec: RlSpec,
    /// Where all of the job's randomness flows from.
    pub seed: u64,
    /// With restarts, which run of the (action, configuration) this is: its files carry `.rN`.
    pub restart: Option<u32>,
}

impl<W: World> Job<'_, W> {
    /// What the fingerprint reads of the training scenarios.
    fn training_contents(&self) -> String {
        let contents: Vec<String> = self
            .missions
            .iter()
            .map(|m| m.scenario.contents())
            .collect();
        crate::runtime::policy::training_contents(&contents)
    }
}

/// The seed of restart `r` of a training run seeded `seed`: the run's own seed for the first, fresh
/// streams for the others.
pub fn restart_seed(seed: u64, r: u32) -> u64 {
    if r == 0 {
        seed
    } else {
        episode_seed(seed ^ 0x07E5_7A27, r as usize)
    }
}

pub use crate::runtime::policy::stem;

pub fn best_policy_path(dir: &Path, stem: &str) -> PathBuf {
    crate::runtime::policy::stem_path(dir, stem)
}

/// Of the restarts of one (action, configuration), given as (restart, what its kept policy did),
/// keeps the best (the earliest on a tie): its policy and log are copied, atomically, to the
/// names `btc run` reads. Returns the kept restart.
pub fn keep_best(
    dir: &Path,
    action: &str,
    config: &str,
    restarts: &[(u32, Merit)],
) -> Result<u32, String> {
    let &(best, _) = restarts
        .iter()
        .reduce(|b, r| if r.1.better_than(&b.1) { r } else { b })
        .ok_or("no restarts to choose from")?;
    let from = stem(action, config, Some(best));
    let to = stem(action, config, None);
    for (src, dst, kind) in [
        (
            best_policy_path(dir, &from),
            best_policy_path(dir, &to),
            Kind::Policy,
        ),
        (log_path(dir, &from), log_path(dir, &to), Kind::Log),
    ] {
        let bytes = files::read(&src, kind)?;
        crate::files::atomic_write(&dst, &bytes)
            .map_err(|e| format!("cannot write `{}`: {e}", dst.display()))?;
    }
    Ok(best)
}

#[derive(Clone, Debug)]
pub struct Summary {
    pub timesteps: u64,
    pub episodes: u64,
    /// The best mean reward of the last 100 episodes at a rollout's end; `None` when no episode
    /// finished (then no policy was written). With `keep = "eval"`: the mean reward at the
    /// rollout whose policy was kept.
    pub best_mean_reward: Option<f64>,
    /// With evaluations: the best of them (with `keep = "eval"`, the kept policy's).
    pub best_eval: Option<EvalFigures>,
    /// This job's environment steps per second of the lane's wall time (NaN where not measured:
    /// a job gathered by a merge).
    pub steps_per_s: f64,
    pub resumed_from: u64,
}

impl Summary {
    /// What the run is judged by among restarts, as `keep` says; `None` when it kept no policy.
    pub fn merit(&self, keep: Keep) -> Option<Merit> {
        match keep {
            Keep::Reward => self.best_mean_reward.map(Merit::Reward),
            Keep::Eval => self.best_eval.map(Merit::Eval),
        }
    }
}

/// How `train` treats a checkpoint it finds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// Go on from it (one that cannot be used is an error).
    Resume,
    /// Delete it, and the run's policy and log, and start over.
    Fresh,
}

/// What `train` keeps per job besides its learner.
struct Books {
    fp: String,
    world_version: &'static str,
    action: String,
    config: String,
    stem: String,
    seed: u64,
    obs_len: usize,
    n_actions: usize,
    timesteps: u64,
    ckpt: PathBuf,
    log: PathBuf,
    best_path: PathBuf,
    rows: Vec<LogRow>,
    columns: log::Columns,
    /// The mean reward of the kept policy's rollout.
    best: Option<f64>,
    keep: Keep,
    /// The best evaluation so far.
    best_eval: Option<EvalFigures>,
    resumed_from: u64,
    /// The run's folder of TensorBoard event files, when asked for.
    events: Option<PathBuf>,
}

impl Books {
    fn meta(&self, timesteps: u64, mean_reward: f64) -> PolicyMeta {
        PolicyMeta {
            action: self.action.clone(),
            config: self.config.clone(),
            fingerprint: self.fp.clone(),
            world_version: self.world_version.to_string(),
            seed: self.seed,
            timesteps,
            actor_sizes: vec![self.obs_len, 64, 64, self.n_actions],
            critic_sizes: vec![self.obs_len, 64, 64, 1],
            mean_reward,
        }
    }

    /// Keeps the rollout's row, with its evaluation if one followed; saves a better policy (by
    /// `keep`) at once, and the log and a checkpoint every 10 rollouts and at the end. A
    /// non-finite loss or weight stops the run, keeping the last good policy and checkpoint.
    fn record(&mut self, l: &Learner, eval: Option<EvalFigures>) -> Result<(), String> {
        let ppo = &l.ppo;
        let mut row = l.row.clone();
        row.eval = eval;
        if !row.finite() || ppo.model().theta.iter().any(|w| !w.is_finite()) {
            // Only what this run (or the one it resumed) has written is there to keep.
            let kept = match (self.best.is_some(), self.ckpt.exists()) {
                (true, true) => format!(
                    "keeping the last good policy `{}` and checkpoint `{}`",
                    self.best_path.display(),
                    self.ckpt.display()
                ),
                (true, false) => format!(
                    "keeping the last good policy `{}` (no checkpoint was written yet)",
                    self.best_path.display()
                ),
                (false, true) => format!(
                    "keeping the checkpoint `{}` (no episode had ended, so no policy was kept)",
                    self.ckpt.display()
                ),
                (false, false) => {
                    "before any policy or checkpoint was written: nothing is kept".to_string()
                }
            };
            return Err(format!(
                "`{}` diverged: the update of rollout {} ({} steps) gave a loss or weight that is not a number (policy loss {}, value loss {}); stopped, {kept}",
                self.stem,
                row.rollout,
                row.timesteps,
                row.policy_loss,
                row.value_loss,
            ));
        }
        let done = row.timesteps;
        // The earliest of equal evaluations stays the best.
        let evaluated_better = eval.filter(|e| self.best_eval.is_none_or(|b| e.better_than(&b)));
        if evaluated_better.is_some() {
            self.best_eval = evaluated_better;
        }
        let better = match self.keep {
            Keep::Reward => row.episodes > 0 && self.best.is_none_or(|b| row.ep_rew_mean > b),
            Keep::Eval => evaluated_better.is_some(),
        };
        if better {
            self.best = Some(row.ep_rew_mean);
            ppo.policy(self.meta(done, row.ep_rew_mean))
                .save(&self.best_path)?;
        }
        self.rows.push(row);
        if done >= self.timesteps || self.rows.len().is_multiple_of(tensorboard::CHUNK) {
            let columns = self.columns;
            let lines: Vec<String> = self.rows.iter().map(|r| r.csv(columns)).collect();
            let mut text = columns.header();
            text.push('\n');
            for l in &lines {
                text.push_str(l);
                text.push('\n');
            }
            crate::files::atomic_write(&self.log, text.as_bytes())
                .map_err(|e| format!("cannot write `{}`: {e}", self.log.display()))?;
            if let Some(dir) = &self.events {
                tensorboard::write_last(dir, columns, &lines)?;
            }
            let mut state = l.state(self.best);
            state.best_eval = self.best_eval;
            save_checkpoint(
                &self.ckpt,
                self.meta(done, self.best.unwrap_or(0.0)),
                ppo.model(),
                state,
            )?;
        }
        Ok(())
    }

    /// Removes what an earlier run of this job left: checkpoint, policy, log (and event files).
    fn clear(&self) -> Result<(), String> {
        if let Some(dir) = &self.events {
            tensorboard::clear(dir)?;
        }
        for p in [&self.ckpt, &self.best_path, &self.log] {
            match std::fs::remove_file(p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(format!("cannot remove `{}`: {e}", p.display()))
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The checkpoint to go on from, if there is one this job can use; one it cannot is an error.
    fn resumable(&self) -> Result<Option<Checkpoint>, String> {
        if !self.ckpt.exists() {
            return Ok(None);
        }
        let at = self.ckpt.display();
        let c = read_checkpoint(&self.ckpt)
            .map_err(|e| format!("cannot resume from {e}; `--fresh` starts the run over"))?;
        if c.meta.fingerprint != self.fp || c.meta.seed != self.seed {
            return Err(format!(
                "`{at}` is the checkpoint of another spec, training scenario or seed (fingerprint {}, seed {}; this run: {}, {}); `--fresh` starts the run over",
                c.meta.fingerprint, c.meta.seed, self.fp, self.seed
            ));
        }
        if c.learner.done > self.timesteps {
            return Err(format!(
                "`{at}` has trained {} steps, more than the {} asked for; ask for more, or `--fresh` starts over",
                c.learner.done, self.timesteps
            ));
        }
        Ok(Some(c))
    }
}

/// Trains `jobs` side by side in one lane, each for `timesteps[i]` environment steps from its seed,
/// writing under `dir`. With [`Start::Resume`] a checkpoint there is gone on from, so that the run
/// ends as an uninterrupted one would, byte for byte. `progress` is told a job's index, its steps
/// done and its log row after each of its rollouts. With `events_dir`, each job's log is also
/// written as TensorBoard event files under it ([`tensorboard`]).
pub fn train<W: World>(
    jobs: &[Job<W>],
    timesteps: &[u64],
    dir: &Path,
    events_dir: Option<&Path>,
    start: Start,
    progress: &mut dyn FnMut(usize, u64, &LogRow),
) -> Result<Vec<Summary>, String> {
    assert_eq!(jobs.len(), timesteps.len());
    let mut books = Vec::new();
    let mut envs = Vec::new();
    let mut starts = Vec::new();
    let evaluators: Vec<Option<Evaluator<W>>> = jobs
        .iter()
        .map(|j| Evaluator::of(&j.missions, j.action, &j.cfg, j.seed))
        .collect();
    for ((job, &timesteps), evaluator) in jobs.iter().zip(timesteps).zip(&evaluators) {
        if let Some(e) = evaluator {
            e.check(timesteps)?;
        }
        let (action, config) = (job.spec.action.as_str(), job.spec.config.as_str());
        let (seed, stem) = (job.seed, stem(action, config, job.restart));
        let n_actions = job.spec.action_space.discrete;
        let obs_len = job.spec.observation.size;
        let version = job.missions[0].world.version;
        let fp = fingerprint(&job.spec, version, Some(&job.training_contents()));
        let events = events_dir.map(|d| tensorboard::run_dir(d, &stem));
        let mut b = Books {
            fp,
            world_version: version,
            action: action.to_string(),
            config: config.to_string(),
            seed,
            obs_len,
            n_actions,
            timesteps,
            ckpt: checkpoint_path(dir, &stem),
            log: log_path(dir, &stem),
            best_path: best_policy_path(dir, &stem),
            stem,
            rows: Vec::new(),
            columns: log::Columns {
                shaped: job.cfg.shaping.is_some(),
                evaluated: evaluator.is_some(),
            },
            best: None,
            keep: evaluator.as_ref().map_or(Keep::Reward, |e| e.keep),
            best_eval: None,
            resumed_from: 0,
            events,
        };
        let mut ppo = Ppo::new(obs_len, n_actions, &job.cfg.ppo, seed);
        let resumed = match start {
            Start::Fresh => {
                b.clear()?;
                None
            }
            Start::Resume => b.resumable()?,
        };
        // The environment's own stream, the same whether the run is resumed or not.
        let env_seed = episode_seed(seed ^ 0x5EED, 0);
        let state = match resumed {
            None => {
                envs.push(TrainEnv::across(
                    job.missions.clone(),
                    job.action,
                    job.cfg.clone(),
                    env_seed,
                )?);
                None
            }
            Some(c) => {
                ppo.restore(c.model).map_err(|e| {
                    format!("`{}`: {e}; `--fresh` starts the run over", b.ckpt.display())
                })?;
                let st = c.learner;
                b.resumed_from = st.done;
                b.best = st.best;
                b.best_eval = st.best_eval;
                b.rows = read_log(&b.log)
                    .into_iter()
                    .filter(|r| r.timesteps <= st.done)
                    .collect();
                if b.rows.len() as u64 != st.rollouts {
                    return Err(format!(
                        "`{}` holds {} rows up to the checkpoint at {} steps, which was written after {} rollouts; `--fresh` starts the run over",
                        b.log.display(),
                        b.rows.len(),
                        st.done,
                        st.rollouts
                    ));
                }
                let point = st.env.clone().ok_or_else(|| {
                    format!(
                        "`{}` does not say where its environment was; `--fresh` starts the run over",
                        b.ckpt.display()
                    )
                })?;
                envs.push(TrainEnv::resume(
                    job.missions.clone(),
                    job.action,
                    job.cfg.clone(),
                    env_seed,
                    &point,
                )?);
                Some(st)
            }
        };
        // Everything random in the learner (sampling, shuffles) flows from its own stream.
        if let Some(dir) = &b.events {
            // The run's event files as its log holds it, whatever an earlier run left there.
            let lines: Vec<String> = b.rows.iter().map(|r| r.csv(b.columns)).collect();
            tensorboard::write_all(dir, b.columns, &lines)?;
        }
        starts.push((ppo, state, Rng::new(episode_seed(seed, 0))));
        books.push(b);
    }
    let mut learners: Vec<Learner> = envs
        .iter_mut()
        .zip(starts)
        .zip(&books)
        .map(|((env, (ppo, state, rng)), b)| match state {
            Some(st) => Learner::resume(env, ppo, b.timesteps, st),
            None => Learner::new(env, ppo, rng, 0, b.timesteps, 0, 0),
        })
        .collect();
    let start = Instant::now();
    learn(&mut learners, &mut |i, l| {
        let before = l.done - l.roll.len() as u64;
        let eval = match &evaluators[i] {
            Some(e) if e.due(before, l.done) => Some(e.run(&l.ppo)?),
            _ => None,
        };
        books[i].record(l, eval)?;
        let row = books[i].rows.last().expect("a row was just recorded");
        progress(i, row.timesteps, row);
        Ok(())
    })?;
    let secs = start.elapsed().as_secs_f64().max(1e-9);
    Ok(learners
        .iter()
        .zip(&books)
        .map(|(l, b)| Summary {
            timesteps: l.done,
            episodes: l.episodes,
            best_mean_reward: b.best,
            best_eval: b.best_eval,
            steps_per_s: (l.done - b.resumed_from) as f64 / secs,
            resumed_from: b.resumed_from,
        })
        .collect())
}

/// What a folder holds of one job.
pub enum Held {
    /// No checkpoint of the job's name.
    Nothing,
    /// A checkpoint of the job's name from another spec, training scenario or seed (another sweep).
    Another(String),
    /// The job's checkpoint, this many steps into its run.
    Unfinished(u64),
    /// The job finished: its summary and its files (checkpoint, log, best policy where an episode
    /// ended), read and checked as `btc train` and `btc run` read them.
    Finished(Summary, Vec<(PathBuf, Vec<u8>)>),
}

/// What `dir` holds of `job`, run for `timesteps`. A finished job's files that do not hold
/// together (a damaged checkpoint or policy, a policy of another run, a log that is not the one
/// the checkpoint was written with, a file missing) are an error naming the file.
pub fn held<W: World>(dir: &Path, job: &Job<W>, timesteps: u64) -> Result<Held, String> {
    let stem = stem(&job.spec.action, &job.spec.config, job.restart);
    let path = checkpoint_path(dir, &stem);
    let Some(bytes) = files::read_if_there(&path, Kind::Checkpoint)? else {
        return Ok(Held::Nothing);
    };
    let c = checkpoint_from_bytes(&path, &bytes)?;
    let fp = fingerprint(
        &job.spec,
        job.missions[0].world.version,
        Some(&job.training_contents()),
    );
    if c.meta.fingerprint != fp || c.meta.seed != job.seed {
        return Ok(Held::Another(format!(
            "`{}` is the checkpoint of another spec, training scenario or seed (fingerprint {}, seed {}; this job: {fp}, {})",
            path.display(),
            c.meta.fingerprint,
            c.meta.seed,
            job.seed
        )));
    }
    let st = &c.learner;
    if st.done != timesteps {
        return Ok(Held::Unfinished(st.done));
    }
    let log = log_path(dir, &stem);
    let text = files::read(&log, Kind::Log)?;
    check_log(&log, &text, st, job.cfg.eval.keep)?;
    let mut files = vec![(path, bytes), (log, text)];
    let policy = best_policy_path(dir, &stem);
    match (st.best, files::read(&policy, Kind::Policy)) {
        (None, _) => {}
        (Some(_), Err(e)) => {
            return Err(format!(
                "{e}: its run's checkpoint says an episode ended, so the run kept this policy"
            ))
        }
        (Some(best), Ok(b)) => {
            let p = crate::runtime::policy::Policy::from_bytes(&b)
                .map_err(|e| format!("`{}`: {e}", policy.display()))?;
            let m = &p.meta;
            if m.fingerprint != fp
                || m.seed != job.seed
                || m.action != job.spec.action
                || m.config != job.spec.config
                || m.mean_reward != best
            {
                return Err(format!(
                    "`{}` is not the best policy of the run its checkpoint `{}` records (its mean reward {}, seed {}; the checkpoint's best {best}, seed {})",
                    policy.display(),
                    checkpoint_path(dir, &stem).display(),
                    m.mean_reward,
                    m.seed,
                    job.seed
                ));
            }
            files.push((policy, b));
        }
    }
    Ok(Held::Finished(
        Summary {
            timesteps: st.done,
            episodes: st.episodes,
            best_mean_reward: st.best,
            best_eval: st.best_eval,
            steps_per_s: f64::NAN,
            resumed_from: 0,
        },
        files,
    ))
}
