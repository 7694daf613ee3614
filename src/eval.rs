//! Episodes of a compiled tree in the minecraft world, and the paper's evaluation metrics
//! (Tables 5 and 6): ACC violations, violation steps, time to completion, success and deaths.

use crate::acc::acc_of;
use crate::chain::Bt;
use crate::ir::{ActionId, CondId, Expr, Program};
use crate::tick::{FlatTree, Status, Ticker};
use crate::world::minecraft::sim::{Control, Outcome, Rng};
use crate::world::minecraft::{Act, Arena, Scenario, Skill, World};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::sync::Arc;

/// What a compiled tree needs to run: the flat tree, its conditions, each action's skill and ACCs.
pub struct Mission {
    pub tree: FlatTree,
    pub conditions: Vec<Expr>,
    pub condition_names: Vec<String>,
    pub action_names: Vec<String>,
    pub skills: Vec<Skill>,
    /// ACCs of each action (over all its occurrences), by action id.
    pub accs: Vec<Vec<CondId>>,
    /// Postconditions of each action, by action id.
    pub post: Vec<Vec<CondId>>,
    pub scenario: Scenario,
    pub arena: Arc<Arena>,
}

impl Mission {
    pub fn new(p: &Program, bt: &Bt, scenario: Scenario) -> Result<Mission, String> {
        if p.world.name != crate::world::minecraft::VOCABULARY.name {
            return Err(format!("world `{}` cannot be simulated", p.world.name));
        }
        let arena = Arc::new(Arena::build(&scenario));
        Ok(Mission {
            tree: FlatTree::new(bt),
            conditions: p.conditions.iter().map(|c| c.expr.clone()).collect(),
            condition_names: p.conditions.iter().map(|c| c.name.clone()).collect(),
            action_names: p.actions.iter().map(|a| a.name.clone()).collect(),
            skills: p.actions.iter().map(|a| Skill::from_ref(a.skill)).collect(),
            accs: (0..p.actions.len())
                .map(|i| acc_of(bt, p, ActionId(i as u32)))
                .collect(),
            post: p.actions.iter().map(|a| a.post.clone()).collect(),
            scenario,
            arena,
        })
    }

    pub fn world(&self, seed: u64) -> World {
        World::new(&self.scenario, self.arena.clone(), seed)
    }
}

/// Decides each tick's control for the action the tree is running.
pub trait Controller {
    fn control(&mut self, m: &Mission, action: ActionId, world: &mut World) -> Act;
}

/// Every action runs its scripted skill.
pub struct Scripted;

impl Controller for Scripted {
    fn control(&mut self, m: &Mission, action: ActionId, world: &mut World) -> Act {
        m.skills[action.0 as usize].act(world)
    }
}

/// Actions with a trained policy act on it; the rest run their skills. A policy samples its action
/// (as it did in training, and as Stable-Baselines3's `predict` does by default) from `rng`, or with
/// `greedy` takes the most probable one (Definition 6's argmax).
pub struct Learned<'p> {
    /// By action id.
    pub policies: Vec<Option<&'p crate::rl::policy::Policy>>,
    pub greedy: bool,
    rng: Rng,
    obs: Vec<f32>,
}

impl<'p> Learned<'p> {
    pub fn new(
        policies: Vec<Option<&'p crate::rl::policy::Policy>>,
        greedy: bool,
        seed: u64,
    ) -> Learned<'p> {
        Learned {
            policies,
            greedy,
            rng: Rng::new(seed),
            obs: vec![0.0; crate::world::minecraft::VOCABULARY.observation_size],
        }
    }
}

