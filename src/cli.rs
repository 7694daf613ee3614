//! clap definitions, turned into checked configurations, and the library calls that do the work.

use btc::deploy::VectorsIn;
use btc::diag::Paint;
use btc::eval::{self, Configs, EvalOptions};
use btc::ir::Program;
use btc::options::ScenarioRef;
use btc::runtime::Pick;
use btc::{emit, project, spec, Compilation, Worlds};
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
    /// Run a tree in its world and print the paper's evaluation table.
    Run(RunArgs),
    /// Run episodes and report, per action, what it did, which ACCs it broke and what the repair
    /// cost, the undo loops, and what to learn.
    #[command(long_about = ANALYZE_ABOUT)]
    Analyze(AnalyzeArgs),
    /// Train the tree's learned actions with PPO, every configuration in parallel.
    Train(TrainArgs),
    /// Write a trained policy's actor (and optionally its critic) as an ONNX model.
    ExportPolicy(ExportArgs),
    /// Write what BehaviorTree.CPP needs to run the trained tree: the bound XML, the ONNX actors,
    /// the observation spec, the conditions as data, test vectors and a manifest.
    Export(BundleArgs),
    /// Read a BehaviorTree.CPP v4 XML file as a .bts tree over an action table.
    Import(ImportArgs),
}

#[derive(clap::Args)]
struct ImportArgs {
    /// The BehaviorTree.CPP file (format 4).
    xml: PathBuf,
    /// The action table whose conditions and actions the XML's leaves name.
    #[arg(long, value_name = "FILE")]
    table: PathBuf,
    /// Write the .bts file here (atomically) instead of stdout; `use` paths are relative to it.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(clap::Args)]
struct BundleArgs {
    /// The tree to export.
    #[arg(default_value = "trees/minecraft.bts")]
    file: PathBuf,
    /// The folder the bundle goes into (made if missing; its files are replaced atomically).
    #[arg(long, value_name = "DIR")]
    bundle: PathBuf,
    /// The configuration whose policies the learned nodes run (`scripted`: none).
    #[arg(long)]
    config: Configs,
    /// Folder of trained policies (default: policies/<tree name> beside the tree's folder).
    #[arg(long, value_name = "DIR")]
    policies: Option<PathBuf>,
    /// The scenario the test vectors are recorded in (default: the first learned action's
    /// training scenario).
    #[arg(long)]
    scenario: Option<ScenarioRef>,
    /// Test vectors per learned action, 1 to 2,000 (each holds the world's observation state:
    /// 2,000 take about 300 MB while recorded, and 45 MB of bundle).
    #[arg(long, default_value_t = 128, value_parser = clap::value_parser!(u32).range(1..=2_000))]
    vectors: u32,
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(clap::Args)]
struct ExportArgs {
    /// The policy file (`.btp`).
    policy: PathBuf,
    /// Where the actor goes: input `obs` [N, observation size] float32, output `logits` [N, actions].
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// Also write the critic: input `obs`, output `value` [N, 1].
    #[arg(long, value_name = "FILE")]
    critic: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RunArgs {
    /// The tree to run.
    #[arg(default_value = "trees/minecraft.bts")]
    file: PathBuf,
    /// Scenario number (`scenarios/N.ron` beside the tree's folder) or a scenario file.
    #[arg(long)]
    scenario: ScenarioRef,
    #[arg(long, default_value = "1000", value_parser = episodes)]
    episodes: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A configuration name, or `all` (`scripted`: every action runs its skill).
    #[arg(long, default_value = "all")]
    config: Configs,
    /// Step limit per episode (default: the scenario's).
    #[arg(long, value_parser = max_steps)]
    max_steps: Option<u32>,
    #[arg(long, value_enum, default_value_t = TableFormat::Text)]
    format: TableFormat,
    /// Write one JSON line per tick of every episode to this file.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Animate the first episode in the terminal.
    #[arg(long)]
    render: bool,
    /// Write the first episode (of the first configuration) as a Groot2 replay, in
    /// BehaviorTree.CPP's file-logger format (`.btlog`).
    #[arg(long, value_name = "FILE")]
    btlog: Option<PathBuf>,
    /// Folder of trained policies (default: policies/<tree name> beside the tree's folder).
    #[arg(long, value_name = "DIR")]
    policies: Option<PathBuf>,
    /// Trained actions take their policy's most probable action instead of sampling it
    /// (`--decisions greedy`).
    #[arg(long, conflicts_with = "decisions")]
    greedy: bool,
    /// How trained actions decide: `sampled` from their policy (as in training), `greedy`
    /// (its most probable action, as a deployed bundle decides by default), or `both`: a table
    /// of each, on the same episodes.
    #[arg(long, value_enum, conflicts_with_all = ["trace", "render", "btlog", "html"])]
    decisions: Option<Decisions>,
    /// Write the first episode (of the first configuration) as a self-contained HTML replay.
    #[arg(long, value_name = "FILE")]
    html: Option<PathBuf>,
    /// Evaluate each training run apart (every restart's policies, `ACTION.CONFIG.rN.btp`) on
    /// the same episodes, and summarise each figure over the runs: mean, 95% interval, range.
    #[arg(long, conflicts_with_all = ["trace", "render", "btlog", "html"])]
    over_runs: bool,
    /// With `--over-runs`: take training runs 0 to K-1 (as `btc train --restarts K` leaves them),
    /// whatever the learn block's `restarts`.
    #[arg(long, requires = "over_runs", value_name = "K")]
    restarts: Option<u32>,
    /// Serve the first configuration's episodes live over BehaviorTree.CPP's Groot2 protocol, on
    /// PORT (default 1667, as Groot2Publisher's) and PORT + 1, one episode after another (write
    /// `--groot2=PORT` before the tree's file).
    #[arg(long, value_name = "PORT", num_args = 0..=1, default_missing_value = "1667",
          conflicts_with_all = ["over_runs", "render"])]
    groot2: Option<u16>,
    /// With `--groot2`: ticks a second, so that a person can follow (default 10; 0: as fast as
    /// the run goes).
    #[arg(long, requires = "groot2", value_name = "HZ", value_parser = tick_rate)]
    tick_rate: Option<f64>,
    /// With `--groot2`: wait for a client's first request before the first tick.
    #[arg(long, requires = "groot2")]
    pause: bool,
}

