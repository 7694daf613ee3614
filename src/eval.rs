//! Evaluation: episodes of a compiled tree in a world, and the paper's metrics (Tables 5 and 6):
//! ACC violations, violation steps, time to completion, success and terminal outcomes (deaths).

use crate::chain::Bt;
use crate::compiled::Compiled;
use crate::ir::{ActionId, CondId, Program};
use crate::project::{numbered_scenario, scenario_path};
use crate::rng::episode_seed;
use crate::runtime::policy::{self, Policy};
use crate::runtime::{Controller, External, ExternalPolicy, Learned, Mission, Pick, Run, Scripted};
use crate::tick::Status;
use crate::world::{load_scenario, Scenario, World};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::hash_map::{Entry, HashMap};
use std::fmt::Write as _;
use std::path::Path;

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Episode {
    pub steps: u32,
    pub success: bool,
    /// The episode ended in one of the world's terminal outcomes (minecraft's death).
    pub died: bool,
    /// At least one ACC violation happened.
    pub violated: bool,
    /// Ticks spent with an ACC violated.
    pub violation_steps: u32,
}

#[derive(Serialize)]
struct TraceLine<'a, T: Serialize> {
    /// The configuration the episode runs in (`scripted`, or a learn block's).
    config: &'a str,
    episode: usize,
    t: u32,
    root: Status,
    action: Option<&'a str>,
    control: Option<String>,
    conditions: Vec<(&'a str, bool)>,
    acc_violations: Vec<Violation<'a>>,
    #[serde(flatten)]
    world: T,
}

/// An open ACC violation in a trace line: the condition, and the action whose ACC it is (the one
/// that ran when it turned false).
#[derive(Serialize)]
struct Violation<'a> {
    acc: &'a str,
    of: &'a str,
}

/// What one tick did, as the trace and the Groot2 replay record it: the tick's number, the
/// root's status, the action that ran and its control, the conditions the tick evaluated (in
/// definition order), the open ACC violations (each with the action whose ACC it is) and the
/// world's own part.
pub struct Tick<T> {
    pub t: u32,
    pub root: Status,
    pub action: Option<ActionId>,
    pub control: Option<String>,
    pub conditions: Vec<(CondId, bool)>,
    pub open: Vec<(CondId, ActionId)>,
    pub world: T,
}

impl<T: Serialize> Tick<T> {
    /// The tick as one `--trace` line (with its newline), names spelt out.
    fn write_line<W: World>(&self, m: &Mission<W>, config: &str, episode: usize, out: &mut String) {
        let name = |c: CondId| m.condition_names[c.0 as usize].as_str();
        let line = TraceLine {
            config,
            episode,
            t: self.t,
            root: self.root,
            action: self.action.map(|a| m.action_name(a)),
            control: self.control.clone(),
            conditions: self.conditions.iter().map(|&(c, v)| (name(c), v)).collect(),
            acc_violations: self
                .open
                .iter()
                .map(|&(c, a)| Violation {
                    acc: name(c),
                    of: m.action_name(a),
                })
                .collect(),
            world: &self.world,
        };
        out.push_str(&serde_json::to_string(&line).expect("trace lines serialise"));
        out.push('\n');
    }
}

/// Called before each tick's control is applied, with the world and the action about to run
/// (for `--render`).
pub type OnFrame<'a, W> = dyn FnMut(&W, Option<&str>) + 'a;

/// Called with each tick's record, for a trace or a replay.
pub type OnTick<'a, W> = dyn FnMut(Tick<<W as World>::Trace>) + 'a;