impl Controller for Learned<'_> {
    fn control(&mut self, m: &Mission, action: ActionId, world: &mut World) -> Act {
        match self.policies[action.0 as usize] {
            Some(p) => {
                world.observe(m.skills[action.0 as usize].target(), &mut self.obs);
                let a = if self.greedy {
                    p.greedy(&self.obs)
                } else {
                    p.sample(&self.obs, &mut self.rng).0
                };
                Act::Do(Control::PRIMITIVES[a])
            }
            None => m.skills[action.0 as usize].act(world),
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Episode {
    pub steps: u32,
    pub success: bool,
    pub died: bool,
    /// At least one ACC violation happened.
    pub violated: bool,
    /// Ticks spent with an ACC violated.
    pub violation_steps: u32,
}

#[derive(Serialize)]
struct TraceLine<'a> {
    episode: usize,
    t: u32,
    root: Status,
    action: Option<&'a str>,
    control: Option<String>,
    conditions: Vec<(&'a str, bool)>,
    acc_violations: Vec<&'a str>,
    /// x, z, health, hunger.
    agent: (i32, i32, f32, f32),
    /// x, z, awake.
    hostiles: Vec<(i32, i32, bool)>,
    cows: Vec<(i32, i32)>,
}

/// Episode seeds: distinct, and independent of how episodes are spread over threads.
pub fn episode_seed(seed: u64, episode: usize) -> u64 {
    Rng::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ episode as u64).next_u64()
}

/// Called before each tick's control is applied, with the action about to run (for `--render`).
pub type OnFrame<'a> = dyn FnMut(&World, Option<&str>) + 'a;

/// Runs one episode. An ACC violation begins at the first tick at which an ACC of the action that
/// just ran is false, and lasts until every violated ACC holds again.
pub fn run_episode(
    m: &Mission,
    world: &mut World,
    ctl: &mut dyn Controller,
    max_steps: u32,
    mut trace: Option<(&mut String, usize)>,
    mut on_frame: Option<&mut OnFrame>,
) -> Episode {
    let mut ticker = Ticker::new();
    let mut ep = Episode::default();
    let mut open: Vec<CondId> = Vec::new();
    // Skills may update the world's memory (explore's waypoint), so conditions read a copy.
    let mut frame: Vec<f64> = Vec::new();
    for t in 0..=max_steps {
        frame.clear();
        frame.extend_from_slice(world.sensors());
        let mut chosen: Option<(ActionId, Control)> = None;
        let root = ticker.tick(&m.tree, &m.conditions, &frame, |a| {
            match ctl.control(m, a, world) {
                Act::Do(c) => {
                    chosen = Some((a, c));
                    Status::Running
                }
                Act::Fail => Status::Failure,
            }
        });
        if let Some((buf, episode)) = trace.as_mut() {
            let line = TraceLine {
                episode: *episode,
                t,
                root,
                action: chosen.map(|(a, _)| m.action_names[a.0 as usize].as_str()),
                control: chosen.map(|(_, c)| format!("{c:?}")),
                conditions: (0..m.conditions.len())
                    .filter_map(|i| {
                        ticker
                            .evaluated(CondId(i as u32))
                            .map(|v| (m.condition_names[i].as_str(), v))
                    })
                    .collect(),
                acc_violations: open
                    .iter()
                    .map(|c| m.condition_names[c.0 as usize].as_str())
                    .collect(),
                agent: (
                    world.agent.pos.x,
                    world.agent.pos.z,
                    world.agent.health,
                    world.agent.hunger,
                ),
                hostiles: world
                    .hostiles
                    .iter()
                    .map(|h| (h.pos.x, h.pos.z, h.awake))
                    .collect(),
                cows: world.cows.iter().map(|c| (c.pos.x, c.pos.z)).collect(),
            };
            buf.push_str(&serde_json::to_string(&line).expect("trace lines serialise"));
            buf.push('\n');
        }
        if let Some(f) = on_frame.as_mut() {
            f(
                world,
                chosen.map(|(a, _)| m.action_names[a.0 as usize].as_str()),
            );
        }
        if root == Status::Success {
            ep.success = true;
            ep.steps = t;
            return ep;
        }
        if t == max_steps {
            break;
        }
        let control = chosen.map_or(Control::Stay, |(_, c)| c);
        world.step(control);
        let s = world.sensors();
        open.retain(|c| !m.conditions[c.0 as usize].holds(s));
        if let Some((a, _)) = chosen {
            for &c in &m.accs[a.0 as usize] {
                if !open.contains(&c) && !m.conditions[c.0 as usize].holds(s) {
                    open.push(c);
                    ep.violated = true;
                }
            }
        }
        if !open.is_empty() {
            ep.violation_steps += 1;
        }
        if world.outcome == Some(Outcome::Died) {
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
    pub completion_steps_mean: f64,
    pub completion_steps_sd: f64,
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
            self.completion_steps_mean,
            self.completion_steps_sd,
            self.success_pct,
            self.death_pct,
        ]
    }
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (0.0, 0.0);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Rounds to 3 decimals so that printed figures do not depend on summation noise.
fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Summarises episodes. Violations are over all episodes; completion time over successful ones.
pub fn summarise(config: &str, eps: &[Episode]) -> Row {
    let n = eps.len().max(1) as f64;
    let pct =
        |f: &dyn Fn(&Episode) -> bool| r3(100.0 * eps.iter().filter(|e| f(e)).count() as f64 / n);
    let (vm, vsd) = mean_sd(
        &eps.iter()
            .map(|e| e.violation_steps as f64)
            .collect::<Vec<_>>(),
    );
    let (cm, csd) = mean_sd(
        &eps.iter()
            .filter(|e| e.success)
            .map(|e| e.steps as f64)
            .collect::<Vec<_>>(),
    );
    Row {
        config: config.to_string(),
        violation_episodes_pct: pct(&|e| e.violated),
        violation_steps_mean: r3(vm),
        violation_steps_sd: r3(vsd),
        completion_steps_mean: r3(cm),
        completion_steps_sd: r3(csd),
        success_pct: pct(&|e| e.success),
        death_pct: pct(&|e| e.died),
    }
}

/// Runs `episodes` episodes in parallel; results are in episode order whatever the thread count.
/// `make` builds each episode's controller from a seed of its own.
/// With `trace`, each episode's trace lines are returned too, in order.
pub fn run_many<C: Controller>(
    m: &Mission,
    episodes: usize,
    seed: u64,
    max_steps: u32,
    trace: bool,
    make: impl Fn(u64) -> C + Sync,
) -> (Vec<Episode>, String) {
    let results: Vec<(Episode, String)> = (0..episodes)
        .into_par_iter()
        .map(|i| {
            let mut world = m.world(episode_seed(seed, i));
            // The controller's own randomness is drawn apart from the world's.
            let mut ctl = make(episode_seed(seed ^ 0xC0FFEE, i));
            let mut buf = String::new();
            let ep = run_episode(
                m,
                &mut world,
                &mut ctl,
                max_steps,
                trace.then_some((&mut buf, i)),
                None,
            );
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

#[derive(Serialize)]
pub struct Report {
    /// The scenario's number, or its file name when given as a path.
    pub scenario: serde_json::Value,
    pub episodes: usize,
    pub seed: u64,
    pub rows: Vec<Row>,
}

pub fn report_text(r: &Report) -> String {
    let mut s = format!(
        "scenario {}: {} episodes, seed {}\n",
        r.scenario, r.episodes, r.seed
    );
    let _ = writeln!(
        s,
        "{:<12} {:>13} {:>18} {:>20} {:>8} {:>7}",
        "config", "ACC viol. %", "viol. steps (SD)", "completion (SD)", "success", "deaths"
    );
    for row in &r.rows {
        let [vp, vm, vsd, cm, csd, ok, dead] = row.figures();
        let _ = writeln!(
            s,
            "{:<12} {vp:>12.1}% {vm:>9.1} ({vsd:>6.1}) {cm:>10.1} ({csd:>6.1}) {ok:>7.1}% {dead:>6.1}%",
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
    s.push_str("| Configuration | ACC violations (% episodes) | ACC violation steps, mean | SD | Time to completion, mean | SD | Success % | Deaths % |\n");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for row in &r.rows {
        let [vp, vm, vsd, cm, csd, ok, dead] = row.figures();
        let _ = writeln!(
            s,
            "| {} | {vp:.1}% | {vm:.1} | {vsd:.1} | {cm:.1} | {csd:.1} | {ok:.1}% | {dead:.1}% |",
            row.config
        );
    }
    s
}
