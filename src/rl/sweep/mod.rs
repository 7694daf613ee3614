//! The training driver behind `btc train`: the sweep of a tree is its jobs, every (learned action,
//! configuration) `restarts` times, each from its own seed; they are dealt into lanes that train on
//! threads of their own, then the best restart of each pair is kept, the training curves drawn, and
//! a summary written. The sweep also comes apart: its plan as data, one job or one shard of the
//! jobs on a machine of a cluster, and a merge of the jobs' files that keeps and draws as one
//! machine would.

use super::lock::OutLock;
use super::train::{self, Job, LogRow, Summary};
use crate::chain::Bt;
use crate::compiled::Compiled;
use crate::eval::Configs;
use crate::ir::Program;
use crate::project::training_scenario;
use crate::runtime::Mission;
use crate::spec::{self, RlSpec};
use crate::world::World;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

mod report;
mod trainers;

pub use report::{Progress, Quiet, RunInfo, TrainReport};
pub use trainers::{Sweep, Trainers};

/// A checked `btc train`.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// Train only these actions (empty: every learned action).
    pub actions: Vec<String>,
    pub configs: Configs,
    /// Environment steps per run (default: the learn block's `timesteps`).
    pub timesteps: Option<u64>,
    pub seed: u64,
    /// Where policies, checkpoints, logs and plots go.
    pub out: PathBuf,
    /// Lanes, one thread each.
    pub jobs: usize,
    /// Runs per (action, configuration) (default: the learn block's `restarts`).
    pub restarts: Option<u32>,
    /// Whether to go on from checkpoints found in `out`, or start over.
    pub start: train::Start,
    /// Which of the sweep's jobs to train.
    pub select: Select,
    /// Where each run's log is also written as TensorBoard event files, a folder per run.
    pub tensorboard: Option<PathBuf>,
}

/// Which jobs of a sweep one `btc train` trains. With anything but `All` it trains only those and
/// writes only their own files (policy, log, checkpoint); a merge then keeps and draws.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Select {
    /// Every job; then the best restarts kept, the curves drawn.
    All,
    /// The job of this index in the plan.
    Job(usize),
    /// The jobs whose index is `index` modulo `count`.
    Shard { index: usize, count: usize },
}

impl Select {
    fn picks(&self, job: usize) -> bool {
        match *self {
            Select::All => true,
            Select::Job(k) => job == k,
            Select::Shard { index, count } => job % count == index,
        }
    }
}

/// One job of a sweep's plan (`btc train --plan` prints one JSON line each), with the files it
/// writes under the output folder.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PlannedJob {
    pub job: usize,
    pub action: String,
    pub config: String,
    /// With restarts, which one (its files carry `.rN`).
    pub restart: Option<u32>,
    pub seed: u64,
    pub timesteps: u64,
    /// The scenario it trains in, or the list its worlds are drawn from (`1`, `[1, 2]`).
    pub scenario: crate::spec::Scenarios,
    pub policy: PathBuf,
    pub log: PathBuf,
    pub checkpoint: PathBuf,
    /// With `--tensorboard DIR`, the folder of its event files.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tensorboard: Option<PathBuf>,
}

/// One (action, configuration) to train: its scenarios, action, settings and spec.
struct Pair {
    scenarios: Vec<crate::ir::TrainingScenario>,
    action: crate::ir::ActionId,
    cfg: crate::ir::RlConfig,
    spec: RlSpec,
}

/// A mission per training scenario.
type Missions<W> = HashMap<crate::ir::TrainingScenario, Mission<W>>;

/// One training run of a pair.
struct Run {
    pair: usize,
    restart: Option<u32>,
    seed: u64,
    timesteps: u64,
}

