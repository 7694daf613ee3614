//! World rules, scenarios and episodes: fire, knockback, aggro, determinism, the paper's problem.

use btc::eval;
use btc::runtime::{Mission, Scripted};
use btc::world::grid::{Dir, Pos};
use btc::world::minecraft::rules::{self as sim, Control, Kind, Tile};
use btc::world::minecraft::scenario::Scenario;
use btc::world::minecraft::{Arena, Minecraft};
use btc::world::Scenario as _;
use btc::world::World as _;
use std::path::Path;
use std::sync::Arc;

fn scenario(text: &str) -> (Scenario, Arc<Arena>) {
    let s = Scenario::from_ron(text).unwrap();
    let a = Arc::new(Arena::build(&s));
    (s, a)
}

const OPEN: &str = "Scenario(name: \"t\", half: 10, fire: [Tile(x: 3, z: 0)],
    agent: (x: Range(0, 0), z: Range(0, 0), facing: East), max_steps: 100)";

#[test]
fn fire_hurts_on_and_next_to_it() {
    let (s, a) = scenario(OPEN);
    let mut w = Minecraft::new(&s, a, 0);
    w.step(Control::Stay);
    assert_eq!(w.agent.health, 20.0);
    w.step(Control::Forward); // (1,0): two cells from the fire.
    assert_eq!(w.agent.health, 20.0);
    w.step(Control::Forward); // (2,0): next to it.
    assert_eq!(w.agent.health, 20.0 - sim::FIRE_DAMAGE_NEXT_TO);
    w.step(Control::Forward); // (3,0): on it.
    assert_eq!(w.agent.pos, Pos::new(3, 0));
    assert_eq!(
        w.agent.health,
        20.0 - sim::FIRE_DAMAGE_NEXT_TO - sim::FIRE_DAMAGE_ON
    );
}

#[test]
fn walls_stop_the_agent_and_it_dies_at_zero_health() {
    let (s, a) = scenario(OPEN);
    let mut w = Minecraft::new(&s, a, 0);
    w.agent.facing = Dir::North;
    for _ in 0..20 {
        w.step(Control::Forward);
    }
    assert_eq!(w.agent.pos, Pos::new(0, -10));
    assert_eq!(w.arena.tile(Pos::new(0, -11)), Tile::Wall);
    w.agent.pos = Pos::new(3, 0);
    w.agent.health = sim::FIRE_DAMAGE_ON / 2.0;
    w.step(Control::Stay);
    assert_eq!(w.outcome, Some(sim::Outcome::Died));
}

#[test]
fn hostiles_wake_within_aggro_radius_in_line_of_sight() {
    let text =
        "Scenario(name: \"t\", half: 15, agent: (x: Range(-12, -12), z: Range(0, 0), facing: East),
        hostiles: [(x: Range(0, 0), z: Range(0, 0))], max_steps: 100)";
    let (s, a) = scenario(text);
    let mut w = Minecraft::new(&s, a, 0);
    w.step(Control::Stay);
    assert!(!w.hostiles[0].awake, "12 cells away it stays idle");
    w.agent.pos = Pos::new(-(sim::AGGRO_RADIUS as i32), 0);
    w.step(Control::Stay);
    assert!(w.hostiles[0].awake, "at the aggro radius it wakes");
    let before = w.hostiles[0].pos;
    for _ in 0..4 * sim::HOSTILE_MOVE_EVERY {
        w.step(Control::Stay);
    }
    assert!(
        w.hostiles[0].pos.dist(w.agent.pos) < before.dist(w.agent.pos),
        "and chases"
    );
    // Walls block the line of sight.
    let arena = &w.arena;
    assert!(arena.line_of_sight(Pos::new(-5, 0), Pos::new(5, 0)));
    assert!(!arena.line_of_sight(Pos::new(-15, 0), Pos::new(-17, 0)));
}

#[test]
fn hostile_strikes_with_knockback_into_fire() {
    let text = "Scenario(name: \"t\", half: 10, fire: [Tile(x: -2, z: 0)],
        agent: (x: Range(0, 0), z: Range(0, 0), facing: East),
        hostiles: [(x: Range(1, 1), z: Range(0, 0), awake: true)], max_steps: 100)";
    let (s, a) = scenario(text);
    let mut w = Minecraft::new(&s, a, 0);
    let mut struck = false;
    for _ in 0..sim::HOSTILE_COOLDOWN {
        w.step(Control::Stay);
        if w.agent.pos != Pos::new(0, 0) {
            struck = true;
            break;
        }
    }
    assert!(struck);
    assert_eq!(
        w.agent.pos,
        Pos::new(-2, 0),
        "knocked two cells back, onto the fire"
    );
    assert_eq!(
        w.agent.health,
        20.0 - sim::HOSTILE_DAMAGE - sim::FIRE_DAMAGE_ON
    );
}

