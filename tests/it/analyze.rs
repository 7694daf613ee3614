//! `btc analyze`: each figure on hand-built corridors where the answer is known by counting, the
//! paper's trees where the issue says what the analysis must name, the paper's undo loop in a
//! scenario of its own, and the command as users run it.

use super::cli::btc;
use super::worlds::line_world;
use btc::analyze::{Analysis, ConfigAnalysis, Figures};
use btc::eval::EvalOptions;
use btc::ir::TrainingScenario;
use btc::options::{Configs, ScenarioRef};
use btc::{Compiled, Worlds};
use std::path::{Path, PathBuf};
use std::process::Command;

fn analyse(worlds: &Worlds, tree: &Compiled, scenario: ScenarioRef, episodes: i64) -> Analysis {
    let places = btc::project::places(&tree.path, &tree.program, &scenario, None).unwrap();
    let options = EvalOptions::new(places)
        .episodes(episodes)
        .unwrap()
        .configs(Configs::parse("scripted"));
    let (a, replays) = worlds
        .of(&tree.program)
        .unwrap()
        .analyze(tree, &options, &[])
        .unwrap();
    assert!(replays.is_empty());
    a
}

fn figures<'a>(c: &'a ConfigAnalysis, action: &str) -> &'a Figures {
    &c.actions
        .iter()
        .find(|a| a.action == action)
        .unwrap_or_else(|| panic!("no action `{action}`"))
        .figures
}

/// The line world's corridor (20 cells home, 200 steps) with the sprinkler as `sprinkler` says,
/// as scenario 2 of a project of its own.
fn corridor(name: &str, sprinkler: &str) -> (Worlds, Compiled, PathBuf) {
    let dir = std::env::temp_dir().join(format!("btc-analyze-{name}-{}", std::process::id()));
    let worlds = line_world::worlds().unwrap();
    let tree = line_world::project(&worlds, &dir, line_world::TREE).unwrap();
    std::fs::write(
        dir.join("scenarios/line/2.ron"),
        format!("(name: \"{name}\", {sprinkler}, max_steps: 200)"),
    )
    .unwrap();
    (worlds, tree, dir)
}

