//! The warehouse world: its rules (the safety controller, the battery, people's routes), its
//! scenarios, and its tree compiled, run and trained through the same library as minecraft's.

use btc::eval;
use btc::runtime::{Mission, Scripted};
use btc::world::grid::{Dir, Pos};
use btc::world::warehouse::rules::{self, Control};
use btc::world::warehouse::{Layout, Scenario, Warehouse, VOCABULARY};
use btc::world::{Scenario as _, World as _};
use std::path::Path;
use std::sync::Arc;

/// An open 12x7 floor: the zone at the right, the dock at the left, one person walking x = 6.
const OPEN: &str = "Scenario(name: \"t\", width: 12, height: 7,
    zone: (x: 10, z: 2, w: 2, h: 3), dock: (x: 0, z: 3),
    robot: (x: Range(2, 2), z: Range(3, 3), battery: Range(50, 50), carrying: true),
    people: [(points: [(x: 6, z: 0), (x: 6, z: 6)])],
    max_steps: 100)";

fn world(text: &str, seed: u64) -> Warehouse {
    let s = Scenario::from_ron(text).unwrap();
    let l = Arc::new(Layout::build(&s));
    Warehouse::new(&s, l, seed)
}

#[test]
fn the_safety_controller_halts_moves_towards_people_but_not_away() {
    let mut w = world(OPEN, 0);
    w.robot.pos = Pos::new(4, 3);
    w.people[0].at = 3; // (6, 3): two cells east of the robot
    w.step(Control::Move(Dir::East));
    assert!(w.robot.halted, "towards the person: refused");
    assert_eq!(w.robot.pos, Pos::new(4, 3));
    w.people[0].at = 3;
    w.step(Control::Move(Dir::West));
    assert!(!w.robot.halted, "away from them: allowed");
    assert_eq!(w.robot.pos, Pos::new(3, 3));
    // Outside the radius every move is free.
    w.people[0].at = 0;
    w.robot.pos = Pos::new(2, 5);
    w.step(Control::Move(Dir::East));
    assert_eq!(w.robot.pos, Pos::new(3, 5));
}

#[test]
fn the_battery_drains_charges_and_strands() {
    let mut w = world(OPEN, 0);
    w.people.clear();
    let b = w.robot.battery;
    w.step(Control::Move(Dir::West));
    assert!((w.robot.battery - (b - rules::MOVE_DRAIN - rules::IDLE_DRAIN)).abs() < 1e-5);
    w.step(Control::Stay);
    assert!((w.robot.battery - (b - rules::MOVE_DRAIN - 2.0 * rules::IDLE_DRAIN)).abs() < 1e-5);
    w.robot.pos = Pos::new(0, 3);
    w.robot.battery = 10.0;
    w.step(Control::Charge);
    assert!((w.robot.battery - (10.0 + rules::CHARGE_PER_TICK - rules::IDLE_DRAIN)).abs() < 1e-5);
    w.robot.battery = 0.2;
    w.step(Control::Move(Dir::East));
    assert_eq!(w.outcome(), Some(0), "stranded");
    let mut terms = [0.0];
    w.reward_terms(&mut terms);
    assert_eq!(terms, [1.0], "m_stranded's term is paid on stranding");
}

#[test]
fn people_walk_their_routes_back_and_forth_and_wait_for_the_robot() {
    let mut w = world(OPEN, 3);
    let mut seen = std::collections::HashSet::new();
    for _ in 0..200 {
        w.robot.battery = 50.0;
        w.step(Control::Stay);
        let p = w.people[0].pos();
        assert_eq!(p.x, 6, "on the route");
        seen.insert(p.z);
    }
    assert_eq!(seen.len(), 7, "end to end: {seen:?}");
    // The robot in the person's next cell stops them.
    let next = w.people[0].next();
    w.robot.pos = next;
    let before = w.people[0].pos();
    for _ in 0..20 {
        w.step(Control::Stay);
    }
    assert_eq!(w.people[0].pos(), before);
}

