//! Trees written by hand: the ACC rule of docs/semantics.md per node kind, the tick of the nodes
//! that remember, the ticker's running path against the ACC table, and the commands on a mixed
//! tree (the BT.CPP conformance is scripts/test-btcpp.sh).

use btc::gen::{random_mixed_tree, scripted_answer};
use btc::ir::{ActionId, Node, Program};
use btc::tick::{FlatTree, Status, Ticker};
use std::path::{Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("btc-trees-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `body` as `tree main` over the minecraft table, compiled.
fn compile_main(dir: &Path, body: &str) -> (Program, btc::chain::Bt) {
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let path = dir.join("main.bts");
    std::fs::write(
        &path,
        format!(
            "world minecraft\nuse \"{}\"\ntree main {{ {body} }}\n",
            actions.display()
        ),
    )
    .unwrap();
    let c = btc::compile_file(&path).unwrap();
    let rendered = c.render_diags(btc::diag::Paint::Plain);
    c.output
        .unwrap_or_else(|| panic!("`{body}` does not compile:\n{rendered}"))
}

/// The ACCs of each occurrence of `action`, by name.
fn accs_of(p: &Program, bt: &btc::chain::Bt, action: &str) -> Vec<Vec<String>> {
    btc::emit::acc_table(bt, p)
        .unwrap()
        .actions
        .into_iter()
        .filter(|e| e.action == action)
        .map(|e| e.acc)
        .collect()
}

#[test]
fn each_node_kind_constrains_the_actions_as_docs_semantics_says() {
    let dir = temp("acc");
    // `eat` needs has_food and achieves not_hungry: its own precondition is never an ACC.
    let cases: &[(&str, &[&str])] = &[
        ("sequence { has_sword  eat }", &["has_sword"]),
        ("memory_sequence { has_sword  eat }", &[]),
        ("fallback { has_sword  eat }", &[]),
        ("memory_fallback { has_sword  eat }", &[]),
        ("parallel(success = 2) { has_sword  eat }", &[]),
        (
            "sequence { has_sword  memory_sequence { can_see_cow  eat } }",
            &["has_sword"],
        ),
        ("sequence { has_sword  retry(2) { eat } }", &["has_sword"]),
        ("sequence { has_sword  inverter { eat } }", &["has_sword"]),
        (
            "sequence { has_sword  parallel(success = 1) { can_see_cow  eat } }",
            &["has_sword"],
        ),
        (
            "sequence { memory_sequence { has_sword  can_see_cow }  eat }",
            &["has_sword", "can_see_cow"],
        ),
        (
            "sequence { parallel(success = 2) { has_sword  can_see_cow }  eat }",
            &["has_sword", "can_see_cow"],
        ),
        (
            "sequence { parallel(success = 1) { has_sword  can_see_cow }  eat }",
            &[],
        ),
        ("sequence { fallback { has_sword  can_see_cow }  eat }", &[]),
        ("sequence { retry(2) { has_sword }  eat }", &["has_sword"]),
        ("sequence { repeat(2) { has_sword }  eat }", &["has_sword"]),
        ("sequence { timeout(5) { has_sword }  eat }", &["has_sword"]),
        ("sequence { inverter { has_sword }  eat }", &[]),
        ("sequence { force_success { has_sword }  eat }", &[]),
        ("sequence { force_failure { has_sword }  eat }", &[]),
        // An action to the left stands for its postconditions; a PPA for its condition.
        ("sequence { chase_cow  eat }", &["close_to_cow"]),
        ("sequence { achieve(has_sword)  eat }", &["has_sword"]),
        ("sequence { achieve(has_food)  eat }", &[]),
    ];
    for (body, want) in cases {
        let (p, bt) = compile_main(&dir, body);
        let got = accs_of(&p, &bt, "eat");
        let want: Vec<String> = want.iter().map(|s| s.to_string()).collect();
        assert_eq!(got, vec![want], "{body}");
        // The learned spec's union is read off the graph by the same rule.
        let eat = p.action_by_name("eat").unwrap();
        let union: Vec<String> = btc::acc::acc_of(&bt, &p, eat)
            .into_iter()
            .map(|c| p.cond(c).name.clone())
            .collect();
        assert_eq!(union, got[0], "{body}: the union over one occurrence");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Ticks `tree` once with conditions from `cond` and actions from `act` (by name), returning the
/// root's status and the leaves ticked, in order, with their statuses.
fn tick(
    ticker: &mut Ticker,
    p: &Program,
    tree: &FlatTree,
    cond: impl Fn(&str) -> bool,
    act: impl Fn(&str) -> Status,
) -> (Status, Vec<String>) {
    let mut seen = Vec::new();
    let root = ticker.tick_with(
        tree,
        |c| cond(&p.cond(c).name),
        |a| act(&p.action(a).name),
        |n, st| match tree.kind_at(n) {
            Node::Condition(c) => seen.push(format!("{}:{st:?}", p.cond(c).name)),
            Node::Action(a) => seen.push(format!("{}:{st:?}", p.action(a).name)),
            _ => {}
        },
    );
    (root, seen)
}

#[test]
fn a_memory_sequence_resumes_where_it_was_running_and_forgets_when_halted() {
    let dir = temp("memory");
    let (p, bt) = compile_main(
        &dir,
        "sequence { has_sword  memory_sequence { can_see_cow  chase_cow  eat } }",
    );
    let tree = FlatTree::new(&bt, &p);
    let mut t = Ticker::new();
    let yes = |_: &str| true;
    let running = |_: &str| Status::Running;
    let (root, seen) = tick(&mut t, &p, &tree, yes, running);
    assert_eq!(root, Status::Running);
    assert_eq!(
        seen,
        [
            "has_sword:Success",
            "can_see_cow:Success",
            "chase_cow:Running"
        ]
    );
    // Resumed at chase_cow: can_see_cow is not asked again.
    let (_, seen) = tick(&mut t, &p, &tree, yes, running);
    assert_eq!(seen, ["has_sword:Success", "chase_cow:Running"]);
    // has_sword fails: the reactive sequence halts the memory sequence ...
    let (root, _) = tick(&mut t, &p, &tree, |c| c != "has_sword", running);
    assert_eq!(root, Status::Failure);
    // ... which starts over.
    let (_, seen) = tick(&mut t, &p, &tree, yes, running);
    assert_eq!(
        seen,
        [
            "has_sword:Success",
            "can_see_cow:Success",
            "chase_cow:Running"
        ]
    );
    // A new episode forgets too.
    t.forget();
    let (_, seen) = tick(&mut t, &p, &tree, yes, running);
    assert_eq!(
        seen,
        [
            "has_sword:Success",
            "can_see_cow:Success",
            "chase_cow:Running"
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn retry_yields_between_attempts_and_timeout_fails_after_its_ticks() {
    let dir = temp("decorators");
    let (p, bt) = compile_main(&dir, "retry(3) { has_sword }");
    let tree = FlatTree::new(&bt, &p);
    let mut t = Ticker::new();
    let no = |_: &str| false;
    let statuses: Vec<Status> = (0..4)
        .map(|_| tick(&mut t, &p, &tree, no, |_| Status::Failure).0)
        .collect();
    // BT.CPP: a failed attempt of a child that was not running waits for the next tick.
    assert_eq!(
        statuses,
        [
            Status::Running,
            Status::Running,
            Status::Failure,
            Status::Running
        ]
    );

    let (p, bt) = compile_main(&dir, "timeout(3) { chase_cow }");
    let tree = FlatTree::new(&bt, &p);
    let mut t = Ticker::new();
    let got: Vec<(Status, usize)> = (0..5)
        .map(|_| {
            let (root, seen) = tick(&mut t, &p, &tree, no, |_| Status::Running);
            (root, seen.len())
        })
        .collect();
    // Three ticks of the child, then Failure without it; then a fresh activation.
    assert_eq!(
        got,
        [
            (Status::Running, 1),
            (Status::Running, 1),
            (Status::Running, 1),
            (Status::Failure, 0),
            (Status::Running, 1)
        ]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_parallel_that_completes_halts_its_running_child() {
    let dir = temp("parallel");
    let (p, bt) = compile_main(
        &dir,
        "parallel(success = 1) { memory_sequence { can_see_cow  chase_cow }  retry(5) { has_sword } }",
    );
    let tree = FlatTree::new(&bt, &p);
    let mut t = Ticker::new();
    // chase_cow runs; has_sword fails and the retry waits for the next tick: Running.
    let (root, seen) = tick(
        &mut t,
        &p,
        &tree,
        |c| c == "can_see_cow",
        |_| Status::Running,
    );
    assert_eq!(root, Status::Running);
    assert_eq!(
        seen,
        [
            "can_see_cow:Success",
            "chase_cow:Running",
            "has_sword:Failure"
        ]
    );
    // Resumed at chase_cow (Running), then has_sword succeeds: Success, chase_cow halted ...
    let (root, seen) = tick(&mut t, &p, &tree, |_| true, |_| Status::Running);
    assert_eq!(root, Status::Success);
    assert_eq!(seen, ["chase_cow:Running", "has_sword:Success"]);
    // ... so the memory sequence starts again at can_see_cow.
    let (_, seen) = tick(&mut t, &p, &tree, |_| true, |_| Status::Running);
    assert_eq!(seen[0], "can_see_cow:Success");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// On random hand-written trees, whenever a tick runs an action, the conditions the ticker reads
/// off its path (less its preconditions), which `btc run` counts violations against, are the ACCs
/// of one of that action's occurrences in `--emit acc`.
#[test]
fn the_running_path_has_the_accs_of_an_occurrence_on_random_trees() {
    let dir = temp("paths");
    let mut ran = 0;
    for seed in 0..40u64 {
        let path = dir.join(format!("mixed_{seed}.bts"));
        std::fs::write(&path, random_mixed_tree(seed)).unwrap();
        let c = btc::compile_file(&path).unwrap();
        let rendered = c.render_diags(btc::diag::Paint::Plain);
        let (p, bt) = c.output.unwrap_or_else(|| panic!("{rendered}"));
        let table = btc::emit::acc_table(&bt, &p).unwrap();
        let tree = FlatTree::new(&bt, &p);
        let mut t = Ticker::new();
        for tick in 0..30 {
            let mut running: Option<ActionId> = None;
            t.tick_with(
                &tree,
                |c| scripted_answer(seed, &p.cond(c).name, tick, 0).is_multiple_of(2),
                |a| {
                    let st = match scripted_answer(seed, &p.action(a).name, tick, 0) % 3 {
                        0 => Status::Running,
                        1 => Status::Success,
                        _ => Status::Failure,
                    };
                    if st == Status::Running {
                        running = Some(a);
                    }
                    st
                },
                |_, _| {},
            );
            let Some(a) = running else { continue };
            ran += 1;
            let pre: Vec<_> = p.action(a).pre.iter().map(|(c, _)| *c).collect();
            let mut acc: Vec<String> = Vec::new();
            for c in t.path_acc() {
                let name = p.cond(*c).name.clone();
                if !pre.contains(c) && !acc.contains(&name) {
                    acc.push(name);
                }
            }
            let name = &p.action(a).name;
            assert!(
                table
                    .actions
                    .iter()
                    .any(|e| &e.action == name && e.acc == acc),
                "seed {seed} tick {tick}: `{name}` ran with path ACCs {acc:?}, which no occurrence has"
            );
        }
    }
    assert!(ran > 100, "only {ran} ticks ran an action");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn btc(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_patrol_tree_compiles_runs_exports_and_replays() {
    let out = btc(&["compile", "trees/patrol.bts", "--emit", "btcpp"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let xml = String::from_utf8(out.stdout).unwrap();
    for tag in [
        "<Sequence>",
        "<RetryUntilSuccessful num_attempts=\"3\">",
        "<Timeout msec=\"40000\">",
        "<ReactiveFallback>",
    ] {
        assert!(xml.contains(tag), "{tag} missing from\n{xml}");
    }
    let out = btc(&[
        "run",
        "trees/patrol.bts",
        "--scenario",
        "2",
        "--config",
        "scripted",
        "--episodes",
        "20",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        rows["rows"][0]["success_pct"],
        serde_json::json!(100.0),
        "{rows}"
    );
    let dir = temp("replays");
    let log = dir.join("x.btlog");
    let html = dir.join("x.html");
    let bundle = dir.join("bundle");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "trees/patrol.bts",
            "--scenario",
            "2",
            "--config",
            "scripted",
            "--episodes",
            "1",
        ];
        args.extend_from_slice(extra);
        btc(&args)
    };
    // Replays and the analysis retrace the memory nodes by ticking the tree again.
    let o = run(&[
        "--btlog",
        log.to_str().unwrap(),
        "--html",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&log)
        .unwrap()
        .starts_with(b"BTCPP4-FileLogger2"));
    assert!(std::fs::read_to_string(&html)
        .unwrap()
        .contains("memory_sequence"));
    let o = btc(&[
        "analyze",
        "trees/patrol.bts",
        "--scenario",
        "2",
        "--episodes",
        "20",
    ]);
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && report.contains("chase_cow"),
        "{report}"
    );
    // A bundle: its action nodes check their postconditions as btc's tick does (the manifest
    // lists them; python/tests/test_deploy.py runs such a bundle in BT.CPP).
    let o = btc(&[
        "export",
        "trees/patrol.bts",
        "--bundle",
        bundle.to_str().unwrap(),
        "--config",
        "scripted",
        "--scenario",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(bundle.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(
        manifest["postconditions"]["search_for_cow"],
        serde_json::json!(["can_see_cow"])
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The done-when of hand-written trees: the patrol's learned leaf, inside `forage`, trains (a
/// few rollouts) and runs from its policy.
#[cfg(feature = "torch")]
#[test]
fn the_learned_leaf_inside_the_hand_written_part_trains_and_runs() {
    let dir = temp("train");
    let tree = dir.join("trees/patrol.bts");
    std::fs::create_dir_all(tree.parent().unwrap()).unwrap();
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    let text = std::fs::read_to_string("trees/patrol.bts")
        .unwrap()
        .replace(
            "\"../actions/minecraft.bts\"",
            &format!("\"{}\"", actions.display()),
        )
        .replace("max_steps = 2500", "max_steps = 100")
        .replace(
            "timesteps = 500000",
            "timesteps = 640\n    ppo { n_steps = 64  batch_size = 32  n_epochs = 2 }",
        );
    std::fs::write(&tree, text).unwrap();
    let scenarios = std::fs::canonicalize("scenarios").unwrap();
    std::os::unix::fs::symlink(scenarios, dir.join("scenarios")).unwrap();
    let out = dir.join("policies");
    let trained = std::process::Command::new(env!("CARGO_BIN_EXE_btc"))
        .args([
            "train",
            tree.to_str().unwrap(),
            "--config",
            "nr_ee",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        trained.status.success(),
        "{}",
        String::from_utf8_lossy(&trained.stderr)
    );
    assert!(out.join("chase_cow.nr_ee.btp").exists());
    let run = btc(&[
        "run",
        tree.to_str().unwrap(),
        "--scenario",
        "2",
        "--config",
        "nr_ee",
        "--episodes",
        "5",
        "--policies",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(rows["rows"][0]["config"], "nr_ee", "{rows}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every sample of tests/data/btcpp (written for btc, one per group of node kinds) imports,
/// exports and imports again into the same tree; `use "sample.xml"` compiles to it as well.
#[test]
fn btcpp_samples_round_trip_through_import_and_export() {
    let dir = temp("import");
    let table = Path::new("actions/minecraft.bts");
    let mut samples: Vec<PathBuf> = std::fs::read_dir("tests/data/btcpp")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    samples.sort();
    assert!(samples.len() >= 2);
    let import = |xml: &Path, out: &Path| -> String {
        let o = btc(&[
            "import",
            xml.to_str().unwrap(),
            "--table",
            table.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out).unwrap()
    };
    let export = |bts: &Path, out: &Path| -> String {
        let o = btc(&[
            "compile",
            bts.to_str().unwrap(),
            "--emit",
            "btcpp",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out).unwrap()
    };
    let text_tree = |bts: &Path| -> String {
        let o = btc(&["compile", bts.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let body = |s: &str| s.lines().skip(1).collect::<Vec<_>>().join("\n");
    for xml in &samples {
        let stem = xml.file_stem().unwrap().to_string_lossy().into_owned();
        let a = dir.join(format!("{stem}.bts"));
        let first = import(xml, &a);
        let b = dir.join(format!("{stem}.xml"));
        let exported = export(&a, &b);
        let c = dir.join(format!("{stem}.again.bts"));
        let second = import(&b, &c);
        assert_eq!(
            text_tree(&a),
            text_tree(&c),
            "{stem}: another tree after a round trip"
        );
        let d = dir.join(format!("{stem}.again.xml"));
        assert_eq!(
            exported,
            export(&c, &d),
            "{stem}: the export is not a fixed point"
        );
        // From the second import on, the text itself is a fixed point too (the first names a
        // subtree as its author did, the export as btc numbers shared subtrees).
        let e = dir.join(format!("{stem}.third.bts"));
        assert_eq!(body(&second), body(&import(&d, &e)), "{stem}");
        assert!(first.contains("tree main {"), "{stem}");
        let by_use = dir.join(format!("{stem}.use.bts"));
        std::fs::write(
            &by_use,
            format!(
                "world minecraft\nuse \"{}\"\nuse \"{}\"\n",
                std::fs::canonicalize(table).unwrap().display(),
                std::fs::canonicalize(xml).unwrap().display()
            ),
        )
        .unwrap();
        assert_eq!(
            text_tree(&by_use),
            text_tree(&a),
            "{stem}: `use` reads another tree"
        );
    }
    // An import never writes over what it reads.
    let o = btc(&[
        "import",
        samples[0].to_str().unwrap(),
        "--table",
        table.to_str().unwrap(),
        "-o",
        table.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Hostile shapes are errors, never a crash: XML nested 100,000 deep, calls that nest 20,000
/// trees deep (compiled; the BT.CPP export refuses the depth), and calls that would build 2^30
/// nodes.
#[test]
fn deep_and_wide_hand_written_trees_are_errors_or_trees_never_crashes() {
    let dir = temp("hostile");
    let d = 100_000;
    std::fs::write(
        dir.join("deep.xml"),
        format!(
            "<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\">{}<fed/>{}</BehaviorTree></root>",
            "<Inverter>".repeat(d),
            "</Inverter>".repeat(d)
        ),
    )
    .unwrap();
    let deep = dir.join("deep.bts");
    std::fs::write(
        &deep,
        "world minecraft\ncondition fed = hunger < 10\nuse \"deep.xml\"\n",
    )
    .unwrap();
    let o = btc(&["check", deep.to_str().unwrap(), "--color", "never"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && err.contains("[E0097]") && err.contains("250 levels"),
        "{err}"
    );

    let n = 20_000;
    let mut calls =
        String::from("world minecraft\ncondition fed = hunger < 10\ntree main { t0 }\n");
    for i in 0..n - 1 {
        calls += &format!("tree t{i} {{ inverter {{ t{} }} }}\n", i + 1);
    }
    calls += &format!("tree t{} {{ fed }}\n", n - 1);
    let chain = dir.join("calls.bts");
    std::fs::write(&chain, calls).unwrap();
    let o = btc(&["compile", chain.to_str().unwrap(), "--emit", "acc"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = btc(&["compile", chain.to_str().unwrap(), "--emit", "btcpp"]);
    assert!(o.status.code() == Some(1) && String::from_utf8_lossy(&o.stderr).contains("256"));

    let mut wide = String::from(
        "world minecraft\ncondition fed = hunger < 10\naction eat { post: fed  run: eat() }\ntree main { u0 }\n",
    );
    for i in 0..30 {
        wide += &format!(
            "tree u{i} {{ memory_sequence {{ u{}  u{} }} }}\n",
            i + 1,
            i + 1
        );
    }
    wide += "tree u30 { eat }\n";
    let fan = dir.join("fan.bts");
    std::fs::write(&fan, wide).unwrap();
    let o = btc(&["check", fan.to_str().unwrap(), "--color", "never"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(1) && err.contains("[E0086]"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