/// Runs one episode. An ACC violation begins at the first tick at which an ACC of the action that
/// just ran is false, and lasts until every violated ACC holds again.
pub fn run_episode<W: World>(
    m: &Mission<W>,
    world: W,
    ctl: &mut impl Controller<W>,
    max_steps: u32,
    mut on_tick: Option<&mut OnTick<W>>,
    mut on_frame: Option<&mut OnFrame<W>>,
) -> Episode {
    let mut run = Run::new(m, world);
    let mut ep = Episode::default();
    for t in 0..=max_steps {
        let d = run.decide(ctl);
        let ran = d.chosen.and_then(|(a, c)| c.map(|c| (a, c)));
        let action = d.chosen.map(|(a, _)| m.action_name(a));
        if let Some(record) = on_tick.as_mut() {
            record(Tick {
                t,
                root: d.root,
                action: d.chosen.map(|(a, _)| a),
                control: ran.map(|(_, c)| format!("{c:?}")),
                conditions: (0..m.conditions.len() as u32)
                    .map(CondId)
                    .filter_map(|c| run.evaluated(c).map(|v| (c, v)))
                    .collect(),
                open: run.open_violations().to_vec(),
                world: run.world.trace(),
            });
        }
        if let Some(f) = on_frame.as_mut() {
            f(&run.world, action);
        }
        if d.root == Status::Success {
            ep.success = true;
            ep.steps = t;
            return ep;
        }
        if t == max_steps || (t % INTERRUPT_TICKS == 0 && crate::interrupt::requested()) {
            break;
        }
        let s = run.step(ran);
        ep.violated |= s.violation_began;
        if s.violating {
            ep.violation_steps += 1;
        }
        if run.world.outcome().is_some() {
            ep.died = true;
            ep.steps = t + 1;
            return ep;
        }
    }
    ep.steps = max_steps;
    ep
}

/// One row of the paper's tables.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    pub config: String,
    pub violation_episodes_pct: f64,
    pub violation_steps_mean: f64,
    pub violation_steps_sd: f64,
    /// Over successful episodes; `None` (JSON `null`, `-` in tables) when none succeeded.
    pub completion_steps_mean: Option<f64>,
    pub completion_steps_sd: Option<f64>,
    pub success_pct: f64,
    pub death_pct: f64,
}

impl Row {
    /// The figures in table order: violation %, violation steps mean and SD, completion mean and SD,
    /// success %, deaths %.
    fn figures(&self) -> [f64; 7] {
        [
            self.violation_episodes_pct,
            self.violation_steps_mean,
            self.violation_steps_sd,
            self.completion_steps_mean.unwrap_or(f64::NAN),
            self.completion_steps_sd.unwrap_or(f64::NAN),
            self.success_pct,
            self.death_pct,
        ]
    }
}

/// Exact integer moments of whole numbers (steps), so that a summary needs no list of episodes
/// and does not depend on the order they are added in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Moments {
    n: u64,
    sum: u128,
    sum_sq: u128,
}

impl Moments {
    fn add(&mut self, x: u32) {
        self.n += 1;
        self.sum += x as u128;
        self.sum_sq += (x as u128) * (x as u128);
    }

    /// Mean and (population) standard deviation; `None` without values.
    fn mean_sd(&self) -> Option<(f64, f64)> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as u128;
        let mean = self.sum as f64 / self.n as f64;
        let var = (n * self.sum_sq - self.sum * self.sum) as f64 / (n * n) as f64;
        Some((mean, var.sqrt()))
    }
}

/// What a table row is computed from: counts and moments over episodes, added one at a time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    episodes: u64,
    violated: u64,
    succeeded: u64,
    died: u64,
    violation_steps: Moments,
    completion: Moments,
}

impl Tally {
    pub fn add(&mut self, e: &Episode) {
        self.episodes += 1;
        self.violated += e.violated as u64;
        self.succeeded += e.success as u64;
        self.died += e.died as u64;
        self.violation_steps.add(e.violation_steps);
        if e.success {
            self.completion.add(e.steps);
        }
    }

