//! One episode of a compiled tree in a world, tick by tick, and many of them in parallel: what
//! each tick did (`Tick`, the trace line it becomes) and how the episode ended (`Episode`).

use super::tally::Tally;
use crate::ir::{ActionId, CondId};
use crate::rng::episode_seed;
use crate::runtime::policy::Policy;
use crate::runtime::{Controller, Decision, Learned, Mission, Pick, Run, Scripted, Stepped};
use crate::tick::Status;
use crate::world::World;
use rayon::prelude::*;
use serde::Serialize;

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
    /// The world's figures at the episode's end, in its vocabulary's order (none for most worlds).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub figures: Vec<f64>,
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
    /// Only hand-written trees reach an action whose postconditions hold.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    succeeded: Vec<&'a str>,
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
    /// The actions that returned Success (their postconditions held), in the order reached.
    pub succeeded: Vec<ActionId>,
    pub world: T,
}

impl<T: Serialize> Tick<T> {
    /// The tick as one `--trace` line (with its newline), names spelt out.
    pub(super) fn write_line<W: World>(
        &self,
        m: &Mission<W>,
        config: &str,
        episode: usize,
        out: &mut String,
    ) {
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
            succeeded: self.succeeded.iter().map(|&a| m.action_name(a)).collect(),
            world: &self.world,
        };
        out.push_str(&serde_json::to_string(&line).expect("trace lines serialise"));
        out.push('\n');
    }
}

/// Called before each tick's control is applied, with the world, the ticks since the episode
/// began and the action about to run (for `--render`).
pub type OnFrame<'a, W> = dyn FnMut(&W, u32, Option<&str>) + 'a;

/// Called with each tick's record, for a trace or a replay.
pub type OnTick<'a, W> = dyn FnMut(Tick<<W as World>::Trace>) + 'a;

/// What looks on as an episode runs: told of each tick's decision before the world steps, and of
/// each step after it. The trace, the replays, `--render` and `btc analyze` are watchers; `()`
/// watches nothing.
pub trait Watch<W: World> {
    /// Tick `t` decided `d`; the world has not stepped yet.
    fn decided(&mut self, _run: &Run<W>, _t: u32, _d: &Decision<W::Control>) {}
    /// The world stepped under tick `t`'s control.
    fn stepped(&mut self, _run: &Run<W>, _t: u32, _s: Stepped) {}
}

impl<W: World> Watch<W> for () {}

/// Two watchers, told in turn.
impl<W: World, A: Watch<W>, B: Watch<W>> Watch<W> for (&mut A, &mut B) {
    fn decided(&mut self, run: &Run<W>, t: u32, d: &Decision<W::Control>) {
        self.0.decided(run, t, d);
        self.1.decided(run, t, d);
    }
    fn stepped(&mut self, run: &Run<W>, t: u32, s: Stepped) {
        self.0.stepped(run, t, s);
        self.1.stepped(run, t, s);
    }
}

/// The trace's and the replays' watcher: each tick's record to `on_tick`, each frame to `on_frame`.
pub struct Hooks<'a, 'b, W: World> {
    pub on_tick: Option<&'a mut OnTick<'b, W>>,
    pub on_frame: Option<&'a mut OnFrame<'b, W>>,
}

impl<W: World> Watch<W> for Hooks<'_, '_, W> {
    fn decided(&mut self, run: &Run<W>, t: u32, d: &Decision<W::Control>) {
        let m = run.mission;
        if let Some(record) = self.on_tick.as_mut() {
            record(Tick {
                t,
                root: d.root,
                action: d.chosen.map(|(a, _)| a),
                control: d.chosen.and_then(|(_, c)| c).map(|c| format!("{c:?}")),
                conditions: (0..m.conditions.len() as u32)
                    .map(CondId)
                    .filter_map(|c| run.evaluated(c).map(|v| (c, v)))
                    .collect(),
                open: run.open_violations().to_vec(),
                succeeded: run.succeeded().to_vec(),
                world: run.world.trace(),
            });
        }
        if let Some(f) = self.on_frame.as_mut() {
            f(
                &run.world,
                run.ticks(),
                d.chosen.map(|(a, _)| m.action_name(a)),
            );
        }
    }
}