#[test]
fn picking_and_dropping_move_a_package_to_the_zone() {
    let text = "Scenario(name: \"t\", width: 8, height: 5, shelves: [(x: 3, z: 0, w: 2, h: 1)],
        zone: (x: 6, z: 2, w: 2, h: 2), dock: (x: 0, z: 4),
        robot: (x: Range(3, 3), z: Range(1, 1), battery: Range(90, 90)),
        packages: [(x: Range(3, 3), z: Range(0, 0))], max_steps: 50)";
    let mut w = world(text, 0);
    w.step(Control::Drop);
    assert_eq!(w.robot.delivered, 0, "nothing to drop");
    w.step(Control::Pick);
    assert!(w.robot.carrying && w.packages.is_empty());
    w.robot.pos = Pos::new(6, 2);
    w.step(Control::Drop);
    assert!(!w.robot.carrying);
    assert_eq!(w.robot.delivered, 1);
    assert_eq!(w.sensors()[10], 1.0, "the `delivered` sensor");
}

#[test]
fn warehouse_scenarios_are_validated() {
    let bad = [
        (
            OPEN.replace("max_steps: 100", "max_steps: 100, colour: 1"),
            "colour",
        ),
        (OPEN.replace("w: 2, h: 3", "w: 0, h: 3"), "zone"),
        (
            OPEN.replace("(x: 6, z: 0), (x: 6, z: 6)", "(x: 6, z: 0), (x: 7, z: 6)"),
            "one axis",
        ),
        (OPEN.replace("Range(50, 50)", "Range(50, 500)"), "battery"),
        (OPEN.replace("width: 12", "width: 100000"), "width"),
    ];
    for (text, want) in bad {
        let e = Scenario::from_ron(&text).unwrap_err().to_string();
        assert!(e.contains(want), "{want}: {e}");
    }
    for n in [1, 2] {
        Scenario::load(Path::new(&format!("scenarios/warehouse/{n}.ron"))).unwrap();
    }
    // Every problem at once, shown in the order of their places in the file.
    let text = OPEN
        .replace("Range(50, 50)", "Range(50, 500)")
        .replace("w: 2, h: 3", "w: 0, h: 3")
        .replace("(x: 6, z: 0), (x: 6, z: 6)", "(x: 6, z: 0), (x: 7, z: 6)");
    let all = Scenario::from_ron(&text).unwrap_err();
    assert_eq!(all.0.len(), 3, "{all}");
    let shown = all.render(Path::new("s.ron"), &text);
    let places: Vec<usize> = ["zone", "battery", "one axis"]
        .iter()
        .map(|w| shown.find(w).unwrap_or_else(|| panic!("{w}: {shown}")))
        .collect();
    let lines: Vec<usize> = shown
        .lines()
        .filter(|l| l.starts_with("s.ron:"))
        .map(|l| l.split(':').nth(1).unwrap().parse().unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "{shown}");
    assert!(lines.windows(2).all(|w| w[0] <= w[1]), "{shown}");
    assert!(places.iter().all(|&p| p > 0));
    // A floor of the wrong size is the one problem said: every other check reads places on it.
    let e = Scenario::from_ron(&text.replace("width: 12", "width: 100000")).unwrap_err();
    assert_eq!(e.0.len(), 1, "{e}");
}

