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

criterion_group!(benches, compile);
criterion_main!(benches);
