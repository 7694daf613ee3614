//! Random hand-written trees (`btc::gen::random_mixed_tree`) and btc's ticks of them with every
//! leaf's answer scripted, for the conformance test against BT.CPP
//! (`scripts/btcpp_mixed_conformance.py` gives BT.CPP the same answers):
//! `cargo run --example mixed_traces -- DIR COUNT TICKS [SEED]` writes DIR/mixed_K.bts and
//! DIR/mixed_K.trace.json, `{"seed", "ticks": [{"leaves": [[name, status], …], "root"}]}`.
//!
//! A condition's answer depends on its name and the tick; an action's on its name, the tick and
//! how many times it was ticked before in that tick (`btc::gen::scripted_answer`).

use btc::gen::scripted_answer;
use btc::ir::Node;
use btc::tick::{FlatTree, Status, Ticker};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(dir), Some(count), Some(ticks)) = (
        args.first(),
        args.get(1).and_then(|c| c.parse::<u64>().ok()),
        args.get(2).and_then(|c| c.parse::<u64>().ok()),
    ) else {
        eprintln!("usage: mixed_traces DIR COUNT TICKS [SEED]");
        std::process::exit(2);
    };
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0);
    let dir = std::path::Path::new(dir);
    let fail = |what: String| -> ! {
        eprintln!("error: {what}");
        std::process::exit(1)
    };
    std::fs::create_dir_all(dir)
        .unwrap_or_else(|e| fail(format!("cannot create `{}`: {e}", dir.display())));
    for k in 0..count {
        let s = seed.wrapping_add(k);
        let path = dir.join(format!("mixed_{k}.bts"));
        btc::atomic_write(&path, btc::gen::random_mixed_tree(s).as_bytes())
            .unwrap_or_else(|e| fail(format!("cannot write `{}`: {e}", path.display())));
        let c = btc::compile_file(&path).unwrap_or_else(|e| fail(e.to_string()));
        let Some((p, bt)) = c.output else {
            fail(format!(
                "`{}` does not compile:\n{}",
                path.display(),
                c.render_diags(btc::diag::Paint::Plain)
            ))
        };
        let tree = FlatTree::new(&bt, &p);
        let mut ticker = Ticker::new();
        let mut lines = Vec::new();
        for t in 0..ticks {
            let mut leaves: Vec<(String, Status)> = Vec::new();
            let mut asked: std::collections::HashMap<btc::ir::ActionId, u64> = Default::default();
            let root = ticker.tick_with(
                &tree,
                |c| scripted_answer(s, &p.cond(c).name, t, 0).is_multiple_of(2),
                |a| {
                    let n = asked.entry(a).or_default();
                    *n += 1;
                    match scripted_answer(s, &p.action(a).name, t, *n - 1) % 10 {
                        0..=3 => Status::Running,
                        4..=6 => Status::Success,
                        _ => Status::Failure,
                    }
                },
                |n, st| match tree.kind_at(n) {
                    Node::Condition(c) => leaves.push((p.cond(c).name.clone(), st)),
                    Node::Action(a) => leaves.push((p.action(a).name.clone(), st)),
                    _ => {}
                },
            );
            lines.push(serde_json::json!({"leaves": leaves, "root": root}));
        }
        let trace = serde_json::json!({"seed": s, "ticks": lines});
        let out = dir.join(format!("mixed_{k}.trace.json"));
        btc::atomic_write(&out, trace.to_string().as_bytes())
            .unwrap_or_else(|e| fail(format!("cannot write `{}`: {e}", out.display())));
    }
}