    /// The row: violations over all episodes, completion time over successful ones.
    pub fn row(&self, config: &str) -> Row {
        let n = self.episodes.max(1) as f64;
        let pct = |k: u64| r3(100.0 * k as f64 / n);
        let (vm, vsd) = self.violation_steps.mean_sd().unwrap_or((0.0, 0.0));
        let completion = self.completion.mean_sd();
        Row {
            config: config.to_string(),
            violation_episodes_pct: pct(self.violated),
            violation_steps_mean: r3(vm),
            violation_steps_sd: r3(vsd),
            completion_steps_mean: completion.map(|c| r3(c.0)),
            completion_steps_sd: completion.map(|c| r3(c.1)),
            success_pct: pct(self.succeeded),
            death_pct: pct(self.died),
        }
    }
}

/// Rounds to 3 decimals so that printed figures do not depend on summation noise.
fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Summarises episodes. Violations are over all episodes; completion time over successful ones.
pub fn summarise(config: &str, eps: &[Episode]) -> Row {
    let mut t = Tally::default();
    eps.iter().for_each(|e| t.add(e));
    t.row(config)
}

/// Runs `episodes` episodes in parallel; results are in episode order whatever the thread count.
/// `make` builds each episode's controller from a seed of its own.
/// With `trace` (the configuration's name, which each line carries), each episode's trace lines
/// are returned too, in order.
pub fn run_many<W: World, C: Controller<W>>(
    m: &Mission<W>,
    episodes: usize,
    seed: u64,
    max_steps: u32,
    trace: Option<&str>,
    make: impl Fn(u64) -> C + Sync,
) -> (Vec<Episode>, String)
where
    W::Scenario: Sync,
{
    run_range(m, 0..episodes, seed, max_steps, trace, &make)
}

/// Episodes `range` of a run seeded `seed`, in parallel, in order.
fn run_range<W: World, C: Controller<W>>(
    m: &Mission<W>,
    range: std::ops::Range<usize>,
    seed: u64,
    max_steps: u32,
    trace: Option<&str>,
    make: &(impl Fn(u64) -> C + Sync),
) -> (Vec<Episode>, String)
where
    W::Scenario: Sync,
{
    let results: Vec<(Episode, String)> = range
        .into_par_iter()
        .map(|i| {
            if crate::interrupt::requested() {
                return (Episode::default(), String::new());
            }
            let world = m.world(episode_seed(seed, i));
            // The controller's own randomness is drawn apart from the world's.
            let mut ctl = make(episode_seed(seed ^ 0xC0FFEE, i));
            let mut buf = String::new();
            let mut line = |tick: Tick<W::Trace>| {
                if let Some(config) = trace {
                    tick.write_line(m, config, i, &mut buf)
                }
            };
            let record: Option<&mut OnTick<W>> = trace.is_some().then_some(&mut line);
            let ep = run_episode(m, world, &mut ctl, max_steps, record, None);
            (ep, buf)
        })
        .collect();
    let mut all = String::new();
    let eps = results
        .into_iter()
        .map(|(e, t)| {
            all.push_str(&t);
            e
        })
        .collect();
    (eps, all)
}

/// An episode looks for a request to stop every this many ticks.
const INTERRUPT_TICKS: u32 = 4096;

/// Episodes are run this many at a time: memory stays bounded however many are asked for.
const CHUNK: usize = 4096;

/// Runs `episodes` episodes, a chunk at a time, and tallies them; trace lines go to `trace` as each
/// chunk finishes, in episode order.
fn tally_many<W: World, C: Controller<W>>(
    m: &Mission<W>,
    config: &str,
    episodes: usize,
    seed: u64,
    max_steps: u32,
    trace: &mut Option<&mut dyn std::io::Write>,
    make: impl Fn(u64) -> C + Sync,
) -> Result<Tally, String>
where
    W::Scenario: Sync,
{
    let mut t = Tally::default();
    for start in (0..episodes).step_by(CHUNK) {
        let range = start..(start + CHUNK).min(episodes);
        let (eps, lines) = run_range(
            m,
            range,
            seed,
            max_steps,
            trace.is_some().then_some(config),
            &make,
        );
        if crate::interrupt::requested() {
            return Err(crate::interrupt::MESSAGE.to_string());
        }
        eps.iter().for_each(|e| t.add(e));
        if let Some(w) = trace.as_mut() {
            w.write_all(lines.as_bytes())
                .map_err(|e| format!("cannot write the trace: {e}"))?;
        }
    }
    Ok(t)
}

