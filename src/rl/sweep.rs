//! The training driver behind `btc train`: every (learned action, configuration) of a tree, each
//! `restarts` times from its own seed, dealt into lanes that train on threads of their own; then the
//! best restart of each kept, the training curves drawn, and a summary.

use super::train::{self, Job, LogRow, Summary};
use crate::chain::Bt;
use crate::eval::Configs;
use crate::ir::Program;
use crate::project::numbered_scenario;
use crate::runtime::Mission;
use crate::spec::{self, RlSpec};
use crate::world::World;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
}

/// One training run of the sweep, as progress reports name it.
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// `ACTION/CONFIG`, or `ACTION/CONFIG.rN` for restart N.
    pub name: String,
    pub timesteps: u64,
}

/// Told how the sweep goes; lanes report from their own threads.
pub trait Progress: Sync {
    /// The runs, before any starts, and the lanes they train in.
    fn plan(&self, runs: &[RunInfo], lanes: usize);
    /// Run `run` has done `done` steps; `row` is its last rollout's log row.
    fn rollout(&self, run: usize, done: u64, row: &LogRow);
    fn finished(&self, run: usize);
}

/// Reports nothing.
pub struct Quiet;

impl Progress for Quiet {
    fn plan(&self, _: &[RunInfo], _: usize) {}
    fn rollout(&self, _: usize, _: u64, _: &LogRow) {}
    fn finished(&self, _: usize) {}
}

/// What a sweep trained.
pub struct TrainReport {
    /// (action, configuration as run: `CONFIG`, `CONFIG.rN` or `CONFIG.rN (kept)`, summary), in run order.
    pub runs: Vec<(String, String, Summary)>,
    pub out: PathBuf,
}

impl TrainReport {
    /// Runs in which no episode finished, so that they wrote no policy, as `ACTION/CONFIG`.
    pub fn unfinished(&self) -> Vec<String> {
        self.runs
            .iter()
            .filter(|(_, _, s)| s.best_mean_reward.is_none())
            .map(|(a, c, _)| format!("{a}/{c}"))
            .collect()
    }
}

impl TrainReport {
    /// The summary table `btc train` prints (80 columns), with a line for each resumed run.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<15} {:<21} {:>9} {:>8} {:>11} {:>8}",
            "action", "config", "timesteps", "episodes", "best reward", "steps/s"
        );
        for (a, c, r) in &self.runs {
            let best = r
                .best_mean_reward
                .map_or("-".to_string(), |b| format!("{b:.1}"));
            let _ = writeln!(
                s,
                "{a:<15} {c:<21} {:>9} {:>8} {best:>11} {:>8.0}",
                r.timesteps, r.episodes, r.steps_per_s
            );
        }
        let _ = writeln!(
            s,
            "{:<15} {:<21} {:>9} {:>8} {:>11} {:>8.0}",
            "all",
            "",
            self.runs
                .iter()
                .map(|(_, _, r)| r.timesteps - r.resumed_from)
                .sum::<u64>(),
            self.runs.iter().map(|(_, _, r)| r.episodes).sum::<u64>(),
            "",
            self.runs.iter().map(|(_, _, r)| r.steps_per_s).sum::<f64>()
        );
        for (a, c, r) in &self.runs {
            if r.resumed_from == r.timesteps {
                let _ = writeln!(s, "{a}/{c}: done already; --fresh starts over");
            } else if r.resumed_from > 0 {
                let _ = writeln!(s, "{a}/{c}: resumed at {} steps", r.resumed_from);
            }
        }
        let _ = writeln!(s, "policies, logs and plots in {}", self.out.display());
        s
    }
}

/// One (action, configuration) to train: its scenario, action, settings and spec.
struct Pair {
    scenario: u32,
    action: crate::ir::ActionId,
    cfg: crate::ir::RlConfig,
    spec: RlSpec,
}

/// A mission per training scenario, by its number.
type Missions<W> = HashMap<u32, Mission<W>>;

/// One training run of a pair.
struct Run {
    pair: usize,
    restart: Option<u32>,
    seed: u64,
    timesteps: u64,
}

/// Trains the learned actions of a compiled tree of world `W` (`tree` is where its scenarios are
/// found: [`crate::project`]).
pub fn train<W: World>(
    tree: &Path,
    p: &Program,
    bt: &Bt,
    o: &TrainOptions,
    progress: &dyn Progress,
) -> Result<TrainReport, String>
where
    W::Scenario: Sync,
{
    let (pairs, missions) = pairs::<W>(tree, p, bt, o)?;
    let out = &o.out;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
    let _lock = OutLock::take(out)?;
    let runs = runs(&pairs, o);
    progress.plan(
        &runs
            .iter()
            .map(|r| {
                let s = &pairs[r.pair].spec;
                RunInfo {
                    name: train::stem(&s.action, &s.config, r.restart).replacen('.', "/", 1),
                    timesteps: r.timesteps,
                }
            })
            .collect::<Vec<_>>(),
        o.jobs.max(1).min(runs.len()),
    );
    let summaries = train_in_lanes(&pairs, &missions, &runs, o, progress)?;
    let done = keep_best(&pairs, &runs, summaries, out)?;
    plot(p, &done, out)?;
    Ok(TrainReport {
        runs: done,
        out: out.clone(),
    })
}