/// Runs one episode. An ACC violation begins at the first tick at which an ACC of the action that
/// just ran is false, and lasts until every violated ACC holds again.
pub fn run_episode<W: World>(
    m: &Mission<W>,
    world: W,
    ctl: &mut impl Controller<W>,
    max_steps: u32,
    watch: &mut impl Watch<W>,
) -> Episode {
    let mut run = Run::new(m, world);
    let mut ep = Episode::default();
    let ended = |run: &Run<W>, mut ep: Episode| {
        if !m.world.figures.is_empty() {
            ep.figures = vec![0.0; m.world.figures.len()];
            run.world.figures(&mut ep.figures);
        }
        ep
    };
    for t in 0..=max_steps {
        let d = run.decide(ctl);
        let ran = d.chosen.and_then(|(a, c)| c.map(|c| (a, c)));
        watch.decided(&run, t, &d);
        if d.root == Status::Success {
            ep.success = true;
            ep.steps = t;
            return ended(&run, ep);
        }
        if t == max_steps || (t % INTERRUPT_TICKS == 0 && crate::interrupt::requested()) {
            break;
        }
        let s = run.step(ran);
        watch.stepped(&run, t, s);
        ep.violated |= s.violation_began;
        if s.violating {
            ep.violation_steps += 1;
        }
        if run.world.outcome().is_some() {
            ep.died = true;
            ep.steps = t + 1;
            return ended(&run, ep);
        }
    }
    ep.steps = max_steps;
    ended(&run, ep)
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
pub(super) fn run_range<W: World, C: Controller<W>>(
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
    run_range_watched(m, range, seed, max_steps, trace, make, &|_| ())
}

/// [`run_range`], each episode `i` also watched by `watch(i)`.
pub(super) fn run_range_watched<W: World, C: Controller<W>, A: Watch<W>>(
    m: &Mission<W>,
    range: std::ops::Range<usize>,
    seed: u64,
    max_steps: u32,
    trace: Option<&str>,
    make: &(impl Fn(u64) -> C + Sync),
    watch: &(impl Fn(usize) -> A + Sync),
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
            let mut ctl = make(controller_seed(seed, i));
            let mut buf = String::new();
            let mut line = |tick: Tick<W::Trace>| {
                if let Some(config) = trace {
                    tick.write_line(m, config, i, &mut buf)
                }
            };
            let mut hooks = Hooks {
                on_tick: trace.is_some().then_some(&mut line as &mut OnTick<W>),
                on_frame: None,
            };
            let mut mine = watch(i);
            let ep = run_episode(m, world, &mut ctl, max_steps, &mut (&mut mine, &mut hooks));
            drop(mine);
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
pub(super) fn tally_many<W: World, C: Controller<W>>(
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
    tally_many_watched(m, config, episodes, seed, max_steps, trace, make, &|_| ())
}

/// [`tally_many`], each episode `i` also watched by `watch(i)`.
#[allow(clippy::too_many_arguments)]
pub(super) fn tally_many_watched<W: World, C: Controller<W>, A: Watch<W>>(
    m: &Mission<W>,
    config: &str,
    episodes: usize,
    seed: u64,
    max_steps: u32,
    trace: &mut Option<&mut dyn std::io::Write>,
    make: impl Fn(u64) -> C + Sync,
    watch: &(impl Fn(usize) -> A + Sync),
) -> Result<Tally, String>
where
    W::Scenario: Sync,
{
    let mut t = Tally::default();
    for start in (0..episodes).step_by(CHUNK) {
        let range = start..(start + CHUNK).min(episodes);
        let (eps, lines) = run_range_watched(
            m,
            range,
            seed,
            max_steps,
            trace.is_some().then_some(config),
            &make,
            watch,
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

/// The seed of episode `i`'s controller: its own randomness is drawn apart from the world's.
fn controller_seed(seed: u64, i: usize) -> u64 {
    episode_seed(seed ^ 0xC0FFEE, i)
}

/// Episode `i` of a configuration (`policies`: by action id, `None` for `scripted`), drawn as
/// every run draws it: for `--render`, for a replay and for `btc analyze`.
pub(crate) fn nth_episode<W: World>(
    m: &Mission<W>,
    policies: Option<&[Option<Policy>]>,
    pick: Pick,
    seed: u64,
    i: usize,
    max_steps: u32,
    watch: &mut impl Watch<W>,
) -> Episode {
    let world = m.world(episode_seed(seed, i));
    match policies {
        None => run_episode(m, world, &mut Scripted, max_steps, watch),
        Some(ps) => {
            let pols = ps.iter().map(Option::as_ref).collect();
            let mut ctl = Learned::new(pols, pick, controller_seed(seed, i));
            run_episode(m, world, &mut ctl, max_steps, watch)
        }
    }
}