#[derive(Serialize)]
pub struct Report {
    /// The scenario's number, or its file name when given as a path.
    pub scenario: serde_json::Value,
    pub episodes: usize,
    pub seed: u64,
    pub rows: Vec<Row>,
    /// What the world calls episodes that ended in an outcome (the `death_pct` column).
    #[serde(skip)]
    pub outcome_heading: &'static str,
}

pub fn report_text(r: &Report) -> String {
    let mut s = format!(
        "scenario {}: {} episodes, seed {}\n",
        r.scenario, r.episodes, r.seed
    );
    let _ = writeln!(
        s,
        "{:<12} {:>13} {:>18} {:>20} {:>8} {:>7}",
        "config",
        "ACC viol. %",
        "viol. steps (SD)",
        "completion (SD)",
        "success",
        r.outcome_heading
    );
    for row in &r.rows {
        let [vp, vm, vsd, cm, csd, ok, dead] = row.figures();
        let completion = if row.completion_steps_mean.is_some() {
            format!("{cm:>10.1} ({csd:>6.1})")
        } else {
            format!("{:>10} {:>8}", "-", "")
        };
        let _ = writeln!(
            s,
            "{:<12} {vp:>12.1}% {vm:>9.1} ({vsd:>6.1}) {completion} {ok:>7.1}% {dead:>6.1}%",
            row.config
        );
    }
    s
}

pub fn report_md(r: &Report) -> String {
    let mut s = format!(
        "Scenario {} ({} episodes, seed {})\n\n",
        r.scenario, r.episodes, r.seed
    );
    let mut heading = r.outcome_heading.to_string();
    if let Some(first) = heading.get_mut(..1) {
        first.make_ascii_uppercase();
    }
    let _ = writeln!(s, "| Configuration | ACC violations (% episodes) | ACC violation steps, mean | SD | Time to completion, mean | SD | Success % | {heading} % |");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for row in &r.rows {
        let [vp, vm, vsd, cm, csd, ok, dead] = row.figures();
        let completion = if row.completion_steps_mean.is_some() {
            format!("{cm:.1} | {csd:.1}")
        } else {
            "- | -".to_string()
        };
        let _ = writeln!(
            s,
            "| {} | {vp:.1}% | {vm:.1} | {vsd:.1} | {completion} | {ok:.1}% | {dead:.1}% |",
            row.config
        );
    }
    s
}

pub use crate::options::{Configs, EvalOptions};
use crate::options::{ALL, SCRIPTED};

pub struct Evaluation {
    pub report: Report,
    /// What the user should know: configurations left out for want of policies.
    pub notes: Vec<String>,
}

/// Shows one rendered frame: the world as text with a status line under it.
pub type Render<'a> = dyn FnMut(&str) + 'a;

