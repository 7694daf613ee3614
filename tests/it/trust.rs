//! What btc says can be trusted (issue 37): a learned action's RL problem holds only the ACCs of
//! occurrences that can act, numbered scenarios travel with the binary, tables say how trained
//! actions decided, and the fault campaign's findings stay fixed.

use super::cli::btc;
use std::path::{Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("btc-trust-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn canonical(p: &str) -> String {
    std::fs::canonicalize(p).unwrap().display().to_string()
}

/// A tree over one of the shipped tables that learns `action` in configuration nr_ee.
fn learning(dir: &Path, world: &str, goals: &str, action: &str, scenario: &str) -> PathBuf {
    let tree = dir.join("learn.bts");
    std::fs::write(
        &tree,
        format!(
            "world {world}\nuse \"{}\"\ngoal {goals}\n\
             learn {{\n  action {action} {{ scenario = {scenario}  max_steps = 200 }}\n  timesteps = 640\n\
             ppo {{ n_steps = 64  batch_size = 32  n_epochs = 2 }}\n\
             config nr_ee {{ m_acc = -1000  end_on_acc = true }}\n}}\n",
            canonical(&format!("actions/{world}.bts"))
        ),
    )
    .unwrap();
    tree
}

fn spec_acc(tree: &Path) -> Vec<String> {
    let (code, out, err) = btc(&[
        "compile",
        tree.to_str().unwrap(),
        "--emit",
        "spec",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    v["specs"][0]["acc"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_string())
        .collect()
}

/// `gather_materials` also sits inside `craft_crafting_table`'s branch, to the right of
/// `has_materials`: that occurrence never acts, so its ACC `has_materials` (the action's own
/// postcondition) is no constraint of the learned action, and W0073 says where.
#[test]
fn a_shared_action_never_holds_its_own_postcondition_as_a_constraint() {
    let dir = temp("gather");
    let tree = learning(
        &dir,
        "minecraft",
        "safe_from_fire, safe_from_hostiles, not_hungry",
        "gather_materials",
        "2",
    );
    let (code, _, err) = btc(&["check", tree.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("[W0073]"), "{err}");
    assert!(
        err.contains("1 of the 2 occurrences of learned action `gather_materials` can never act"),
        "{err}"
    );
    assert!(
        err.contains("learn.bts:5:"),
        "at the learn block's action: {err}"
    );
    assert_eq!(spec_acc(&tree), ["safe_from_fire", "safe_from_hostiles"]);
    // The warehouse's go_to_shelf: `carrying` is to the left of its second place.
    let tree = learning(
        &dir,
        "warehouse",
        "clear_of_people, battery_ok, delivered",
        "go_to_shelf",
        "2",
    );
    let (code, _, err) = btc(&["check", tree.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("[W0073]"), "{err}");
    let acc = spec_acc(&tree);
    assert!(!acc.contains(&"carrying".to_string()), "{acc:?}");
    assert!(!acc.contains(&"at_package".to_string()), "{acc:?}");
    // The shipped trees learn nothing that never acts: they check without a warning.
    for t in [
        "trees/minecraft.bts",
        "trees/warehouse.bts",
        "trees/patrol.bts",
    ] {
        let (code, _, err) = btc(&["check", t]);
        assert_eq!((code, err.as_str()), (0, ""), "{t}");
    }
}

/// Trained where it must gather from nothing, the learned gather is charged the ACCs of the
/// occurrence that runs: its episodes last (before, each ended at its first step, violating
/// `has_materials`, 640 episodes in 640 steps).
#[cfg(feature = "torch")]
#[test]
fn a_learned_shared_action_trains_on_the_running_occurrences_accs() {
    let dir = temp("gather-train");
    std::fs::copy("tests/data/scenarios/craft.ron", dir.join("craft.ron")).unwrap();
    let tree = learning(
        &dir,
        "minecraft",
        "safe_from_fire, safe_from_hostiles, not_hungry",
        "gather_materials",
        "\"craft.ron\"",
    );
    let out = dir.join("policies");
    let (code, _, err) = btc(&[
        "train",
        tree.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let log = std::fs::read_to_string(out.join("gather_materials.nr_ee.csv")).unwrap();
    let mut episodes = 0;
    for row in log.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        episodes = f[2].parse::<u64>().unwrap();
        let reward: f64 = f[3].parse().unwrap();
        assert!(reward > -1000.0, "every episode a violation: {row}");
    }
    assert!(episodes < 64, "{episodes} episodes in 640 steps:\n{log}");
}

/// `--scenario 1` in a folder of one's own: the world's built-in scenario, and the table says
/// so; a file beside the tree wins, and the table names it.
#[test]
fn numbered_scenarios_travel_with_the_binary() {
    let dir = temp("own");
    std::fs::copy("actions/minecraft.bts", dir.join("minecraft.bts")).unwrap();
    std::fs::write(
        dir.join("my.bts"),
        "world minecraft\nuse \"minecraft.bts\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n",
    )
    .unwrap();
    let run = |dir: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
            .current_dir(dir)
            .args(["run", "my.bts", "--scenario", "1", "--episodes", "20"])
            .output()
            .unwrap()
    };
    let out = run(&dir);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        table.starts_with("scenario 1 (built-in): 20 episodes, seed 0, trained actions sampled"),
        "{table}"
    );
    // The same episodes as the checkout's own scenarios/1.ron.
    let (_, here, _) = btc(&[
        "run",
        "trees/minecraft.bts",
        "--scenario",
        "1",
        "--episodes",
        "20",
        "--config",
        "scripted",
    ]);
    let rows = |t: &str| t.lines().skip(1).map(str::to_string).collect::<Vec<_>>();
    assert_eq!(rows(&table), rows(&here));
    assert!(here.starts_with("scenario 1 (scenarios/1.ron)"), "{here}");
    // A file beside the tree wins over the built-in one.
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    std::fs::copy(
        "tests/data/scenarios/craft.ron",
        dir.join("scenarios/1.ron"),
    )
    .unwrap();
    let table = String::from_utf8_lossy(&run(&dir).stdout).into_owned();
    assert!(table.starts_with("scenario 1 (scenarios/1.ron)"), "{table}");
    assert_ne!(rows(&table), rows(&here));
    // A number no world has is an error naming the built-in ones.
    let (code, _, err) = btc(&[
        "run",
        dir.join("my.bts").to_str().unwrap(),
        "--scenario",
        "7",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("world `minecraft` has scenarios 1, 2 built in"),
        "{err}"
    );
}

/// Every table says how trained actions decided, in each format.
#[test]
fn tables_say_greedy_or_sampled() {
    let args = [
        "run",
        "trees/minecraft.bts",
        "--scenario",
        "2",
        "--episodes",
        "5",
        "--config",
        "nr_ee",
    ];
    let (_, text, _) = btc(&args);
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with("trained actions sampled"),
        "{text}"
    );
    let mut greedy = args.to_vec();
    greedy.push("--greedy");
    let (_, text, _) = btc(&greedy);
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with("trained actions greedy"),
        "{text}"
    );
    greedy.extend(["--format", "json"]);
    let (_, json, _) = btc(&greedy);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["decisions"], "greedy");
    assert_eq!(v["scenario_source"], "scenarios/2.ron");
    let mut md = args.to_vec();
    md.extend(["--format", "md"]);
    let (_, md, _) = btc(&md);
    assert!(
        md.starts_with("Scenario 2 (scenarios/2.ron): 5 episodes, seed 0; trained actions sampled"),
        "{md}"
    );
}

/// A subtree called twice at each of 30 levels (2^30 leaves unfolded, 1 KB written) checks, runs
/// and lists its ACCs within bounds: what a Success stands for is a set, not a list doubled at each
/// level (which asked for 4 GB).
#[test]
fn shared_hand_written_subtrees_do_not_unfold_exponentially() {
    let dir = temp("doubling");
    let mut s = format!(
        "world minecraft\nuse \"{}\"\ntree main {{ t0 }}\n",
        canonical("actions/minecraft.bts")
    );
    for i in 0..30 {
        s += &format!(
            "tree t{i} {{ sequence {{ has_food t{} t{} }} }}\n",
            i + 1,
            i + 1
        );
    }
    s += "tree t30 { fallback { not_hungry eat } }\n";
    let tree = dir.join("doubling.bts");
    std::fs::write(&tree, s).unwrap();
    let t = tree.to_str().unwrap();
    let (code, _, err) = btc(&["check", t]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = btc(&[
        "run",
        t,
        "--scenario",
        "2",
        "--episodes",
        "3",
        "--config",
        "scripted",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("scripted"), "{out}");
    let (code, _, err) = btc(&["compile", t, "--emit", "acc"]);
    assert_ne!(code, 0);
    assert!(err.contains("10000000"), "the documented refusal: {err}");
}

/// XML whose error falls inside a multi-byte character is an error at its place, not a panic;
/// a `<SubTree>` without an ID is an error, not a node dropped with the composites above it.
#[test]
fn bad_xml_is_an_error_at_its_place() {
    let dir = temp("xml");
    let table = canonical("actions/minecraft.bts");
    for (name, xml, says) in [
        ("euro", "<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\"><eat a=€/></BehaviorTree></root>", "not well-formed XML"),
        ("after", "<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\"><eat/></BehaviorTree></root>é", "not well-formed XML"),
        ("prefix", "<a:éx xmlns:a=\"urn:x\"/>", "E0097"),
        ("subtree", "<root BTCPP_format=\"4\" main_tree_to_execute=\"M\"><BehaviorTree ID=\"M\"><Sequence><SubTree/><search_for_cow/></Sequence></BehaviorTree></root>", "`<SubTree>` without an `ID`"),
    ] {
        let file = dir.join(format!("{name}.xml"));
        std::fs::write(&file, xml).unwrap();
        let out = dir.join(format!("{name}.bts"));
        let (code, _, err) = btc(&["import", file.to_str().unwrap(), "--table", &table, "-o", out.to_str().unwrap()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains(says), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(!out.exists(), "{name}");
        let tree = dir.join(format!("{name}-use.bts"));
        std::fs::write(&tree, format!("world minecraft\nuse \"{table}\"\nuse \"{name}.xml\"\n")).unwrap();
        let (code, _, err) = btc(&["check", tree.to_str().unwrap()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

/// XML nested 200 levels imports (a `.bts` tree nests at most 64 braces, so deep parts become
/// trees of their own) and means what `use` of the XML means: the same tree, tick for tick.
#[test]
fn deep_xml_imports_as_trees_of_parts() {
    let dir = temp("deep");
    let table = canonical("actions/minecraft.bts");
    let depth = 200;
    let mut xml =
        String::from("<root BTCPP_format=\"4\" main_tree_to_execute=\"M\"><BehaviorTree ID=\"M\">");
    for i in 0..depth {
        xml += if i % 2 == 0 {
            "<Sequence><has_food/>"
        } else {
            "<Fallback><not_hungry/>"
        };
    }
    xml += "<eat/>";
    for i in (0..depth).rev() {
        xml += if i % 2 == 0 {
            "</Sequence>"
        } else {
            "</Fallback>"
        };
    }
    xml += "</BehaviorTree></root>";
    let file = dir.join("deep.xml");
    std::fs::write(&file, &xml).unwrap();
    let out = dir.join("deep.bts");
    let (code, _, err) = btc(&[
        "import",
        file.to_str().unwrap(),
        "--table",
        &table,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("tree main_part1 {"), "{text}");
    let used = dir.join("used.bts");
    std::fs::write(
        &used,
        format!("world minecraft\nuse \"{table}\"\nuse \"deep.xml\"\n"),
    )
    .unwrap();
    let run = |t: &Path| {
        let (code, out, err) = btc(&[
            "run",
            t.to_str().unwrap(),
            "--scenario",
            "2",
            "--episodes",
            "5",
            "--config",
            "scripted",
            "--format",
            "json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["rows"].clone()
    };
    assert_eq!(run(&out), run(&used));
}

/// A potential or a condition over a number past the finite ones is refused at check time (it
/// was caught only at training's first rollout).
#[test]
fn numbers_that_are_not_finite_are_check_errors() {
    let dir = temp("inf");
    for (name, shaping) in [
        ("big", "1e400"),
        ("sum", "1e308 + 1e308 - (1e308 + 1e308)"),
        ("cond", "-dist(cow)"),
    ] {
        let cond = if name == "cond" {
            "condition far = dist(cow) > 1e999\n"
        } else {
            ""
        };
        let tree = dir.join(format!("{name}.bts"));
        std::fs::write(
            &tree,
            format!(
                "world minecraft\nuse \"{}\"\n{cond}goal safe_from_fire, safe_from_hostiles, not_hungry\n\
                 learn {{ action chase_cow {{ scenario = 2  shaping = {shaping} }} }}\n",
                canonical("actions/minecraft.bts")
            ),
        )
        .unwrap();
        let (code, _, err) = btc(&["check", tree.to_str().unwrap()]);
        assert_eq!(code, 1, "{name}: {err}");
        assert!(err.contains("[E0051]"), "{name}: {err}");
    }
}

/// No output replaces a file btc wrote as a training result, whatever the command reads; `-o -`
/// is standard output, not a file named `-`.
#[test]
fn outputs_never_replace_training_results() {
    let dir = temp("results");
    let policy = dir.join("kept.btp");
    std::fs::copy("policies/minecraft/chase_cow.nr_ee.btp", &policy).unwrap();
    let log = dir.join("log.csv");
    std::fs::write(&log, "rollout,timesteps,episodes,ep_rew_mean\n1,64,1,0\n").unwrap();
    let before = std::fs::read(&policy).unwrap();
    for target in [&policy, &log] {
        let t = target.to_str().unwrap();
        for args in [
            vec![
                "run",
                "trees/minecraft.bts",
                "--scenario",
                "2",
                "--episodes",
                "1",
                "--config",
                "scripted",
                "--html",
                t,
            ],
            vec!["compile", "trees/minecraft.bts", "--emit", "tree", "-o", t],
        ] {
            let (code, _, err) = btc(&args);
            assert_ne!(code, 0, "{args:?}");
            assert!(err.contains("never replaces a training result"), "{err}");
        }
    }
    assert_eq!(std::fs::read(&policy).unwrap(), before);
    let here = temp("dash");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
        .current_dir(&here)
        .args([
            "compile",
            &canonical("trees/minecraft.bts"),
            "--emit",
            "tree",
            "-o",
            "-",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("chase_cow"));
    assert!(!here.join("-").exists());
}

/// What an error echoes of its input is cut short: a 10 MB unknown name is not printed whole
/// (it was, twice), and a file named as a scenario that is none is not shown at all (a file of
/// secrets, `/proc/self/environ`, printed its first line).
#[test]
fn errors_cut_what_they_echo_and_show_no_file_that_is_not_a_scenario() {
    let dir = temp("echo");
    let big = dir.join("big.bts");
    std::fs::write(
        &big,
        format!("world minecraft\ngoal {}\n", "x".repeat(10_000_000)),
    )
    .unwrap();
    let (code, _, err) = btc(&["check", big.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("[E0040]"), "{}", &err[..err.len().min(2000)]);
    assert!(err.len() < 10_000, "{} bytes of errors", err.len());
    std::fs::write(dir.join("secret.txt"), "SECRET=hunter2 and more\n").unwrap();
    let tree = dir.join("secret.bts");
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n\
             learn {{ action chase_cow {{ scenario = [\"secret.txt\"] }} }}\n",
            canonical("actions/minecraft.bts")
        ),
    )
    .unwrap();
    let (code, _, err) = btc(&["train", tree.to_str().unwrap(), "--plan"]);
    assert_ne!(code, 0);
    assert!(err.contains("not a scenario file"), "{err}");
    assert!(!err.contains("hunter2") && !err.contains("SECRET"), "{err}");
    // A scenario with an error further in still shows its line.
    let bad = dir.join("bad.ron");
    std::fs::write(&bad, "Scenario(\n    name: \"x\",\n    halff: 3,\n)\n").unwrap();
    let (code, _, err) = btc(&[
        "run",
        "trees/minecraft.bts",
        "--scenario",
        bad.to_str().unwrap(),
        "--episodes",
        "1",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("halff"), "{err}");
}

/// Smaller findings of a new user's first hour.
#[test]
fn first_hour_findings_stay_fixed() {
    let dir = temp("first-hour");
    // A configuration the tree does not have is named as such.
    let (code, _, err) = btc(&[
        "export",
        "trees/minecraft.bts",
        "--bundle",
        dir.join("b").to_str().unwrap(),
        "--config",
        "nope",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no configuration `nope`") && err.contains("nr_ee"),
        "{err}"
    );
    assert!(!dir.join("b").exists());
    // A quoted text compared with a number is one clear error, not a type error and a syntax error.
    let t = dir.join("text.bts");
    std::fs::write(&t, "world warehouse\ncondition full = battery >= \"x\"\n").unwrap();
    let (code, _, err) = btc(&["check", t.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("[E0050] Error: a quoted text in an expression"),
        "{err}"
    );
    assert!(
        !err.contains("E0001") && !err.contains("compare it"),
        "{err}"
    );
    assert!(err.contains("(1 error)"), "{err}");
}

/// `--decisions both` prints a table of each on the same episodes (each the table its mode alone
/// prints), and a bundle's manifest records both evaluations, with a warning where greedy is much
/// worse.
#[test]
fn both_decisions_side_by_side_and_in_the_bundle() {
    let base = [
        "run",
        "trees/minecraft.bts",
        "--scenario",
        "1",
        "--episodes",
        "40",
        "--config",
        "nr_ee",
    ];
    let with = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend(extra);
        let (code, out, err) = btc(&a);
        assert_eq!(code, 0, "{err}");
        out
    };
    let (sampled, greedy) = (with(&[]), with(&["--greedy"]));
    assert_eq!(
        with(&["--decisions", "both"]),
        format!("{sampled}\n{greedy}")
    );
    let v: serde_json::Value =
        serde_json::from_str(&with(&["--decisions", "both", "--format", "json"])).unwrap();
    assert_eq!(v["sampled"]["decisions"], "sampled");
    assert_eq!(v["greedy"]["decisions"], "greedy");
    let dir = temp("bundle-eval");
    let b = dir.join("b");
    let (code, _, err) = btc(&[
        "export",
        "trees/minecraft.bts",
        "--bundle",
        b.to_str().unwrap(),
        "--config",
        "nr_ee",
        "--vectors",
        "16",
    ]);
    assert_eq!(code, 0, "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("manifest.json")).unwrap()).unwrap();
    let e = &m["evaluation"];
    assert_eq!(e["episodes"], 200);
    let (g, s) = (&e["greedy"], &e["sampled"]);
    assert_eq!(
        (g["config"].as_str(), s["config"].as_str()),
        (Some("nr_ee"), Some("nr_ee"))
    );
    let f = |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap();
    let worse = f(g, "success_pct") < f(s, "success_pct") - 10.0
        || f(g, "violation_episodes_pct") > f(s, "violation_episodes_pct") + 10.0;
    assert_eq!(
        err.contains("warning: greedy decisions are much worse"),
        worse,
        "{err}\n{e}"
    );
}

/// `btc analyze`'s proposed learn block pastes into the tree as it is (a scenario file
/// included), with PPO's reward scale and a step count, and is never offered for an action the
/// tree learns already.
#[test]
fn the_proposed_learn_block_checks_once_pasted() {
    let dir = temp("proposal");
    let tree = dir.join("mine.bts");
    let head = format!(
        "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n",
        canonical("actions/minecraft.bts")
    );
    std::fs::write(&tree, &head).unwrap();
    for scenario in ["2", "tests/data/scenarios/fire-between.ron"] {
        let (code, out, err) = btc(&[
            "analyze",
            tree.to_str().unwrap(),
            "--scenario",
            scenario,
            "--episodes",
            "20",
            "--format",
            "json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let block = v["configs"][0]["learn"][0]["learn"]
            .as_str()
            .unwrap()
            .to_string();
        assert!(
            block.contains("reward_scale") && block.contains("timesteps"),
            "{block}"
        );
        let pasted = dir.join("pasted.bts");
        std::fs::write(&pasted, format!("{head}{block}")).unwrap();
        let (code, _, err) = btc(&["check", pasted.to_str().unwrap()]);
        assert_eq!((code, err.as_str()), (0, ""), "{block}");
    }
    // The shipped tree learns its top candidates: none is offered as a block to paste.
    let (code, out, err) = btc(&[
        "analyze",
        "trees/minecraft.bts",
        "--scenario",
        "2",
        "--episodes",
        "20",
        "--config",
        "scripted",
    ]);
    assert_eq!(code, 0, "{err}");
    for line in out.lines().filter(|l| l.starts_with("to learn `")) {
        let name = line
            .trim_start_matches("to learn `")
            .split('`')
            .next()
            .unwrap();
        assert!(!["chase_cow", "defeat_hostile"].contains(&name), "{out}");
    }
}

/// An action a completing Parallel halts within the tick does not step the world: BT.CPP halted
/// it (btc stepped the world with it, 84 ticks in 117 random trees).
#[test]
fn a_halted_action_does_not_act() {
    let dir = temp("halted");
    let tree = dir.join("halt.bts");
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ntree main {{ parallel(success = 2) {{ chase_cow close_to_apple }} }}\n",
            canonical("actions/minecraft.bts")
        ),
    )
    .unwrap();
    let trace = dir.join("t.jsonl");
    let (code, _, err) = btc(&[
        "run",
        tree.to_str().unwrap(),
        "--scenario",
        "2",
        "--episodes",
        "1",
        "--max-steps",
        "30",
        "--config",
        "scripted",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 31, "ticks 0 to 30");
    for l in &lines {
        assert_eq!(l["root"], "failure", "{l}");
        assert!(l["action"].is_null(), "a halted action acted: {l}");
        let at = |l: &serde_json::Value| (l["agent"]["x"].clone(), l["agent"]["z"].clone());
        assert_eq!(at(l), at(&lines[0]), "the agent moved: {l}");
    }
}

/// A resumed training says how much its checkpoints have done, not only the steps in all.
#[cfg(feature = "torch")]
#[test]
fn a_resumed_training_says_what_is_left() {
    let dir = temp("resume");
    let tree = learning(
        &dir,
        "minecraft",
        "safe_from_fire, safe_from_hostiles, not_hungry",
        "chase_cow",
        "2",
    );
    let out = dir.join("policies");
    let train = || {
        btc(&[
            "train",
            tree.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (code, first, err) = train();
    assert_eq!(code, 0, "{err}");
    assert!(
        first.starts_with("training 1 run (640 environment steps in all) in 1 lane"),
        "{first}"
    );
    let (code, again, err) = train();
    assert_eq!(code, 0, "{err}");
    assert!(
        again.starts_with(
            "training 1 run (640 environment steps in all, 640 done before: 0 to go) in 1 lane"
        ),
        "{again}"
    );
}

/// A bundle's test vectors come from many episodes (at most N/32 from one, one decision in
/// seven) and from every scenario the action trains in: all of `defeat_hostile`'s came from one
/// episode, 123 of 128 facing south.
#[test]
fn test_vectors_spread_over_episodes_and_training_scenarios() {
    let dir = temp("vectors");
    for (tree, action, scenarios) in [
        ("trees/minecraft.bts", "defeat_hostile", 1),
        ("trees/warehouse.bts", "drive_to_zone", 2),
    ] {
        let b = dir.join(action);
        let (code, _, err) = btc(&[
            "export",
            tree,
            "--bundle",
            b.to_str().unwrap(),
            "--config",
            "nr_ee",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(b.join(format!("vectors/{action}.nr_ee.json"))).unwrap(),
        )
        .unwrap();
        let vs = v["vectors"].as_array().unwrap();
        assert_eq!(vs.len(), 128);
        let mut per: std::collections::BTreeMap<String, usize> = Default::default();
        for x in vs {
            *per.entry(format!("{}/{}", x["scenario"], x["episode"]))
                .or_default() += 1;
        }
        assert!(per.len() >= 32 && per.values().all(|&n| n <= 4), "{per:?}");
        let from: std::collections::BTreeSet<String> =
            vs.iter().map(|x| x["scenario"].to_string()).collect();
        assert_eq!(from.len(), scenarios, "{from:?}");
        // Chosen for what they cover: `defeat_hostile`'s, drawn from the first decisions of each
        // episode, had never a wall in the grid; now walls and every facing are among them.
        if action == "defeat_hostile" {
            let walls = vs
                .iter()
                .filter(|x| x["state"]["cells"].to_string().contains("\"wall\""));
            assert!(walls.count() >= 8);
            let facings: std::collections::BTreeSet<String> = vs
                .iter()
                .map(|x| x["state"]["agent"]["facing"].to_string())
                .collect();
            assert_eq!(facings.len(), 4, "{facings:?}");
        }
    }
}
