//! World and interpreter speed: world steps per second, nanoseconds per full tick of the
//! minecraft tree, and 1,000 scripted episodes of each scenario.

use btc::eval;
use btc::runtime::{Mission, Scripted};
use btc::tick::{FlatTree, Status, Ticker};
use btc::world::minecraft::Control;
use btc::world::minecraft::Minecraft;
use btc::world::minecraft::Scenario;
use btc::world::Scenario as _;
use btc::world::World as _;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

fn mission(n: u32) -> Mission<Minecraft> {
    let c = btc::compile_file(Path::new("trees/minecraft.bts")).unwrap();
    let (p, bt) = c.output.unwrap();
    let s = Scenario::load(Path::new(&format!("scenarios/{n}.ron"))).unwrap();
    Mission::new(&p, &bt, s).unwrap()
}

fn world_steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("world");
    const STEPS: u64 = 10_000;
    g.throughput(Throughput::Elements(STEPS));
    for n in [1, 2] {
        let m = mission(n);
        // A fixed primitive pattern: walks, turns and attacks, as a policy would.
        let pattern = [
            Control::Forward,
            Control::Forward,
            Control::TurnLeft,
            Control::Forward,
            Control::Attack,
            Control::TurnRight,
        ];
        g.bench_function(format!("steps_scenario_{n}"), |b| {
            b.iter(|| {
                let mut w = m.world(1);
                for i in 0..STEPS as usize {
                    if w.outcome().is_some() {
                        w = m.world(i as u64);
                    }
                    w.step(pattern[i % pattern.len()]);
                }
                w.tick
            })
        });
    }
    g.finish();
}

fn tree_tick(c: &mut Criterion) {
    let m = mission(2);
    let c2 = btc::compile_file(Path::new("trees/minecraft.bts")).unwrap();
    let (p2, bt) = c2.output.unwrap();
    let tree = FlatTree::new(&bt, &p2);
    let w = m.world(3);
    let sensors = w.sensors().to_vec();
    let mut ticker = Ticker::new();
    // Hungry, so the tick walks down to chase_cow: the deepest path of the tree.
    c.bench_function("tick/minecraft_tree", |b| {
        b.iter(|| {
            ticker.tick(&tree, &m.conditions, std::hint::black_box(&sensors), |_| {
                Status::Running
            })
        })
    });
    // The hand-written patrol over the same table, its memory sequence resuming each tick.
    let c3 = btc::compile_file(Path::new("trees/patrol.bts")).unwrap();
    let (p3, bt3) = c3.output.unwrap();
    let patrol = FlatTree::new(&bt3, &p3);
    let conditions: Vec<_> = p3.conditions.iter().map(|c| c.expr.clone()).collect();
    let mut ticker = Ticker::new();
    c.bench_function("tick/patrol_tree", |b| {
        b.iter(|| {
            ticker.tick(&patrol, &conditions, std::hint::black_box(&sensors), |_| {
                Status::Running
            })
        })
    });
}

fn episodes(c: &mut Criterion) {
    let mut g = c.benchmark_group("episodes");
    g.sample_size(10);
    for n in [1, 2] {
        let m = mission(n);
        g.bench_function(format!("scripted_1000_scenario_{n}"), |b| {
            b.iter(|| {
                eval::run_many(&m, 1000, 0, m.scenario.max_steps, None, |_| Scripted)
                    .0
                    .len()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, world_steps, tree_tick, episodes);
criterion_main!(benches);