/// A tick rate: a finite number of ticks a second, 0 (unpaced) up to 10,000.
fn tick_rate(arg: &str) -> Result<f64, String> {
    let hz: f64 = arg.parse().map_err(|e| format!("{e}"))?;
    if !(0.0..=10_000.0).contains(&hz) {
        return Err(format!(
            "{arg} ticks a second: give 0 (as fast as the run goes) to 10000"
        ));
    }
    Ok(hz)
}

/// `btc train`'s flags, read by the `btc-train` helper (in `btc` itself they are parsed only to
/// check them and to show them in `--help`).
#[derive(clap::Args)]
#[allow(dead_code)]
pub(crate) struct TrainArgs {
    /// The tree whose `learn` blocks to train.
    #[arg(default_value = "trees/minecraft.bts")]
    pub(crate) file: PathBuf,
    /// Train only this action (repeatable; default: every learned action).
    #[arg(long)]
    pub(crate) action: Vec<String>,
    /// A configuration name, or `all`.
    #[arg(long, default_value = "all")]
    pub(crate) config: Configs,
    /// Environment steps per policy (default: the learn block's `timesteps`).
    #[arg(long)]
    pub(crate) timesteps: Option<u64>,
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Where policies, checkpoints, logs and plots go (default: as `btc run --policies`).
    #[arg(long, value_name = "DIR")]
    pub(crate) out: Option<PathBuf>,
    /// Threads to train on (default: the number of cores). The policies are split into this many
    /// lanes; a lane trains its policies side by side, updating them together.
    #[arg(long)]
    pub(crate) jobs: Option<usize>,
    /// Training runs per policy, from different seeds (default: the learn block's `restarts`);
    /// the run with the best mean training reward is kept.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub(crate) restarts: Option<u32>,
    /// Start every run over, deleting its checkpoint, policy and log (default: go on from
    /// checkpoints found in the output folder).
    #[arg(long)]
    pub(crate) fresh: bool,
    /// Print every job of the sweep (action, configuration, restart, seed, the files it writes) as
    /// JSON lines, in the order `--job` and `--shard` count in, and train nothing.
    #[arg(long, conflicts_with_all = ["job", "shard", "merge"])]
    pub(crate) plan: bool,
    /// Train job K of `--plan` alone, writing only its own files (no keeping, no plots: `--merge`).
    #[arg(long, value_name = "K", conflicts_with_all = ["shard", "merge"])]
    pub(crate) job: Option<usize>,
    /// Train the jobs whose index is I modulo N (`I/N`), or `auto`: I and N from Slurm's
    /// SLURM_ARRAY_TASK_ID, _MIN, _STEP and _COUNT, or one job per index from Kubernetes'
    /// JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "I/N|auto", conflicts_with = "merge")]
    pub(crate) shard: Option<String>,
    /// Gather the finished jobs' files from these folders into `--out`, keep the best restarts and
    /// draw the curves, as one `btc train` of the whole sweep would.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub(crate) merge: Vec<PathBuf>,
    /// Also write each run's log as TensorBoard event files, one folder per run under DIR
    /// (`tensorboard --logdir DIR`); steps are environment steps.
    #[arg(long, value_name = "DIR")]
    pub(crate) tensorboard: Option<PathBuf>,
}

