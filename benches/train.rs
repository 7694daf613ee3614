//! Training speed: environment steps per second, PPO updates included, with Stable-Baselines3's
//! default hyperparameters (n_steps 2048, batch 64, 10 epochs) on chase_cow in scenario 2, one thread.

use btc::eval::Mission;
use btc::rl::env::TrainEnv;
use btc::rl::ppo::Ppo;
use btc::rl::train::learn;
use btc::world::minecraft::sim::Rng;
use btc::world::minecraft::Scenario;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

fn train_steps(c: &mut Criterion) {
    tch::set_num_threads(1);
    let comp = btc::compile_file(Path::new("trees/minecraft.bts")).unwrap();
    let (p, bt) = comp.output.unwrap();
    let m = Mission::new(
        &p,
        &bt,
        Scenario::load(Path::new("scenarios/2.ron")).unwrap(),
    )
    .unwrap();
    let chase = p.action_by_name("chase_cow").unwrap();
    let cfg = p.learned(chase).unwrap().configs[0].clone();
    assert_eq!(cfg.ppo, btc::ir::PpoParams::default(), "SB3's defaults");
    const STEPS: u64 = 2 * 2048;
    let mut g = c.benchmark_group("train");
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("chase_cow_sb3_defaults", |b| {
        b.iter(|| {
            let mut env = TrainEnv::new(&m, chase, cfg.clone(), 0).unwrap();
            let mut ppo = Ppo::new(137, 6, &cfg.ppo, 0);
            let mut rng = Rng::new(0);
            let mut episodes = 0;
            learn(
                &mut env,
                &mut ppo,
                &cfg.ppo,
                0,
                STEPS,
                0,
                &mut episodes,
                &mut rng,
                &mut |_, _| Ok(()),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, train_steps);
criterion_main!(benches);