/// The (action, configuration) pairs the options select, and a mission per training scenario.
fn pairs<W: World>(
    tree: &Path,
    p: &Program,
    bt: &Bt,
    o: &TrainOptions,
) -> Result<(Vec<Pair>, Missions<W>), String> {
    let specs: Vec<RlSpec> = spec::specs(p, bt)
        .specs
        .into_iter()
        .filter(|s| o.actions.is_empty() || o.actions.contains(&s.action))
        .filter(|s| match &o.configs {
            Configs::All => true,
            Configs::One(c) => &s.config == c,
        })
        .collect();
    if specs.is_empty() {
        let config = match &o.configs {
            Configs::All => "all",
            Configs::One(c) => c,
        };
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
        let n = cfg.scenario.ok_or_else(|| {
            format!(
                "the learn block gives `{}` no `scenario = N` to train in",
                s.action
            )
        })?;
        if let std::collections::hash_map::Entry::Vacant(slot) = missions.entry(n) {
            let scenario = numbered_scenario(tree, W::vocabulary().name, n)?;
            slot.insert(Mission::new(p, bt, scenario)?);
        }
        pairs.push(Pair {
            scenario: n,
            action: a,
            cfg,
            spec: s,
        });
    }
    Ok((pairs, missions))
}

/// Every pair `restarts` times, each run from its own seed.
fn runs(pairs: &[Pair], o: &TrainOptions) -> Vec<Run> {
    let mut runs = Vec::new();
    for (i, pair) in pairs.iter().enumerate() {
        let n = o.restarts.unwrap_or(pair.cfg.restarts);
        for r in 0..n {
            runs.push(Run {
                pair: i,
                restart: (n > 1).then_some(r),
                seed: train::restart_seed(o.seed, r),
                timesteps: o.timesteps.unwrap_or(pair.cfg.timesteps),
            });
        }
    }
    runs
}

/// Trains the runs in lanes, one per thread; within a lane they are updated together (see
/// [`train::learn`]). Returns each run's summary, in run order.
fn train_in_lanes<W: World>(
    pairs: &[Pair],
    missions: &Missions<W>,
    runs: &[Run],
    o: &TrainOptions,
    progress: &dyn Progress,
) -> Result<Vec<Summary>, String>
where
    W::Scenario: Sync,
{
    // One libtorch thread per lane: the networks are small, and policies train side by side.
    tch::set_num_threads(1);
    let threads = o.jobs.max(1);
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
                    .map(|&j| {
                        let pair = &pairs[runs[j].pair];
                        Job {
                            mission: &missions[&pair.scenario],
                            action: pair.action,
                            cfg: pair.cfg.clone(),
                            spec: pair.spec.clone(),
                            seed: runs[j].seed,
                            restart: runs[j].restart,
                        }
                    })
                    .collect();
                let steps: Vec<u64> = lane.iter().map(|&j| runs[j].timesteps).collect();
                let r = train::train(&jobs, &steps, &o.out, o.start, &mut |i, done, row| {
                    progress.rollout(lane[i], done, row)
                });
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

/// Of several restarts of a pair, the one with the best mean training reward takes the policy's
/// own name. Returns (action, configuration as run, summary) per run, marking the kept ones.
fn keep_best(
    pairs: &[Pair],
    runs: &[Run],
    summaries: Vec<Summary>,
    out: &Path,
) -> Result<Vec<(String, String, Summary)>, String> {
    let mut kept: HashMap<usize, u32> = HashMap::new();
    for (i, pair) in pairs.iter().enumerate() {
        let tried: Vec<(u32, f64)> = runs
            .iter()
            .zip(&summaries)
            .filter(|(r, _)| r.pair == i)
            .filter_map(|(r, sum)| Some((r.restart?, sum.best_mean_reward?)))
            .collect();
        if !tried.is_empty() {
            let s = &pair.spec;
            kept.insert(i, train::keep_best(out, &s.action, &s.config, &tried)?);
        }
    }
    Ok(runs
        .iter()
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
        .collect())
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
        let path = out.join(format!("{a}.svg"));
        crate::atomic_write(&path, svg.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    }
    Ok(())
}

/// A training run's hold on its output folder: `.btc-train.lock` there, naming the process, so that
/// two runs cannot write one folder's policies and logs at once. Removed when dropped; one left by
/// a process that no longer runs (killed) is taken over.
struct OutLock(PathBuf);

impl OutLock {
    fn take(dir: &Path) -> Result<OutLock, String> {
        let path = dir.join(".btc-train.lock");
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    writeln!(f, "{}", std::process::id())
                        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
                    return Ok(OutLock(path));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid = holder.trim().parse::<u32>().ok();
                    let alive = match pid {
                        // Where /proc is there, a pid without an entry no longer runs.
                        Some(p) if Path::new("/proc/self").exists() => {
                            Path::new(&format!("/proc/{p}")).exists()
                        }
                        _ => true,
                    };
                    if alive {
                        return Err(format!(
                            "`{}` is in use by another `btc train` (process {}, lock `{}`); wait for it to finish, or train into another `--out`",
                            dir.display(),
                            pid.map_or("unknown".to_string(), |p| p.to_string()),
                            path.display()
                        ));
                    }
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(format!("cannot create `{}`: {e}", path.display())),
            }
        }
        Err(format!("cannot take the lock `{}`", path.display()))
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