/// `btc analyze --help`: how each figure is counted.
const ANALYZE_ABOUT: &str = "\
Run episodes as `btc run` runs them (the same seed gives the same episodes) and report, for each
configuration asked for (default: scripted, every action running its skill):

Per action, and per occurrence where the tree holds it more than once:
  activations   runs of consecutive ticks in which it was the running leaf
  ticks         ticks in which it was the running leaf
  post          activations after one of whose steps every postcondition held, and the mean
                ticks they took
  failures      ticks in which the tick reached it and it returned Failure
  violations    ACC violations it began: an ACC of the occurrence that ran turned false after
                its step
  viol. ticks   the steps after which those violations were still open, in all

ACC violations, per action and ACC: the episodes with one, how many, the ticks they lasted, and
the repair: the actions that ran while they lasted, with their ticks.

Undo loops: in one episode, an action began a violation of one of its ACCs, the same actions
repaired it, and it broke the same ACC again, at least twice; per loop the episodes caught in it,
the violations, and how those episodes ended (success, the world's outcome, the step limit).

What to learn: the actions ranked by the ticks their violations and failures cost
(violation ticks + failures), each with its ACCs and postconditions, and a `learn` block for
the first (the paper's four configurations, in the scenario analysed) to paste into the tree.

--format html writes one self-contained page: the tree with each action's share of the
violations and failures, the tables, and a replay of the episodes `--replay` names.";

#[derive(clap::Args)]
struct AnalyzeArgs {
    /// The tree to analyse.
    #[arg(default_value = "trees/minecraft.bts")]
    file: PathBuf,
    /// Scenario number (`scenarios/N.ron` beside the tree's folder) or a scenario file.
    #[arg(long)]
    scenario: ScenarioRef,
    #[arg(long, default_value = "1000", value_parser = episodes)]
    episodes: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A configuration name, `all`, or `scripted` (every action runs its skill).
    #[arg(long, default_value = "scripted")]
    config: Configs,
    /// Step limit per episode (default: the scenario's).
    #[arg(long, value_parser = max_steps)]
    max_steps: Option<u32>,
    /// Folder of trained policies (default: policies/<tree name> beside the tree's folder).
    #[arg(long, value_name = "DIR")]
    policies: Option<PathBuf>,
    /// Trained actions take their policy's most probable action instead of sampling it.
    #[arg(long)]
    greedy: bool,
    #[arg(long, value_enum, default_value_t = AnalyzeFormat::Text)]
    format: AnalyzeFormat,
    /// The episodes the HTML report replays, of each configuration (default: 0).
    #[arg(long, value_name = "EPISODE", num_args = 1..)]
    replay: Vec<usize>,
    /// Write the report here (atomically) instead of to standard output.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum AnalyzeFormat {
    Text,
    Json,
    Md,
    Html,
}

/// The most episodes one HTML report replays.
const MAX_REPLAYS: usize = 16;

/// `btc run --decisions`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Decisions {
    Sampled,
    Greedy,
    Both,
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
    /// Output format: acc and tree take text|json, spec ron|json.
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
    /// BehaviorTree.CPP v4 XML.
    Btcpp,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    Text,
    Json,
    Ron,
}

/// How a command stops early: with an error to report, or on a closed pipe, which ends it quietly
/// (as `head` users expect of Unix tools).
pub(crate) enum Stop {
    Error(String),
    ClosedPipe,
}

impl From<String> for Stop {
    fn from(e: String) -> Stop {
        Stop::Error(e)
    }
}

/// Writes to standard output; a write error is an error, a closed pipe a quiet stop.
pub(crate) fn print(text: &str) -> Result<(), Stop> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Stop::ClosedPipe),
        Err(e) => Err(Stop::Error(format!("cannot write to standard output: {e}"))),
    }
}