#[test]
fn a_dry_corridor_is_one_walk_home() {
    // The sprinkler never runs: `go_home` walks 20 cells in one activation and nothing else runs.
    let (worlds, tree, dir) = corridor("dry", "sprinkler: (8, 12), period: 1, on: 0");
    let a = analyse(&worlds, &tree, ScenarioRef::Numbered(2), 5);
    let c = &a.configs[0];
    assert_eq!((c.ended.success, c.ended.step_limit), (5, 0));
    // 20 steps and the tick at which the root succeeds, in each of 5 episodes.
    assert_eq!(c.ticks, 5 * 21);
    let f = figures(c, "go_home");
    assert_eq!(
        (f.activations, f.ticks, f.reached_post, f.ticks_to_post),
        (5, 100, 5, 100)
    );
    assert_eq!((f.failures, f.violations, f.violation_ticks), (0, 0, 0));
    assert_eq!(figures(c, "step_back"), &Figures::default());
    assert!(c.violations.is_empty() && c.loops.is_empty() && c.learn.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_sprinkler_always_on_is_an_undo_loop_counted_tick_by_tick() {
    // The sprinkler wets cell 8 always. go_home walks 0 -> 8 in ticks 0-7 and is wet: its ACC
    // `dry` is violated. step_back (tick 8) steps back to 7, dry again: the repair took 1 tick.
    // go_home (tick 9) steps to 8 again, and so on: go_home on odd ticks, step_back on even ones,
    // up to tick 200, the step limit, which steps nothing.
    let (worlds, tree, dir) = corridor("wet", "sprinkler: (8, 8), period: 1, on: 1");
    let a = analyse(&worlds, &tree, ScenarioRef::Numbered(2), 3);
    let c = &a.configs[0];
    assert_eq!((c.ended.success, c.ended.step_limit), (0, 3));
    assert_eq!(c.ticks, 3 * 201);
    let go = figures(c, "go_home");
    // Activations: ticks 0-7, then each odd tick from 9 to 199 (96 of them).
    assert_eq!((go.activations, go.ticks), (3 * 97, 3 * 104));
    assert_eq!((go.reached_post, go.failures), (0, 0));
    // A violation after each of its steps into cell 8 (steps 7, 9, ..., 199), each lasting one
    // step; the last one is still open when the episode ends at step 200.
    assert_eq!((go.violations, go.violation_ticks), (3 * 97, 3 * 97));
    let back = figures(c, "step_back");
    // Each even tick from 8 to 200; its step reaches `dry` on all but the last, which has no step.
    assert_eq!(
        (
            back.activations,
            back.ticks,
            back.reached_post,
            back.ticks_to_post
        ),
        (3 * 97, 3 * 97, 3 * 96, 3 * 96)
    );
    assert_eq!((back.violations, back.failures), (0, 0));
    assert_eq!(c.violations.len(), 1);
    let v = &c.violations[0];
    assert_eq!((v.action.as_str(), v.acc.as_str()), ("go_home", "dry"));
    assert_eq!((v.episodes, v.count, v.ticks), (3, 3 * 97, 3 * 97));
    assert_eq!(v.repair.len(), 1);
    assert_eq!(
        (v.repair[0].action.as_deref(), v.repair[0].ticks),
        (Some("step_back"), 3 * 97)
    );
    assert_eq!(c.loops.len(), 1);
    let l = &c.loops[0];
    assert_eq!(
        (l.action.as_str(), l.acc.as_str(), l.repair.as_slice()),
        ("go_home", "dry", &["step_back".to_string()][..])
    );
    assert_eq!((l.episodes, l.cycles, l.most_cycles), (3, 3 * 97, 97));
    assert_eq!(
        (l.ended.success, l.ended.outcome, l.ended.step_limit),
        (0, 0, 3)
    );
    assert_eq!(c.learn.len(), 1);
    assert_eq!(
        (c.learn[0].action.as_str(), c.learn[0].cost),
        ("go_home", 3 * 97)
    );
    assert_eq!(c.learn[0].accs, ["dry"]);
    assert_eq!(c.learn[0].post, ["home"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_action_that_cannot_act_is_counted_as_failing_every_tick() {
    // Wet at the start, at cell 0: step_back cannot step back (Failure), so the root fails and no
    // action runs, every tick to the step limit.
    let (worlds, tree, dir) = corridor("stuck", "sprinkler: (0, 0), period: 1, on: 1");
    let a = analyse(&worlds, &tree, ScenarioRef::Numbered(2), 2);
    let c = &a.configs[0];
    assert_eq!(c.ended.step_limit, 2);
    let back = figures(c, "step_back");
    assert_eq!(
        (back.failures, back.ticks, back.activations),
        (2 * 201, 0, 0)
    );
    assert_eq!(figures(c, "go_home"), &Figures::default());
    assert_eq!(c.learn.len(), 1);
    let k = &c.learn[0];
    assert_eq!(
        (
            k.action.as_str(),
            k.cost,
            k.failure_ticks,
            k.violation_ticks
        ),
        ("step_back", 2 * 201, 2 * 201, 0)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn minecraft() -> Compiled {
    btc::compile_file(Path::new("trees/minecraft.bts"))
        .unwrap()
        .into_compiled(Path::new("trees/minecraft.bts"))
        .unwrap()
}

/// The violation ticks and ticks of an analysis are those `btc run` measures on the same episodes.
fn agrees_with_the_evaluation(worlds: &Worlds, tree: &Compiled, scenario: u32, a: &Analysis) {
    let places = btc::project::places(
        &tree.path,
        &tree.program,
        &ScenarioRef::Numbered(scenario),
        None,
    )
    .unwrap();
    let options = EvalOptions::new(places)
        .episodes(a.episodes as i64)
        .unwrap()
        .configs(Configs::parse("scripted"));
    let e = worlds
        .of(&tree.program)
        .unwrap()
        .evaluate(tree, &options, None, None)
        .unwrap();
    let row = &e.report.rows[0];
    let c = &a.configs[0];
    let n = a.episodes as f64;
    // These trees' violations are of one ACC at a time, so their ticks add up to the episodes'.
    let violating: u64 = c.violations.iter().map(|v| v.ticks).sum();
    assert!(
        (violating as f64 - row.violation_steps_mean * n).abs() < 0.5,
        "{violating} against {}",
        row.violation_steps_mean * n
    );
    assert_eq!(row.success_pct, 100.0);
    // Every episode succeeds: its ticks are its steps and the tick at which the root succeeds.
    let completion = row.completion_steps_mean.unwrap();
    assert!((c.ticks as f64 - (completion + 1.0) * n).abs() < 0.5);
}

#[test]
fn the_minecraft_analysis_names_the_paper_s_actions_and_their_acc() {
    let worlds = Worlds::embedded();
    let tree = minecraft();
    // Scenario 2: the chase breaks `safe_from_hostiles`, and the fight repairs it.
    let a = analyse(&worlds, &tree, ScenarioRef::Numbered(2), 100);
    agrees_with_the_evaluation(&worlds, &tree, 2, &a);
    let c = &a.configs[0];
    let v = &c.violations[0];
    assert_eq!(
        (v.action.as_str(), v.acc.as_str()),
        ("chase_cow", "safe_from_hostiles")
    );
    assert_eq!(v.repair[0].action.as_deref(), Some("defeat_hostile"));
    assert_eq!(c.learn[0].action, "chase_cow");
    // The tree learns it already: no block is proposed (pasted, it would be E0030).
    assert!(c.learn[0].learned && c.learn[0].learn.is_empty());
    // Of the same table without a learn block, the block proposed is the tree's own for the
    // action: scenario 2 and the paper's four configurations with the tree's m_acc and end_on_acc.
    let plain = analyse(&worlds, &goals_only(), ScenarioRef::Numbered(2), 100);
    let top = &plain.configs[0].learn[0];
    assert_eq!((top.action.as_str(), top.learned), ("chase_cow", false));
    let proposed = compile_with_learn_block(&top.learn);
    let (mine, theirs) = (
        learned(&proposed, "chase_cow"),
        learned(&tree.program, "chase_cow"),
    );
    assert_eq!(mine, theirs);
    // Scenario 1: the fight breaks `safe_from_fire`.
    let a = analyse(&worlds, &tree, ScenarioRef::Numbered(1), 100);
    agrees_with_the_evaluation(&worlds, &tree, 1, &a);
    let c = &a.configs[0];
    assert_eq!(
        (
            c.violations[0].action.as_str(),
            c.violations[0].acc.as_str()
        ),
        ("defeat_hostile", "safe_from_fire")
    );
    assert_eq!(c.learn[0].action, "defeat_hostile");
    assert!(c.learn[0].learned);
}

/// Each configuration of `action`'s learn block: its name, scenarios, m_acc and end_on_acc.
fn learned(p: &btc::ir::Program, action: &str) -> Vec<(String, Vec<TrainingScenario>, f64, bool)> {
    let a = p.action_by_name(action).unwrap();
    p.learned(a)
        .unwrap()
        .configs
        .iter()
        .map(|c| (c.name.clone(), c.scenarios.clone(), c.m_acc, c.end_on_acc))
        .collect()
}

/// The minecraft table and goals without a learn block, then `block`, compiled as `btc check`
/// compiles it.
/// The minecraft table and goals, learning nothing.
fn goals_only() -> Compiled {
    let dir = std::env::temp_dir().join(format!("btc-analyze-plain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let file = dir.join("plain.bts");
    std::fs::write(
        &file,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n",
            actions.display()
        ),
    )
    .unwrap();
    btc::compile_file(&file)
        .unwrap()
        .into_compiled(&file)
        .unwrap()
}

fn compile_with_learn_block(block: &str) -> btc::ir::Program {
    let dir = std::env::temp_dir().join(format!("btc-analyze-paste-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("trees")).unwrap();
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let file = dir.join("trees/pasted.bts");
    std::fs::write(
        &file,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n{block}",
            actions.display()
        ),
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_btc"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = btc::compile_file(&file).unwrap();
    let program = c.output.unwrap().0;
    std::fs::remove_dir_all(&dir).unwrap();
    program
}

#[test]
fn the_warehouse_analysis_names_the_drive() {
    let worlds = Worlds::embedded();
    let path = Path::new("trees/warehouse.bts");
    let tree = btc::compile_file(path)
        .unwrap()
        .into_compiled(path)
        .unwrap();
    let a = analyse(&worlds, &tree, ScenarioRef::Numbered(2), 100);
    agrees_with_the_evaluation(&worlds, &tree, 2, &a);
    let c = &a.configs[0];
    assert_eq!(c.learn[0].action, "drive_to_zone");
    assert_eq!(c.violations[0].action, "drive_to_zone");
    assert_eq!(
        c.violations[0].repair[0].action.as_deref(),
        Some("keep_clear")
    );
}

#[test]
fn a_fire_between_the_agent_and_the_cow_is_the_paper_s_chase_and_escape_loop() {
    let a = analyse(
        &Worlds::embedded(),
        &minecraft(),
        ScenarioRef::File("tests/data/scenarios/fire-between.ron".into()),
        20,
    );
    let c = &a.configs[0];
    let l = &c.loops[0];
    assert_eq!(
        (l.action.as_str(), l.acc.as_str(), l.repair.as_slice()),
        (
            "chase_cow",
            "safe_from_fire",
            &["escape_fire".to_string()][..]
        )
    );
    // Every episode is caught in it, and none gets out: they end at the step limit.
    assert_eq!((l.episodes, l.ended.step_limit), (20, 20));
    assert!(l.most_cycles >= 100, "{l:?}");
    assert_eq!(c.learn[0].action, "chase_cow");
    // Of the table learning nothing, the block proposed names the file scenario by its full path
    // (a learn block names files relative to the tree's folder), and pastes as it is.
    let plain = analyse(
        &Worlds::embedded(),
        &goals_only(),
        ScenarioRef::File("tests/data/scenarios/fire-between.ron".into()),
        20,
    );
    let top = &plain.configs[0].learn[0];
    assert_eq!(top.action, "chase_cow");
    let path = std::fs::canonicalize("tests/data/scenarios/fire-between.ron").unwrap();
    assert!(
        top.learn.contains(&format!(
            "action chase_cow {{ scenario = {:?} }}",
            path.display().to_string()
        )),
        "{}",
        top.learn
    );
    compile_with_learn_block(&top.learn);
}

#[test]
fn a_shared_action_is_counted_per_occurrence() {
    // Hungry, no sword, no food, trees to gather from: the sword needs materials and a crafting
    // table, and the table needs materials too, so the tree holds gather_materials twice (one
    // shared subtree, two places).
    let dir = std::env::temp_dir().join(format!("btc-analyze-shared-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("craft.ron");
    std::fs::write(
        &scenario,
        "Scenario(name: \"craft\", description: \"\", half: 8,
            agent: (x: Range(-2, 2), z: Range(-2, 2), facing: East, hunger: 15),
            trees: [(x: Range(4, 6), z: Range(-6, 6), apples: 0), (x: Range(-6, -4), z: Range(-6, 6), apples: 0)],
            cows: [(x: Range(5, 6), z: Range(5, 6))],
            max_steps: 1500)",
    )
    .unwrap();
    let a = analyse(
        &Worlds::embedded(),
        &minecraft(),
        ScenarioRef::File(scenario),
        10,
    );
    let c = &a.configs[0];
    let gather = c
        .actions
        .iter()
        .find(|x| x.action == "gather_materials")
        .unwrap();
    assert_eq!(gather.occurrences.len(), 2);
    for o in &gather.occurrences {
        assert_eq!(a.tree[o.node].name.as_deref(), Some("gather_materials"));
    }
    // A tick reaches the second place only past the first's Fallback, which succeeded on the
    // same condition: the first place gathers every time, the second never.
    let (first, second) = (&gather.occurrences[0], &gather.occurrences[1]);
    assert!(first.node < second.node);
    assert!(first.figures.ticks > 0, "{gather:?}");
    assert_eq!(first.figures, gather.figures);
    assert_eq!(second.figures, Figures::default());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn btc_analyze_is_the_same_bytes_for_the_same_seed_in_every_format() {
    for format in ["text", "json", "md", "html"] {
        let args = [
            "analyze",
            "trees/minecraft.bts",
            "--scenario",
            "1",
            "--episodes",
            "30",
            "--seed",
            "4",
            "--format",
            format,
        ];
        let (code, first, err) = btc(&args);
        assert_eq!(code, 0, "{err}");
        assert_eq!(btc(&args).1, first, "{format}");
        let (_, other, _) = btc(&[&args[..7], &["5", "--format", format]].concat());
        assert_ne!(other, first, "{format}: another seed, other episodes");
    }
    let (_, json, _) = btc(&[
        "analyze",
        "--scenario",
        "2",
        "--episodes",
        "10",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["configs"][0]["config"], "scripted");
    assert_eq!(v["tree"].as_array().unwrap().len(), 39);
}

#[test]
fn the_html_report_is_one_file_that_fetches_nothing() {
    let dir = std::env::temp_dir().join(format!("btc-analyze-html-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("report.html");
    let (code, _, err) = btc(&[
        "analyze",
        "trees/warehouse.bts",
        "--scenario",
        "2",
        "--episodes",
        "5",
        "--format",
        "html",
        "--replay",
        "0",
        "3",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let page = std::fs::read_to_string(&out).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    for fetch in ["src=", "href=", "http://", "https://", "@import", "url("] {
        let hits: Vec<&str> = page
            .lines()
            .filter(|l| l.contains(fetch) && !l.contains("http://www.w3.org/2000/svg"))
            .collect();
        assert!(hits.is_empty(), "`{fetch}` in {hits:?}");
    }
    let data = &page[page.find("id=\"data\">").unwrap() + 10..];
    let data: serde_json::Value =
        serde_json::from_str(&data[..data.find("</script>").unwrap()]).unwrap();
    let replays = data["replays"].as_array().unwrap();
    assert_eq!(replays.len(), 2);
    assert_eq!(replays[1]["episode"], 3);
    // Each tick holds a status letter for every node drawn.
    let nodes = data["tree"].as_array().unwrap().len();
    for t in replays[0]["ticks"].as_array().unwrap() {
        assert_eq!(t["status"].as_str().unwrap().len(), nodes);
    }
    // An output over a file the command reads is refused, and so is an episode not analysed.
    let (code, _, err) = btc(&[
        "analyze",
        "trees/warehouse.bts",
        "--scenario",
        "2",
        "-o",
        "trees/warehouse.bts",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("trees/warehouse.bts"), "{err}");
    let (code, _, err) = btc(&[
        "analyze",
        "--scenario",
        "2",
        "--episodes",
        "5",
        "--format",
        "html",
        "--replay",
        "5",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("episodes 0 to 4"), "{err}");
    // Episodes to replay go with the HTML report only: elsewhere they are refused, not ignored.
    let (code, _, err) = btc(&[
        "analyze",
        "--scenario",
        "2",
        "--episodes",
        "5",
        "--replay",
        "1",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("--format html"), "{err}");
    // `btc run --html` writes the replay alone, of the trace's first episode.
    let alone = dir.join("replay.html");
    let (code, _, err) = btc(&[
        "run",
        "--scenario",
        "1",
        "--config",
        "scripted",
        "--episodes",
        "2",
        "--html",
        alone.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let page = std::fs::read_to_string(&alone).unwrap();
    assert!(page.contains("\"analysis\":null"));
    std::fs::remove_dir_all(&dir).unwrap();
}
