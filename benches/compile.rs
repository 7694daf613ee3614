//! Compile-time scaling: parse, check, chain and derive each action's ACCs (on the graph, without
//! unfolding it) for generated action tables whose actions share preconditions (see
//! `btc::bench_table`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::path::Path;

fn compile(c: &mut Criterion) {
    let mut g = c.benchmark_group("compile");
    g.sample_size(10);
    for n in [100, 1_000, 10_000] {
        let src = btc::bench_table(n, 3);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(
            BenchmarkId::new("parse_check_chain_acc", n),
            &src,
            |b, src| {
                b.iter(|| {
                    let c = btc::compile_bytes(
                        Path::new("gen.bts"),
                        "gen.bts".into(),
                        src.clone().into_bytes(),
                    );
                    let (p, bt) = c.output.expect("generated tables compile");
                    // The last action's ACCs, from the graph (the unfolding is exponential).
                    let last = btc::ir::ActionId(n as u32 - 1);
                    btc::acc::acc_of(&bt, &p, last).len()
                })
            },
        );
    }
    g.finish();
}

/// The RL specs of many learned actions on one deep chain: each action's ACCs cost the Sequences
/// above it with conditions to its left, not the whole chain above it.
fn specs(c: &mut Criterion) {
    let mut g = c.benchmark_group("specs");
    g.sample_size(10);
    let (depth, learned) = (20_000, 2_000);
    let mut src = String::from("world minecraft\n");
    for i in 0..=depth {
        src += &format!("condition y{i} = count(materials) > {i}\n");
    }
    for i in 0..depth {
        src += &format!(
            "action a{i} {{ pre: y{}  post: y{i}  run: explore() }}\n",
            i + 1
        );
    }
    src += "goal y0\nlearn {\n";
    for i in (0..depth).step_by(depth / learned) {
        src += &format!("    action a{i}\n");
    }
    src += "    config standard { m_acc = 0 }\n}\n";
    let c = btc::compile_bytes(Path::new("chain.bts"), "chain.bts".into(), src.into_bytes());
    let (p, bt) = c.output.expect("the chain compiles");
    g.bench_function("learned_2000_on_a_20000_chain", |b| {
        b.iter(|| btc::spec::specs(&p, &bt).specs.len())
    });
    g.finish();
}

criterion_group!(benches, compile, specs);
criterion_main!(benches);
