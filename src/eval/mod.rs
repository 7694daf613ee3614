//! Evaluation: episodes of a compiled tree in a world, and the paper's metrics (Tables 5 and 6):
//! ACC violations, violation steps, time to completion, success and terminal outcomes (deaths).

mod btlog;
mod episode;
pub mod live;
mod policies;
mod report;
mod runs;
pub mod tally;

pub use btlog::btlog;
pub use episode::{run_episode, run_many, Episode, Hooks, OnFrame, OnTick, Tick, Watch};
pub use report::{report_md, report_text, Report};
pub use runs::{evaluate_over_runs, over_runs_md, over_runs_text, ConfigRuns, OverRuns, Spread};
pub use tally::{summarise, Row, Tally};

use crate::chain::Bt;
use crate::compiled::Compiled;
use crate::ir::Program;
use crate::runtime::policy::Policy;
use crate::runtime::{External, ExternalPolicy, Learned, Mission, Pick, Scripted};
use crate::world::{load_scenario, Scenario, World};
pub(crate) use episode::nth_episode;
use episode::{tally_many, tally_many_watched};
pub(crate) use policies::Selected;
use policies::{load_policies, Run};

pub use crate::options::{Configs, EvalOptions};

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
    compiled: &Compiled,
    o: &EvalOptions,
    render: Option<&mut Render>,
    mut trace: Option<&mut dyn std::io::Write>,
) -> Result<Evaluation, String> {
    let (p, bt) = (&compiled.program, &compiled.bt);
    let (
        mission,
        Selected {
            configs,
            policies,
            notes,
        },
    ) = prepare::<W>(p, bt, o, &[])?;
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    fn learned(ps: &[Option<Policy>], pick: Pick, seed: u64) -> Learned<'_> {
        Learned::new(ps.iter().map(Option::as_ref).collect(), pick, seed)
    }
    if let Some(show) = render {
        let mut frame = |w: &W, t: u32, action: Option<&str>| {
            show(&format!(
                "{}{} t={} action={} {}",
                w.render(),
                configs[0],
                t,
                action.unwrap_or("-"),
                w.status()
            ))
        };
        let first = policies[0].as_deref();
        let mut hooks = Hooks {
            on_tick: None,
            on_frame: Some(&mut frame),
        };
        nth_episode(&mission, first, o.pick, o.seed, 0, max_steps, &mut hooks);
    }
    let mut rows = Vec::new();
    for (k, (c, pols)) in configs.iter().zip(&policies).enumerate() {
        let sink = &mut trace;
        let served = o.live.as_ref().filter(|_| k == 0);
        let tally = match (served, pols) {
            (Some(live), _) => live_tally(
                compiled,
                c,
                &mission,
                pols.as_deref(),
                o,
                max_steps,
                live,
                sink,
            )?,
            (None, pols) => match pols {
                None => tally_many(&mission, c, o.episodes, o.seed, max_steps, sink, |_| {
                    Scripted
                })?,
                Some(ps) => tally_many(&mission, c, o.episodes, o.seed, max_steps, sink, |seed| {
                    learned(ps, o.pick, seed)
                })?,
            },
        };
        rows.push(tally.row(c, mission.world.figures));
    }
    let report = Report {
        scenario: o.scenario().report_value(),
        scenario_source: o.scenario_source(),
        decisions: o.decisions(),
        episodes: o.episodes,
        seed: o.seed,
        rows,
        outcome_heading: p.world.outcome_heading,
    };
    Ok(Evaluation { report, notes })
}