/// Evaluates a compiled tree in world `W`: each configuration asked for, with its trained policies,
/// over the same episodes, run a chunk at a time (memory stays bounded however many). With
/// `render`, the first configuration's first episode is shown frame by frame first; with `trace`,
/// one JSON line per tick of every episode is written there, configuration by configuration.
pub fn evaluate<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    render: Option<&mut Render>,
    mut trace: Option<&mut dyn std::io::Write>,
) -> Result<Evaluation, String> {
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    let (
        mission,
        Selected {
            configs,
            policies,
            notes,
        },
    ) = prepare::<W>(tree, p, bt, o, &[])?;
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    fn learned(ps: &[Option<Policy>], pick: Pick, seed: u64) -> Learned<'_> {
        Learned::new(ps.iter().map(Option::as_ref).collect(), pick, seed)
    }
    if let Some(show) = render {
        let world = mission.world(episode_seed(o.seed, 0));
        let mut frame = |w: &W, action: Option<&str>| {
            show(&format!(
                "{}{} t={} action={} {}",
                w.render(),
                configs[0],
                w.tick(),
                action.unwrap_or("-"),
                w.status()
            ))
        };
        let ctl_seed = episode_seed(o.seed ^ 0xC0FFEE, 0);
        match &policies[0] {
            None => run_episode(
                &mission,
                world,
                &mut Scripted,
                max_steps,
                None,
                Some(&mut frame),
            ),
            Some(ps) => run_episode(
                &mission,
                world,
                &mut learned(ps, o.pick, ctl_seed),
                max_steps,
                None,
                Some(&mut frame),
            ),
        };
    }
    let mut rows = Vec::new();
    for (c, pols) in configs.iter().zip(&policies) {
        let sink = &mut trace;
        let tally = match pols {
            None => tally_many(&mission, c, o.episodes, o.seed, max_steps, sink, |_| {
                Scripted
            })?,
            Some(ps) => tally_many(&mission, c, o.episodes, o.seed, max_steps, sink, |seed| {
                learned(ps, o.pick, seed)
            })?,
        };
        rows.push(tally.row(c));
    }
    let report = Report {
        scenario: o.scenario.report_value(),
        episodes: o.episodes,
        seed: o.seed,
        rows,
        outcome_heading: p.world.outcome_heading,
    };
    Ok(Evaluation { report, notes })
}

/// Evaluates one configuration in which the learned actions named in `policies` act on those
/// policies from outside btc (a Python callable), and the configuration's other learned actions
/// on their trained `.btp` files from `o.policies`, picked as `o.pick` says. `o.configs` must name
/// the configuration. Episodes run on rayon's pool as `evaluate`'s do: a caller whose policies keep
/// state of their own (a random generator) runs this on a one-thread pool to keep the order of
/// their calls fixed.
pub fn evaluate_external<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    policies: &[(&str, &dyn ExternalPolicy)],
) -> Result<Evaluation, String>
where
    W::Scenario: Sync,
{
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    let Configs::One(config) = &o.configs else {
        return Err("policies given from outside btc act in one configuration: name it".into());
    };
    let specs = crate::spec::specs(p, bt).specs;
    let learned: Vec<&str> = specs
        .iter()
        .filter(|s| &s.config == config)
        .map(|s| s.action.as_str())
        .collect();
    if learned.is_empty() {
        // An unknown configuration is the error to report (`scripted` has no learned actions).
        prepare::<W>(tree, p, bt, o, &[])?;
    }
    let mut external: Vec<Option<&dyn ExternalPolicy>> = vec![None; p.actions.len()];
    for (name, policy) in policies {
        match p.action_by_name(name).filter(|_| learned.contains(name)) {
            Some(a) => external[a.0 as usize] = Some(*policy),
            None => {
                return Err(format!(
                    "`{name}` is not a learned action of configuration `{config}`; its learned actions are: {}",
                    learned.join(", ")
                ))
            }
        }
    }
    let outside: Vec<&str> = policies.iter().map(|(n, _)| *n).collect();
    let (mission, selected) = prepare::<W>(tree, p, bt, o, &outside)?;
    let trained = (selected.policies.into_iter().next().flatten())
        .unwrap_or_else(|| vec![None; p.actions.len()]);
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    let tally = tally_many(
        &mission,
        config,
        o.episodes,
        o.seed,
        max_steps,
        &mut None,
        |seed| {
            External::new(
                external.clone(),
                Learned::new(trained.iter().map(Option::as_ref).collect(), o.pick, seed),
            )
        },
    )?;
    Ok(Evaluation {
        report: Report {
            scenario: o.scenario.report_value(),
            episodes: o.episodes,
            seed: o.seed,
            rows: vec![tally.row(config)],
            outcome_heading: p.world.outcome_heading,
        },
        notes: Vec::new(),
    })
}

/// One configuration's policies, by action id; `None` for `scripted`.
type PolicySet = Option<Vec<Option<Policy>>>;

