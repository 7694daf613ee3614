//! Snapshot tests over `tests/data/{valid,invalid}/*.bts` and the minecraft tree's ACCs.

use btc::{compile_bytes, compile_file, emit, spec};
use std::collections::HashSet;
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
            assert!(
                !c.has_errors(),
                "{}",
                c.render_diags(btc::diag::Paint::Plain)
            );
            let (p, bt) = c.output.as_ref().unwrap();
            let specs = spec::specs(p, bt);
            let out = format!(
                "--- diagnostics\n{}--- tree\n{}--- acc\n{}\n--- spec\n{}\n--- dot\n{}",
                c.render_diags(btc::diag::Paint::Plain),
                emit::text_tree(bt, p),
                serde_json::to_string_pretty(&emit::acc_table(bt, p).unwrap()).unwrap(),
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
            insta::assert_snapshot!(c.render_diags(btc::diag::Paint::Plain));
        }
    );
}

#[test]
fn minecraft_accs_are_the_papers_table_3() {
    let c = compile_file(Path::new("trees/minecraft.bts")).unwrap();
    assert!(
        c.diags.is_empty(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
    let (p, bt) = c.output.unwrap();
    let table = emit::acc_table(&bt, &p).unwrap();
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
    assert_eq!(
        s.specs[0].scenario,
        Some(btc::spec::Scenarios::One(
            btc::ir::TrainingScenario::Numbered(1)
        ))
    );
    assert_eq!(
        s.specs[4].scenario,
        Some(btc::spec::Scenarios::One(
            btc::ir::TrainingScenario::Numbered(2)
        ))
    );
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
    assert!(
        !c.has_errors(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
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
    assert!(
        !c.has_errors(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
    let (p, bt) = c.output.unwrap();
    // Every node is a condition check (<= one per condition), an action, or one of at most two
    // composites per action: linear in the table.
    assert!(bt.graph.node_count() <= p.conditions.len() + 3 * p.actions.len() + 1);
    // Every action's ACCs come from the graph without unfolding it; listing every occurrence of
    // the exponential unfolding is refused, with the bound.
    for a in 0..p.actions.len() as u32 {
        btc::acc::acc_of(&bt, &p, btc::ir::ActionId(a));
    }
    let e = btc::acc::occurrences(&bt, &p).unwrap_err();
    assert!(e.contains("10000000"), "{e}");
}

/// `x_i` achieved by two actions that both need `x_{i+1}`, and the last needing `x_0`: Algorithm 1
/// cuts the cycle at `x_0` whichever way it came, so the expansion of each `x_i` is the same under
/// both of its parents. Built once per (condition, cycle conditions above it), the graph stays
/// linear in k (it was 3 * 2^k - 2 action occurrences: 214 MB of `--emit acc` at k = 20).
#[test]
fn cyclic_chains_stay_polynomial_and_long_chains_cost_no_stack() {
    let cyclic = |k: usize| {
        let mut s = String::from("world minecraft\n");
        for i in 0..=k {
            s += &format!("condition x{i} = count(materials) > {i}\n");
        }
        for i in 0..k {
            for name in ["a", "b"] {
                s += &format!(
                    "action {name}{i} {{ pre: x{} post: x{i} run: gather(tree) }}\n",
                    i + 1
                );
            }
        }
        s += &format!("action c{k} {{ pre: x0 post: x{k} run: gather(tree) }}\ngoal x0\n");
        s
    };
    for k in [5, 20, 60] {
        let c = compile_bytes(Path::new("c.bts"), "c.bts".into(), cyclic(k).into_bytes());
        assert!(
            !c.has_errors(),
            "{}",
            c.render_diags(btc::diag::Paint::Plain)
        );
        let (p, bt) = c.output.unwrap();
        let actions = bt
            .graph
            .node_weights()
            .filter(|n| matches!(n, btc::chain::Node::Action(_)))
            .count();
        assert_eq!(actions, 2 * k + 1, "k = {k}: one node per action");
        assert!(
            c.diags.iter().any(|d| d.code == "W0071"),
            "the cycle is reported"
        );
        if k == 5 {
            // The unfolding is Algorithm 1's tree: 3 * 2^k - 2 occurrences, listed one by one.
            assert_eq!(btc::acc::occurrences(&bt, &p).unwrap().len(), 3 * 32 - 2);
        }
    }
    // A chain 15,000 actions long: chaining runs on an explicit stack (it overflowed the call stack).
    let n = 15_000;
    let mut s = String::from("world minecraft\n");
    for i in 0..=n {
        s += &format!("condition y{i} = count(materials) > {i}\n");
    }
    for i in 0..n {
        s += &format!(
            "action a{i} {{ pre: y{} post: y{i} run: gather(tree) }}\n",
            i + 1
        );
    }
    s += "goal y0\n";
    let c = compile_bytes(Path::new("l.bts"), "l.bts".into(), s.into_bytes());
    assert!(
        !c.has_errors(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
    let (p, bt) = c.output.unwrap();
    assert_eq!(btc::acc::occurrences(&bt, &p).unwrap().len(), n);
    // The text tree writes deep levels' depth as a number: its size stays linear.
    assert!(btc::emit::text_tree(&bt, &p).len() < 400 * n);
}

/// Past the first cycles listed, W0071 counts every cut of the unfolded tree, reused expansions'
/// included: a ring where each action needs the next two conditions cuts 177 times, on 123
/// distinct cycles (both counted here by unfolding it as Algorithm 1 does).
#[test]
fn cycles_past_the_listed_ones_are_counted() {
    let n = 10;
    // The goal first: the count is placed at it, and so is among the warnings shown.
    let mut s = String::from("world minecraft\ngoal c0\n");
    for i in 0..n {
        s += &format!("condition c{i} = hunger > {i}\n");
    }
    for i in 0..n {
        s += &format!(
            "action a{i} {{ pre: c{}, c{}  post: c{i}  run: explore() }}\n",
            (i + 1) % n,
            (i + 2) % n
        );
    }
    fn unfold(
        n: usize,
        c: usize,
        path: &mut Vec<usize>,
        cuts: &mut u64,
        cycles: &mut HashSet<Vec<usize>>,
    ) {
        if let Some(from) = path.iter().position(|&x| x == c) {
            *cuts += 1;
            let mut cycle = path[from..].to_vec();
            let least = (0..cycle.len()).min_by_key(|&i| cycle[i]).unwrap();
            cycle.rotate_left(least);
            cycles.insert(cycle);
            return;
        }
        path.push(c);
        unfold(n, (c + 1) % n, path, cuts, cycles);
        unfold(n, (c + 2) % n, path, cuts, cycles);
        path.pop();
    }
    let (mut cuts, mut cycles) = (0, HashSet::new());
    unfold(n, 0, &mut Vec::new(), &mut cuts, &mut cycles);
    assert!(cycles.len() > btc::chain::MAX_CYCLE_REPORTS);
    let c = compile_bytes(Path::new("r.bts"), "r.bts".into(), s.into_bytes());
    let w0071: Vec<&str> = c
        .diags
        .iter()
        .filter(|d| d.code == "W0071")
        .map(|d| d.message.as_str())
        .collect();
    // 100 cycles and the count, of which the first 100 warnings by place are kept to be shown.
    assert_eq!(
        w0071.len() + c.unkept.warnings,
        btc::chain::MAX_CYCLE_REPORTS + 1
    );
    assert_eq!(w0071.len(), btc::diag::MAX_SHOWN);
    let summary = format!("chaining cut cycles {cuts} times in all; only the 100 above are listed");
    assert!(w0071.contains(&summary.as_str()));
}

/// Diagnostics past those shown are counted, not kept (nor built); a declaration too large for
/// the parser's step budget is one error at its keyword, not millions of tokens and diagnostics.
#[test]
fn diagnostics_past_the_shown_ones_are_counted_and_huge_declarations_refused() {
    let goals = |n: usize| {
        let names: Vec<String> = (0..n).map(|i| format!("g{i}")).collect();
        format!(
            "world minecraft\ncondition c = hunger > 1\ngoal {}\n",
            names.join(",")
        )
    };
    let c = compile_bytes(
        Path::new("g.bts"),
        "g.bts".into(),
        goals(300_000).into_bytes(),
    );
    assert_eq!(c.errors(), 300_000);
    assert_eq!(c.diags.len(), btc::diag::MAX_SHOWN);
    assert_eq!(c.unkept.errors, 300_000 - btc::diag::MAX_SHOWN);
    // The kept ones are the first by place.
    assert_eq!(c.diags[0].message, "unknown condition `g0`");
    assert_eq!(c.diags[99].message, "unknown condition `g99`");
    assert!(c
        .render_diags(btc::diag::Paint::Plain)
        .ends_with("note: 299900 more diagnostics not shown (299900 of them errors): fix the ones above first\n"));
    let c = compile_bytes(
        Path::new("g.bts"),
        "g.bts".into(),
        goals(1_000_000).into_bytes(),
    );
    assert_eq!(c.errors(), 1);
    let text = c.render_diags(btc::diag::Paint::Plain);
    assert!(
        text.contains("[E0006]") && text.contains("g.bts:3:1"),
        "{}",
        &text[..text.len().min(3000)]
    );
}

/// A ring of 100,000 actions (each needs the next one's postcondition) chains into one path of
/// 400,001 nodes, under the stated node bound: it compiles, with its one cycle reported. Its
/// expansions' keys cost the same however long the path above them.
#[test]
fn a_ring_of_100_000_actions_compiles() {
    let n = 100_000;
    let mut s = String::from("world minecraft\n");
    for i in 0..n {
        s += &format!("condition c{i} = hunger > {i}\n");
    }
    s += "goal c0\n";
    for i in 0..n {
        s += &format!(
            "action a{i} {{ pre: c{}  post: c{i}  run: explore() }}\n",
            (i + 1) % n
        );
    }
    let c = compile_bytes(Path::new("ring.bts"), "ring.bts".into(), s.into_bytes());
    assert!(
        !c.has_errors(),
        "{}",
        &c.render_diags(btc::diag::Paint::Plain)[..2000]
    );
    let cycles = c.diags.iter().filter(|d| d.code == "W0071").count();
    assert_eq!(cycles, 1);
    let (p, bt) = c.output.unwrap();
    assert_eq!(btc::acc::occurrences(&bt, &p).unwrap().len(), n);
}

/// A densely cyclic table, whose Algorithm-1 tree really is exponential, is refused with E0086
/// within the stated bound rather than run out of memory.
#[test]
fn a_densely_cyclic_table_is_refused_with_e0086() {
    // bench_table's layers, and the bottom layer needing the top one's conditions: one big cycle.
    let mut src = btc::bench_table(400, 3);
    let width = 20;
    for col in 0..width {
        let top = 380 + col;
        src = src.replacen(
            &format!("action a{col} {{ post: c{col}  run: gather(tree)"),
            &format!("action a{col} {{ post: c{col}  run: gather(tree)  pre: c{top}"),
            1,
        );
    }
    let c = compile_bytes(Path::new("d.bts"), "d.bts".into(), src.into_bytes());
    assert!(c.has_errors());
    assert!(c.output.is_none());
    let text = c.render_diags(btc::diag::Paint::Plain);
    assert!(
        text.contains("[E0086]") && text.contains("500000 nodes"),
        "{}",
        &text[..2000.min(text.len())]
    );
}

/// Algorithm 1 written down directly: recursive, every condition's expansion built afresh on each
/// path, a condition already being expanded above left a check.
#[derive(Debug, PartialEq)]
enum Plain {
    Seq(Vec<Plain>),
    Fallback(Vec<Plain>),
    Cond(u32),
    Act(u32),
}

struct Table {
    conditions: u32,
    /// (pre, post) per action.
    actions: Vec<(Vec<u32>, Vec<u32>)>,
    goals: Vec<u32>,
}

impl Table {
    fn source(&self) -> String {
        let mut s = String::from("world minecraft\n");
        for i in 0..self.conditions {
            s += &format!("condition c{i} = count(materials) > {i}\n");
        }
        let names = |cs: &[u32]| {
            cs.iter()
                .map(|c| format!("c{c}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (i, (pre, post)) in self.actions.iter().enumerate() {
            let pre = if pre.is_empty() {
                String::new()
            } else {
                format!("pre: {}  ", names(pre))
            };
            s += &format!(
                "action a{i} {{ {pre}post: {}  run: gather(tree) }}\n",
                names(post)
            );
        }
        s + &format!("goal {}\n", names(&self.goals))
    }

    fn expand(&self, c: u32, path: &mut Vec<u32>) -> Plain {
        let achievers: Vec<usize> = (0..self.actions.len())
            .filter(|&a| self.actions[a].1.contains(&c))
            .collect();
        if achievers.is_empty() || path.contains(&c) {
            return Plain::Cond(c);
        }
        let mut options = vec![Plain::Cond(c)];
        for a in achievers {
            let pre = &self.actions[a].0;
            if pre.is_empty() {
                options.push(Plain::Act(a as u32));
            } else {
                path.push(c);
                let mut seq: Vec<Plain> = pre.iter().map(|&q| self.expand(q, path)).collect();
                path.pop();
                seq.push(Plain::Act(a as u32));
                options.push(Plain::Seq(seq));
            }
        }
        Plain::Fallback(options)
    }

    /// The cycles Algorithm 1 cuts while unfolding, each as its conditions from the least one.
    fn cycles(&self) -> std::collections::BTreeSet<Vec<u32>> {
        fn walk(
            t: &Table,
            c: u32,
            path: &mut Vec<u32>,
            out: &mut std::collections::BTreeSet<Vec<u32>>,
        ) {
            let achievers: Vec<usize> = (0..t.actions.len())
                .filter(|&a| t.actions[a].1.contains(&c))
                .collect();
            if achievers.is_empty() {
                return;
            }
            if let Some(from) = path.iter().position(|&x| x == c) {
                let mut cycle = path[from..].to_vec();
                let least = (0..cycle.len()).min_by_key(|&i| cycle[i]).unwrap();
                cycle.rotate_left(least);
                out.insert(cycle);
                return;
            }
            for a in achievers {
                path.push(c);
                for &q in &t.actions[a].0 {
                    walk(t, q, path, out);
                }
                path.pop();
            }
        }
        let mut out = std::collections::BTreeSet::new();
        for &g in &self.goals {
            walk(self, g, &mut Vec::new(), &mut out);
        }
        out
    }

    fn tree(&self) -> Plain {
        Plain::Seq(
            self.goals
                .iter()
                .map(|&g| self.expand(g, &mut Vec::new()))
                .collect(),
        )
    }
    /// Definition 5 on the plain tree, per occurrence in tick order: the conditions every child to
    /// the action's left under each Sequence above it stands for, root first, without repeats and
    /// without the action's own preconditions.
    fn accs(&self, tree: &Plain) -> Vec<(u32, Vec<u32>)> {
        fn stands_for(t: &Plain) -> Vec<u32> {
            match t {
                Plain::Cond(c) => vec![*c],
                Plain::Fallback(k) => stands_for(&k[0]),
                Plain::Seq(k) => k.iter().flat_map(stands_for).collect(),
                Plain::Act(_) => Vec::new(),
            }
        }
        fn walk(t: &Plain, left: &mut Vec<u32>, table: &Table, out: &mut Vec<(u32, Vec<u32>)>) {
            match t {
                Plain::Act(a) => {
                    let pre = &table.actions[*a as usize].0;
                    let mut acc = Vec::new();
                    for &c in left.iter() {
                        if !pre.contains(&c) && !acc.contains(&c) {
                            acc.push(c);
                        }
                    }
                    out.push((*a, acc));
                }
                Plain::Cond(_) => {}
                Plain::Fallback(k) => k.iter().for_each(|k| walk(k, left, table, out)),
                Plain::Seq(k) => {
                    let len = left.len();
                    for child in k {
                        walk(child, left, table, out);
                        left.extend(stands_for(child));
                    }
                    left.truncate(len);
                }
            }
        }
        let mut out = Vec::new();
        walk(tree, &mut Vec::new(), self, &mut out);
        out
    }
}

/// btc's graph unfolded into the tree it stands for; `None` past `budget` nodes.
fn unfold(bt: &btc::chain::Bt, n: btc::chain::NodeId, budget: &mut usize) -> Option<Plain> {
    use btc::chain::Node;
    *budget = budget.checked_sub(1)?;
    let kids = |budget: &mut usize| -> Option<Vec<Plain>> {
        bt.children(n)
            .into_iter()
            .map(|k| unfold(bt, k, budget))
            .collect()
    };
    Some(match bt.node(n) {
        Node::Sequence => Plain::Seq(kids(budget)?),
        Node::Fallback => Plain::Fallback(kids(budget)?),
        Node::Condition(c) => Plain::Cond(c.0),
        Node::Action(a) => Plain::Act(a.0),
        other => panic!("chaining builds only Sequences, Fallbacks and leaves, not {other:?}"),
    })
}

/// On thousands of generated tables, acyclic and cyclic, the tree btc builds (shared, keyed by the
/// cycle conditions above) unfolds into exactly Algorithm 1's tree, its ACCs are Definition 5's per
/// occurrence (in tick order, each in path order), and goals no action achieves are warned about.
#[test]
fn chaining_unfolds_into_algorithm_1s_tree_on_generated_tables() {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = |n: u32| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) % n as u64) as u32
    };
    let (mut compared, mut cyclic, mut dead) = (0, 0, 0);
    for _ in 0..3000 {
        let conditions = 2 + next(6);
        let actions = (0..1 + next(7))
            .map(|_| {
                let pre: Vec<u32> = (0..next(4)).map(|_| next(conditions)).collect();
                let mut post = vec![next(conditions)];
                if next(4) == 0 {
                    let extra = next(conditions);
                    if !post.contains(&extra) {
                        post.push(extra);
                    }
                }
                (pre, post)
            })
            .collect();
        // A goal listed twice is a warning and counts once.
        let mut goals: Vec<u32> = Vec::new();
        for _ in 0..1 + next(3) {
            let g = next(conditions);
            if !goals.contains(&g) {
                goals.push(g);
            }
        }
        let t = Table {
            conditions,
            actions,
            goals,
        };
        let src = t.source();
        let c = compile_bytes(Path::new("g.bts"), "g.bts".into(), src.clone().into_bytes());
        assert!(
            !c.has_errors(),
            "{src}\n{}",
            c.render_diags(btc::diag::Paint::Plain)
        );
        let (p, bt) = c.output.unwrap();
        let mut budget = 20_000;
        let Some(got) = unfold(&bt, bt.root, &mut budget) else {
            continue;
        };
        let want = t.tree();
        assert_eq!(got, want, "{src}");
        // ACCs per occurrence, in tick order, each in path order.
        let occurrences = btc::acc::occurrences(&bt, &p).unwrap();
        let occ: Vec<(u32, Vec<u32>)> = occurrences
            .iter()
            .map(|o| (o.action.0, o.acc.iter().map(|c| c.0).collect()))
            .collect();
        assert_eq!(occ, t.accs(&want), "{src}");
        // Which occurrences can act: the tick itself, under every assignment of the conditions
        // (each one a free boolean here), reaches them with a postcondition false, every action
        // before them having failed (a skill may fail, and the tick then goes on).
        let posts: Vec<Vec<u32>> = t.actions.iter().map(|a| a.1.clone()).collect();
        let mut acts = vec![false; occ.len()];
        for world in 0..1u32 << conditions {
            tick_plain(&want, world, &posts, &mut 0, &mut acts);
        }
        let never: Vec<bool> = occurrences.iter().map(|o| o.never_acts.is_some()).collect();
        let oracle: Vec<bool> = acts.iter().map(|a| !a).collect();
        assert_eq!(never, oracle, "never acts, per occurrence, of {src}");
        dead += never.iter().filter(|&&n| n).count();
        // An action's ACCs from the graph (Definition 5's union, one table for every action) are
        // the union of the ACCs of its occurrences that can act, less its preconditions; the
        // union over every occurrence is `union_of`'s. So no action's constraints hold its own
        // postcondition unless an occurrence that acts has it there.
        let tables = btc::acc::AccTables::new(&bt, &p);
        for a in 0..p.actions.len() as u32 {
            let id = btc::ir::ActionId(a);
            let pre: Vec<u32> = p.action(id).pre.iter().map(|(c, _)| c.0).collect();
            let union = |acting_only: bool| {
                let mut u: Vec<u32> = occ
                    .iter()
                    .zip(&never)
                    .filter(|((x, _), n)| *x == a && !(acting_only && **n))
                    .flat_map(|((_, acc), _)| acc.iter().copied())
                    .filter(|c| !pre.contains(c))
                    .collect();
                u.sort_unstable();
                u.dedup();
                u
            };
            let sorted = |v: Vec<btc::ir::CondId>| {
                let mut v: Vec<u32> = v.iter().map(|c| c.0).collect();
                v.sort_unstable();
                v
            };
            let live = tables.live(&p, id);
            assert!(live.decided, "{src}");
            assert_eq!(sorted(live.acc.clone()), union(true), "action {a} of {src}");
            assert_eq!(
                sorted(tables.union_of(&p, id)),
                union(false),
                "action {a} of {src}"
            );
            let mine = occ.iter().zip(&never).filter(|((x, _), _)| *x == a);
            assert_eq!(
                live.acting,
                mine.clone().filter(|(_, n)| !**n).count(),
                "{src}"
            );
            assert_eq!(live.never.len(), mine.filter(|(_, n)| **n).count(), "{src}");
            for c in &p.action(id).post {
                if live.acc.contains(c) {
                    assert!(
                        occ.iter()
                            .zip(&never)
                            .any(|((x, acc), n)| *x == a && !n && acc.contains(&c.0)),
                        "{src}"
                    );
                }
            }
        }
        // The goals no action achieves are warned about, each once.
        let bare = t
            .goals
            .iter()
            .filter(|&&g| !t.actions.iter().any(|a| a.1.contains(&g)))
            .count();
        let w0070 = c.diags.iter().filter(|d| d.code == "W0070").count();
        assert_eq!(w0070, bare, "{src}");
        // Every cycle the unfolding cuts is reported once, reused expansions' included.
        let reported: Vec<Vec<u32>> = c
            .diags
            .iter()
            .filter(|d| d.code == "W0071")
            .map(|d| {
                let text = d.message.strip_prefix("chaining cycle: ").unwrap();
                let mut cycle: Vec<u32> = text
                    .split(" -> ")
                    .filter(|x| !x.starts_with('['))
                    .map(|x| x.strip_prefix('c').unwrap().parse().unwrap())
                    .collect();
                assert_eq!(cycle.pop(), cycle.first().copied(), "{text}");
                let least = (0..cycle.len()).min_by_key(|&i| cycle[i]).unwrap();
                cycle.rotate_left(least);
                cycle
            })
            .collect();
        let set: std::collections::BTreeSet<Vec<u32>> = reported.iter().cloned().collect();
        assert_eq!(set.len(), reported.len(), "a cycle reported twice: {src}");
        assert_eq!(set, t.cycles(), "{src}");
        compared += 1;
        cyclic += !set.is_empty() as u32;
    }
    assert!(
        compared > 2500 && cyclic > 300 && dead > 100,
        "{compared} compared, {cyclic} cyclic, {dead} occurrences that never act"
    );
}

/// Ticks Algorithm 1's tree once in `world` (bit i: condition i holds), every action failing,
/// and marks in `acts` each occurrence (numbered in tick order, from `*next`) that the tick reaches
/// with a postcondition false; a reached action with every postcondition true succeeds, as btc's
/// tick has it. With every action failing, one tick visits every occurrence the world lets a tick
/// reach.
fn tick_plain(
    t: &Plain,
    world: u32,
    posts: &[Vec<u32>],
    next: &mut usize,
    acts: &mut [bool],
) -> bool {
    fn skip(t: &Plain, next: &mut usize) {
        match t {
            Plain::Seq(k) | Plain::Fallback(k) => k.iter().for_each(|k| skip(k, next)),
            Plain::Act(_) => *next += 1,
            Plain::Cond(_) => {}
        }
    }
    let holds = |c: u32| world >> c & 1 == 1;
    match t {
        Plain::Cond(c) => holds(*c),
        Plain::Act(a) => {
            let i = *next;
            *next += 1;
            let done = posts[*a as usize].iter().all(|&c| holds(c));
            acts[i] |= !done;
            done
        }
        Plain::Seq(kids) | Plain::Fallback(kids) => {
            // A Sequence goes on while its children succeed, a Fallback while they fail.
            let go_on = matches!(t, Plain::Seq(_));
            for (i, k) in kids.iter().enumerate() {
                if tick_plain(k, world, posts, next, acts) != go_on {
                    kids[i + 1..].iter().for_each(|k| skip(k, next));
                    return !go_on;
                }
            }
            go_on
        }
    }
}

/// The text of every `<Condition ID="NAME">`'s description in BT.CPP XML, unescaped.
fn xml_descriptions(xml: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for part in xml.split("<Condition ID=\"").skip(1) {
        let (name, rest) = part.split_once('"').unwrap();
        let text = rest.split("description=\"").nth(1).unwrap();
        let text = text.split_once('"').unwrap().0;
        let text = text
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&apos;", "'")
            .replace("&amp;", "&");
        out.push((name.to_string(), text));
    }
    out
}

#[test]
fn every_expression_is_exported_as_written_and_reparses_to_itself() {
    // Trees whose world is not built into btc (one read from a Python file, as Crafter's) need a
    // Python with btc's package: python/tests/ compiles and runs them. Known by the world the
    // file declares, as parsed.
    let embedded = [
        btc::world::minecraft::VOCABULARY.name,
        btc::world::warehouse::VOCABULARY.name,
    ];
    let python_world = |p: &std::path::Path| {
        let text = std::fs::read_to_string(p).unwrap();
        let mut diags = btc::diag::Diags::default();
        let ast = btc::syntax::parse(btc::source::FileId(0), &text, &mut diags);
        ast.items.iter().any(|i| {
            matches!(i, btc::syntax::ast::Item::World(w) if !embedded.contains(&w.name.name.as_str()))
        })
    };
    let mut files: Vec<std::path::PathBuf> = ["tests/data/valid", "trees", "actions"]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bts"))
        .filter(|p| !python_world(p))
        .collect();
    // Parentheses round the first and the last operand, comments after, as written.
    let dir = std::env::temp_dir().join(format!("btc-exprs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let parens = dir.join("parens.bts");
    std::fs::write(
        &parens,
        format!(
            "world minecraft\nuse \"{}\"\n\
             condition c1 = (hunger > 3 || attacked) && has(food)\n\
             condition c2 = !(attacked) && (has(food))   // a comment ( with a parenthesis\n\
             condition c3 = ((dist(fire) > 1.5)) /* ) */ \n\
             condition c4 = -(hunger) + (2) < (3)\n\
             goal c1, c2, c3, c4, not_hungry\n",
            std::fs::canonicalize("actions/minecraft.bts")
                .unwrap()
                .display()
        ),
    )
    .unwrap();
    files.push(parens.clone());
    let mut checked = 0;
    for file in &files {
        let c = compile_file(file).unwrap();
        let Some((p, bt)) = c.output.as_ref() else {
            panic!(
                "{}: {}",
                file.display(),
                c.render_diags(btc::diag::Paint::Plain)
            )
        };
        for cond in &p.conditions {
            let probe = format!(
                "world {}\ncondition probe = {}\n",
                p.world.name, cond.source
            );
            let again = compile_bytes(
                &dir.join("probe.bts"),
                "probe.bts".into(),
                probe.into_bytes(),
            );
            let (q, _) = again.output.as_ref().unwrap_or_else(|| {
                panic!(
                    "`{}` of {} does not re-parse: {}",
                    cond.source,
                    file.display(),
                    again.render_diags(btc::diag::Paint::Plain)
                )
            });
            assert_eq!(
                q.conditions[0].expr,
                cond.expr,
                "`{}` of {}",
                cond.source,
                file.display()
            );
            checked += 1;
        }
        if p.goals.is_empty() {
            continue;
        }
        let by_name = |n: &str| p.conditions.iter().find(|c| c.name == n);
        for (name, text) in xml_descriptions(&emit::btcpp(bt, p).unwrap()) {
            match by_name(&name) {
                Some(c) => assert_eq!(text, c.source, "{name} in {}'s XML", file.display()),
                // A parameterised condition's node type: each grounding's name and expression.
                None => {
                    for part in text.split("; ") {
                        let (grounding, source) = part.split_once(": ").unwrap();
                        let c = by_name(grounding).unwrap();
                        assert_eq!(c.grounding.as_ref().unwrap().head, name);
                        assert_eq!(source, c.source, "{name} in {}'s XML", file.display());
                    }
                }
            }
        }
        let specs = serde_json::to_value(spec::specs(p, bt)).unwrap();
        let text = specs.to_string();
        for expr in text.split("\"expr\":\"").skip(1) {
            let expr: String =
                serde_json::from_str(&format!("\"{}\"", expr.split_once('"').unwrap().0)).unwrap();
            assert!(
                p.conditions.iter().any(|c| c.source == expr),
                "`{expr}` of {}'s specs is no condition as written",
                file.display()
            );
        }
    }
    let c = compile_file(&parens).unwrap();
    let p = &c.output.as_ref().unwrap().0;
    let written: Vec<&str> = p.conditions[p.conditions.len() - 4..]
        .iter()
        .map(|c| c.source.as_str())
        .collect();
    assert_eq!(
        written,
        [
            "(hunger > 3 || attacked) && has(food)",
            "!(attacked) && (has(food))",
            "((dist(fire) > 1.5))",
            "-(hunger) + (2) < (3)"
        ]
    );
    assert!(checked > 20, "{checked} expressions");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_keyword_is_refused_as_a_name() {
    for k in btc::syntax::KEYWORDS {
        let text = format!("world minecraft\ncondition {k} = hunger < 5\n");
        let c = compile_bytes(Path::new("k.bts"), "k.bts".into(), text.into_bytes());
        assert!(c.has_errors(), "`{k}` taken as a name");
    }
    // And a name that only starts like one is a name.
    let c = compile_bytes(
        Path::new("k.bts"),
        "k.bts".into(),
        b"world minecraft\ncondition worldly = hunger < 5\n".to_vec(),
    );
    assert!(
        !c.has_errors(),
        "{}",
        c.render_diags(btc::diag::Paint::Plain)
    );
}