/// Writes diagnostics to standard error. Where that fails there is nowhere left to say so.
pub(crate) fn eprint(text: &str) {
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// What `btc train` does: in `btc`, hand the command line to the `btc-train` helper; in the
/// helper, train.
pub(crate) type Train = fn(TrainArgs, Paint) -> Result<ExitCode, Stop>;

pub(crate) fn run(train: Train) -> ExitCode {
    let cli = Cli::parse();
    let color = match cli.color {
        Color::Always => Paint::Ansi,
        Color::Never => Paint::Plain,
        Color::Auto
            if std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none() =>
        {
            Paint::Ansi
        }
        Color::Auto => Paint::Plain,
    };
    // A world written in Python that raised, or whose worker died, unwinds (the world's methods
    // cannot fail): its message ends the command as any error does.
    let command = std::panic::AssertUnwindSafe(|| match cli.command {
        Command::Compile(args) => compile(args, color),
        Command::Check { file } => check(&file, color),
        Command::Run(args) => {
            btc::interrupt::catch_signals();
            run_scenario(args, color)
        }
        Command::Analyze(args) => {
            btc::interrupt::catch_signals();
            analyze(args, color)
        }
        Command::Train(args) => train(args, color),
        Command::ExportPolicy(args) => export_policy(args),
        Command::Export(args) => {
            btc::interrupt::catch_signals();
            export_bundle(args, color)
        }
        Command::Import(args) => import(args, color),
    });
    let result = match std::panic::catch_unwind(command) {
        Ok(result) => result,
        Err(payload) => match payload.downcast::<btc::world::hosted::WorldFailed>() {
            Ok(failed) => Err(Stop::Error(failed.0)),
            Err(other) => std::panic::resume_unwind(other),
        },
    };
    match result {
        Ok(code) => code,
        Err(Stop::ClosedPipe) => ExitCode::SUCCESS,
        Err(Stop::Error(_)) if btc::interrupt::requested() => {
            eprint("btc: interrupted; nothing was written\n");
            ExitCode::from(130)
        }
        Err(Stop::Error(msg)) => {
            eprint(&format!("error: {msg}\n"));
            ExitCode::FAILURE
        }
    }
}

/// A compiled tree and the files it was read from.
pub(crate) struct Compiled {
    pub(crate) tree: btc::Compiled,
    pub(crate) sources: Vec<PathBuf>,
}

/// Compiles and prints diagnostics; `None` when errors stopped compilation.
pub(crate) fn compiled(file: &Path, color: Paint) -> Result<Option<Compiled>, String> {
    let c: Compilation = btc::compile_file(file)?;
    if !c.diags.is_empty() {
        eprint(&c.render_diags(color));
    }
    let errors = c.errors();
    if errors > 0 {
        eprint(&format!(
            "error: could not compile `{}` ({errors} error{})\n",
            file.display(),
            if errors == 1 { "" } else { "s" }
        ));
        return Ok(None);
    }
    let mut sources: Vec<PathBuf> = c.sources.iter().map(|(_, f)| f.path.clone()).collect();
    // A world read from its file is read too: no output may be written over it.
    if let Some(h) = (c.output.as_ref()).and_then(|(p, _)| btc::world::hosted::host_of(p.world)) {
        sources.push(h.file.clone());
    }
    Ok(c.output.map(|(program, bt)| Compiled {
        tree: btc::Compiled {
            path: file.to_path_buf(),
            program,
            bt,
        },
        sources,
    }))
}

fn check(file: &Path, color: Paint) -> Result<ExitCode, Stop> {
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
            (Emit::Tree, Some(Format::Json)) => Format::Json,
            (Emit::Tree | Emit::Dot | Emit::Btcpp, None) => Format::Text,
            (Emit::Tree | Emit::Dot | Emit::Btcpp, Some(Format::Text)) => Format::Text,
            (_, Some(_)) => {
                return Err("unsupported `--format` for this `--emit`: acc and tree take text|json, spec ron|json, dot and btcpp only text".into())
            }
        };
        Ok(CompileConfig {
            emit,
            format,
            acc_of: self.acc_of.clone(),
        })
    }
}

