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

fn run_scenario(args: RunArgs, color: bool) -> Result<ExitCode, String> {
    use btc::eval::{self, Mission, Report, Scripted};
    let path = scenario_path(&args.file, &args.scenario)?;
    let scenario = btc::world::minecraft::Scenario::load(&path)?;
    let Some((p, bt)) = compiled(&args.file, color)? else {
        return Ok(ExitCode::FAILURE);
    };
    let configs: Vec<String> = match args.config.as_str() {
        "all" | "scripted" => vec!["scripted".to_string()],
        other => {
            return Err(format!(
                "unknown configuration `{other}`: this build runs `scripted` (or `all`); learned configurations need trained policies"
            ))
        }
    };
    if args.episodes == 0 {
        return Err("`--episodes` must be at least 1".into());
    }
    let mission = Mission::new(&p, &bt, scenario)?;
    let max_steps = args.max_steps.unwrap_or(mission.scenario.max_steps);
    if args.render {
        let mut world = mission.world(eval::episode_seed(args.seed, 0));
        let mut frame = |w: &btc::world::minecraft::World, action: Option<&str>| {
            println!(
                "\x1b[H\x1b[2J{}t={} action={} health={:.1} hunger={:.1}",
                w.render(),
                w.tick,
                action.unwrap_or("-"),
                w.agent.health,
                w.agent.hunger
            );
            let _ = std::io::stdout().flush();
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        eval::run_episode(
            &mission,
            &mut world,
            &mut Scripted,
            max_steps,
            None,
            Some(&mut frame),
        );
    }
    let mut rows = Vec::new();
    let mut traces = String::new();
    for c in &configs {
        let (eps, trace) = eval::run_many(
            &mission,
            args.episodes,
            args.seed,
            max_steps,
            args.trace.is_some(),
            || Scripted,
        );
        rows.push(eval::summarise(c, &eps));
        traces.push_str(&trace);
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