/// The configurations to evaluate, each with its policies, and notes on those left out.
/// One episode as a Groot2 replay, in BehaviorTree.CPP's `FileLogger2` format: the magic
/// `BTCPP4-FileLogger2`, protocol byte 1, the tree's XML ([`crate::emit::btlog_xml`], nodes
/// numbered by `_uid`) after its length (int32), the start time (int64 microseconds, here 0, so
/// that the file is the same bytes every run), then a 9-byte record per node status change
/// (48-bit microseconds since the start, 16-bit uid, status 0 idle, 1 running, 2 success,
/// 3 failure), all little-endian. Tick `t` is at `t` milliseconds. It is episode 0 of the first
/// configuration the options select, replayed from its trace, so it is the trace's episode.
pub fn btlog<W: World>(c: &Compiled, o: &EvalOptions) -> Result<Vec<u8>, String>
where
    W::Scenario: Sync,
{
    let (tree, p, bt) = (c.path.as_path(), &c.program, &c.bt);
    let xml = crate::emit::btlog_xml(bt, p)?;
    let (mission, Selected { policies, .. }) = prepare::<W>(tree, p, bt, o, &[])?;
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    // Episode 0 of the first configuration, drawn as `evaluate` draws it.
    let world = mission.world(episode_seed(o.seed, 0));
    let ctl_seed = episode_seed(o.seed ^ 0xC0FFEE, 0);
    let mut ticks: Vec<Tick<W::Trace>> = Vec::new();
    let mut keep = |t: Tick<W::Trace>| ticks.push(t);
    match &policies[0] {
        None => run_episode(
            &mission,
            world,
            &mut Scripted,
            max_steps,
            Some(&mut keep),
            None,
        ),
        Some(ps) => {
            let mut ctl = Learned::new(ps.iter().map(Option::as_ref).collect(), o.pick, ctl_seed);
            run_episode(&mission, world, &mut ctl, max_steps, Some(&mut keep), None)
        }
    };
    if crate::interrupt::requested() {
        return Err(crate::interrupt::MESSAGE.to_string());
    }
    let sizes = mission.tree.unfolded_sizes(crate::emit::MAX_UNFOLDED + 1);
    let mut out = Vec::new();
    out.extend_from_slice(b"BTCPP4-FileLogger2");
    out.push(1);
    out.extend_from_slice(&(xml.len() as i32).to_le_bytes());
    out.extend_from_slice(xml.as_bytes());
    out.extend_from_slice(&0i64.to_le_bytes());
    let mut was = vec![0u8; sizes[0] as usize];
    for tick in &ticks {
        let mut values = vec![None; p.conditions.len()];
        for &(c, v) in &tick.conditions {
            values[c.0 as usize] = Some(v);
        }
        let ran = tick.action;
        let unrecorded = std::cell::Cell::new(false);
        let statuses = mission.tree.unfolded_statuses(
            &sizes,
            |c| {
                values[c.0 as usize].unwrap_or_else(|| {
                    unrecorded.set(true);
                    false
                })
            },
            ran,
        );
        assert!(
            !unrecorded.get(),
            "a replayed tick reaches only conditions its tick evaluated"
        );
        let micros = tick.t as u64 * 1000;
        for (i, st) in statuses.iter().enumerate() {
            let code = match st {
                None => 0,
                Some(Status::Running) => 1,
                Some(Status::Success) => 2,
                Some(Status::Failure) => 3,
            };
            if code != was[i] {
                was[i] = code;
                out.extend_from_slice(&micros.to_le_bytes()[..6]);
                out.extend_from_slice(&((i + 1) as u16).to_le_bytes());
                out.push(code);
            }
        }
    }
    Ok(out)
}

