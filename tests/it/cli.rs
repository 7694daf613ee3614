//! The `btc` binary as users run it: exit codes, outputs, and nothing half-written.

use std::process::Command;

pub(crate) fn btc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_btc"))
        .args(args)
        .output()
        .expect("btc runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn acc_json_has_the_documented_shape() {
    let (code, out, _) = btc(&[
        "compile",
        "trees/minecraft.bts",
        "--emit",
        "acc",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.starts_with(r#"{"actions":[{"action":"escape_fire","pre":[],"#),
        "{out}"
    );
    assert!(out.contains(
        r#"{"action":"chase_cow","pre":["can_see_cow"],"post":["close_to_cow"],"acc":["safe_from_fire","safe_from_hostiles","has_sword"],"learn":true}"#
    ));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // One entry per occurrence: gather_materials is shared, under craft_sword and under
    // craft_crafting_table, and the second occurrence has has_materials to its left: it can
    // never act (its own postcondition holds there), and says so.
    assert_eq!(v["actions"].as_array().unwrap().len(), 11);
    assert!(out.contains(
        r#"{"action":"gather_materials","pre":[],"post":["has_materials"],"acc":["safe_from_fire","safe_from_hostiles"],"learn":false}"#
    ));
    assert!(out.contains(
        r#"{"action":"gather_materials","pre":[],"post":["has_materials"],"acc":["safe_from_fire","safe_from_hostiles","has_materials"],"learn":false,"never_acts":"`has_materials` must hold above it and be false"}"#
    ), "{out}");
}

#[test]
fn dot_marks_the_figure_1_action() {
    let (code, out, _) = btc(&[
        "compile",
        "trees/minecraft.bts",
        "--dot",
        "--acc-of",
        "chase_cow",
    ]);
    assert_eq!(code, 0);
    assert!(out.starts_with("digraph bt {"));
    let line = |label: &str| {
        out.lines()
            .find(|l| l.contains(&format!("label=\"{label}")))
            .unwrap()
            .to_string()
    };
    assert!(line("chase_cow").contains("peripheries=2"));
    assert!(line("close_to_cow").contains("peripheries=2"));
    for acc in ["safe_from_fire", "safe_from_hostiles", "has_sword"] {
        assert!(line(acc).contains("palegreen"), "{acc}");
    }
    assert!(!line("not_hungry").contains("palegreen"));
}

#[test]
fn spec_formats_parse_back() {
    let (code, ron_out, _) = btc(&["compile", "trees/minecraft.bts", "--emit", "spec"]);
    assert_eq!(code, 0);
    let v: ron::Value = ron::from_str(&ron_out).unwrap();
    assert!(format!("{v:?}").contains("nr_ee"));
    let (code, json_out, _) = btc(&[
        "compile",
        "trees/minecraft.bts",
        "--emit",
        "spec",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json_out).unwrap();
    assert_eq!(v["specs"].as_array().unwrap().len(), 8);
}

#[test]
fn check_fails_on_errors_and_writes_no_output_file() {
    let dir = std::env::temp_dir().join(format!("btc-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.dot");
    let (code, stdout, stderr) = btc(&[
        "check",
        "--color",
        "never",
        "tests/data/invalid/type_errors.bts",
    ]);
    assert_eq!(code, 1);
    assert!(stdout.is_empty());
    assert!(stderr.contains("[E0050]"));
    let (code, _, _) = btc(&[
        "compile",
        "tests/data/invalid/type_errors.bts",
        "--dot",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(!out.exists());
    let (code, _, _) = btc(&[
        "compile",
        "trees/minecraft.bts",
        "--dot",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .starts_with("digraph"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_file_is_an_error_not_a_panic() {
    let (code, _, stderr) = btc(&["check", "no/such/file.bts"]);
    assert_eq!(code, 1);
    assert!(stderr.contains("cannot read"), "{stderr}");
}

#[test]
fn warnings_alone_do_not_fail() {
    let (code, _, stderr) = btc(&["check", "--color", "never", "tests/data/valid/cycle.bts"]);
    assert_eq!(code, 0);
    assert!(stderr.contains("[W0071]"));
}

#[cfg(feature = "torch")]
#[test]
fn train_with_restarts_keeps_one_run_under_the_policys_name() {
    let dir = std::env::temp_dir().join(format!("btc-cli-restarts-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    let (code, stdout, stderr) = btc(&[
        "train",
        "--action",
        "chase_cow",
        "--config",
        "nr_ee",
        "--timesteps",
        "6144",
        "--restarts",
        "2",
        "--jobs",
        "1",
        "--out",
        out,
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("nr_ee.r0") && stdout.contains("nr_ee.r1"),
        "{stdout}"
    );
    assert_eq!(stdout.matches("(kept)").count(), 1, "{stdout}");
    let kept = if stdout.contains("nr_ee.r0 (kept)") {
        0
    } else {
        1
    };
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert_eq!(
        read("chase_cow.nr_ee.btp"),
        read(&format!("chase_cow.nr_ee.r{kept}.btp"))
    );
    assert!(read("chase_cow.nr_ee.r0.btp") != read("chase_cow.nr_ee.r1.btp"));
    assert!(dir.join("chase_cow.svg").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn warehouse_trees_check_compile_and_run_through_the_same_cli() {
    let (code, _, stderr) = btc(&["check", "trees/warehouse.bts"]);
    assert_eq!(code, 0, "{stderr}");
    let (code, dot, _) = btc(&[
        "compile",
        "trees/warehouse.bts",
        "--dot",
        "--acc-of",
        "drive_to_zone",
    ]);
    assert_eq!(code, 0);
    assert!(dot.contains("drive_to_zone") && dot.contains("palegreen"));
    let (code, spec, _) = btc(&[
        "compile",
        "trees/warehouse.bts",
        "--emit",
        "spec",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&spec).unwrap();
    assert_eq!(v["world"], "warehouse");
    let (code, acc, _) = btc(&[
        "compile",
        "trees/warehouse.bts",
        "--emit",
        "acc",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    assert!(acc.contains(
        r#"{"action":"drive_to_zone","pre":["carrying"],"post":["in_zone"],"acc":["clear_of_people","battery_ok"],"learn":true}"#
    ), "{acc}");
    let (code, table, stderr) = btc(&[
        "run",
        "trees/warehouse.bts",
        "--scenario",
        "2",
        "--config",
        "all",
        "--episodes",
        "50",
    ]);
    assert_eq!(code, 0, "{stderr}");
    // scripted and the four trained configurations, from the shipped policies.
    for config in ["scripted", "standard", "neg_reward", "end_episode", "nr_ee"] {
        assert!(
            table.lines().any(|l| l.starts_with(config)),
            "{config}: {table}"
        );
    }
    assert!(table.contains("stranded"), "the world's outcome column");
    // Scenario 2 of a warehouse tree is the warehouse's, not minecraft's `scenarios/2.ron`.
    assert!(
        table.starts_with("scenario 2 (scenarios/warehouse/2.ron): 50 episodes"),
        "{table}"
    );
}

#[cfg(feature = "torch")]
#[test]
fn warehouse_trains_through_the_same_cli() {
    let dir = std::env::temp_dir().join(format!("btc-cli-warehouse-{}", std::process::id()));
    let (code, stdout, stderr) = btc(&[
        "train",
        "trees/warehouse.bts",
        "--config",
        "standard",
        "--timesteps",
        "2048",
        "--restarts",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.lines().any(|l| l
            .split_whitespace()
            .take(2)
            .eq(["drive_to_zone", "standard"])),
        "{stdout}"
    );
    let policy =
        btc::runtime::policy::Policy::load(&dir.join("drive_to_zone.standard.btp")).unwrap();
    assert_eq!(policy.meta.world_version, "warehouse-1");
    assert_eq!(policy.meta.actor_sizes, [69, 64, 64, 5]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small minecraft tree that trains `chase_cow`'s nr_ee in short rollouts (a checkpoint every 640
/// steps), written under `dir`; its scenario is found in the working directory.
#[cfg(feature = "torch")]
fn short_training_tree(dir: &std::path::Path, timesteps: u64) -> std::path::PathBuf {
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let tree = dir.join("trees/short.bts");
    std::fs::create_dir_all(tree.parent().unwrap()).unwrap();
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n\
             learn {{\n  action chase_cow {{ scenario = 2 }}\n  timesteps = {timesteps}\n\
             ppo {{ n_steps = 64  batch_size = 32  n_epochs = 2 }}\n\
             config nr_ee {{ m_acc = -1000  end_on_acc = true }}\n}}\n",
            actions.display()
        ),
    )
    .unwrap();
    tree
}

#[cfg(feature = "torch")]
#[test]
fn a_run_killed_and_resumed_ends_as_the_uninterrupted_one_byte_for_byte() {
    let dir = std::env::temp_dir().join(format!("btc-cli-kill-{}", std::process::id()));
    let tree = short_training_tree(&dir, 12_800);
    let (whole, parts) = (dir.join("whole"), dir.join("parts"));
    let train = |out: &std::path::Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_btc"));
        c.args(["train", tree.to_str().unwrap(), "--jobs", "1", "--out"])
            .arg(out);
        c
    };
    let done = train(&whole).output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    // Killed (SIGKILL: nothing to clean up) once its first checkpoint is on disk.
    let mut child = train(&parts)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let ckpt = parts.join("chase_cow.nr_ee.checkpoint.btp");
    while !ckpt.exists() {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    std::thread::sleep(std::time::Duration::from_millis(30));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), None, "killed before it finished");
    assert!(
        parts.join(".btc-train.lock").exists(),
        "a killed run leaves its lock"
    );
    let again = train(&parts).output().unwrap();
    let out = String::from_utf8_lossy(&again.stdout);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(out.contains("resumed at"), "{out}");
    for file in [
        "chase_cow.nr_ee.btp",
        "chase_cow.nr_ee.csv",
        "chase_cow.nr_ee.checkpoint.btp",
    ] {
        let read = |d: &std::path::Path| std::fs::read(d.join(file)).unwrap();
        assert!(read(&whole) == read(&parts), "{file} differs");
    }
    // Done already: nothing is trained again unless asked to start over.
    let (code, out, _) = btc(&[
        "train",
        tree.to_str().unwrap(),
        "--out",
        parts.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("done already; --fresh starts over"), "{out}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(feature = "torch")]
#[test]
fn a_second_run_into_one_folder_is_refused_naming_the_first() {
    let dir = std::env::temp_dir().join(format!("btc-cli-lock-{}", std::process::id()));
    let tree = short_training_tree(&dir, 640);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // This test's own process holds it.
    std::fs::write(
        out.join(".btc-train.lock"),
        format!("{}\n", std::process::id()),
    )
    .unwrap();
    let args = [
        "train",
        tree.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, _, err) = btc(&args);
    assert_eq!(code, 1);
    assert!(
        err.contains("in use by another `btc train`")
            && err.contains(&std::process::id().to_string()),
        "{err}"
    );
    // A lock whose process is gone is taken over.
    let gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    let _ = { gone }.wait();
    std::fs::write(out.join(".btc-train.lock"), format!("{pid}\n")).unwrap();
    let (code, _, err) = btc(&args);
    assert_eq!(code, 0, "{err}");
    assert!(!out.join(".btc-train.lock").exists(), "released at the end");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(feature = "torch")]
#[test]
fn a_run_in_which_no_episode_finishes_says_so_and_writes_no_policy() {
    let dir = std::env::temp_dir().join(format!("btc-cli-noep-{}", std::process::id()));
    let tree = short_training_tree(&dir, 128);
    let out = dir.join("out");
    let (code, stdout, err) = btc(&[
        "train",
        tree.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        err.contains("no episode finished in chase_cow/nr_ee"),
        "{err}"
    );
    assert!(!out.join("chase_cow.nr_ee.btp").exists());
    // Off a terminal, training says what it does as it goes: a plan line, a line per rollout.
    assert!(
        stdout.starts_with("training 1 run (128 environment steps in all) in 1 lane"),
        "{stdout}"
    );
    assert!(stdout.contains("chase_cow/nr_ee 64/128 steps"), "{stdout}");
    assert!(stdout.lines().all(|l| l.len() <= 80), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn hints_to_train_name_the_tree_and_the_policy_folder() {
    let dir = std::env::temp_dir().join(format!("btc-cli-hint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (code, _, err) = btc(&[
        "run",
        "trees/warehouse.bts",
        "--scenario",
        "2",
        "--config",
        "nr_ee",
        "--episodes",
        "1",
        "--policies",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    let want = format!(
        "btc train trees/warehouse.bts --config nr_ee --out {}",
        dir.display()
    );
    assert!(err.contains(&want), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn btcpp_export_is_reactive_shares_subtrees_and_describes_every_node() {
    let (code, xml, err) = btc(&["compile", "trees/minecraft.bts", "--emit", "btcpp"]);
    assert_eq!(code, 0, "{err}");
    assert!(xml.starts_with(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<root BTCPP_format=\"4\" main_tree_to_execute=\"MainTree\">\n"
    ));
    assert!(!xml.contains("<Sequence") && !xml.contains("<Fallback"));
    assert!(xml.contains("<ReactiveSequence>") && xml.contains("<ReactiveFallback>"));
    // gather_materials' expansion is needed under craft_sword and craft_crafting_table.
    assert_eq!(xml.matches("<SubTree ID=\"Shared1\"/>").count(), 2);
    assert_eq!(xml.matches("<BehaviorTree ID=\"Shared1\">").count(), 1);
    assert!(xml.contains(
        "<Condition ID=\"safe_from_fire\">\n      <MetadataFields>\n        <Metadata description=\"dist(fire) &gt; 1.5\"/>"
    ));
    assert!(xml.contains("<Action ID=\"chase_cow\">"));
    assert!(xml.contains(
        "<Metadata description=\"pre: can_see_cow; post: close_to_cow; skill: approach(cow); learned\"/>\n        <Metadata learned=\"true\"/>"
    ));
    assert_eq!(xml.matches("<Action ID=").count(), 10, "each action once");
}

#[test]
fn btcpp_export_refuses_names_bt_cpp_would_not_take() {
    let dir = std::env::temp_dir().join(format!("btc-btcpp-names-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, why) in [
        (
            "Sequence",
            "has the name of a node BehaviorTree.CPP has built in",
        ),
        ("MainTree", "has the name of a tree the export writes"),
        ("Shared2", "has the name of a tree the export writes"),
        (
            "Action",
            "has a name BehaviorTree.CPP's XML parser reads as its own tag",
        ),
        (
            "Condition",
            "has a name BehaviorTree.CPP's XML parser reads as its own tag",
        ),
        (
            "Control",
            "has a name BehaviorTree.CPP's XML parser reads as its own tag",
        ),
        (
            "Decorator",
            "has a name BehaviorTree.CPP's XML parser reads as its own tag",
        ),
        (
            "BehaviorTree",
            "has a name BehaviorTree.CPP's XML parser reads as its own tag",
        ),
        (
            "Root",
            "has a name BehaviorTree.CPP's XML parser reads as its own tag",
        ),
    ] {
        let f = dir.join(format!("{name}.bts"));
        std::fs::write(
            &f,
            format!("world minecraft\ncondition full = hunger < 5\naction {name} {{ post: full  run: eat() }}\ngoal full\n"),
        )
        .unwrap();
        let (code, out, err) = btc(&["compile", f.to_str().unwrap(), "--emit", "btcpp"]);
        assert_eq!(code, 1, "{name}: {out}");
        assert!(err.contains(&format!("action `{name}` {why}")), "{err}");
    }
    // A table without goals: no empty ReactiveSequence, an error.
    let f = dir.join("goalless.bts");
    std::fs::write(
        &f,
        "world minecraft\ncondition full = hunger < 5\naction eat_now { post: full  run: eat() }\n",
    )
    .unwrap();
    let (code, out, err) = btc(&["compile", f.to_str().unwrap(), "--emit", "btcpp"]);
    assert_eq!(code, 1, "{out}");
    assert!(err.contains("has no goals"), "{err}");
    // A chain 200 actions long nests 400 levels deep: an error saying why, and nothing written.
    let mut text = String::from("world minecraft\n");
    for i in 0..=200 {
        text.push_str(&format!("condition c{i} = hunger < {i}\n"));
    }
    for i in 0..200 {
        text.push_str(&format!(
            "action a{i} {{ pre: c{}  post: c{i}  run: eat() }}\n",
            i + 1
        ));
    }
    text.push_str("goal c0\n");
    let f = dir.join("deep.bts");
    std::fs::write(&f, text).unwrap();
    let (code, out, err) = btc(&["compile", f.to_str().unwrap(), "--emit", "btcpp"]);
    assert_eq!(code, 1);
    assert!(
        out.is_empty() && err.contains("deeper than 256 XML levels"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tree_json_lists_each_node_once_with_its_children_in_order() {
    let (code, out, _) = btc(&[
        "compile",
        "trees/minecraft.bts",
        "--emit",
        "tree",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let nodes = v["nodes"].as_array().unwrap();
    assert_eq!(v["root"], 0);
    for (i, n) in nodes.iter().enumerate() {
        assert_eq!(n["id"], i);
    }
    let gather: Vec<&serde_json::Value> = nodes
        .iter()
        .filter(|n| n["name"] == "gather_materials")
        .collect();
    assert_eq!(gather.len(), 1, "a shared node once");
    assert_eq!(gather[0]["kind"], "action");
    // Its Fallback (has_materials, Sequence(gather_materials)) is the child of two Sequences.
    let parents_of = |id: &serde_json::Value| {
        nodes
            .iter()
            .filter(|n| n["children"].as_array().is_some_and(|c| c.contains(id)))
            .count()
    };
    let shared = nodes
        .iter()
        .find(|n| {
            n["kind"] == "fallback"
                && n["children"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|c| nodes[c.as_u64().unwrap() as usize]["name"] == "has_materials")
        })
        .unwrap();
    assert_eq!(parents_of(&shared["id"]), 2);
    assert_eq!(nodes[0]["children"], serde_json::json!([1, 4, 7]));
    let learned: Vec<&str> = nodes
        .iter()
        .filter(|n| n["learned"] == true)
        .map(|n| n["name"].as_str().unwrap())
        .collect();
    assert_eq!(learned, ["defeat_hostile", "chase_cow"]);
}

#[test]
fn btlog_is_bt_cpps_file_logger_layout_and_the_same_bytes_every_run() {
    let dir = std::env::temp_dir().join(format!("btc-btlog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = |name: &str| {
        let path = dir.join(name);
        let (code, _, err) = btc(&[
            "run",
            "--scenario",
            "2",
            "--config",
            "nr_ee",
            "--episodes",
            "2",
            "--btlog",
            path.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        std::fs::read(path).unwrap()
    };
    let (a, b) = (log("a.btlog"), log("b.btlog"));
    assert_eq!(a, b, "deterministic");
    assert!(a.starts_with(b"BTCPP4-FileLogger2\x01"));
    let n = i32::from_le_bytes(a[19..23].try_into().unwrap()) as usize;
    let xml = std::str::from_utf8(&a[23..23 + n]).unwrap();
    assert!(xml.contains("<ReactiveSequence _uid=\"1\">"));
    assert!(
        !xml.contains("<SubTree"),
        "shared subtrees written out in place"
    );
    let uids = xml.matches(" _uid=\"").count();
    assert_eq!(&a[23 + n..31 + n], &0i64.to_le_bytes());
    let records = &a[31 + n..];
    assert!(!records.is_empty() && records.len() % 9 == 0);
    for r in records.chunks(9) {
        let uid = u16::from_le_bytes([r[6], r[7]]) as usize;
        assert!((1..=uids).contains(&uid) && r[8] <= 3, "{r:?}");
    }
    let (code, _, err) = btc(&[
        "run",
        "--scenario",
        "2",
        "--btlog",
        dir.join("x.log").to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("ends in `.btlog`"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn over_runs_needs_learned_configurations_of_two_runs_or_more() {
    let (code, _, err) = btc(&[
        "run",
        "--scenario",
        "2",
        "--over-runs",
        "--config",
        "scripted",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("the scripted configuration trains nothing"),
        "{err}"
    );
    let (code, _, err) = btc(&[
        "run",
        "--scenario",
        "2",
        "--over-runs",
        "--trace",
        "t.jsonl",
    ]);
    assert_eq!(code, 2, "clap refuses the pair: {err}");
    let dir = std::env::temp_dir().join(format!("btc-over-runs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tree = dir.join("one.bts");
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal not_hungry\nlearn {{\n  action chase_cow {{ scenario = 2 }}\n  config standard {{ m_acc = 0 }}\n}}\n",
            actions.display()
        ),
    )
    .unwrap();
    let (code, _, err) = btc(&[
        "run",
        tree.to_str().unwrap(),
        "--scenario",
        "2",
        "--over-runs",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("`standard` trains one run per action (`restarts = 1`)"),
        "{err}"
    );
    // `--restarts K` names the runs, whatever the learn block's: 2 to 100, only with --over-runs.
    for (k, want) in [
        ("1", "2 to 100 training runs"),
        ("101", "2 to 100 training runs"),
    ] {
        let (code, _, err) = btc(&["run", "--scenario", "2", "--over-runs", "--restarts", k]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains(want), "{err}");
    }
    let (code, _, err) = btc(&["run", "--scenario", "2", "--restarts", "2"]);
    assert_eq!(code, 2, "clap wants --over-runs: {err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn export_bundle_writes_what_its_manifest_lists() {
    use sha2::{Digest, Sha256};
    let dir = std::env::temp_dir().join(format!("btc-bundle-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (code, _, err) = btc(&[
        "export",
        "trees/minecraft.bts",
        "--bundle",
        dir.to_str().unwrap(),
        "--config",
        "nr_ee",
        "--vectors",
        "8",
    ]);
    assert_eq!(code, 0, "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["format"], "btc-bundle/1");
    assert_eq!(manifest["config"], "nr_ee");
    let mut listed = Vec::new();
    for f in manifest["files"].as_array().unwrap() {
        let path = f["path"].as_str().unwrap();
        let bytes = std::fs::read(dir.join(path)).unwrap();
        assert_eq!(bytes.len() as u64, f["bytes"].as_u64().unwrap(), "{path}");
        let sum: String = Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(sum, f["sha256"].as_str().unwrap(), "{path}");
        listed.push(path.to_string());
    }
    assert_eq!(
        listed,
        [
            "conditions.json",
            "models/chase_cow.nr_ee.onnx",
            "models/defeat_hostile.nr_ee.onnx",
            "observation.json",
            "tree.ports.xml",
            "tree.xml",
            "vectors/chase_cow.nr_ee.json",
            "vectors/conditions.json",
            "vectors/defeat_hostile.nr_ee.json",
        ]
    );
    // Each action's vectors come from its own training scenario, 8 of them.
    for (action, scenario) in [("chase_cow", 2), ("defeat_hostile", 1)] {
        let v: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("vectors/{action}.nr_ee.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(v["scenario"], scenario);
        let vectors = v["vectors"].as_array().unwrap();
        assert_eq!(vectors.len(), 8);
        assert_eq!(vectors[0]["observation"].as_array().unwrap().len(), 137);
        assert_eq!(vectors[0]["logits"].as_array().unwrap().len(), 6);
    }
    // The binding: in the model's metadata, and as ports in the second file.
    let xml = std::fs::read_to_string(dir.join("tree.xml")).unwrap();
    assert!(xml.contains(r#"<Metadata model="models/chase_cow.nr_ee.onnx"/>"#));
    assert!(xml.contains(r#"<Metadata observation="chase_cow_observation"/>"#));
    // The same bytes for the same seed.
    let again = dir.join("again");
    btc(&[
        "export",
        "trees/minecraft.bts",
        "--bundle",
        again.to_str().unwrap(),
        "--config",
        "nr_ee",
        "--vectors",
        "8",
    ]);
    for path in &listed {
        assert_eq!(
            std::fs::read(dir.join(path)).unwrap(),
            std::fs::read(again.join(path)).unwrap(),
            "{path}"
        );
    }
    // One configuration per bundle, and the bundle never lands on a file the command reads.
    let (code, _, err) = btc(&[
        "export",
        "trees/minecraft.bts",
        "--bundle",
        dir.to_str().unwrap(),
        "--config",
        "all",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("one configuration"), "{err}");
    // A tree of its own named as a bundle file, in the bundle's folder: refused, nothing written.
    let odd = dir.join("odd");
    std::fs::create_dir_all(&odd).unwrap();
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let tree = odd.join("manifest.json");
    let text = format!(
        "world minecraft\nuse \"{}\"\ngoal safe_from_fire\n",
        actions.display()
    );
    std::fs::write(&tree, &text).unwrap();
    let (code, _, err) = btc(&[
        "export",
        tree.to_str().unwrap(),
        "--bundle",
        odd.to_str().unwrap(),
        "--config",
        "scripted",
        "--scenario",
        "1",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("manifest.json"), "{err}");
    assert_eq!(std::fs::read_to_string(&tree).unwrap(), text);
    assert!(!odd.join("tree.xml").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