/// Every job of the sweep the options describe, in the fixed order that `--job K` and `--shard`
/// count in: pairs as the specs list them, restarts in order.
pub fn plan<W: World>(c: &Compiled, o: &TrainOptions) -> Result<Vec<PlannedJob>, String> {
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    let (pairs, _) = pairs::<W>(tree, p, bt, o)?;
    Ok(runs(&pairs, o)?
        .iter()
        .enumerate()
        .map(|(job, r)| {
            let s = &pairs[r.pair].spec;
            let stem = train::stem(&s.action, &s.config, r.restart);
            PlannedJob {
                job,
                action: s.action.clone(),
                config: s.config.clone(),
                restart: r.restart,
                seed: r.seed,
                timesteps: r.timesteps,
                scenario: crate::spec::Scenarios::of(&pairs[r.pair].scenarios)
                    .expect("a pair trains in some scenario"),
                policy: train::best_policy_path(&o.out, &stem),
                log: train::log_path(&o.out, &stem),
                checkpoint: train::checkpoint_path(&o.out, &stem),
                tensorboard: o
                    .tensorboard
                    .as_ref()
                    .map(|d| train::tensorboard::run_dir(d, &stem)),
            }
        })
        .collect())
}

/// Trains the learned actions of a compiled tree of world `W` (`tree` is where its scenarios are
/// found: [`crate::project`]): the jobs `o.select` picks; with all of them, then keeps the best
/// restarts and draws the curves.
pub fn train<W: World>(
    c: &Compiled,
    o: &TrainOptions,
    progress: &dyn Progress,
) -> Result<TrainReport, String>
where
    W::Scenario: Sync,
{
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    let (pairs, missions) = pairs::<W>(tree, p, bt, o)?;
    let out = &o.out;
    let all = runs(&pairs, o)?;
    let count = all.len();
    if let Select::Job(k) = o.select {
        if k >= count {
            return Err(format!(
                "there is no job {k}: the sweep has {count} (0 to {}; `--plan` lists them)",
                count - 1
            ));
        }
    }
    let picked: Vec<usize> = (0..count).filter(|&j| o.select.picks(j)).collect();
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
    // The whole sweep holds the folder; a job holds its own files only, so that jobs of one
    // sweep on a shared folder do not wait for each other.
    let _folder = match o.select {
        Select::All => Some(OutLock::take(out, ".btc-train.lock")?),
        _ => None,
    };
    let _jobs = picked
        .iter()
        .map(|&j| {
            let s = &pairs[all[j].pair].spec;
            let stem = train::stem(&s.action, &s.config, all[j].restart);
            OutLock::take(out, &format!("{stem}.lock"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    // With their locks held, the temporary files of these jobs (and, holding the folder, of the
    // files kept from them) can only be a stopped run's.
    let mut stems: Vec<String> = picked
        .iter()
        .map(|&j| {
            let s = &pairs[all[j].pair].spec;
            train::stem(&s.action, &s.config, all[j].restart)
        })
        .collect();
    if _folder.is_some() {
        stems.extend(picked.iter().map(|&j| {
            let s = &pairs[all[j].pair].spec;
            train::stem(&s.action, &s.config, None)
        }));
    }
    super::lock::remove_stale_temps(out, &stems);
    let runs: Vec<&Run> = picked.iter().map(|&j| &all[j]).collect();
    let mut infos = Vec::new();
    for r in &runs {
        let s = &pairs[r.pair].spec;
        // What a resumed run has done already; a checkpoint that cannot be used is the
        // training's own error to give, so it counts as nothing here.
        let done = match o.start {
            train::Start::Resume => {
                match train::held(out, &job_of(&pairs, &missions, r), r.timesteps) {
                    Ok(train::Held::Unfinished(done)) => done,
                    Ok(train::Held::Finished(..)) => r.timesteps,
                    _ => 0,
                }
            }
            train::Start::Fresh => 0,
        };
        infos.push(RunInfo {
            name: train::stem(&s.action, &s.config, r.restart).replacen('.', "/", 1),
            timesteps: r.timesteps,
            done,
        });
    }
    progress.plan(&infos, o.jobs.max(1).min(runs.len()));
    let summaries = train_in_lanes(&pairs, &missions, &runs, o, progress)?;
    let done = match o.select {
        Select::All => {
            let done = keep_best(&pairs, &all, summaries, out)?;
            plot(p, &done, out)?;
            done
        }
        _ => named(&pairs, &runs, summaries, &HashMap::new()),
    };
    Ok(TrainReport {
        runs: done,
        out: out.clone(),
    })
}

/// Gathers the files of every job of the sweep from the folders `from` into `o.out`, then keeps
/// the best restarts and draws the curves as [`train`] of the whole sweep does. A folder holds a
/// job when it has the job's checkpoint (its spec, training scenario and seed), finished; folders
/// holding another sweep's file of that name, or the job half done, are passed over, so the order
/// of `from` does not matter. Every file is checked as its reader checks it before anything is
/// written; a missing folder, a damaged or inconsistent file, or a job no folder holds is an error
/// naming it, and then nothing is written.
pub fn merge<W: World>(
    c: &Compiled,
    o: &TrainOptions,
    from: &[PathBuf],
) -> Result<TrainReport, String> {
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    for dir in from {
        if !dir.is_dir() {
            return Err(format!(
                "`{}` given to `--merge` is not a folder; nothing was written",
                dir.display()
            ));
        }
    }
    let (pairs, missions) = pairs::<W>(tree, p, bt, o)?;
    let all = runs(&pairs, o)?;
    let mut found = Vec::new();
    let mut missing = Vec::new();
    for (j, r) in all.iter().enumerate() {
        let job = job_of(&pairs, &missions, r);
        let mut hit = None;
        let mut seen = Vec::new();
        for dir in from {
            match train::held(dir, &job, r.timesteps)
                .map_err(|e| format!("{e}; nothing was written"))?
            {
                train::Held::Finished(sum, files) => {
                    if hit.is_none() {
                        hit = Some((sum, files));
                    }
                }
                train::Held::Nothing => {}
                train::Held::Another(why) => seen.push(why),
                train::Held::Unfinished(done) => seen.push(format!(
                    "`{}` has it at {done} of {} steps",
                    dir.display(),
                    r.timesteps
                )),
            }
        }
        let name = train::stem(&job.spec.action, &job.spec.config, r.restart).replacen('.', "/", 1);
        match hit {
            Some(h) => found.push(h),
            None if seen.is_empty() => missing.push(format!("{j} ({name})")),
            None => missing.push(format!("{j} ({name}: {})", seen.join("; "))),
        }
    }
    if !missing.is_empty() {
        return Err(format!(
            "{} of {} jobs have not finished in {}: job{} {}; nothing was written",
            missing.len(),
            all.len(),
            from.iter()
                .map(|d| format!("`{}`", d.display()))
                .collect::<Vec<_>>()
                .join(", "),
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        ));
    }
    let out = &o.out;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
    let _folder = OutLock::take(out, ".btc-train.lock")?;
    let mut summaries = Vec::new();
    for (sum, files) in found {
        for (src, bytes) in files {
            let dst = out.join(src.file_name().expect("a file"));
            if same_path(&src, &dst) {
                continue;
            }
            crate::files::atomic_write(&dst, &bytes)
                .map_err(|e| format!("cannot write `{}`: {e}", dst.display()))?;
        }
        summaries.push(sum);
    }
    if let Some(dir) = &o.tensorboard {
        for r in &all {
            let s = &pairs[r.pair].spec;
            let stem = train::stem(&s.action, &s.config, r.restart);
            train::tensorboard::write_from_log(
                &train::tensorboard::run_dir(dir, &stem),
                &train::log_path(out, &stem),
            )?;
        }
    }
    let done = keep_best(&pairs, &all, summaries, out)?;
    plot(p, &done, out)?;
    Ok(TrainReport {
        runs: done,
        out: out.clone(),
    })
}

/// Whether two paths name one file (both there, same device and inode), so that a merge into a
/// folder it gathers from leaves the files in place.
fn same_path(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The (action, configuration) pairs the options select, and a mission per training scenario.
fn pairs<W: World>(
    tree: &Path,
    p: &Program,
    bt: &Bt,
    o: &TrainOptions,
) -> Result<(Vec<Pair>, Missions<W>), String> {
    let all_specs = spec::specs(p, bt).specs;
    let learned: Vec<&str> = all_specs.iter().map(|s| s.action.as_str()).collect();
    if let Some(a) = o.actions.iter().find(|a| !learned.contains(&a.as_str())) {
        let mut names = learned.clone();
        names.dedup();
        return Err(format!(
            "`--action {a}`: `{}` learns no action `{a}` (its learned actions: {})",
            tree.display(),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        ));
    }
    if o.configs == Configs::Scripted {
        return Err(format!(
            "nothing to train in `{}`: every action runs its scripted skill; name a configuration of the learn block, or `all`",
            crate::options::SCRIPTED
        ));
    }
    let specs: Vec<RlSpec> = all_specs
        .into_iter()
        .filter(|s| o.actions.is_empty() || o.actions.contains(&s.action))
        .filter(|s| o.configs.takes(&s.config))
        .collect();
    if specs.is_empty() {
        let config = o.configs.name();
        return Err(format!(
            "nothing to train: no learned action{} with configuration `{config}` in `{}`",
            if o.actions.is_empty() {
                String::new()
            } else {
                format!(" among {}", o.actions.join(", "))
            },
            tree.display()
        ));
    }
    let mut missions: Missions<W> = HashMap::new();
    let mut pairs = Vec::new();
    for s in specs {
        let a = p
            .action_by_name(&s.action)
            .expect("specs name actions of the program");
        let cfg = p
            .learned(a)
            .and_then(|l| l.configs.iter().find(|c| c.name == s.config))
            .expect("spec from config")
            .clone();
        if cfg.scenarios.is_empty() {
            return Err(format!(
                "the learn block gives `{}` no `scenario = N` (or `\"FILE\"`) to train in",
                s.action
            ));
        }
        for n in &cfg.scenarios {
            if let std::collections::hash_map::Entry::Vacant(slot) = missions.entry(n.clone()) {
                let scenario = training_scenario::<W>(tree, p.world, n)?;
                slot.insert(Mission::new(p, bt, scenario)?);
            }
        }
        pairs.push(Pair {
            scenarios: cfg.scenarios.clone(),
            action: a,
            cfg,
            spec: s,
        });
    }
    Ok((pairs, missions))
}

/// Every pair `restarts` times, each run from its own seed; an error where the sweep's steps in
/// all do not fit the 64 bits they are counted in.
fn runs(pairs: &[Pair], o: &TrainOptions) -> Result<Vec<Run>, String> {
    let mut runs = Vec::new();
    let mut total: u64 = 0;
    for (i, pair) in pairs.iter().enumerate() {
        let n = o.restarts.unwrap_or(pair.cfg.restarts);
        for r in 0..n {
            let timesteps = o.timesteps.unwrap_or(pair.cfg.timesteps);
            total = total.checked_add(timesteps).ok_or_else(|| {
                format!(
                    "the sweep's environment steps in all pass {} (its runs of {timesteps} steps each, {n} per (action, configuration)); give fewer `--timesteps` or `--restarts`",
                    u64::MAX
                )
            })?;
            runs.push(Run {
                pair: i,
                restart: (n > 1).then_some(r),
                seed: train::restart_seed(o.seed, r),
                timesteps,
            });
        }
    }
    Ok(runs)
}

/// The training job of a run.
fn job_of<'m, W: World>(pairs: &[Pair], missions: &'m Missions<W>, r: &Run) -> Job<'m, W> {
    let pair = &pairs[r.pair];
    Job {
        missions: pair.scenarios.iter().map(|n| &missions[n]).collect(),
        action: pair.action,
        cfg: pair.cfg.clone(),
        spec: pair.spec.clone(),
        seed: r.seed,
        restart: r.restart,
    }
}

/// Trains the runs in lanes, one per thread; within a lane they are updated together (see
/// [`train::learn`]). Returns each run's summary, in run order.
fn train_in_lanes<W: World>(
    pairs: &[Pair],
    missions: &Missions<W>,
    runs: &[&Run],
    o: &TrainOptions,
    progress: &dyn Progress,
) -> Result<Vec<Summary>, String>
where
    W::Scenario: Sync,
{
    // One libtorch thread per lane: the networks are small, and policies train side by side.
    tch::set_num_threads(1);
    // No more threads than runs: a thread without a lane would only wait.
    let threads = o.jobs.clamp(1, runs.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    // Dealt round-robin, so that each lane gets its share of every action's (differently costly)
    // worlds; what a policy learns does not depend on its lane.
    let lanes = threads.min(runs.len());
    let lane_runs: Vec<Vec<usize>> = (0..lanes)
        .map(|l| (l..runs.len()).step_by(lanes).collect())
        .collect();
    type Trained = Vec<(usize, Summary)>;
    let results: Vec<Result<Trained, String>> = pool.install(|| {
        use rayon::prelude::*;
        lane_runs
            .par_iter()
            .map(|lane| {
                let jobs: Vec<Job<W>> = lane
                    .iter()
                    .map(|&j| job_of(pairs, missions, runs[j]))
                    .collect();
                let steps: Vec<u64> = lane.iter().map(|&j| runs[j].timesteps).collect();
                let r = train::train(
                    &jobs,
                    &steps,
                    &o.out,
                    o.tensorboard.as_deref(),
                    o.start,
                    &mut |i, done, row| progress.rollout(lane[i], done, row),
                );
                lane.iter().for_each(|&j| progress.finished(j));
                r.map(|sums| lane.iter().copied().zip(sums).collect())
            })
            .collect()
    });
    let mut by_run = Vec::new();
    for r in results {
        by_run.extend(r?);
    }
    by_run.sort_by_key(|(j, _)| *j);
    Ok(by_run.into_iter().map(|(_, s)| s).collect())
}

/// Of several restarts of a pair, the best (by mean training reward, or with `keep = "eval"` by
/// evaluation) takes the policy's own name. Returns (action, configuration as run, summary) per run, marking the kept ones.
fn keep_best(
    pairs: &[Pair],
    runs: &[Run],
    summaries: Vec<Summary>,
    out: &Path,
) -> Result<Vec<(String, String, Summary)>, String> {
    let mut kept: HashMap<usize, u32> = HashMap::new();
    for (i, pair) in pairs.iter().enumerate() {
        let keep = pair.cfg.eval.keep;
        let tried: Vec<(u32, train::evaluate::Merit)> = runs
            .iter()
            .zip(&summaries)
            .filter(|(r, _)| r.pair == i)
            .filter_map(|(r, sum)| Some((r.restart?, sum.merit(keep)?)))
            .collect();
        if !tried.is_empty() {
            let s = &pair.spec;
            kept.insert(i, train::keep_best(out, &s.action, &s.config, &tried)?);
        }
    }
    let runs: Vec<&Run> = runs.iter().collect();
    Ok(named(pairs, &runs, summaries, &kept))
}

/// (action, configuration as run, summary) per run, marking the restarts `kept`.
fn named(
    pairs: &[Pair],
    runs: &[&Run],
    summaries: Vec<Summary>,
    kept: &HashMap<usize, u32>,
) -> Vec<(String, String, Summary)> {
    runs.iter()
        .zip(summaries)
        .map(|(r, sum)| {
            let s = &pairs[r.pair].spec;
            let config = match r.restart {
                None => s.config.clone(),
                Some(n) if kept.get(&r.pair) == Some(&n) => format!("{}.r{n} (kept)", s.config),
                Some(n) => format!("{}.r{n}", s.config),
            };
            (s.action.clone(), config, sum)
        })
        .collect()
}

/// The training curves of every configuration of each action trained: `ACTION.svg`.
fn plot(p: &Program, done: &[(String, String, Summary)], out: &Path) -> Result<(), String> {
    let mut actions: Vec<&str> = Vec::new();
    for (a, _, _) in done {
        if !actions.contains(&a.as_str()) {
            actions.push(a);
        }
    }
    for a in actions {
        let configs: Vec<String> = p
            .learned(p.action_by_name(a).expect("learned action"))
            .map(|l| l.configs.iter().map(|c| c.name.clone()).collect())
            .unwrap_or_default();
        let series: Vec<(String, Vec<LogRow>)> = configs
            .iter()
            .map(|c| {
                let log = train::log_path(out, &train::stem(a, c, None));
                (c.clone(), train::read_log(&log))
            })
            .filter(|(_, rows)| !rows.is_empty())
            .collect();
        let svg = super::plot::svg(&format!("Training results for {a}"), &series);
        let path = out.join(format!("{}.svg", crate::names::file_stem(a)));
        crate::files::atomic_write(&path, svg.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    }
    Ok(())
}