/// `btc import`: the XML's trees as a .bts file, written only once it compiles.
fn import(args: ImportArgs, color: Paint) -> Result<ExitCode, Stop> {
    let at = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("imported.bts"));
    if let Some(out) = &args.output {
        outputs(&[out], &[args.xml.clone(), args.table.clone()])?;
    }
    match btc::import_btcpp(&args.xml, &args.table, &at)? {
        btc::Imported::Refused(c) => {
            eprint(&c.render_diags(color));
            Ok(ExitCode::FAILURE)
        }
        btc::Imported::Tree(text) => {
            write_output(args.output.as_deref(), &text)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn compile(args: CompileArgs, color: Paint) -> Result<ExitCode, Stop> {
    let cfg = args.config()?;
    let Some(Compiled { tree, sources }) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let (p, bt) = (&tree.program, &tree.bt);
    if let Some(out) = &args.output {
        let mut inputs = sources.clone();
        inputs.extend(learn_scenarios(&args.file, p));
        outputs(&[out], &inputs)?;
    }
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
            emit::dot(bt, p, focus)
        }
        Emit::Tree => match cfg.format {
            Format::Json => {
                serde_json::to_string(&emit::tree_json(bt, p)).map_err(|e| e.to_string())? + "\n"
            }
            _ => emit::text_tree(bt, p),
        },
        Emit::Btcpp => emit::btcpp(bt, p)?,
        Emit::Acc => {
            let t = emit::acc_table(bt, p)?;
            match cfg.format {
                Format::Json => serde_json::to_string(&t).map_err(|e| e.to_string())? + "\n",
                _ => emit::acc_text(&t),
            }
        }
        Emit::Spec => {
            let s = spec::specs(p, bt);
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
fn write_output(path: Option<&Path>, text: &str) -> Result<(), Stop> {
    match path {
        None => print(text),
        // `-o -`: standard output, as other tools read it.
        Some(p) if p == Path::new("-") => print(text),
        Some(p) => btc::atomic_write(p, text.as_bytes())
            .map_err(|e| Stop::Error(format!("cannot write `{}`: {e}", p.display()))),
    }
}

/// The one rule for a command's outputs: none may be a file the command reads (`inputs`: sources,
/// scenarios, policies), none may be a link, a device or a folder, and no two may be one path.
/// Checked before anything is written.
fn outputs(outs: &[&Path], inputs: &[PathBuf]) -> Result<(), String> {
    for (i, out) in outs.iter().enumerate() {
        writable(out, inputs)?;
        if let Some(other) = outs[..i].iter().find(|o| same_place(o, out)) {
            return Err(format!(
                "`{}` and `{}` are one file: each output needs a path of its own",
                other.display(),
                out.display()
            ));
        }
    }
    Ok(())
}

/// Whether two output paths name one place (their folders resolved; the files need not exist).
fn same_place(a: &Path, b: &Path) -> bool {
    let place = |p: &Path| {
        let folder = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        folder
            .canonicalize()
            .ok()
            .map(|d| d.join(p.file_name().unwrap_or_default()))
    };
    match (place(a), place(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// The scenarios a compilation reads besides the sources: those its learn blocks train in.
fn learn_scenarios(tree: &Path, p: &Program) -> Vec<PathBuf> {
    p.learned
        .iter()
        .flat_map(|l| l.configs.iter().flat_map(|c| c.scenarios.iter()))
        .filter_map(|n| project::training_path(tree, p.world, n).ok())
        .filter_map(|s| s.file().map(Path::to_path_buf))
        .collect()
}

/// The files `btc run` reads besides the sources: its scenario, the learn blocks' scenarios and
/// every policy file it may load.
fn read_by_run(p: &Program, places: &btc::options::Places) -> Vec<PathBuf> {
    let mut read: Vec<PathBuf> = places
        .scenario_file
        .file()
        .into_iter()
        .map(Path::to_path_buf)
        .collect();
    read.extend(
        places
            .training
            .values()
            .flatten()
            .filter_map(|s| s.file().map(Path::to_path_buf)),
    );
    for l in &p.learned {
        let a = p.action(l.action);
        read.extend(
            l.configs
                .iter()
                .map(|c| btc::runtime::policy::policy_path(&places.policies, &a.name, &c.name)),
        );
    }
    read
}

/// Refuses an output path that would overwrite a file the command reads, or that names
/// something other than a regular file or a new path (a link, a device, a folder): atomic writes
/// replace whatever is there with a regular file.
fn writable(out: &Path, sources: &[PathBuf]) -> Result<(), String> {
    if out == Path::new("-") {
        return Ok(());
    }
    match std::fs::symlink_metadata(out) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(format!("cannot write `{}`: {e}", out.display())),
        Ok(m) if m.file_type().is_symlink() => Err(format!(
            "`{}` is a symbolic link: name the file itself (outputs are written as new regular files)",
            out.display()
        )),
        Ok(m) if !m.is_file() => Err(format!(
            "`{}` is not a regular file: outputs are written as regular files, to a new path or over one",
            out.display()
        )),
        Ok(m) => match sources.iter().find(|s| same_file(&m, s)) {
            Some(s) => Err(format!(
                "`{}` is the {} `{}`, which this command reads: writing there would overwrite it",
                out.display(),
                if s.extension().is_some_and(|e| e == "bts") {
                    "source file"
                } else {
                    "input file"
                },
                s.display()
            )),
            None => match training_result(out) {
                Some(what) => Err(format!(
                    "`{}` is {what} that btc wrote: an output never replaces a training result; name another file",
                    out.display()
                )),
                None => Ok(()),
            },
        },
    }
}

/// What training file `path` is, by its first bytes, if it is one: a policy, a checkpoint, a
/// lock or a training log, whatever its name or folder.
fn training_result(path: &Path) -> Option<&'static str> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .ok()?
        .take(64)
        .read_to_end(&mut head)
        .ok()?;
    [
        ("btc-policy ", "a trained policy"),
        ("btc-checkpoint ", "a training checkpoint"),
        ("btc-lock ", "a training lock"),
        ("rollout,timesteps,episodes,", "a training log"),
    ]
    .into_iter()
    .find(|(magic, _)| head.starts_with(magic.as_bytes()))
    .map(|(_, what)| what)
}

#[cfg(unix)]
fn same_file(out: &std::fs::Metadata, source: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(source).is_ok_and(|s| s.dev() == out.dev() && s.ino() == out.ino())
}

#[cfg(not(unix))]
fn same_file(_: &std::fs::Metadata, _: &Path) -> bool {
    false
}

/// `--episodes`, checked as the library checks it.
fn episodes(arg: &str) -> Result<usize, String> {
    let n: i64 = arg.parse().map_err(|e| format!("{e}"))?;
    btc::options::check_episodes(n)
}

/// `--max-steps`, checked as the library checks it.
fn max_steps(arg: &str) -> Result<u32, String> {
    let n: u32 = arg.parse().map_err(|e| format!("{e}"))?;
    btc::options::check_max_steps(n)
}

/// The episodes a command runs, as its flags name them: what `run`, `analyze` and `export` share.
struct Episodes<'a> {
    file: &'a Path,
    scenario: &'a ScenarioRef,
    episodes: usize,
    seed: u64,
    config: &'a Configs,
    max_steps: Option<u32>,
    policies: Option<PathBuf>,
    pick: Pick,
}

impl Episodes<'_> {
    /// The run the flags ask for, with every file it reads found once, here.
    fn options(self, p: &Program) -> Result<EvalOptions, String> {
        let places = project::places(self.file, p, self.scenario, self.policies)?;
        Ok(EvalOptions::new(places)
            .episodes(self.episodes as i64)?
            .seed(self.seed)
            .configs(self.config.clone())
            .max_steps(self.max_steps)?
            .pick(self.pick))
    }
}

impl RunArgs {
    fn options(&self, p: &Program) -> Result<EvalOptions, String> {
        Episodes {
            file: &self.file,
            scenario: &self.scenario,
            episodes: self.episodes,
            seed: self.seed,
            config: &self.config,
            max_steps: self.max_steps,
            policies: self.policies.clone(),
            pick: self.picks()[0],
        }
        .options(p)
    }

    /// The decisions asked for, a table each.
    fn picks(&self) -> &'static [Pick] {
        match (self.decisions, self.greedy) {
            (Some(Decisions::Both), _) => &[Pick::Sample, Pick::Greedy],
            (Some(Decisions::Greedy), _) | (None, true) => &[Pick::Greedy],
            (Some(Decisions::Sampled), _) | (None, false) => &[Pick::Sample],
        }
    }
}

/// Tables of one run per decision mode, as one output: text and Markdown one after another,
/// JSON one report, or with both modes `{"sampled": REPORT, "greedy": REPORT}`.
fn decided_tables<R: serde::Serialize>(
    reports: &[(Pick, R)],
    format: TableFormat,
    text: fn(&R) -> String,
    md: fn(&R) -> String,
) -> Result<String, Stop> {
    let json = |r: &R| serde_json::to_string(r).map_err(|e| Stop::Error(e.to_string()));
    Ok(match (format, reports) {
        (TableFormat::Json, [(_, r)]) => json(r)? + "\n",
        (TableFormat::Json, _) => {
            let parts: Vec<String> = reports
                .iter()
                .map(|(pick, r)| Ok(format!("\"{}\":{}", pick.word(), json(r)?)))
                .collect::<Result<_, Stop>>()?;
            format!("{{{}}}\n", parts.join(","))
        }
        (TableFormat::Text, _) => reports
            .iter()
            .map(|(_, r)| text(r))
            .collect::<Vec<_>>()
            .join("\n"),
        (TableFormat::Md, _) => reports
            .iter()
            .map(|(_, r)| md(r))
            .collect::<Vec<_>>()
            .join("\n"),
    })
}

fn run_scenario(args: RunArgs, color: Paint) -> Result<ExitCode, Stop> {
    let Some(Compiled { tree, sources }) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let p = &tree.program;
    if let Some(b) = &args.btlog {
        if b.extension().is_none_or(|e| e != "btlog") {
            return Err(Stop::Error(format!(
                "`{}`: a replay's name ends in `.btlog`, which Groot2 and BehaviorTree.CPP expect",
                b.display()
            )));
        }
    }
    let mut options = args.options(p)?.runs(args.restarts)?;
    if let Some(port) = args.groot2 {
        let server = btc::monitor::Groot2::serve(port)?;
        eprint(&format!(
            "serving the Groot2 protocol on port {port} (and {}){}\n",
            port as u32 + 1,
            if args.pause {
                "; the first tick waits for a client"
            } else {
                ""
            }
        ));
        options = options.live(Some(btc::monitor::Live {
            server: std::sync::Arc::new(server),
            tick_rate: args.tick_rate.unwrap_or(10.0),
            start: if args.pause {
                btc::monitor::Start::OnFirstRequest
            } else {
                btc::monitor::Start::AtOnce
            },
        }));
    }
    if args.over_runs {
        let mut reports = Vec::new();
        for &pick in args.picks() {
            let o = options.clone().pick(pick);
            reports.push((
                pick,
                Worlds::embedded().of(p)?.evaluate_over_runs(&tree, &o)?,
            ));
        }
        let text = decided_tables(
            &reports,
            args.format,
            eval::over_runs_text,
            eval::over_runs_md,
        )?;
        write_output(None, &text)?;
        return Ok(ExitCode::SUCCESS);
    }
    let outs: Vec<&Path> = [&args.trace, &args.btlog, &args.html]
        .into_iter()
        .flatten()
        .map(PathBuf::as_path)
        .collect();
    if !outs.is_empty() {
        let mut inputs = sources.clone();
        inputs.extend(read_by_run(p, options.places()));
        outputs(&outs, &inputs)?;
    }
    let worlds = Worlds::embedded();
    // The first failed write stops the animation; the rest of the episode runs unseen.
    let mut shown: Result<(), Stop> = Ok(());
    let mut show = |frame: &str| {
        if shown.is_ok() {
            shown = print(&format!("\x1b[H\x1b[2J{frame}\n"));
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    };
    let render: Option<&mut eval::Render> = if args.render { Some(&mut show) } else { None };
    let mut trace = match &args.trace {
        Some(t) => Some(
            btc::AtomicFile::create(t)
                .map_err(|err| format!("cannot write `{}`: {err}", t.display()))?,
        ),
        None => None,
    };
    let e = worlds.of(p)?.evaluate(
        &tree,
        &options,
        render,
        trace.as_mut().map(|t| t as &mut dyn Write),
    )?;
    shown?;
    // `--decisions both`: the same episodes again, greedy (nothing else is written).
    let mut reports = vec![(options.decisions(), e.report)];
    for &pick in &args.picks()[1..] {
        let o = options.clone().pick(pick).live(None);
        reports.push((pick, worlds.of(p)?.evaluate(&tree, &o, None, None)?.report));
    }
    if let Some(b) = &args.btlog {
        let bytes = worlds.of(p)?.btlog(&tree, &options)?;
        btc::atomic_write(b, &bytes)
            .map_err(|err| format!("cannot write `{}`: {err}", b.display()))?;
    }
    if let Some(h) = &args.html {
        let (tree_nodes, replays) = worlds.of(p)?.replays(&tree, &options, &[0])?;
        let page = btc::analyze::html::replay_page(
            p.world.name,
            &options.scenario().to_string(),
            &tree_nodes,
            &replays,
        );
        btc::atomic_write(h, page.as_bytes())
            .map_err(|err| format!("cannot write `{}`: {err}", h.display()))?;
    }
    for n in &e.notes {
        eprint(&format!("note: {n}\n"));
    }
    if let (Some(file), Some(t)) = (trace, &args.trace) {
        file.commit()
            .map_err(|err| format!("cannot write `{}`: {err}", t.display()))?;
    }
    let text = decided_tables(&reports, args.format, eval::report_text, eval::report_md)?;
    write_output(None, &text)?;
    Ok(ExitCode::SUCCESS)
}

fn analyze(args: AnalyzeArgs, color: Paint) -> Result<ExitCode, Stop> {
    let Some(Compiled { tree, sources }) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let p = &tree.program;
    let options = Episodes {
        file: &args.file,
        scenario: &args.scenario,
        episodes: args.episodes,
        seed: args.seed,
        config: &args.config,
        max_steps: args.max_steps,
        policies: args.policies.clone(),
        pick: if args.greedy {
            Pick::Greedy
        } else {
            Pick::Sample
        },
    }
    .options(p)?;
    if let Some(out) = &args.output {
        let mut inputs = sources.clone();
        inputs.extend(read_by_run(p, options.places()));
        outputs(&[out], &inputs)?;
    }
    let replay: &[usize] = match (args.format, args.replay.as_slice()) {
        (AnalyzeFormat::Html, []) => &[0],
        (AnalyzeFormat::Html, r) => r,
        (_, []) => &[],
        (_, _) => {
            return Err(Stop::Error(
                "`--replay` names episodes for the HTML report: add `--format html`".into(),
            ))
        }
    };
    if replay.len() > MAX_REPLAYS {
        return Err(Stop::Error(format!(
            "`--replay` names {} episodes; a report replays at most {MAX_REPLAYS}",
            replay.len()
        )));
    }
    if let Some(&i) = replay.iter().find(|&&i| i >= options.episode_count()) {
        return Err(Stop::Error(format!(
            "`--replay {i}`: the analysis runs episodes 0 to {}",
            options.episode_count() - 1
        )));
    }
    let (a, replays) = Worlds::embedded().of(p)?.analyze(&tree, &options, replay)?;
    for n in &a.notes {
        eprint(&format!("note: {n}\n"));
    }
    let text = match args.format {
        AnalyzeFormat::Text => btc::analyze::analysis_text(&a),
        AnalyzeFormat::Md => btc::analyze::analysis_md(&a),
        AnalyzeFormat::Json => serde_json::to_string(&a).map_err(|e| e.to_string())? + "\n",
        AnalyzeFormat::Html => btc::analyze::html::report(&a, &replays),
    };
    write_output(args.output.as_deref(), &text)?;
    Ok(ExitCode::SUCCESS)
}

/// `btc export --bundle`: the files written into the folder, each atomically.
fn export_bundle(args: BundleArgs, color: Paint) -> Result<ExitCode, Stop> {
    let Some(Compiled { tree, sources }) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let p = &tree.program;
    if let Configs::One(name) = &args.config {
        let mut names: Vec<&str> = p
            .learned
            .iter()
            .flat_map(|l| l.configs.iter().map(|c| c.name.as_str()))
            .collect();
        names.sort_unstable();
        names.dedup();
        if !names.contains(&name.as_str()) {
            return Err(Stop::Error(format!(
                "the tree has no configuration `{}`; its configurations: {}, and `scripted`",
                name.chars().take(100).collect::<String>(),
                names.join(", ")
            )));
        }
    }
    let (scenario, vectors_in) = match &args.scenario {
        Some(s) => (s.clone(), VectorsIn::Named),
        None => {
            // The configuration's first training scenario; for `scripted`, which records no
            // vectors, any learn block's.
            let first = p
                .learned
                .iter()
                .find_map(|l| {
                    l.configs
                        .iter()
                        .find(|c| args.config.takes(&c.name))
                        .and_then(|c| c.scenarios.first())
                })
                .or_else(|| {
                    matches!(args.config, Configs::Scripted)
                        .then(|| {
                            p.learned
                                .iter()
                                .flat_map(|l| &l.configs)
                                .find_map(|c| c.scenarios.first())
                        })
                        .flatten()
                });
            match first {
                Some(n) => (ScenarioRef::from(n), VectorsIn::Training),
                None => {
                    return Err(Stop::Error(
                        "no learn block names a scenario for this configuration: give the test vectors' one with `--scenario`".into(),
                    ))
                }
            }
        }
    };
    let options = Episodes {
        file: &args.file,
        scenario: &scenario,
        episodes: 1000,
        seed: args.seed,
        config: &args.config,
        max_steps: None,
        policies: args.policies.clone(),
        pick: Pick::Greedy,
    }
    .options(p)?;
    let b = Worlds::embedded()
        .of(p)?
        .bundle(&tree, &options, args.vectors as usize, vectors_in)?;
    let paths: Vec<PathBuf> = b.files.iter().map(|(f, _)| args.bundle.join(f)).collect();
    let mut inputs = sources.clone();
    inputs.extend(read_by_run(p, options.places()));
    let outs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    outputs(&outs, &inputs)?;
    for dir in paths.iter().filter_map(|f| f.parent()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot make the folder `{}`: {e}", dir.display()))?;
    }
    for (path, (_, bytes)) in paths.iter().zip(&b.files) {
        btc::atomic_write(path, bytes)
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    }
    for w in &b.warnings {
        eprint(&format!("warning: {w}\n"));
    }
    eprint(&format!(
        "wrote {} files into `{}` (manifest.json lists them with their SHA-256)\n",
        b.files.len(),
        args.bundle.display()
    ));
    Ok(ExitCode::SUCCESS)
}

/// `btc export-policy`: the actor (and critic) as ONNX, written atomically.
fn export_policy(args: ExportArgs) -> Result<ExitCode, Stop> {
    use btc::runtime::onnx;
    let policy = btc::runtime::policy::Policy::load(&args.policy)?;
    let m = &policy.meta;
    let doc = format!(
        "btc policy of `{}` ({}), trained {} steps from seed {}; spec fingerprint {}, world {}",
        m.action, m.config, m.timesteps, m.seed, m.fingerprint, m.world_version
    );
    let meta = onnx::policy_metadata(m);
    let mut targets = vec![(
        args.output.clone(),
        onnx::model(&policy.actor, "actor", "obs", "logits", &doc, &meta),
    )];
    if let Some(c) = &args.critic {
        targets.push((
            c.clone(),
            onnx::model(&policy.critic, "critic", "obs", "value", &doc, &meta),
        ));
    }
    let outs: Vec<&Path> = targets.iter().map(|(p, _)| p.as_path()).collect();
    outputs(&outs, std::slice::from_ref(&args.policy))?;
    for (path, bytes) in targets {
        btc::atomic_write(&path, &bytes)
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
    }
    Ok(ExitCode::SUCCESS)
}
