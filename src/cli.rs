//! clap definitions, turned into checked configurations, and the commands that run them.

use btc::chain::Bt;
use btc::ir::Program;
use btc::{emit, spec, Compilation};
use clap::{Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "btc",
    version,
    about = "Compile, run and train backward-chained behavior trees"
)]
struct Cli {
    /// Colour diagnostics: auto (when stderr is a terminal and NO_COLOR is unset), always, never.
    #[arg(long, global = true, value_enum, default_value_t = Color::Auto)]
    color: Color,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Subcommand)]
enum Command {
    /// Compile a .bts file and print the tree, its ACCs or its RL problem specs.
    Compile(CompileArgs),
    /// Report every diagnostic of a .bts file; exit 1 on any error.
    Check { file: PathBuf },
    /// Run a tree in the minecraft world and print the paper's evaluation table.
    Run(RunArgs),
    /// Train the tree's learned actions with PPO, every configuration in parallel.
    Train(TrainArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    /// The tree to run.
    #[arg(default_value = "trees/minecraft.bts")]
    file: PathBuf,
    /// Scenario number (`scenarios/N.ron` beside the tree's folder) or a scenario file.
    #[arg(long)]
    scenario: String,
    #[arg(long, default_value_t = 1000)]
    episodes: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A configuration name, or `all` (`scripted`: every action runs its skill).
    #[arg(long, default_value = "all")]
    config: String,
    /// Step limit per episode (default: the scenario's).
    #[arg(long)]
    max_steps: Option<u32>,
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    format: TableFormat,
    /// Write one JSON line per tick of every episode to this file.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Animate the first episode in the terminal.
    #[arg(long)]
    render: bool,
    /// Folder of trained policies (default: policies/<tree name> beside the tree's folder).
    #[arg(long, value_name = "DIR")]
    policies: Option<PathBuf>,
    /// Trained actions take their policy's most probable action instead of sampling it.
    #[arg(long)]
    greedy: bool,
}

#[derive(clap::Args)]
struct TrainArgs {
    /// The tree whose `learn` blocks to train.
    #[arg(default_value = "trees/minecraft.bts")]
    file: PathBuf,
    /// Train only this action (repeatable; default: every learned action).
    #[arg(long)]
    action: Vec<String>,
    /// A configuration name, or `all`.
    #[arg(long, default_value = "all")]
    config: String,
    /// Environment steps per policy (default: the learn block's `timesteps`).
    #[arg(long)]
    timesteps: Option<u64>,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where policies, checkpoints, logs and plots go (default: as `btc run --policies`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Threads to train on (default: the number of cores). The policies are split into this many
    /// lanes; a lane trains its policies side by side, updating them together.
    #[arg(long)]
    jobs: Option<usize>,
    /// Training runs per policy, from different seeds (default: the learn block's `restarts`);
    /// the run with the best mean training reward is kept.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100))]
    restarts: Option<u32>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TableFormat {
    Text,
    Json,
    Md,
}

#[derive(clap::Args)]
struct CompileArgs {
    file: PathBuf,
    /// Print Graphviz DOT (same as `--emit dot`).
    #[arg(long)]
    dot: bool,
    /// With DOT: draw the paper's Figure 1 for this action (double box, postcondition, ACCs).
    #[arg(long, value_name = "ACTION")]
    acc_of: Option<String>,
    /// What to print.
    #[arg(long, value_enum)]
    emit: Option<Emit>,
    /// Output format: acc takes text|json, spec ron|json.
    #[arg(long, value_enum)]
    format: Option<Format>,
    /// Write the output to this file (atomically) instead of stdout.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Emit {
    Tree,
    Acc,
    Spec,
    Dot,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    Text,
    Json,
    Ron,
}

pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let color = match cli.color {
        Color::Always => true,
        Color::Never => false,
        Color::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    };
    let result = match cli.command {
        Command::Compile(args) => compile(args, color),
        Command::Check { file } => check(&file, color),
        Command::Run(args) => run_scenario(args, color),
        Command::Train(args) => train(args, color),
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

/// Compiles and prints diagnostics; `None` when errors stopped compilation.
fn compiled(file: &Path, color: bool) -> Result<Option<(Program, Bt)>, String> {
    let c: Compilation = btc::compile_file(file)?;
    if !c.diags.is_empty() {
        eprint!("{}", c.render_diags(color));
    }
    let errors = c.diags.iter().filter(|d| d.is_error()).count();
    if errors > 0 {
        eprintln!(
            "error: could not compile `{}` ({errors} error{})",
            file.display(),
            if errors == 1 { "" } else { "s" }
        );
        return Ok(None);
    }
    Ok(c.output)
}

fn check(file: &Path, color: bool) -> Result<ExitCode, String> {
    Ok(match compiled(file, color)? {
        Some(_) => ExitCode::SUCCESS,
        None => ExitCode::FAILURE,
    })
}

/// The checked form of `compile`'s flags.
struct CompileConfig {
    emit: Emit,
    format: Format,
    acc_of: Option<String>,
}

impl CompileArgs {
    fn config(&self) -> Result<CompileConfig, String> {
        let emit = match (self.dot, self.emit) {
            (true, None) | (true, Some(Emit::Dot)) => Emit::Dot,
            (true, Some(_)) => {
                return Err("`--dot` cannot be combined with another `--emit`".into())
            }
            (false, Some(e)) => e,
            (false, None) => Emit::Tree,
        };
        if self.acc_of.is_some() && emit != Emit::Dot {
            return Err("`--acc-of` draws a DOT figure: add `--dot`".into());
        }
        let format = match (emit, self.format) {
            (Emit::Acc, None) => Format::Text,
            (Emit::Spec, None) => Format::Ron,
            (Emit::Acc, Some(f @ (Format::Text | Format::Json))) => f,
            (Emit::Spec, Some(f @ (Format::Ron | Format::Json))) => f,
            (Emit::Tree | Emit::Dot, None) => Format::Text,
            (Emit::Tree | Emit::Dot, Some(Format::Text)) => Format::Text,
            (_, Some(_)) => {
                return Err("unsupported `--format` for this `--emit`: acc takes text|json, spec ron|json, tree and dot only text".into())
            }
        };
        Ok(CompileConfig {
            emit,
            format,
            acc_of: self.acc_of.clone(),
        })
    }
}

fn compile(args: CompileArgs, color: bool) -> Result<ExitCode, String> {
    let cfg = args.config()?;
    let Some((p, bt)) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let text = match cfg.emit {
        Emit::Dot => {
            let focus = match &cfg.acc_of {
                None => None,
                Some(name) => Some(p.action_by_name(name).ok_or_else(|| {
                    let names: Vec<&str> = p.actions.iter().map(|a| a.name.as_str()).collect();
                    match btc::diag::did_you_mean(name, names.iter().copied()) {
                        Some(m) => {
                            format!("unknown action `{name}` for `--acc-of`; did you mean `{m}`?")
                        }
                        None => format!(
                            "unknown action `{name}` for `--acc-of`; the actions are: {}",
                            names.join(", ")
                        ),
                    }
                })?),
            };
            emit::dot(&bt, &p, focus)
        }
        Emit::Tree => emit::text_tree(&bt, &p),
        Emit::Acc => {
            let t = emit::acc_table(&bt, &p);
            match cfg.format {
                Format::Json => serde_json::to_string(&t).map_err(|e| e.to_string())? + "\n",
                _ => emit::acc_text(&t),
            }
        }
        Emit::Spec => {
            let s = spec::specs(&p, &bt);
            match cfg.format {
                Format::Json => serde_json::to_string_pretty(&s).map_err(|e| e.to_string())? + "\n",
                _ => {
                    ron::ser::to_string_pretty(&s, ron::ser::PrettyConfig::default())
                        .map_err(|e| e.to_string())?
                        + "\n"
                }
            }
        }
    };
    write_output(args.output.as_deref(), &text)?;
    Ok(ExitCode::SUCCESS)
}

/// Writes to stdout, or atomically to a file (a temporary beside it, then a rename).
fn write_output(path: Option<&Path>, text: &str) -> Result<(), String> {
    match path {
        None => {
            let mut out = std::io::stdout().lock();
            // A closed pipe (`btc … | head`) is not an error worth reporting.
            let _ = out.write_all(text.as_bytes());
            Ok(())
        }
        Some(p) => btc::atomic_write(p, text.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", p.display())),
    }
}

/// Finds a scenario: a number names `scenarios/N.ron` next to the tree's folder (then in the
/// working directory); anything else is a path.
fn scenario_path(tree: &Path, arg: &str) -> Result<PathBuf, String> {
    if arg.parse::<u32>().is_err() {
        return Ok(PathBuf::from(arg));
    }
    let beside = tree
        .parent()
        .and_then(Path::parent)
        .map(|d| d.join("scenarios").join(format!("{arg}.ron")));
    let here = PathBuf::from("scenarios").join(format!("{arg}.ron"));
    beside
        .into_iter()
        .chain(std::iter::once(here))
        .find(|p| p.exists())
        .ok_or_else(|| format!("no scenario {arg}: looked for scenarios/{arg}.ron beside the tree's folder and in the working directory"))
}

/// Scenario `n`, found as `scenario_path` finds it: where a learned action trains.
fn numbered_scenario(tree: &Path, n: u32) -> Result<btc::world::minecraft::Scenario, String> {
    btc::world::minecraft::Scenario::load(&scenario_path(tree, &n.to_string())?)
}

fn run_scenario(args: RunArgs, color: bool) -> Result<ExitCode, String> {
    use btc::eval::{self, Mission, Report, Scripted};
    let path = scenario_path(&args.file, &args.scenario)?;
    let scenario = btc::world::minecraft::Scenario::load(&path)?;
    let Some((p, bt)) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let dir = args
        .policies
        .clone()
        .unwrap_or_else(|| default_policy_dir(&args.file));
    let (configs, policies) = load_policies(&p, &bt, &args.file, &dir, &args.config)?;
    if args.episodes == 0 {
        return Err("`--episodes` must be at least 1".into());
    }
    let mission = Mission::new(&p, &bt, scenario)?;
    let max_steps = args.max_steps.unwrap_or(mission.scenario.max_steps);
    if args.render {
        // The first configuration asked for, with its policies.
        let mut world = mission.world(eval::episode_seed(args.seed, 0));
        let mut frame = |w: &btc::world::minecraft::World, action: Option<&str>| {
            println!(
                "\x1b[H\x1b[2J{}{} t={} action={} health={:.1} hunger={:.1}",
                w.render(),
                configs[0],
                w.tick,
                action.unwrap_or("-"),
                w.agent.health,
                w.agent.hunger
            );
            let _ = std::io::stdout().flush();
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        let mut ctl: Box<dyn eval::Controller> = match &policies[0] {
            None => Box::new(Scripted),
            Some(ps) => Box::new(eval::Learned::new(
                ps.iter().map(Option::as_ref).collect(),
                args.greedy,
                eval::episode_seed(args.seed ^ 0xC0FFEE, 0),
            )),
        };
        eval::run_episode(
            &mission,
            &mut world,
            ctl.as_mut(),
            max_steps,
            None,
            Some(&mut frame),
        );
    }
    let mut rows = Vec::new();
    let mut traces = String::new();
    for (c, pols) in configs.iter().zip(&policies) {
        let trace = args.trace.is_some();
        let (eps, t) = match pols {
            None => eval::run_many(&mission, args.episodes, args.seed, max_steps, trace, |_| {
                Scripted
            }),
            Some(ps) => eval::run_many(
                &mission,
                args.episodes,
                args.seed,
                max_steps,
                trace,
                |seed| {
                    eval::Learned::new(ps.iter().map(Option::as_ref).collect(), args.greedy, seed)
                },
            ),
        };
        rows.push(eval::summarise(c, &eps));
        traces.push_str(&t);
    }
    if let Some(t) = &args.trace {
        btc::atomic_write(t, traces.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", t.display()))?;
    }
    let report = Report {
        scenario: match args.scenario.parse::<u64>() {
            Ok(n) => n.into(),
            Err(_) => args.scenario.clone().into(),
        },
        episodes: args.episodes,
        seed: args.seed,
        rows,
    };
    let text = match args.format {
        TableFormat::Text => eval::report_text(&report),
        TableFormat::Md => eval::report_md(&report),
        TableFormat::Json => serde_json::to_string(&report).map_err(|e| e.to_string())? + "\n",
    };
    write_output(None, &text)?;
    Ok(ExitCode::SUCCESS)
}

fn default_policy_dir(tree: &Path) -> PathBuf {
    let stem = tree
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    tree.parent()
        .and_then(Path::parent)
        .unwrap_or(Path::new("."))
        .join("policies")
        .join(stem)
}

type PolicySet = Option<Vec<Option<btc::rl::policy::Policy>>>;

/// The configurations to evaluate and, for learned ones, each action's policy (by action id).
/// `all` is `scripted` plus every configuration whose policies are all trained; a named
/// configuration must be complete. A policy trained for another spec or in another version of
/// its training scenario (found beside `tree` as `btc train` finds it) is always refused.
fn load_policies(
    p: &Program,
    bt: &Bt,
    tree: &Path,
    dir: &Path,
    which: &str,
) -> Result<(Vec<String>, Vec<PolicySet>), String> {
    let specs = spec::specs(p, bt).specs;
    let mut training = std::collections::HashMap::new();
    let mut names: Vec<String> = Vec::new();
    for s in &specs {
        if !names.contains(&s.config) {
            names.push(s.config.clone());
        }
    }
    let wanted: Vec<String> = match which {
        "all" => std::iter::once("scripted".to_string())
            .chain(names.iter().cloned())
            .collect(),
        "scripted" => vec!["scripted".to_string()],
        c if names.iter().any(|n| n == c) => vec![c.to_string()],
        c => {
            let mut all = vec!["scripted".to_string(), "all".to_string()];
            all.extend(names.iter().cloned());
            return Err(format!(
                "unknown configuration `{c}`: this tree has {}",
                all.join(", ")
            ));
        }
    };
    let (mut configs, mut sets) = (Vec::new(), Vec::new());
    for c in wanted {
        if c == "scripted" {
            configs.push(c);
            sets.push(None);
            continue;
        }
        let mut set: Vec<Option<btc::rl::policy::Policy>> = vec![None; p.actions.len()];
        let mut missing = Vec::new();
        for s in specs.iter().filter(|s| s.config == c) {
            let path = btc::rl::policy::policy_path(dir, &s.action, &s.config);
            if !path.exists() {
                missing.push(s.action.clone());
                continue;
            }
            let a = p
                .action_by_name(&s.action)
                .expect("specs name actions of the program");
            let scenario = match s.scenario {
                Some(n) => {
                    if let std::collections::hash_map::Entry::Vacant(slot) = training.entry(n) {
                        slot.insert(numbered_scenario(tree, n)?);
                    }
                    training.get(&n)
                }
                None => None,
            };
            set[a.0 as usize] = Some(btc::rl::policy::load_for(dir, s, scenario)?);
        }
        if !missing.is_empty() {
            let msg = format!(
                "no trained policy for {} in configuration `{c}` under `{}`; train with: btc train --config {c}",
                missing.join(", "),
                dir.display()
            );
            if which == "all" {
                eprintln!("note: {msg}");
                continue;
            }
            return Err(msg);
        }
        configs.push(c);
        sets.push(Some(set));
    }
    Ok((configs, sets))
}

#[cfg(not(feature = "torch"))]
fn train(_: TrainArgs, _: bool) -> Result<ExitCode, String> {
    Err("this btc was built without the `torch` feature, so it cannot train; rebuild with default features (see the README)".into())
}

#[cfg(feature = "torch")]
fn train(args: TrainArgs, color: bool) -> Result<ExitCode, String> {
    use btc::eval::Mission;
    use btc::rl::train::{self, Job};
    use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
    use std::collections::HashMap;
    let Some((p, bt)) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_policy_dir(&args.file));
    let specs: Vec<spec::RlSpec> = spec::specs(&p, &bt)
        .specs
        .into_iter()
        .filter(|s| args.action.is_empty() || args.action.contains(&s.action))
        .filter(|s| args.config == "all" || s.config == args.config)
        .collect();
    if specs.is_empty() {
        return Err(format!(
            "nothing to train: no learned action{} with configuration `{}` in `{}`",
            if args.action.is_empty() {
                String::new()
            } else {
                format!(" among {}", args.action.join(", "))
            },
            args.config,
            args.file.display()
        ));
    }
    let mut missions: HashMap<u32, Mission> = HashMap::new();
    let mut jobs_spec = Vec::new();
    for s in &specs {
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
            slot.insert(Mission::new(&p, &bt, numbered_scenario(&args.file, n)?)?);
        }
        jobs_spec.push((n, a, cfg, s.clone()));
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
    // One libtorch thread per policy: the networks are small, and policies train side by side.
    tch::set_num_threads(1);
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    let bars = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:<28} {bar:30} {pos}/{len} steps {msg}")
        .map_err(|e| e.to_string())?;
    // Every (action, configuration) trains `restarts` times, each run from its own seed.
    struct Run {
        spec: usize,
        restart: Option<u32>,
        seed: u64,
        timesteps: u64,
    }
    let mut runs = Vec::new();
    for (i, (_, _, cfg, _)) in jobs_spec.iter().enumerate() {
        let n = args.restarts.unwrap_or(cfg.restarts);
        for r in 0..n {
            runs.push(Run {
                spec: i,
                restart: (n > 1).then_some(r),
                seed: train::restart_seed(args.seed, r),
                timesteps: args.timesteps.unwrap_or(cfg.timesteps),
            });
        }
    }
    // Runs train in lanes, one per thread; within a lane they are updated together (see rl::train).
    // Dealt round-robin, so that each lane gets its share of every action's (differently costly)
    // worlds; what a policy learns does not depend on its lane.
    let lanes = threads.min(runs.len());
    let lane_jobs: Vec<Vec<usize>> = (0..lanes)
        .map(|l| (l..runs.len()).step_by(lanes).collect())
        .collect();
    let run_name = |r: &Run| {
        let s = &jobs_spec[r.spec].3;
        train::stem(&s.action, &s.config, r.restart).replacen('.', "/", 1)
    };
    let job_bars: Vec<ProgressBar> = runs
        .iter()
        .map(|r| {
            let bar = bars.add(ProgressBar::new(r.timesteps));
            bar.set_style(style.clone());
            bar.set_prefix(run_name(r));
            bar
        })
        .collect();
    type Trained = Vec<(usize, train::Summary)>;
    let results: Vec<Result<Trained, String>> = pool.install(|| {
        use rayon::prelude::*;
        lane_jobs
            .par_iter()
            .map(|lane| {
                let jobs: Vec<Job> = lane
                    .iter()
                    .map(|&j| {
                        let (n, a, cfg, s) = &jobs_spec[runs[j].spec];
                        Job {
                            mission: &missions[n],
                            action: *a,
                            cfg: cfg.clone(),
                            spec: s.clone(),
                            seed: runs[j].seed,
                            restart: runs[j].restart,
                        }
                    })
                    .collect();
                let steps: Vec<u64> = lane.iter().map(|&j| runs[j].timesteps).collect();
                let r = train::train(&jobs, &steps, &out, &mut |i, done, row| {
                    let bar = &job_bars[lane[i]];
                    bar.set_position(done);
                    bar.set_message(format!(
                        "reward {:.1}  {:.0} steps/s",
                        row.ep_rew_mean, row.steps_per_s
                    ));
                });
                lane.iter().for_each(|&j| job_bars[j].finish());
                r.map(|sums| lane.iter().copied().zip(sums).collect())
            })
            .collect()
    });
    let mut by_job = Vec::new();
    for r in results {
        by_job.extend(r?);
    }
    by_job.sort_by_key(|(j, _)| *j);
    // Of several restarts, the one with the best mean training reward takes the policy's own name.
    let mut kept: HashMap<usize, u32> = HashMap::new();
    for (i, (_, _, _, s)) in jobs_spec.iter().enumerate() {
        let tried: Vec<(u32, f64)> = by_job
            .iter()
            .filter(|(j, _)| runs[*j].spec == i)
            .filter_map(|(j, sum)| runs[*j].restart.map(|r| (r, sum.best_mean_reward)))
            .collect();
        if !tried.is_empty() {
            kept.insert(i, train::keep_best(&out, &s.action, &s.config, &tried)?);
        }
    }
    let ok: Vec<(String, String, train::Summary)> = by_job
        .into_iter()
        .map(|(j, sum)| {
            let r = &runs[j];
            let s = &jobs_spec[r.spec].3;
            let config = match r.restart {
                None => s.config.clone(),
                Some(n) if kept.get(&r.spec) == Some(&n) => format!("{}.r{n} (kept)", s.config),
                Some(n) => format!("{}.r{n}", s.config),
            };
            (s.action.clone(), config, sum)
        })
        .collect();
    let mut by_action: Vec<String> = Vec::new();
    for (a, _, _) in &ok {
        if !by_action.contains(a) {
            by_action.push(a.clone());
        }
    }
    for a in &by_action {
        let configs: Vec<String> = p
            .learned(p.action_by_name(a).expect("learned action"))
            .map(|l| l.configs.iter().map(|c| c.name.clone()).collect())
            .unwrap_or_default();
        let series: Vec<(String, Vec<train::LogRow>)> = configs
            .iter()
            .map(|c| {
                let log = train::log_path(&out, &train::stem(a, c, None));
                (c.clone(), train::read_log(&log))
            })
            .filter(|(_, rows)| !rows.is_empty())
            .collect();
        let svg = btc::rl::plot::svg(&format!("Training results for {a}"), &series);
        let path = out.join(format!("{a}.svg"));
        btc::atomic_write(&path, svg.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    }
    println!(
        "{:<16} {:<22} {:>10} {:>9} {:>14} {:>10}",
        "action", "config", "timesteps", "episodes", "best reward", "steps/s"
    );
    for (a, c, s) in &ok {
        let resumed = if s.resumed_from > 0 {
            format!("  (resumed at {})", s.resumed_from)
        } else {
            String::new()
        };
        println!(
            "{a:<16} {c:<22} {:>10} {:>9} {:>14.1} {:>10.0}{resumed}",
            s.timesteps, s.episodes, s.best_mean_reward, s.steps_per_s
        );
    }
    println!(
        "{:<16} {:<22} {:>10} {:>9} {:>14} {:>10.0}",
        "all",
        "",
        ok.iter()
            .map(|(_, _, s)| s.timesteps - s.resumed_from)
            .sum::<u64>(),
        ok.iter().map(|(_, _, s)| s.episodes).sum::<u64>(),
        "",
        ok.iter().map(|(_, _, s)| s.steps_per_s).sum::<f64>()
    );
    println!("policies, logs and plots in {}", out.display());
    Ok(ExitCode::SUCCESS)
}