/// What `evaluate`, `evaluate_external` and `btlog` run: the tree in the scenario the options
/// name, and the configurations they select with their policies (but those of the actions named
/// in `outside`).
fn prepare<W: World>(
    tree: &Path,
    p: &Program,
    bt: &Bt,
    o: &EvalOptions,
    outside: &[&str],
) -> Result<(Mission<W>, Selected), String> {
    let scenario = load_scenario::<W>(p.world, &scenario_path(tree, p.world.name, &o.scenario)?)?;
    let selected = load_policies::<W>(p, bt, tree, &o.policies, &o.configs, outside)?;
    Ok((Mission::<W>::new(p, bt, scenario)?, selected))
}

struct Selected {
    configs: Vec<String>,
    policies: Vec<PolicySet>,
    notes: Vec<String>,
}

/// The configurations to evaluate and, for learned ones, each action's policy (by action id),
/// but for the actions named in `outside`, whose policies the caller has. A policy trained for
/// another spec or in another version of its training scenario is always refused.
fn load_policies<W: World>(
    p: &Program,
    bt: &Bt,
    tree: &Path,
    dir: &Path,
    which: &Configs,
    outside: &[&str],
) -> Result<Selected, String> {
    let specs = crate::spec::specs(p, bt).specs;
    let mut training: HashMap<u32, W::Scenario> = HashMap::new();
    let mut names: Vec<String> = Vec::new();
    for s in &specs {
        if !names.contains(&s.config) {
            names.push(s.config.clone());
        }
    }
    let wanted: Vec<Option<String>> = match which {
        Configs::All => std::iter::once(None)
            .chain(names.iter().cloned().map(Some))
            .collect(),
        Configs::Scripted => vec![None],
        Configs::One(c) if names.contains(c) => vec![Some(c.clone())],
        Configs::One(c) => {
            let mut all = vec![SCRIPTED.to_string(), ALL.to_string()];
            all.extend(names.iter().cloned());
            return Err(format!(
                "unknown configuration `{c}`: this tree has {}",
                all.join(", ")
            ));
        }
    };
    let (mut configs, mut sets, mut notes) = (Vec::new(), Vec::new(), Vec::new());
    for c in wanted {
        let Some(c) = c else {
            configs.push(SCRIPTED.to_string());
            sets.push(None);
            continue;
        };
        let mut set: Vec<Option<Policy>> = vec![None; p.actions.len()];
        let mut missing = Vec::new();
        for s in specs
            .iter()
            .filter(|s| s.config == c && !outside.contains(&s.action.as_str()))
        {
            let path = policy::policy_path(dir, &s.action, &s.config);
            if !path.exists() {
                missing.push(s.action.clone());
                continue;
            }
            let a = p
                .action_by_name(&s.action)
                .expect("specs name actions of the program");
            let scenario = match s.scenario {
                Some(n) => {
                    if let Entry::Vacant(slot) = training.entry(n) {
                        slot.insert(numbered_scenario::<W>(tree, p.world, n)?);
                    }
                    training.get(&n).map(|s| s.contents())
                }
                None => None,
            };
            let retrain =
                retrain_command(tree, dir, &format!(" --action {} --config {c}", s.action));
            set[a.0 as usize] = Some(policy::load_for(
                dir,
                s,
                p.world.version,
                scenario.as_deref(),
                &retrain,
            )?);
        }
        if !missing.is_empty() {
            let msg = format!(
                "no trained policy for {} in configuration `{c}` under `{}`; train with: {}",
                missing.join(", "),
                dir.display(),
                retrain_command(tree, dir, &format!(" --config {c}"))
            );
            if *which == Configs::All {
                notes.push(msg);
                continue;
            }
            return Err(msg);
        }
        configs.push(c);
        sets.push(Some(set));
    }
    Ok(Selected {
        configs,
        policies: sets,
        notes,
    })
}

/// The `btc train` command that trains `tree`'s policies into `dir`, with `what` (e.g.
/// ` --config nr_ee`) selecting which.
fn retrain_command(tree: &Path, dir: &Path, what: &str) -> String {
    let out = if dir == crate::project::default_policy_dir(tree) {
        String::new()
    } else {
        format!(" --out {}", dir.display())
    };
    format!("btc train {}{what}{out}", tree.display())
}