fn mission(n: u32) -> Mission<Warehouse> {
    let c = btc::compile_file(Path::new("trees/warehouse.bts")).unwrap();
    assert!(
        !c.has_errors(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
    let (p, bt) = c.output.unwrap();
    let s = Scenario::load(Path::new(&format!("scenarios/warehouse/{n}.ron"))).unwrap();
    Mission::new(&p, &bt, s).unwrap()
}

#[test]
fn the_drive_to_the_zone_has_the_accs_that_matter() {
    let c = btc::compile_file(Path::new("trees/warehouse.bts")).unwrap();
    let (p, bt) = c.output.unwrap();
    let spec = btc::spec::specs(&p, &bt);
    assert_eq!(spec.world, "warehouse");
    let drive = &spec.specs[0];
    assert_eq!(drive.action, "drive_to_zone");
    let accs: Vec<&str> = drive.acc.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(accs, ["clear_of_people", "battery_ok"]);
    assert_eq!(drive.observation.size, VOCABULARY.observation_size);
    assert_eq!(drive.action_space.discrete, 5);
    assert_eq!(spec.specs.len(), 4, "the paper's four configurations");
    let json = serde_json::to_value(drive).unwrap();
    assert_eq!(json["reward"]["m_stranded"], 0.0, "the world's own term");
    assert!(
        json["reward"].get("m_damage").is_none(),
        "minecraft's are not"
    );
}

#[test]
fn the_blind_drive_comes_too_close_to_people_and_the_tree_backs_off() {
    // The scripted drive is blind to the safety radius: in scenario 2 it comes within it in most
    // episodes, and the tree then backs off (keep_clear) and still delivers every time.
    let m = mission(2);
    let (eps, trace) = eval::run_many(&m, 200, 0, 600, Some("scripted"), |_| Scripted);
    let row = eval::summarise("scripted", &eps, &[]);
    assert!(row.violation_episodes_pct > 30.0, "{row:?}");
    assert_eq!(row.success_pct, 100.0, "{row:?}");
    assert!(trace.contains("\"action\":\"keep_clear\""));
    // The whole shift too: charge when low, fetch, deliver.
    let m = mission(1);
    let (eps, trace) = eval::run_many(&m, 200, 0, 1000, Some("scripted"), |_| Scripted);
    assert!(eval::summarise("scripted", &eps, &[]).success_pct > 95.0);
    for action in ["charge", "go_to_shelf", "pick", "drive_to_zone", "deliver"] {
        assert!(
            trace.contains(&format!("\"action\":\"{action}\"")),
            "{action}"
        );
    }
}

#[test]
fn same_seed_same_warehouse_trace() {
    let m = mission(1);
    let (a, ta) = eval::run_many(&m, 6, 42, 300, Some("scripted"), |_| Scripted);
    let (b, tb) = eval::run_many(&m, 6, 42, 300, Some("scripted"), |_| Scripted);
    assert_eq!((a, &ta), (b, &tb));
    let (_, tc) = eval::run_many(&m, 6, 43, 300, Some("scripted"), |_| Scripted);
    assert_ne!(ta, tc);
    let (_, short) = eval::run_many(&m, 1, 7, 8, Some("scripted"), |_| Scripted);
    insta::assert_snapshot!("warehouse_scenario_1", short);
}

#[test]
fn shipped_warehouse_policies_match_the_tree() {
    let tree = Path::new("trees/warehouse.bts");
    let c = btc::compile_file(tree).unwrap();
    let (p, bt) = c.output.unwrap();
    for spec in btc::spec::specs(&p, &bt).specs {
        // The fingerprint reads every training scenario's contents, in the order listed.
        let listed = spec
            .scenario
            .as_ref()
            .expect("the drive names its scenarios")
            .listed();
        let contents: Vec<String> = listed
            .iter()
            .map(|t| {
                btc::project::training_scenario::<Warehouse>(tree, &VOCABULARY, t)
                    .unwrap()
                    .contents()
            })
            .collect();
        assert_eq!(contents.len(), 2, "scenario 2 and band.ron");
        btc::runtime::policy::load_for(
            &btc::runtime::policy::policy_path(
                Path::new("policies/warehouse"),
                &spec.action,
                &spec.config,
            ),
            &spec,
            VOCABULARY.version,
            Some(&btc::runtime::policy::training_contents(&contents)),
            "retrain",
        )
        .unwrap();
    }
}
