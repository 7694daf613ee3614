//! Training learned actions: rollouts with the tree in the loop, PPO updates, per-rollout CSV logs,
//! the best policy (by the mean reward of the last 100 episodes) and a checkpoint to resume from, all
//! written atomically.
//!
//! Several (action, configuration) jobs can train in one lane, on one thread: each collects its own
//! rollout in its own world, then the jobs whose networks and hyperparameters agree are updated
//! together (`ppo::update_group`), which pays libtorch's per-op overhead once for all of them.

use super::env::{Env, ResumePoint, TrainEnv};
use super::gae::gae;
use super::ppo::{update_group, Batch, Model, Ppo, Rollout};
use crate::files::{self, Kind};
use crate::ir::{ActionId, RlConfig};
use crate::rng::{episode_seed, Rng};
use crate::runtime::policy::{fingerprint, PolicyMeta};
use crate::runtime::Mission;
use crate::spec::RlSpec;
use crate::world::{Scenario, World};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One (action, configuration) to train, from one seed.
pub struct Job<'m, W: World> {
    pub mission: &'m Mission<W>,
    pub action: ActionId,
    pub cfg: RlConfig,
    pub spec: RlSpec,
    /// Where all of the job's randomness flows from.
    pub seed: u64,
    /// With restarts, which run of the (action, configuration) this is: its files carry `.rN`.
    pub restart: Option<u32>,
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

#[derive(Clone, Debug, Default, PartialEq)]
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

/// The log's columns: everything in a row but its wall-clock speed, so that a run's log is the same
/// bytes however fast the machine (and an interrupted run's, resumed, the uninterrupted run's).
pub const CSV_HEADER: &str =
    "rollout,timesteps,episodes,ep_rew_mean,ep_len_mean,policy_loss,value_loss,entropy,approx_kl,clip_fraction";

impl LogRow {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{:.4},{:.2},{:.6},{:.4},{:.5},{:.6},{:.5}",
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
        )
    }

    /// A row of a log; logs of earlier versions had an 11th column, the steps per second.
    fn parse(line: &str) -> Option<LogRow> {
        let f: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (f.len() == 10 || f.len() == 11).then(|| LogRow {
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
            steps_per_s: f.get(10).copied().unwrap_or(0.0),
        })
    }

    /// Every figure of the row is a number (not NaN or infinite).
    fn finite(&self) -> bool {
        [
            self.ep_rew_mean,
            self.ep_len_mean,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction,
        ]
        .iter()
        .all(|x| x.is_finite())
    }
}

pub fn read_log(path: &Path) -> Vec<LogRow> {
    files::read(path, Kind::Log)
        .ok()
        .and_then(|b| String::from_utf8(b).ok())
        .map(|t| t.lines().skip(1).filter_map(LogRow::parse).collect())
        .unwrap_or_default()
}

pub fn checkpoint_path(dir: &Path, stem: &str) -> PathBuf {
    dir.join(format!("{stem}.checkpoint.btp"))
}

/// The checkpoint format: see [`crate::runtime::blob`]; the floats are the model's weights, then
/// Adam's first and second moments.
const CHECKPOINT_MAGIC: &str = "btc-checkpoint 2";

/// A checkpoint's header: the policy's metadata, Adam's step count, the length of each of the
/// three vectors that follow, and the learner's state.
#[derive(serde::Serialize, serde::Deserialize)]
struct CheckpointHeader {
    meta: PolicyMeta,
    adam_steps: u64,
    params: usize,
    learner: LearnerState,
}

