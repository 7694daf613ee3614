//! `btc train` itself: progress bars, the training driver's options, the summary.

use crate::cli::{compiled, print, Compiled, Stop, TrainArgs};
use btc::project;
use btc::rl::sweep::{Select, TrainOptions, Trainers};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// Training progress: a bar per run on a terminal, else a plain line per rollout (for logs).
struct Bars {
    all: indicatif::MultiProgress,
    runs: std::sync::OnceLock<Vec<indicatif::ProgressBar>>,
    names: std::sync::OnceLock<Vec<(String, u64)>>,
    terminal: bool,
    /// The first failed write of a progress line; the rest are not tried.
    failed: std::sync::Mutex<Option<Stop>>,
}

impl Bars {
    fn line(&self, text: String) {
        let mut failed = self.failed.lock().expect("no panics while holding it");
        if failed.is_none() {
            if let Err(e) = print(&text) {
                *failed = Some(e);
            }
        }
    }
}

impl btc::rl::sweep::Progress for Bars {
    fn plan(&self, runs: &[btc::rl::sweep::RunInfo], lanes: usize) {
        let steps: u64 = runs.iter().map(|r| r.timesteps).sum();
        let done: u64 = runs.iter().map(|r| r.done.min(r.timesteps)).sum();
        let resumed = if done > 0 {
            format!(", {done} done before: {} to go", steps - done)
        } else {
            String::new()
        };
        self.line(format!(
            "training {} run{} ({steps} environment steps in all{resumed}) in {lanes} lane{}\n",
            runs.len(),
            if runs.len() == 1 { "" } else { "s" },
            if lanes == 1 { "" } else { "s" },
        ));
        let _ = self
            .names
            .set(runs.iter().map(|r| (r.name.clone(), r.timesteps)).collect());
        if !self.terminal {
            return;
        }
        // 80 columns: 28 + 1 + 20 + 1 + 4 + 1 + 22 = 77.
        let style = indicatif::ProgressStyle::with_template(
            "{prefix:<28!} {bar:20} {percent:>3}% {msg:<22!}",
        )
        .expect("the template parses");
        let bars = runs
            .iter()
            .map(|r| {
                let bar = self.all.add(indicatif::ProgressBar::new(r.timesteps));
                bar.set_style(style.clone());
                bar.set_prefix(r.name.clone());
                bar
            })
            .collect();
        let _ = self.runs.set(bars);
    }
    fn rollout(&self, run: usize, done: u64, row: &btc::rl::train::LogRow) {
        match self.runs.get().and_then(|b| b.get(run)) {
            Some(bar) => {
                bar.set_position(done);
                bar.set_message(format!(
                    "r {:.1}{} {:.0}/s",
                    row.ep_rew_mean,
                    extras(row),
                    row.steps_per_s
                ));
            }
            None => {
                let (name, of) = self
                    .names
                    .get()
                    .and_then(|n| n.get(run))
                    .cloned()
                    .unwrap_or_default();
                self.line(format!(
                    "{name} {done}/{of} steps, {} episodes, reward {:.1}{}, {:.0} steps/s\n",
                    row.episodes,
                    row.ep_rew_mean,
                    extras(row),
                    row.steps_per_s
                ));
            }
        }
    }
    fn finished(&self, run: usize) {
        if let Some(bar) = self.runs.get().and_then(|b| b.get(run)) {
            bar.finish();
        }
    }
}

/// What one `btc train` does with the sweep.
enum Task {
    Plan,
    Train(Select),
    Merge(Vec<PathBuf>),
}

impl TrainArgs {
    fn task(&self) -> Result<Task, String> {
        if self.plan {
            return Ok(Task::Plan);
        }
        if !self.merge.is_empty() {
            if self.fresh {
                return Err("`--fresh` starts training over; a merge trains nothing".into());
            }
            return Ok(Task::Merge(self.merge.clone()));
        }
        Ok(Task::Train(match (self.job, self.shard.as_deref()) {
            (Some(k), _) => Select::Job(k),
            (None, Some("auto")) => shard_from_env(|v| std::env::var(v).ok())?,
            (None, Some(s)) => shard(s)?,
            (None, None) => Select::All,
        }))
    }
}

/// `--shard I/N`.
fn shard(arg: &str) -> Result<Select, String> {
    let bad = || format!("`--shard {arg}`: expected I/N with 0 <= I < N (e.g. 0/4), or `auto`");
    let (i, n) = arg.split_once('/').ok_or_else(bad)?;
    let (index, count): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if index >= count {
        return Err(bad());
    }
    Ok(Select::Shard { index, count })
}

