//! Snapshot tests over `tests/data/{valid,invalid}/*.bts` and the minecraft tree's ACCs.

use btc::{compile_bytes, compile_file, emit, spec};
use std::path::Path;

/// The path relative to the package root, so snapshots do not depend on where the clone lives.
fn relative(path: &Path) -> &Path {
    path.strip_prefix(env!("CARGO_MANIFEST_DIR"))
        .unwrap_or(path)
}

#[test]
fn valid_files() {
    insta::glob!(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"),
        "valid/*.bts",
        |path| {
            let c = compile_file(relative(path)).unwrap();
            assert!(!c.has_errors(), "{}", c.render_diags(false));
            let (p, bt) = c.output.as_ref().unwrap();
            let specs = spec::specs(p, bt);
            let out = format!(
                "--- diagnostics\n{}--- tree\n{}--- acc\n{}\n--- spec\n{}\n--- dot\n{}",
                c.render_diags(false),
                emit::text_tree(bt, p),
                serde_json::to_string_pretty(&emit::acc_table(bt, p)).unwrap(),
                ron::ser::to_string_pretty(&specs, ron::ser::PrettyConfig::default()).unwrap(),
                emit::dot(bt, p, None),
            );
            insta::assert_snapshot!(out);
        }
    );
}

#[test]
fn invalid_files() {
    insta::glob!(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"),
        "invalid/*.bts",
        |path| {
            let c = compile_file(relative(path)).unwrap();
            assert!(c.has_errors(), "expected errors in {}", path.display());
            assert!(c.output.is_none());
            insta::assert_snapshot!(c.render_diags(false));
        }
    );
}

#[test]
fn minecraft_accs_are_the_papers_table_3() {
    let c = compile_file(Path::new("trees/minecraft.bts")).unwrap();
    assert!(c.diags.is_empty(), "{}", c.render_diags(false));
    let (p, bt) = c.output.unwrap();
    let table = emit::acc_table(&bt, &p);
    let acc = |name: &str| -> Vec<&str> {
        let e = table.actions.iter().find(|e| e.action == name).unwrap();
        e.acc.iter().map(String::as_str).collect()
    };
    assert_eq!(acc("defeat_hostile"), ["safe_from_fire"]);
    assert_eq!(
        acc("chase_cow"),
        ["safe_from_fire", "safe_from_hostiles", "has_sword"]
    );
    insta::assert_snapshot!(emit::acc_text(&table));
}

#[test]
fn minecraft_specs_cover_table_4() {
    let c = compile_file(Path::new("trees/minecraft.bts")).unwrap();
    let (p, bt) = c.output.unwrap();
    let s = spec::specs(&p, &bt);
    let rows: Vec<(String, String, f64, bool)> = s
        .specs
        .iter()
        .map(|r| {
            (
                r.action.clone(),
                r.config.clone(),
                r.reward.m_acc,
                r.termination.on_acc_violation,
            )
        })
        .collect();
    let want = |a: &str| {
        vec![
            (a.to_string(), "standard".to_string(), 0.0, false),
            (a.to_string(), "neg_reward".to_string(), -10.0, false),
            (a.to_string(), "end_episode".to_string(), 0.0, true),
            (a.to_string(), "nr_ee".to_string(), -1000.0, true),
        ]
    };
    assert_eq!(rows, [want("defeat_hostile"), want("chase_cow")].concat());
    assert!(s
        .specs
        .iter()
        .all(|r| r.reward.m_p == 1000.0 && r.reward.m_t == -0.1));
    assert_eq!(s.specs[0].scenario, Some(1));
    assert_eq!(s.specs[4].scenario, Some(2));
    assert_eq!(s.specs[4].termination.max_steps, 2500);
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for (open, close) in [("(", ")"), ("!(", ")")] {
        let src = format!(
            "world minecraft\ncondition deep = {}hunger < 1{}\ngoal deep\n",
            open.repeat(10_000),
            close.repeat(10_000)
        );
        let c = compile_bytes(Path::new("deep.bts"), "deep.bts".into(), src.into_bytes());
        let codes: Vec<&str> = c.diags.iter().map(|d| d.code).collect();
        assert_eq!(codes, ["E0004"]);
    }
    // Long flat chains are fine: `&&` and `||` are n-ary, and `!` runs are a list.
    let chain = vec!["hunger < 1"; 10_000].join(" && ");
    let nots = "!".repeat(10_000);
    let src = format!("world minecraft\ncondition wide = {chain}\ncondition neg = {nots}attacked\ngoal wide, neg\n");
    let c = compile_bytes(Path::new("wide.bts"), "wide.bts".into(), src.into_bytes());
    assert!(!c.has_errors(), "{}", c.render_diags(false));
}

#[test]
fn every_error_is_reported_sorted_by_position() {
    let c = compile_file(Path::new("tests/data/invalid/unknown_names.bts")).unwrap();
    let spans: Vec<_> = c.diags.iter().map(|d| d.primary.span).collect();
    let mut sorted = spans.clone();
    sorted.sort();
    assert_eq!(spans, sorted);
    assert_eq!(c.diags.len(), 6);
}

/// Layered action tables where every action shares preconditions with its neighbours: fully
/// unfolded, the tree would grow exponentially with depth; shared, it stays linear.
#[test]
fn shared_preconditions_do_not_blow_up() {
    let src = btc::bench_table(2_000, 4);
    let c = compile_bytes(Path::new("gen.bts"), "gen.bts".into(), src.into_bytes());
    assert!(!c.has_errors(), "{}", c.render_diags(false));
    let (p, bt) = c.output.unwrap();
    // Every node is a condition check (<= one per condition), an action, or one of at most two
    // composites per action: linear in the table.
    assert!(bt.graph.node_count() <= p.conditions.len() + 3 * p.actions.len() + 1);
    let occ = btc::acc::occurrences(&bt, &p);
    assert_eq!(occ.len(), p.actions.len());
}