/// The episodes of configuration `config` one after another, each tick served to Groot2 clients
/// as `live` says (and written to `trace`): the same episodes, in the same order, as
/// [`tally_many`] runs in parallel.
#[allow(clippy::too_many_arguments)]
fn live_tally<W: World>(
    compiled: &Compiled,
    config: &str,
    mission: &Mission<W>,
    policies: Option<&[Option<Policy>]>,
    o: &EvalOptions,
    max_steps: u32,
    live: &crate::monitor::Live,
    trace: &mut Option<&mut dyn std::io::Write>,
) -> Result<Tally, String> {
    let sizes = mission.tree.unfolded_sizes(crate::emit::MAX_UNFOLDED + 1);
    let layout = live::Layout::new(compiled, &mission.tree)?;
    live.server.publish(|s| {
        s.uuid = layout.uuid;
        s.xml.clone_from(&layout.xml);
        s.status = layout.idle_buffer();
        s.blackboards.clear();
    });
    if live.start == crate::monitor::Start::OnFirstRequest
        && !live.server.wait_for_request(crate::interrupt::requested)
    {
        return Err(crate::interrupt::MESSAGE.to_string());
    }
    let slots = crate::world::described::slot_names(mission.world);
    let serve = |index: usize| live::Serve {
        live,
        follow: live::Follow::new(&layout, &sizes),
        episode: live::Episode {
            config,
            index,
            policies,
            pick: o.pick,
            seed: o.seed,
        },
        synced: true,
        buffer: Vec::new(),
        due: None,
        slots: &slots,
    };
    if live.tick_rate == 0.0 {
        let stage = std::sync::atomic::AtomicUsize::new(live::FREE);
        let staged = |i: usize| live::Staged {
            serve: serve(i),
            stage: &stage,
            held: false,
        };
        return match policies {
            None => tally_many_watched(
                mission,
                config,
                o.episodes,
                o.seed,
                max_steps,
                trace,
                |_| Scripted,
                &staged,
            ),
            Some(ps) => tally_many_watched(
                mission,
                config,
                o.episodes,
                o.seed,
                max_steps,
                trace,
                |seed| Learned::new(ps.iter().map(Option::as_ref).collect(), o.pick, seed),
                &staged,
            ),
        };
    }
    // Paced: one episode after another, each shown whole.
    let mut serve = serve(0);
    let mut t = Tally::default();
    for i in 0..o.episodes {
        if crate::interrupt::requested() {
            return Err(crate::interrupt::MESSAGE.to_string());
        }
        serve.episode.index = i;
        let mut lines = String::new();
        let mut line = |tick: Tick<W::Trace>| tick.write_line(mission, config, i, &mut lines);
        let mut hooks = Hooks {
            on_tick: trace.is_some().then_some(&mut line as &mut OnTick<W>),
            on_frame: None,
        };
        let ep = nth_episode(
            mission,
            policies,
            o.pick,
            o.seed,
            i,
            max_steps,
            &mut (&mut serve, &mut hooks),
        );
        t.add(&ep);
        if let Some(w) = trace.as_mut() {
            w.write_all(lines.as_bytes())
                .map_err(|e| format!("cannot write the trace: {e}"))?;
        }
    }
    Ok(t)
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
    let (p, bt) = (&c.program, &c.bt);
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
        prepare::<W>(p, bt, o, &[])?;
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
    let (mission, selected) = prepare::<W>(p, bt, o, &outside)?;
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
            scenario: o.scenario().report_value(),
            scenario_source: o.scenario_source(),
            decisions: o.decisions(),
            episodes: o.episodes,
            seed: o.seed,
            rows: vec![tally.row(config, mission.world.figures)],
            outcome_heading: p.world.outcome_heading,
        },
        notes: Vec::new(),
    })
}

/// What `btc analyze` runs: the tree in the scenario the options name, and the configurations
/// they select with their policies.
pub(crate) fn prepare_run<W: World>(
    p: &Program,
    bt: &Bt,
    o: &EvalOptions,
) -> Result<(Mission<W>, Selected), String> {
    prepare::<W>(p, bt, o, &[])
}

/// What `evaluate`, `evaluate_external` and `btlog` run: the tree in the scenario the options
/// name, and the configurations they select with their policies (but those of the actions named
/// in `outside`).
fn prepare<W: World>(
    p: &Program,
    bt: &Bt,
    o: &EvalOptions,
    outside: &[&str],
) -> Result<(Mission<W>, Selected), String> {
    let scenario = load_scenario::<W>(p.world, &o.places.scenario_file)?;
    let selected = load_policies::<W>(p, bt, &o.places, &o.configs, Run::Kept, outside)?;
    Ok((Mission::<W>::new(p, bt, scenario)?, selected))
}
