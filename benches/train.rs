//! Training speed: environment steps per second, PPO updates included, with Stable-Baselines3's
//! default hyperparameters (n_steps 2048, batch 64, 10 epochs) on chase_cow in scenario 2, one thread:
//! one policy alone, and the four configurations in one lane.

use btc::rl::env::TrainEnv;
use btc::rl::ppo::Ppo;
use btc::rl::train::{learn, Learner};
use btc::rng::Rng;
use btc::runtime::Mission;
use btc::world::minecraft::Minecraft;
use btc::world::minecraft::Scenario;
use btc::world::Scenario as _;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

fn train_steps(c: &mut Criterion) {
    tch::set_num_threads(1);
    let comp = btc::compile_file(Path::new("trees/minecraft.bts")).unwrap();
    let (p, bt) = comp.output.unwrap();
    let m: Mission<Minecraft> = Mission::new(
        &p,
        &bt,
        Scenario::load(Path::new("scenarios/2.ron")).unwrap(),
    )
    .unwrap();
    let chase = p.action_by_name("chase_cow").unwrap();
    // SB3's defaults: the tree's `reward_scale` (one multiplication a step) is not one of them.
    let sb3 = |c: &btc::ir::RlConfig| btc::ir::RlConfig {
        ppo: btc::ir::PpoParams::default(),
        ..c.clone()
    };
    let cfg = sb3(&p.learned(chase).unwrap().configs[0]);
    const STEPS: u64 = 2 * 2048;
    let mut g = c.benchmark_group("train");
    g.sample_size(10);
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("chase_cow_sb3_defaults", |b| {
        b.iter(|| {
            let mut env = TrainEnv::new(&m, chase, cfg.clone(), 0).unwrap();
            let ppo = Ppo::new(137, 6, &cfg.ppo, 0);
            let mut one = [Learner::new(&mut env, ppo, Rng::new(0), 0, STEPS, 0, 0)];
            learn(&mut one, &mut |_, _| Ok(())).unwrap()
        })
    });
    // The four configurations of chase_cow in one lane, as `btc train` runs them: four worlds, four
    // policies, their updates batched together. Throughput counts all four jobs' steps.
    let configs: Vec<_> = p.learned(chase).unwrap().configs.iter().map(sb3).collect();
    g.throughput(Throughput::Elements(STEPS * configs.len() as u64));
    g.bench_function("chase_cow_4_configs_one_lane", |b| {
        b.iter(|| {
            let mut envs: Vec<TrainEnv<Minecraft>> = configs
                .iter()
                .map(|c| TrainEnv::new(&m, chase, c.clone(), 0).unwrap())
                .collect();
            let mut lane: Vec<Learner> = envs
                .iter_mut()
                .zip(&configs)
                .map(|(env, c)| {
                    let ppo = Ppo::new(137, 6, &c.ppo, 0);
                    Learner::new(env, ppo, Rng::new(0), 0, STEPS, 0, 0)
                })
                .collect();
            learn(&mut lane, &mut |_, _| Ok(())).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, train_steps);
criterion_main!(benches);