/// `--shard auto`: a Slurm array task's place in its array, or a Kubernetes Indexed Job's index
/// (then one job per index: give the Job as many completions as `--plan` has lines).
///
/// A Slurm array is `MIN-MAX[:STEP]`: its COUNT tasks are MIN, MIN + STEP, ..., so task ID is shard
/// (ID - MIN) / STEP of COUNT. An array given as a list that is not such a progression
/// (`--array=0,3,4`) has no shard number for some of its tasks: those are refused.
fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<Select, String> {
    let number = |name: &str| -> Result<Option<usize>, String> {
        var(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("`{name}` is `{v}`, not a number"))
            })
            .transpose()
    };
    if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
        let count = number("SLURM_ARRAY_TASK_COUNT")?
            .ok_or("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")?;
        let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
        if step == 0 {
            return Err("`SLURM_ARRAY_TASK_STEP` is 0; an array's step is at least 1".into());
        }
        let index = id
            .checked_sub(min)
            .filter(|from_min| from_min % step == 0)
            .map(|from_min| from_min / step)
            .filter(|&i| i < count)
            .ok_or_else(|| {
                format!(
                    "Slurm array task {id} is not among the {count} tasks from {min} in steps of {step}: \
                     `--shard auto` needs an array `--array=MIN-MAX[:STEP]` (a list of task ids must be such a progression)"
                )
            })?;
        return Ok(Select::Shard { index, count });
    }
    if let Some(k) = number("JOB_COMPLETION_INDEX")? {
        return Ok(Select::Job(k));
    }
    Err("`--shard auto` found neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job); give `--shard I/N`".into())
}

/// `btc train`: trains the tree's learned actions (or prints its plan, or merges its jobs) and
/// prints the summary.
pub(crate) fn train(args: TrainArgs, color: btc::diag::Paint) -> Result<ExitCode, Stop> {
    let task = args.task()?;
    let Some(Compiled { tree, .. }) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let options = TrainOptions {
        actions: args.action.clone(),
        configs: args.config.clone(),
        timesteps: args.timesteps,
        seed: args.seed,
        out: args
            .out
            .clone()
            .unwrap_or_else(|| project::default_policy_dir(&args.file)),
        jobs: args
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        restarts: args.restarts,
        start: if args.fresh {
            btc::rl::train::Start::Fresh
        } else {
            btc::rl::train::Start::Resume
        },
        select: Select::All,
        tensorboard: args.tensorboard.clone(),
    };
    let trainers = Trainers::embedded();
    let sweep = trainers.of(&tree.program)?;
    let report = match task {
        Task::Plan => {
            let mut text = String::new();
            for job in sweep.plan(&tree, &options)? {
                text.push_str(&serde_json::to_string(&job).map_err(|e| e.to_string())?);
                text.push('\n');
            }
            print(&text)?;
            return Ok(ExitCode::SUCCESS);
        }
        Task::Merge(from) => sweep.merge(&tree, &options, &from)?,
        Task::Train(select) => {
            let options = TrainOptions { select, ..options };
            let bars = Bars {
                all: indicatif::MultiProgress::new(),
                runs: std::sync::OnceLock::new(),
                names: std::sync::OnceLock::new(),
                terminal: std::io::stdout().is_terminal(),
                failed: std::sync::Mutex::new(None),
            };
            let report = sweep.train(&tree, &options, &bars)?;
            if let Some(stop) = bars
                .failed
                .into_inner()
                .expect("no panics while holding it")
            {
                return Err(stop);
            }
            report
        }
    };
    print(&report.text())?;
    let unfinished = report.unfinished();
    if !unfinished.is_empty() {
        return Err(Stop::Error(format!(
            "no episode finished in {}: they wrote no policy; train them longer (`--timesteps`)",
            unfinished.join(", ")
        )));
    }
    Ok(ExitCode::SUCCESS)
}

/// A shaped run's unshaped mean return beside the shaped one, so that runs of different shapings
/// compare on Definition 6's reward; and the evaluation that followed the rollout, if one did.
fn extras(row: &btc::rl::train::LogRow) -> String {
    let unshaped = row
        .ep_rew_unshaped_mean
        .map(|u| format!(" unshaped {u:.1}"))
        .unwrap_or_default();
    let eval = row
        .eval
        .map(|e| {
            format!(
                " eval {:.0}% success {:.0}% violations",
                100.0 * e.success_rate,
                100.0 * e.acc_violation_rate
            )
        })
        .unwrap_or_default();
    format!("{unshaped}{eval}")
}