/// Writes a checkpoint atomically: the model's weights with Adam's state, so that a resumed run
/// goes on with the optimiser where it was (a fresh Adam's first steps move every weight by about
/// the learning rate, whatever its gradient), and the learner's state, so that it goes on exactly
/// as the uninterrupted run.
fn save_checkpoint(
    path: &Path,
    meta: PolicyMeta,
    model: &Model,
    learner: LearnerState,
) -> Result<(), String> {
    let header = CheckpointHeader {
        meta,
        adam_steps: model.steps,
        params: model.theta.len(),
        learner,
    };
    let bytes = crate::runtime::blob::write(
        CHECKPOINT_MAGIC,
        &header,
        model.theta.iter().chain(&model.m).chain(&model.v),
    );
    crate::files::atomic_write(path, &bytes)
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

/// The episodes the mean training reward is taken over.
const REWARD_WINDOW: usize = 100;

/// A checkpoint read back: the policy's metadata, the model and the learner's state.
#[derive(Debug)]
pub struct Checkpoint {
    pub meta: PolicyMeta,
    pub model: Model,
    pub learner: LearnerState,
}

/// Reads a checkpoint written by `save_checkpoint`.
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint, String> {
    let bytes = files::read(path, Kind::Checkpoint)?;
    checkpoint_from_bytes(path, &bytes)
}

/// A checkpoint from the bytes of the file at `path` (named in errors).
fn checkpoint_from_bytes(path: &Path, bytes: &[u8]) -> Result<Checkpoint, String> {
    let bad = |what: String| format!("`{}`: {what}", path.display());
    let (header, floats): (CheckpointHeader, Vec<f32>) = crate::runtime::blob::read(
        bytes,
        CHECKPOINT_MAGIC,
        "written by another btc; `--fresh` starts the run over",
    )
    .map_err(bad)?;
    let n = header.params;
    if Some(floats.len()) != n.checked_mul(3) {
        return Err(bad(format!(
            "holds {} numbers of state, its header says 3 x {n}",
            floats.len()
        )));
    }
    let st = &header.learner;
    if st.recent.len() > REWARD_WINDOW || st.recent.len() as u64 > st.episodes {
        return Err(bad(format!(
            "its window of recent episodes holds {} of {} episodes (at most {REWARD_WINDOW}); `--fresh` starts the run over",
            st.recent.len(),
            st.episodes
        )));
    }
    if st.rollouts > st.done {
        return Err(bad(format!(
            "{} rollouts in {} steps cannot be; `--fresh` starts the run over",
            st.rollouts, st.done
        )));
    }
    let model = Model {
        theta: floats[..n].to_vec(),
        m: floats[n..2 * n].to_vec(),
        v: floats[2 * n..].to_vec(),
        steps: header.adam_steps,
    };
    Ok(Checkpoint {
        meta: header.meta,
        model,
        learner: header.learner,
    })
}

pub fn log_path(dir: &Path, stem: &str) -> PathBuf {
    dir.join(format!("{stem}.csv"))
}

pub fn best_policy_path(dir: &Path, stem: &str) -> PathBuf {
    crate::runtime::policy::stem_path(dir, stem)
}

/// Of the restarts of one (action, configuration), given as (restart, best mean training reward),
/// keeps the one with the highest reward (the earliest on a tie): its policy and log are copied,
/// atomically, to the names `btc run` reads. Returns the kept restart.
pub fn keep_best(
    dir: &Path,
    action: &str,
    config: &str,
    restarts: &[(u32, f64)],
) -> Result<u32, String> {
    let &(best, _) = restarts
        .iter()
        .reduce(|b, r| if r.1 > b.1 { r } else { b })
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
    /// finished (then no policy was written).
    pub best_mean_reward: Option<f64>,
    /// This job's environment steps per second of the lane's wall time (NaN where not measured:
    /// a job gathered by a merge).
    pub steps_per_s: f64,
    pub resumed_from: u64,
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
    best: Option<f64>,
    resumed_from: u64,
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

    /// Keeps the rollout's row; saves a better policy at once, and the log and a checkpoint every
    /// 10 rollouts and at the end. A non-finite loss or weight stops the run, keeping the last good
    /// policy and checkpoint.
    fn record(&mut self, l: &Learner) -> Result<(), String> {
        let (ppo, row) = (&l.ppo, &l.row);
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
        if row.episodes > 0 && self.best.is_none_or(|b| row.ep_rew_mean > b) {
            self.best = Some(row.ep_rew_mean);
            ppo.policy(self.meta(done, row.ep_rew_mean))
                .save(&self.best_path)?;
        }
        self.rows.push(row.clone());
        if done >= self.timesteps || self.rows.len().is_multiple_of(10) {
            let mut text = String::from(CSV_HEADER);
            text.push('\n');
            for r in &self.rows {
                text.push_str(&r.csv());
                text.push('\n');
            }
            crate::files::atomic_write(&self.log, text.as_bytes())
                .map_err(|e| format!("cannot write `{}`: {e}", self.log.display()))?;
            save_checkpoint(
                &self.ckpt,
                self.meta(done, self.best.unwrap_or(0.0)),
                ppo.model(),
                l.state(self.best),
            )?;
        }
        Ok(())
    }

    /// Removes what an earlier run of this job left: checkpoint, policy, log.
    fn clear(&self) -> Result<(), String> {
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
/// done and its log row after each of its rollouts.
pub fn train<W: World>(
    jobs: &[Job<W>],
    timesteps: &[u64],
    dir: &Path,
    start: Start,
    progress: &mut dyn FnMut(usize, u64, &LogRow),
) -> Result<Vec<Summary>, String> {
    assert_eq!(jobs.len(), timesteps.len());
    let mut books = Vec::new();
    let mut envs = Vec::new();
    let mut starts = Vec::new();
    for (job, &timesteps) in jobs.iter().zip(timesteps) {
        let (action, config) = (job.spec.action.as_str(), job.spec.config.as_str());
        let (seed, stem) = (job.seed, stem(action, config, job.restart));
        let n_actions = job.spec.action_space.discrete;
        let obs_len = job.spec.observation.size;
        let version = job.mission.world.version;
        let fp = fingerprint(&job.spec, version, Some(&job.mission.scenario.contents()));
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
            best: None,
            resumed_from: 0,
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
                envs.push(TrainEnv::new(
                    job.mission,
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
                    job.mission,
                    job.action,
                    job.cfg.clone(),
                    env_seed,
                    &point,
                )?);
                Some(st)
            }
        };
        // Everything random in the learner (sampling, shuffles) flows from its own stream.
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
        books[i].record(l)?;
        progress(i, l.row.timesteps, &l.row);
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
        job.mission.world.version,
        Some(&job.mission.scenario.contents()),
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
    check_log(&log, &text, st)?;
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
            steps_per_s: f64::NAN,
            resumed_from: 0,
        },
        files,
    ))
}