#[test]
fn attacks_kill_and_a_cow_drops_food() {
    let text = "Scenario(name: \"t\", half: 10, agent: (x: Range(0, 0), z: Range(0, 0), facing: East, sword: true),
        cows: [(x: Range(1, 1), z: Range(0, 0))], max_steps: 100)";
    let (s, a) = scenario(text);
    let mut w = Minecraft::new(&s, a, 0);
    let hits = (sim::COW_HEALTH / sim::SWORD_DAMAGE).ceil() as u32;
    let mut t = 0;
    while !w.cows.is_empty() && t < 200 {
        w.cows[0].pos = Pos::new(1, 0); // hold the cow still
        w.step(Control::Attack);
        t += 1;
    }
    assert!(w.cows.is_empty());
    assert_eq!(w.agent.food, 1);
    assert_eq!(w.agent.sword, sim::SWORD_DURABILITY - hits as u16);
    assert!(
        t > (hits - 1) * sim::ATTACK_COOLDOWN as u32,
        "attacks have a cooldown"
    );
}

fn mission(n: u32) -> Mission<Minecraft> {
    let c = btc::compile_file(Path::new("trees/minecraft.bts")).unwrap();
    let (p, bt) = c.output.unwrap();
    let s = Scenario::load(Path::new(&format!("scenarios/{n}.ron"))).unwrap();
    Mission::new(&p, &bt, s).unwrap()
}

#[test]
fn same_seed_same_trace() {
    for n in [1, 2] {
        let m = mission(n);
        let (a, ta) = eval::run_many(&m, 8, 42, 400, Some("scripted"), |_| Scripted);
        let (b, tb) = eval::run_many(&m, 8, 42, 400, Some("scripted"), |_| Scripted);
        assert_eq!(a, b);
        assert_eq!(ta, tb);
        let (_, tc) = eval::run_many(&m, 8, 43, 400, Some("scripted"), |_| Scripted);
        assert_ne!(ta, tc, "another seed draws other starts");
    }
}

#[test]
fn short_trace_per_scenario() {
    for n in [1, 2] {
        let m = mission(n);
        let (_, trace) = eval::run_many(&m, 1, 7, 12, Some("scripted"), |_| Scripted);
        insta::assert_snapshot!(format!("scenario_{n}"), trace);
    }
}

/// The paper's problem: chasing the cow blind to hazards wakes the hostile in most episodes.
#[test]
fn hazard_blind_chase_wakes_the_hostile() {
    let m = mission(2);
    let (eps, _) = eval::run_many(&m, 200, 0, 2500, None, |_| Scripted);
    let row = eval::summarise("scripted", &eps, &[]);
    assert!(row.violation_episodes_pct > 60.0, "{row:?}");
    assert_eq!(row.success_pct, 100.0, "{row:?}");
    let mean = |v: bool| {
        let xs: Vec<f64> = eps
            .iter()
            .filter(|e| e.violated == v)
            .map(|e| e.steps as f64)
            .collect();
        xs.iter().sum::<f64>() / xs.len() as f64
    };
    // The fight costs: in scenario 2 (hostile health 120) several times the clean chase, as in the
    // paper's Table 6; with scenario 1's hostile (health 80) this was under 3x.
    let (violated, clean) = (mean(true), mean(false));
    assert!(violated - clean > 3.5 * clean, "{violated} vs {clean}");
}

#[test]
fn a_scenario_sets_its_hostiles_health_and_policies_see_the_fraction_left() {
    let m = mission(2);
    let mut w = m.world(0);
    assert_eq!(w.hostiles[0].health, 120.0);
    let mut obs = vec![0.0; btc::world::minecraft::VOCABULARY.observation_size];
    w.observation(Kind::Cow, &mut obs);
    assert_eq!(obs[10], 1.0);
    w.hostiles[0].health = 30.0;
    w.observation(Kind::Cow, &mut obs);
    assert_eq!(obs[10], 0.25);
    // The spec's label says so: the field is no health out of 20.
    let labels = btc::world::minecraft::VOCABULARY.observation;
    assert!(
        labels.contains(&"hostile health / its health at the start (0 when none)"),
        "{labels:?}"
    );
    let bad =
        "Scenario(name: \"t\", half: 10, agent: (x: Range(0, 0), z: Range(0, 0), facing: East),
        hostiles: [(x: Range(3, 3), z: Range(0, 0), health: 0)], max_steps: 10)";
    let e = Scenario::from_ron(bad).unwrap_err().to_string();
    assert!(e.contains("health"), "{e}");
}

#[test]
fn scenario_files_are_validated() {
    let bad = "Scenario(name: \"t\", half: 10, agent: (x: Range(5, 50), z: Range(0, 0), facing: East), max_steps: 10)";
    let e = Scenario::from_ron(bad).unwrap_err().to_string();
    assert!(e.contains("agent x"), "{e}");
    assert!(Scenario::from_ron("Scenario(").is_err());
}