/// A finished run's log against its checkpoint: the header, one row per rollout in order, each
/// line as the run writes it, the last at the checkpoint's steps and episodes, and the best mean
/// reward among its rows.
fn check_log(path: &Path, text: &[u8], st: &LearnerState) -> Result<(), String> {
    let bad = |what: String| {
        Err(format!(
            "`{}` is not the log its run's checkpoint was written with: {what}",
            path.display()
        ))
    };
    let Ok(text) = std::str::from_utf8(text) else {
        return bad("it is not text".into());
    };
    let mut lines = text.split_terminator('\n');
    if lines.next() != Some(CSV_HEADER) {
        return bad("its first line is not the log's header".into());
    }
    let mut rows = 0u64;
    let mut last: Option<LogRow> = None;
    let mut best: Option<f64> = None;
    for (i, line) in lines.enumerate() {
        // Logs from before 2026-12-15 end their rows with the steps per second.
        let row = LogRow::parse(line).filter(|r| {
            let csv = r.csv();
            line == csv
                || line
                    .strip_prefix(&csv)
                    .is_some_and(|speed| speed.starts_with(','))
        });
        let Some(row) = row else {
            return bad(format!("line {} is not a row as btc writes them", i + 2));
        };
        if row.rollout != i as u64 + 1 {
            return bad(format!(
                "line {} is rollout {}, not {}",
                i + 2,
                row.rollout,
                i + 1
            ));
        }
        if row.episodes > 0 && best.is_none_or(|b| row.ep_rew_mean > b) {
            best = Some(row.ep_rew_mean);
        }
        rows += 1;
        last = Some(row);
    }
    if rows != st.rollouts {
        return bad(format!(
            "{rows} rows, the checkpoint was written after {} rollouts",
            st.rollouts
        ));
    }
    if let Some(l) = &last {
        if l.timesteps != st.done {
            return bad(format!(
                "its last row is at {} steps, the checkpoint at {}",
                l.timesteps, st.done
            ));
        }
    }
    let shown = |b: Option<f64>| b.map(|b| format!("{b:.4}"));
    if shown(best) != shown(st.best) {
        return bad(format!(
            "its best mean reward is {}, the checkpoint's {}",
            shown(best).unwrap_or_else(|| "none".into()),
            shown(st.best).unwrap_or_else(|| "none".into())
        ));
    }
    Ok(())
}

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
    /// The episode in progress: its reward and length so far.
    pub ep_reward: f64,
    pub ep_len: u64,
    /// The best mean reward so far, if an episode finished.
    pub best: Option<f64>,
    pub env: Option<ResumePoint>,
}

/// One PPO run in progress: its environment, networks, generator and episode statistics.
pub struct Learner<'e> {
    env: &'e mut dyn Env,
    pub ppo: Ppo,
    rng: Rng,
    /// Environment steps done, and to do in all.
    pub done: u64,
    pub timesteps: u64,
    pub rollouts: u64,
    pub episodes: u64,
    obs: Vec<f32>,
    recent: VecDeque<(f64, u64)>,
    ep_reward: f64,
    ep_len: u64,
    roll: Rollout,
    adv: Vec<f32>,
    returns: Vec<f32>,
    row: LogRow,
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
        l.ep_reward = st.ep_reward;
        l.ep_len = st.ep_len;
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
            ep_reward: self.ep_reward,
            ep_len: self.ep_len,
            best,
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
            if step.terminated || step.truncated {
                if self.recent.len() == REWARD_WINDOW {
                    self.recent.pop_front();
                }
                self.recent.push_back((self.ep_reward, self.ep_len));
                self.episodes += 1;
                self.ep_reward = 0.0;
                self.ep_len = 0;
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

/// Flush-to-zero and denormals-are-zero for this thread's vector arithmetic while it lives, as
/// torch's `set_flush_denormal(True)`. Adam's moments decay geometrically where gradients vanish and
/// sink into the subnormal range, where every operation on them takes a slow path: a 300k-step run
/// of `chase_cow` took 34.1 s without this and 24.9 s with it, and gave the same policy byte for byte.
/// Values below 1.2e-38 count as 0 (against Adam's eps of 1e-5 and weights of order 0.1 they weigh
/// nothing).
struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    fn on_this_thread() -> FlushDenormals {
        #[cfg(target_arch = "x86_64")]
        {
            let saved = mxcsr::get();
            // FTZ (bit 15) and DAZ (bit 6).
            mxcsr::set(saved | 0x8040);
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushDenormals {}
    }
}

impl Drop for FlushDenormals {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        mxcsr::set(self.saved);
    }
}

#[cfg(target_arch = "x86_64")]
mod mxcsr {
    use std::arch::asm;

    pub fn get() -> u32 {
        let mut v: u32 = 0;
        // SAFETY: stmxcsr stores the 4-byte control register to the address given, a live u32.
        unsafe { asm!("stmxcsr [{}]", in(reg) &mut v, options(nostack, preserves_flags)) };
        v
    }

    pub fn set(v: u32) {
        // SAFETY: ldmxcsr loads the control register from a live u32; the values set here only
        // change rounding of subnormals and keep all exceptions masked as they were.
        unsafe { asm!("ldmxcsr [{}]", in(reg) &v, options(nostack, readonly, preserves_flags)) };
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
                    policy_loss: stats.policy_loss,
                    value_loss: stats.value_loss,
                    entropy: stats.entropy,
                    approx_kl: stats.approx_kl,
                    clip_fraction: stats.clip_fraction,
                    steps_per_s: 0.0,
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
