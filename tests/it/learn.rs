//! Learning: Definition 6's rewards and terminations on staged world situations, the no-reset rule,
//! policy files and fingerprints, and (with libtorch) PPO itself.

use btc::ir::{ActionId, RlConfig};
use btc::rl::env::{Env, TrainEnv};
use btc::runtime::policy::{self, Mlp, Policy, PolicyMeta};
use btc::runtime::Mission;
use btc::world::grid::Pos;
use btc::world::minecraft::{Minecraft, Scenario, VOCABULARY};
use btc::world::Scenario as _;
use std::path::Path;

const VERSION: &str = VOCABULARY.version;

fn minecraft() -> (btc::ir::Program, btc::chain::Bt) {
    let c = btc::compile_file(Path::new("trees/minecraft.bts")).unwrap();
    c.output.unwrap()
}

fn compiled_minecraft() -> btc::Compiled {
    let path = Path::new("trees/minecraft.bts");
    btc::compile_file(path)
        .unwrap()
        .into_compiled(path)
        .unwrap()
}

fn scenario(n: u32) -> Scenario {
    Scenario::load(Path::new(&format!("scenarios/{n}.ron"))).unwrap()
}

fn mission(n: u32) -> (Mission<Minecraft>, btc::ir::Program, btc::chain::Bt) {
    let (p, bt) = minecraft();
    (Mission::new(&p, &bt, scenario(n)).unwrap(), p, bt)
}

fn cfg(p: &btc::ir::Program, action: ActionId, config: &str) -> RlConfig {
    p.learned(action)
        .unwrap()
        .configs
        .iter()
        .find(|c| c.name == config)
        .unwrap()
        .clone()
}

const STAY: usize = 4;
const ATTACK: usize = 5;

#[test]
fn postcondition_pays_m_p_and_ends_the_episode() {
    let (m, p, _) = mission(2);
    let chase = p.action_by_name("chase_cow").unwrap();
    let c = cfg(&p, chase, "standard");
    let mut env = TrainEnv::new(&m, chase, c.clone(), 1).unwrap();
    // Stage it: the cow next to the agent. Whatever the cow does this tick, it stays within 2.
    let me = env.world().agent.pos;
    env.world_mut().cows[0].pos = Pos::new(me.x + 1, me.z);
    let s = env.step(STAY).unwrap();
    assert!(s.post && s.terminated && !s.truncated);
    assert_eq!(s.reward as f64, c.m_p);
}

#[test]
fn acc_violation_pays_m_acc_and_ends_only_with_end_on_acc() {
    let (m, p, _) = mission(2);
    let chase = p.action_by_name("chase_cow").unwrap();
    for (config, ends) in [("neg_reward", false), ("nr_ee", true)] {
        let c = cfg(&p, chase, config);
        let mut env = TrainEnv::new(&m, chase, c.clone(), 2).unwrap();
        env.world_mut().hostiles[0].awake = true; // safe_from_hostiles, an ACC of chase_cow, is now false
        let tick_before = env.world().tick;
        let s = env.step(STAY).unwrap();
        assert!(s.acc_violated && !s.post, "{config}");
        assert_eq!(s.terminated, ends, "{config}");
        let repair_ticks = (env.world().tick - tick_before - 1) as f64;
        if ends {
            assert_eq!(s.reward as f64, c.m_acc, "{config}");
        } else {
            // The episode goes on through the repair, and each tick of it is charged to this step:
            // m_acc while an ACC is false, m_t after. Solve for the violated ticks: a whole number,
            // at least the first repair tick (the hostile is still awake then).
            let violated = (s.reward as f64 - c.m_acc - c.m_t * repair_ticks) / (c.m_acc - c.m_t);
            assert!(
                (violated - violated.round()).abs() < 1e-2
                    && violated.round() >= 1.0
                    && violated.round() <= repair_ticks,
                "{config}: reward {} over {repair_ticks} repair ticks",
                s.reward
            );
        }
        // Either way the world is not reset: the rest of the tree (defeat_hostile's skill) repairs
        // the ACC, and chase_cow runs again, later in the same world.
        assert!(
            env.world().tick > tick_before + 1,
            "{config}: the world went on"
        );
        assert!(
            env.world().hostiles.is_empty(),
            "{config}: the hostile was defeated first"
        );
        assert!(
            env.world().agent.hunger > 10.0,
            "{config}: still the same hungry agent"
        );
    }
}

#[test]
fn otherwise_each_step_costs_m_t_and_long_episodes_are_truncated() {
    let (m, p, _) = mission(2);
    let chase = p.action_by_name("chase_cow").unwrap();
    let mut c = cfg(&p, chase, "standard");
    c.max_steps = 3;
    let mut env = TrainEnv::new(&m, chase, c.clone(), 3).unwrap();
    for i in 1..=3 {
        let s = env.step(STAY).unwrap();
        assert!(
            (s.reward as f64 - c.m_t).abs() < 1e-6,
            "{} vs {}",
            s.reward,
            c.m_t
        );
        assert!(!s.terminated);
        assert_eq!(s.truncated, i == 3);
        assert_eq!(
            s.final_obs.is_some(),
            i == 3,
            "a truncated step carries the observation to bootstrap from"
        );
    }
}

#[test]
fn death_ends_the_episode_and_a_kill_pays_damage() {
    let (m, p, _) = mission(1);
    let fight = p.action_by_name("defeat_hostile").unwrap();
    let c = cfg(&p, fight, "standard");
    let mut env = TrainEnv::new(&m, fight, c.clone(), 4).unwrap();
    // A hostile with 1 health right ahead: the attack kills it, so safe_from_hostiles holds.
    let me = env.world().agent.pos;
    let ahead = me.step(env.world().agent.facing);
    env.world_mut().hostiles[0].pos = ahead;
    env.world_mut().hostiles[0].health = 1.0;
    env.world_mut().agent.cooldown = 0;
    let s = env.step(ATTACK).unwrap();
    assert!(s.post && s.terminated);
    assert_eq!(
        s.reward as f64,
        c.m_p + c.world_rewards[0] * btc::world::minecraft::rules::SWORD_DAMAGE as f64
    );
    // Death: a dying agent ends the episode with m_death added.
    let mut env = TrainEnv::new(&m, fight, c.clone(), 5).unwrap();
    env.world_mut().agent.health = 0.5;
    let me = env.world().agent.pos;
    env.world_mut().hostiles[0].pos = Pos::new(me.x, me.z + 1);
    env.world_mut().hostiles[0].cooldown = 1;
    let s = env.step(STAY).unwrap();
    assert!(s.terminated && !s.post);
    assert!(
        (s.reward as f64 - (c.m_t + c.world_rewards[1])).abs() < 1e-3
            || (s.reward as f64 - (c.m_acc + c.world_rewards[1])).abs() < 1e-3
    );
}

fn tiny_policy(seed: u64, fingerprint: &str) -> Policy {
    let mut rng = btc::rng::Rng::new(seed);
    let mut mlp = |sizes: &[usize]| Mlp {
        sizes: sizes.to_vec(),
        layers: sizes
            .windows(2)
            .map(|w| {
                let f = |rng: &mut btc::rng::Rng, n| {
                    (0..n)
                        .map(|_| rng.below(1000) as f32 / 1000.0 - 0.5)
                        .collect()
                };
                (f(&mut rng, w[0] * w[1]), f(&mut rng, w[1]))
            })
            .collect(),
    };
    // The spec's 137 observations and 6 actions, one small hidden layer.
    let actor = mlp(&[137, 3, 6]);
    let critic = mlp(&[137, 3, 1]);
    Policy {
        meta: PolicyMeta {
            action: "chase_cow".into(),
            config: "nr_ee".into(),
            fingerprint: fingerprint.into(),
            world_version: VERSION.into(),
            seed,
            timesteps: 10,
            actor_sizes: vec![137, 3, 6],
            critic_sizes: vec![137, 3, 1],
            mean_reward: 1.5,
        },
        actor,
        critic,
    }
}

#[test]
fn policy_files_round_trip_and_mismatches_are_refused() {
    let (p, bt) = minecraft();
    let specs = btc::spec::specs(&p, &bt).specs;
    let spec = specs
        .iter()
        .find(|s| s.action == "chase_cow" && s.config == "nr_ee")
        .unwrap();
    let arena = scenario(2);
    let dir = std::env::temp_dir().join(format!("btc-policy-{}", std::process::id()));
    let path = policy::policy_path(&dir, "chase_cow", "nr_ee");
    let good = tiny_policy(
        7,
        &policy::fingerprint(spec, VERSION, Some(&arena.contents())),
    );
    good.save(&path).unwrap();
    let back = policy::load_for(&path, spec, VERSION, Some(&arena.contents()), "retrain").unwrap();
    assert_eq!(back, good);
    let obs: Vec<f32> = (0..137).map(|i| i as f32 / 137.0).collect();
    assert_eq!(back.greedy(&obs), good.greedy(&obs));
    // Another spec (here: another M_ACC) has another fingerprint: the policy is refused.
    let other = specs
        .iter()
        .find(|s| s.action == "chase_cow" && s.config == "standard")
        .unwrap();
    assert_ne!(
        policy::fingerprint(other, VERSION, Some(&arena.contents())),
        policy::fingerprint(spec, VERSION, Some(&arena.contents()))
    );
    tiny_policy(
        7,
        &policy::fingerprint(other, VERSION, Some(&arena.contents())),
    )
    .save(&path)
    .unwrap();
    let retrain = "btc train trees/minecraft.bts --action chase_cow --config nr_ee";
    let e = policy::load_for(&path, spec, VERSION, Some(&arena.contents()), retrain).unwrap_err();
    assert!(e.contains("retrain it: ") && e.ends_with(retrain), "{e}");
    // So is one trained in another version of its scenario; a renamed or redescribed one is the same.
    good.save(&path).unwrap();
    let mut edited = arena.clone();
    edited.hostiles[0].health += 10.0;
    let e =
        policy::load_for(&path, spec, VERSION, Some(&edited.contents()), "retrain").unwrap_err();
    assert!(
        e.contains("training scenario") && e.contains("retrain"),
        "{e}"
    );
    let mut renamed = arena.clone();
    renamed.name = "another name".into();
    renamed.description = "another description".into();
    assert_eq!(
        policy::load_for(&path, spec, VERSION, Some(&renamed.contents()), "retrain").unwrap(),
        good
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn damaged_or_mislabelled_policies_are_refused() {
    let (p, bt) = minecraft();
    let specs = btc::spec::specs(&p, &bt).specs;
    let spec = specs
        .iter()
        .find(|s| s.action == "chase_cow" && s.config == "nr_ee")
        .unwrap();
    let arena = scenario(2).contents();
    let fp = policy::fingerprint(spec, VERSION, Some(&arena));
    let good = tiny_policy(7, &fp);
    let bytes = good.to_bytes();
    let load = |b: &[u8]| Policy::from_bytes(b);
    assert_eq!(load(&bytes).unwrap(), good);
    // Any flipped bit, in the header or the weights, fails the checksum; so do a cut and an extra byte.
    for at in [20, bytes.len() / 2, bytes.len() - 1] {
        let mut b = bytes.clone();
        b[at] ^= 0x40;
        assert!(load(&b).unwrap_err().contains("damaged"), "byte {at}");
    }
    assert!(load(&bytes[..bytes.len() - 3]).is_err());
    assert!(load(&[&bytes[..], &[0u8]].concat()).is_err());
    // NaN or infinite weights are refused even with a good checksum.
    let mut nan = good.clone();
    nan.actor.layers[0].0[5] = f32::NAN;
    assert!(load(&nan.to_bytes()).unwrap_err().contains("finite"));
    // The first format, without a checksum, is refused with what to do.
    let old = String::from_utf8_lossy(&bytes).replacen("btc-policy 2", "btc-policy 1", 1);
    assert!(load(old.as_bytes()).unwrap_err().contains("retrain"));
    // Layer sizes that describe no network are an error, not an allocation or a panic.
    for sizes in [vec![], vec![137], vec![137, 0, 6], vec![137, 1 << 40, 6]] {
        let mut odd = good.clone();
        odd.meta.actor_sizes = sizes.clone();
        assert!(load(&odd.to_bytes()).is_err(), "{sizes:?}");
    }
    // A header naming another action or configuration, or networks that do not fit the spec.
    let dir = std::env::temp_dir().join(format!("btc-policy-bad-{}", std::process::id()));
    let path = policy::policy_path(&dir, "chase_cow", "nr_ee");
    let try_load = |p: &Policy| {
        p.save(&path).unwrap();
        policy::load_for(&path, spec, VERSION, Some(&arena), "RETRAIN").unwrap_err()
    };
    let mut other = good.clone();
    other.meta.action = "defeat_hostile".into();
    other.meta.config = "standard".into();
    let e = try_load(&other);
    assert!(
        e.contains("holds the policy of `defeat_hostile`") && e.ends_with("RETRAIN"),
        "{e}"
    );
    let mut wide = tiny_policy(7, &fp);
    wide.actor.sizes = vec![137, 3, 7];
    wide.actor.layers[1] = (vec![0.5; 21], vec![0.0; 7]);
    wide.meta.actor_sizes = vec![137, 3, 7];
    assert!(try_load(&wide).contains("do not fit"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shipped_policies_match_the_tree() {
    // `btc run --scenario 1` works on a fresh clone: every configuration's policies load.
    let (p, bt) = minecraft();
    for spec in btc::spec::specs(&p, &bt).specs {
        let arena = match spec.scenario.as_ref().unwrap().listed() {
            [btc::ir::TrainingScenario::Numbered(n)] => scenario(*n),
            other => panic!("minecraft's actions train in one numbered scenario, not {other:?}"),
        };
        policy::load_for(
            &policy::policy_path(Path::new("policies/minecraft"), &spec.action, &spec.config),
            &spec,
            VERSION,
            Some(&arena.contents()),
            "retrain",
        )
        .unwrap();
    }
}

#[cfg(feature = "torch")]
mod torch {
    use super::*;
    use btc::ir::PpoParams;
    use btc::rl::env::Step;
    use btc::rl::ppo::Ppo;
    use btc::rl::train::evaluate::Merit;
    use btc::rl::train::{self, learn, Job, Learner};
    use btc::rng::Rng;

    /// A corridor of 8 cells: action 2 steps right, 3 steps left, the rest stay. Reaching the right
    /// end pays `gain`; each step costs `gain / 100`; 40 steps truncate.
    struct Corridor {
        at: usize,
        t: u32,
        gain: f32,
    }

    impl Corridor {
        fn new() -> Corridor {
            Corridor::paying(1.0)
        }
        fn paying(gain: f32) -> Corridor {
            Corridor { at: 0, t: 0, gain }
        }
    }

    impl Env for Corridor {
        fn obs_len(&self) -> usize {
            8
        }
        fn n_actions(&self) -> usize {
            6
        }
        fn observe(&self) -> Vec<f32> {
            (0..8).map(|i| (i == self.at) as u8 as f32).collect()
        }
        fn step(&mut self, a: usize) -> Result<Step, String> {
            match a {
                2 => self.at += 1,
                3 => self.at = self.at.saturating_sub(1),
                _ => {}
            }
            self.t += 1;
            let post = self.at == 7;
            let truncated = !post && self.t >= 40;
            let final_obs = truncated.then(|| self.observe());
            if post || truncated {
                self.at = 0;
                self.t = 0;
            }
            Ok(Step {
                reward: self.gain * if post { 1.0 } else { -0.01 },
                shaping: 0.0,
                terminated: post,
                truncated,
                final_obs,
                obs: self.observe(),
                acc_violated: false,
                post,
            })
        }
    }

    fn params() -> PpoParams {
        PpoParams {
            learning_rate: 3e-3,
            n_steps: 256,
            batch_size: 64,
            n_epochs: 4,
            ..PpoParams::default()
        }
    }

    /// Trains one corridor policy per seed, all in one lane (updated together).
    fn train_corridors(seeds: &[u64], steps: u64) -> Vec<Policy> {
        train_corridors_paying(seeds, steps, 1.0, &params()).0
    }

    /// As `train_corridors`, in corridors paying `gain`, with PPO settings `p`; also gives each
    /// learner's log rows.
    fn train_corridors_paying(
        seeds: &[u64],
        steps: u64,
        gain: f32,
        p: &PpoParams,
    ) -> (Vec<Policy>, Vec<Vec<train::LogRow>>) {
        tch::set_num_threads(1);
        let mut envs: Vec<Corridor> = seeds.iter().map(|_| Corridor::paying(gain)).collect();
        let mut learners: Vec<Learner> = envs
            .iter_mut()
            .zip(seeds)
            .map(|(env, &seed)| {
                let ppo = Ppo::new(8, 6, p, seed);
                Learner::new(env, ppo, Rng::new(seed), 0, steps, 0, 0)
            })
            .collect();
        let mut rows: Vec<Vec<train::LogRow>> = vec![Vec::new(); seeds.len()];
        learn(&mut learners, &mut |i, l| {
            let row = l.row();
            rows[i].push(row.clone());
            assert_eq!(row.rollout, rows[i].len() as u64);
            Ok(())
        })
        .unwrap();
        assert!(rows
            .iter()
            .all(|r| r.len() as u64 == steps.div_ceil(p.n_steps as u64)));
        let policies = learners
            .iter()
            .map(|l| l.ppo.policy(tiny_policy(0, "").meta))
            .collect();
        (policies, rows)
    }

    fn train_corridor(seed: u64, steps: u64) -> Policy {
        train_corridors(&[seed], steps).pop().unwrap()
    }

    #[test]
    fn ppo_learns_the_corridor() {
        let policy = train_corridor(1, 12_000);
        let mut env = Corridor::new();
        let mut steps = 0;
        loop {
            let s = env.step(policy.greedy(&env.observe())).unwrap();
            steps += 1;
            if s.terminated || s.truncated {
                assert!(s.post, "the greedy policy reaches the end");
                break;
            }
        }
        assert_eq!(steps, 7, "by the shortest way");
    }

    #[test]
    fn reward_scale_only_rescales_what_ppo_learns_from() {
        // A corridor paying 1024 times as much, learned with reward_scale = 1/1024 (exact in
        // binary), is the plain corridor to PPO: the same policy, byte for byte. The log keeps the
        // rewards the environment paid.
        let scaled = PpoParams {
            reward_scale: 1.0 / 1024.0,
            ..params()
        };
        let (plain, plain_rows) = train_corridors_paying(&[6], 2048, 1.0, &params());
        let (big, big_rows) = train_corridors_paying(&[6], 2048, 1024.0, &scaled);
        assert_eq!(plain[0].to_bytes(), big[0].to_bytes());
        for (a, b) in plain_rows[0].iter().zip(&big_rows[0]) {
            assert!(
                (b.ep_rew_mean - 1024.0 * a.ep_rew_mean).abs()
                    < 1e-3 * b.ep_rew_mean.abs().max(1.0)
            );
            assert_eq!(a.ep_len_mean, b.ep_len_mean);
        }
        let (unscaled, _) = train_corridors_paying(&[6], 2048, 1024.0, &params());
        assert_ne!(unscaled[0].to_bytes(), big[0].to_bytes());
    }

    #[test]
    fn models_group_unless_their_update_settings_differ() {
        let p = params();
        let scaled = PpoParams {
            reward_scale: 0.001,
            ..params()
        };
        let faster = PpoParams {
            learning_rate: 1e-2,
            ..params()
        };
        let a = Ppo::new(8, 6, &p, 1);
        assert!(
            a.groups_with(&Ppo::new(8, 6, &scaled, 2)),
            "reward_scale acts on rollouts only"
        );
        assert!(!a.groups_with(&Ppo::new(8, 6, &faster, 2)));
        assert!(!a.groups_with(&Ppo::new(9, 6, &p, 2)));
    }

    #[test]
    fn initialisation_is_orthogonal() {
        let ppo = Ppo::new(137, 6, &PpoParams::default(), 11);
        let p = ppo.policy(tiny_policy(0, "").meta);
        let (w, _) = &p.actor.layers[0]; // [64, 137], gain sqrt 2: W W^T = 2 I
        for i in 0..64 {
            for j in 0..64 {
                let dot: f32 = (0..137).map(|k| w[i * 137 + k] * w[j * 137 + k]).sum();
                let want = if i == j { 2.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-4, "({i},{j}): {dot}");
            }
        }
        assert!(
            p.critic.layers[2].1.iter().all(|b| *b == 0.0),
            "biases start at zero"
        );
    }

    #[test]
    fn same_seed_same_policy() {
        let a = train_corridor(3, 1024);
        let b = train_corridor(3, 1024);
        let c = train_corridor(4, 1024);
        assert_eq!(a.to_bytes(), b.to_bytes());
        assert_ne!(a.to_bytes(), c.to_bytes());
    }

    #[test]
    fn a_policy_trained_beside_others_is_the_one_trained_alone() {
        // Updated together in one group, each model still gets exactly its own update.
        let together = train_corridors(&[3, 4, 5], 1000);
        for (seed, p) in [3, 4, 5].into_iter().zip(&together) {
            assert_eq!(
                p.to_bytes(),
                train_corridor(seed, 1000).to_bytes(),
                "seed {seed}"
            );
        }
    }

    /// A job of `short_nr_ee_chase`'s problem from `seed`.
    fn job<'m>(
        m: &'m Mission<Minecraft>,
        action: ActionId,
        cfg: &RlConfig,
        spec: &btc::spec::RlSpec,
        seed: u64,
    ) -> Job<'m, Minecraft> {
        Job {
            missions: vec![m],
            action,
            cfg: cfg.clone(),
            spec: spec.clone(),
            seed,
            restart: None,
        }
    }

    /// chase_cow's nr_ee problem with 256-step rollouts, on one libtorch thread.
    fn short_nr_ee_chase() -> (Mission<Minecraft>, ActionId, RlConfig, btc::spec::RlSpec) {
        tch::set_num_threads(1);
        let (m, p, bt) = mission(2);
        let chase = p.action_by_name("chase_cow").unwrap();
        let mut c = cfg(&p, chase, "nr_ee");
        c.ppo.n_steps = 256;
        let spec = btc::spec::specs(&p, &bt)
            .specs
            .into_iter()
            .find(|s| s.action == "chase_cow" && s.config == "nr_ee")
            .unwrap();
        (m, chase, c, spec)
    }

    #[test]
    fn training_resumes_from_its_checkpoint() {
        let (m, chase, c, spec) = short_nr_ee_chase();
        let dir = std::env::temp_dir().join(format!("btc-resume-{}", std::process::id()));
        let job = job(&m, chase, &c, &spec, 9);
        let train_to = |steps: u64| {
            train::train(
                std::slice::from_ref(&job),
                &[steps],
                &dir,
                None,
                train::Start::Resume,
                &mut |_, _, _| {},
            )
            .unwrap()
            .remove(0)
        };
        // Adam's step count goes on across the resume: one step per minibatch per epoch.
        let adam_steps = || {
            train::read_checkpoint(&train::checkpoint_path(&dir, "chase_cow.nr_ee"))
                .unwrap()
                .model
                .steps
        };
        let p = &job.cfg.ppo;
        let per_rollout = 256u64.div_ceil(p.batch_size as u64) * p.n_epochs as u64;
        let first = train_to(2560);
        assert_eq!((first.timesteps, first.resumed_from), (2560, 0));
        assert_eq!(adam_steps(), 10 * per_rollout);
        let second = train_to(5120);
        assert_eq!((second.timesteps, second.resumed_from), (5120, 2560));
        assert_eq!(adam_steps(), 20 * per_rollout);
        let ckpt = train::checkpoint_path(&dir, "chase_cow.nr_ee");
        let bytes = std::fs::read(&ckpt).unwrap();
        std::fs::write(&ckpt, &bytes[..bytes.len() - 5]).unwrap();
        let err = train::read_checkpoint(&ckpt).unwrap_err();
        assert!(err.contains("damaged"), "{err}");
        let rows = train::read_log(&train::log_path(&dir, "chase_cow.nr_ee"));
        assert_eq!(rows.len(), 20, "one log row per rollout, across the resume");
        assert!(rows
            .windows(2)
            .all(|w| w[1].timesteps == w[0].timesteps + 256));
        let saved = Policy::load(&btc::runtime::policy::policy_path(
            &dir,
            "chase_cow",
            "nr_ee",
        ))
        .unwrap();
        assert_eq!(
            saved.meta.fingerprint,
            btc::runtime::policy::fingerprint(
                &job.spec,
                VERSION,
                Some(&job.missions[0].scenario.contents())
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_resumed_run_ends_as_the_uninterrupted_run_byte_for_byte() {
        // Stopped at a checkpoint (here: a run asked for 10 rollouts, so its last checkpoint is
        // at 2,560 steps) and resumed, a run's policy, log and checkpoint are the uninterrupted
        // run's: the generators, the reward window, the episode in progress and the world all go on.
        let (m, chase, c, spec) = short_nr_ee_chase();
        let job = job(&m, chase, &c, &spec, 11);
        let base = std::env::temp_dir().join(format!("btc-resume-bytes-{}", std::process::id()));
        let train_to = |dir: &Path, steps: u64, start| {
            train::train(
                std::slice::from_ref(&job),
                &[steps],
                dir,
                Some(&dir.join("tb")),
                start,
                &mut |_, _, _| {},
            )
            .unwrap()
            .remove(0)
        };
        let (whole, parts) = (base.join("whole"), base.join("parts"));
        let w = train_to(&whole, 5120, train::Start::Fresh);
        train_to(&parts, 2560, train::Start::Fresh);
        // An event file no run of these rows wrote (another run's, say) is not kept.
        let events = |d: &Path| d.join("tb").join("chase_cow.nr_ee");
        std::fs::write(
            events(&parts).join("events.out.tfevents.0000000031.btc"),
            b"stale",
        )
        .unwrap();
        let p = train_to(&parts, 5120, train::Start::Resume);
        assert_eq!(p.resumed_from, 2560);
        assert_eq!(
            (w.episodes, w.best_mean_reward),
            (p.episodes, p.best_mean_reward)
        );
        for file in [
            "chase_cow.nr_ee.btp",
            "chase_cow.nr_ee.csv",
            "chase_cow.nr_ee.checkpoint.btp",
        ] {
            let read = |d: &Path| std::fs::read(d.join(file)).unwrap();
            assert!(read(&whole) == read(&parts), "{file} differs");
        }
        // TensorBoard's event files too: a chunk of 10 rollouts each.
        let listing = |d: &Path| {
            let mut names: Vec<String> = std::fs::read_dir(events(d))
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            names
        };
        assert_eq!(
            listing(&whole),
            [
                "events.out.tfevents.0000000001.btc",
                "events.out.tfevents.0000000011.btc"
            ]
        );
        assert_eq!(listing(&parts), listing(&whole));
        for name in listing(&whole) {
            let read = |d: &Path| std::fs::read(events(d).join(&name)).unwrap();
            assert!(read(&whole) == read(&parts), "{name} differs");
        }
        // A run resumed with the window of recent rewards lost would keep another best policy:
        // the kept one is the uninterrupted run's, at its own step count.
        let kept = Policy::load(&whole.join("chase_cow.nr_ee.btp")).unwrap();
        assert!(kept.meta.mean_reward != 0.0);
        // --fresh throws the checkpoint away and trains from 0 again, to the same bytes.
        let f = train_to(&parts, 5120, train::Start::Fresh);
        assert_eq!(f.resumed_from, 0);
        let read = |d: &Path| std::fs::read(d.join("chase_cow.nr_ee.btp")).unwrap();
        assert!(read(&whole) == read(&parts));
        // A damaged checkpoint is reported, not silently trained over.
        let ckpt = train::checkpoint_path(&parts, "chase_cow.nr_ee");
        let mut bytes = std::fs::read(&ckpt).unwrap();
        let at = bytes.len() - 9;
        bytes[at] ^= 1;
        std::fs::write(&ckpt, &bytes).unwrap();
        let e = train::train(
            std::slice::from_ref(&job),
            &[7680],
            &parts,
            None,
            train::Start::Resume,
            &mut |_, _, _| {},
        )
        .err()
        .unwrap();
        assert!(e.contains("damaged") && e.contains("--fresh"), "{e}");
        // A checkpoint whose checksum holds but whose reward window cannot be (1,000 episodes in
        // a window of 100) is refused, naming it.
        let f = train_to(&parts, 5120, train::Start::Fresh);
        assert_eq!(f.resumed_from, 0);
        let bytes = std::fs::read(&ckpt).unwrap();
        let (mut head, floats): (serde_json::Value, Vec<f32>) =
            btc::runtime::blob::read(&bytes, "btc-checkpoint 2", "").unwrap();
        head["learner"]["recent"] = serde_json::json!(vec![(1.0, 5); 1000]);
        head["learner"]["episodes"] = serde_json::json!(5000);
        std::fs::write(
            &ckpt,
            btc::runtime::blob::write("btc-checkpoint 2", &head, &floats),
        )
        .unwrap();
        let e = train::train(
            std::slice::from_ref(&job),
            &[7680],
            &parts,
            None,
            train::Start::Resume,
            &mut |_, _, _| {},
        )
        .err()
        .unwrap();
        assert!(
            e.contains("chase_cow.nr_ee.checkpoint.btp") && e.contains("holds 1000 of 5000"),
            "{e}"
        );
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn a_diverging_run_stops_with_an_error_and_keeps_its_last_good_policy() {
        let (m, chase, mut c, spec) = short_nr_ee_chase();
        // A learning rate no network survives: its losses or weights stop being numbers.
        c.ppo.learning_rate = 1e30;
        let job = job(&m, chase, &c, &spec, 5);
        let dir = std::env::temp_dir().join(format!("btc-diverge-{}", std::process::id()));
        let e = train::train(
            std::slice::from_ref(&job),
            &[25_600],
            &dir,
            None,
            train::Start::Fresh,
            &mut |_, _, _| {},
        )
        .expect_err("the run stops");
        assert!(e.contains("diverged"), "{e}");
        // It claims to keep exactly the files that are there, and what it keeps is whole and
        // finite (loading checks both).
        let best = btc::runtime::policy::policy_path(&dir, "chase_cow", "nr_ee");
        let ckpt = dir.join("chase_cow.nr_ee.checkpoint.btp");
        assert_eq!(e.contains("last good policy"), best.exists(), "{e}");
        assert_eq!(
            e.contains("and checkpoint") || e.contains("keeping the checkpoint"),
            ckpt.exists(),
            "{e}"
        );
        if best.exists() {
            Policy::load(&best).unwrap();
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_checkpoint_header_with_an_absurd_size_is_an_error_not_a_panic() {
        let (m, chase, c, spec) = short_nr_ee_chase();
        let job = job(&m, chase, &c, &spec, 6);
        let dir = std::env::temp_dir().join(format!("btc-ckpt-size-{}", std::process::id()));
        train::train(
            std::slice::from_ref(&job),
            &[2560],
            &dir,
            None,
            train::Start::Fresh,
            &mut |_, _, _| {},
        )
        .unwrap();
        let ckpt = train::checkpoint_path(&dir, "chase_cow.nr_ee");
        let bytes = std::fs::read(&ckpt).unwrap();
        // Rewrite the header's size with a consistent checksum, as a buggy or hostile writer might.
        let mut parts = bytes.splitn(4, |b| *b == b'\n');
        let (_, head, _, payload) = (
            parts.next().unwrap(),
            parts.next().unwrap(),
            parts.next().unwrap(),
            parts.next().unwrap(),
        );
        let head = String::from_utf8_lossy(head)
            .replace("\"params\":26764", &format!("\"params\":{}", 1u64 << 62));
        let floats: Vec<f32> = payload
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        let header: serde_json::Value = serde_json::from_str(&head).unwrap();
        std::fs::write(
            &ckpt,
            btc::runtime::blob::write("btc-checkpoint 2", &header, &floats),
        )
        .unwrap();
        let e = train::read_checkpoint(&ckpt).unwrap_err();
        assert!(e.contains("its header says"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn restarts_train_from_fresh_seeds_and_the_best_reward_is_kept() {
        let (m, chase, c, spec) = short_nr_ee_chase();
        let dir = std::env::temp_dir().join(format!("btc-restarts-{}", std::process::id()));
        let jobs: Vec<Job<Minecraft>> = (0..3)
            .map(|r| Job {
                missions: vec![&m],
                action: chase,
                cfg: c.clone(),
                spec: spec.clone(),
                seed: train::restart_seed(9, r),
                restart: Some(r),
            })
            .collect();
        let sums = train::train(
            &jobs,
            &[2560; 3],
            &dir,
            None,
            train::Start::Resume,
            &mut |_, _, _| {},
        )
        .unwrap();
        let load = |stem: &str| Policy::load(&dir.join(format!("{stem}.btp"))).unwrap();
        let runs: Vec<Policy> = (0..3)
            .map(|r| load(&train::stem("chase_cow", "nr_ee", Some(r))))
            .collect();
        assert_eq!(
            runs[0].meta.seed, 9,
            "the first restart is the run's own seed"
        );
        assert!(runs[1].meta.seed != 9 && runs[2].meta.seed != runs[1].meta.seed);
        assert!(runs[0].to_bytes() != runs[1].to_bytes());
        let tried: Vec<(u32, f64)> = (0..3)
            .map(|r| (r, sums[r as usize].best_mean_reward.unwrap()))
            .collect();
        let merits: Vec<(u32, Merit)> = tried.iter().map(|&(r, b)| (r, Merit::Reward(b))).collect();
        let kept = train::keep_best(&dir, "chase_cow", "nr_ee", &merits).unwrap();
        let best = tried.iter().map(|t| t.1).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(tried[kept as usize].1, best);
        assert_eq!(
            load("chase_cow.nr_ee").to_bytes(),
            runs[kept as usize].to_bytes()
        );
        let log = |stem: &str| std::fs::read(train::log_path(&dir, stem)).unwrap();
        assert_eq!(
            log("chase_cow.nr_ee"),
            log(&train::stem("chase_cow", "nr_ee", Some(kept)))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// `short_nr_ee_chase` evaluated every 768 steps on 6 greedy episodes, the policy kept by them.
    fn evaluated_chase() -> (Mission<Minecraft>, ActionId, RlConfig, btc::spec::RlSpec) {
        let (m, chase, mut c, mut spec) = short_nr_ee_chase();
        c.eval = btc::ir::EvalSettings {
            every: Some(768),
            episodes: 6,
            pick: btc::options::Pick::Greedy,
            keep: btc::ir::Keep::Eval,
        };
        spec.evaluation = Some(btc::spec::EvalSpec {
            every: 768,
            episodes: 6,
            decisions: btc::options::Pick::Greedy,
            keep: btc::ir::Keep::Eval,
        });
        (m, chase, c, spec)
    }

    #[test]
    fn evaluations_are_logged_and_choose_the_kept_policy_and_a_resumed_run_chooses_the_same() {
        let (m, chase, c, spec) = evaluated_chase();
        let job = job(&m, chase, &c, &spec, 5);
        let base = std::env::temp_dir().join(format!("btc-eval-{}", std::process::id()));
        let train_to = |dir: &Path, steps: u64| {
            train::train(
                std::slice::from_ref(&job),
                &[steps],
                dir,
                Some(&dir.join("tb")),
                train::Start::Resume,
                &mut |_, _, _| {},
            )
            .unwrap()
            .remove(0)
        };
        let (whole, parts) = (base.join("whole"), base.join("parts"));
        let w = train_to(&whole, 3072);
        let text = std::fs::read_to_string(whole.join("chase_cow.nr_ee.csv")).unwrap();
        let header = text.lines().next().unwrap();
        assert!(
            header.ends_with(",eval_success_rate,eval_acc_violation_rate,eval_ep_len_mean"),
            "{header}"
        );
        let rows = train::read_log(&whole.join("chase_cow.nr_ee.csv"));
        assert_eq!(rows.len(), 12);
        // After the rollouts that reach 768, 1536, 2304 and 3072 steps.
        let evaluated: Vec<u64> = rows
            .iter()
            .filter(|r| r.eval.is_some())
            .map(|r| r.timesteps)
            .collect();
        assert_eq!(evaluated, [768, 1536, 2304, 3072]);
        for line in text.lines().skip(1) {
            let evaluated_here = !line.ends_with(",,,");
            let t: u64 = line.split(',').nth(1).unwrap().parse().unwrap();
            assert_eq!(evaluated_here, evaluated.contains(&t), "{line}");
        }
        // The kept policy is the one evaluated best (the earliest of equals), with its row's reward.
        let best = rows
            .iter()
            .filter(|r| r.eval.is_some())
            .reduce(|b, r| {
                if r.eval.unwrap().better_than(&b.eval.unwrap()) {
                    r
                } else {
                    b
                }
            })
            .unwrap();
        let kept = Policy::load(&whole.join("chase_cow.nr_ee.btp")).unwrap();
        assert_eq!(kept.meta.timesteps, best.timesteps);
        // (The log prints rewards to 4 decimals.)
        let shown = |x: f64| format!("{x:.4}");
        assert_eq!(shown(kept.meta.mean_reward), shown(best.ep_rew_mean));
        assert_eq!(w.best_eval, best.eval);
        assert_eq!(w.best_mean_reward.map(shown), Some(shown(best.ep_rew_mean)));
        assert_eq!(w.merit(btc::ir::Keep::Eval), best.eval.map(Merit::Eval));
        // The evaluation's figures are shares of 6 episodes and ticks no longer than the scenario's.
        for r in &rows {
            if let Some(e) = r.eval {
                for share in [e.success_rate, e.acc_violation_rate] {
                    assert!(((share * 6.0).round() - share * 6.0).abs() < 1e-3, "{e:?}");
                }
                assert!(e.ep_len_mean > 0.0, "{e:?}");
            }
        }
        // TensorBoard gets the evaluations under SB3's `eval/` tags.
        let events = std::fs::read(
            whole
                .join("tb/chase_cow.nr_ee")
                .join("events.out.tfevents.0000000001.btc"),
        )
        .unwrap();
        let has = |tag: &str| events.windows(tag.len()).any(|w| w == tag.as_bytes());
        assert!(has("eval/success_rate") && has("eval/mean_ep_length"));
        // Trained to 2,560 steps, between evaluations, and then on: the same files, byte for byte
        // (the best evaluation so far travels in the checkpoint).
        train_to(&parts, 2560);
        let p = train_to(&parts, 3072);
        assert_eq!(p.resumed_from, 2560);
        for file in [
            "chase_cow.nr_ee.btp",
            "chase_cow.nr_ee.csv",
            "chase_cow.nr_ee.checkpoint.btp",
        ] {
            let read = |d: &Path| std::fs::read(d.join(file)).unwrap();
            assert!(read(&whole) == read(&parts), "{file} differs");
        }
        // A finished folder is taken as it is by a sweep's merge: its log agrees with its kept policy.
        assert!(matches!(
            train::held(&whole, &job, 3072).unwrap(),
            train::Held::Finished(..)
        ));
        // Trained in one lane beside a run of the same seed without evaluations: the evaluated
        // run's files are those it has alone, and the evaluations changed no update (the two end
        // with the same weights).
        let mut plain_cfg = c.clone();
        plain_cfg.eval = btc::ir::EvalSettings::default();
        let mut plain_spec = spec.clone();
        plain_spec.evaluation = None;
        plain_spec.config = "plain".into();
        let lane_job = |cfg: &RlConfig, spec: &btc::spec::RlSpec| Job {
            missions: vec![&m],
            action: chase,
            cfg: cfg.clone(),
            spec: spec.clone(),
            seed: 5,
            restart: None,
        };
        let lane = base.join("lane");
        train::train(
            &[lane_job(&c, &spec), lane_job(&plain_cfg, &plain_spec)],
            &[3072, 3072],
            &lane,
            None,
            train::Start::Resume,
            &mut |_, _, _| {},
        )
        .unwrap();
        for file in ["chase_cow.nr_ee.btp", "chase_cow.nr_ee.csv"] {
            let read = |d: &Path| std::fs::read(d.join(file)).unwrap();
            assert!(read(&whole) == read(&lane), "{file} differs in a lane");
        }
        let weights = |stem: &str| {
            train::read_checkpoint(&train::checkpoint_path(&lane, stem))
                .unwrap()
                .model
                .theta
        };
        assert_eq!(weights("chase_cow.nr_ee"), weights("chase_cow.plain"));
        // A run that would never be evaluated cannot keep a policy by evaluation.
        let err = train::train(
            std::slice::from_ref(&job),
            &[512],
            &base.join("short"),
            None,
            train::Start::Resume,
            &mut |_, _, _| {},
        )
        .unwrap_err();
        assert!(err.contains("never evaluated"), "{err}");
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn with_keep_eval_the_restart_evaluated_best_is_kept() {
        let (m, chase, c, spec) = evaluated_chase();
        let dir = std::env::temp_dir().join(format!("btc-eval-restarts-{}", std::process::id()));
        let jobs: Vec<Job<Minecraft>> = (0..3)
            .map(|r| Job {
                restart: Some(r),
                ..job(&m, chase, &c, &spec, train::restart_seed(21, r))
            })
            .collect();
        let sums = train::train(
            &jobs,
            &[1536; 3],
            &dir,
            None,
            train::Start::Resume,
            &mut |_, _, _| {},
        )
        .unwrap();
        let tried: Vec<(u32, Merit)> = (0..3)
            .map(|r| (r, sums[r as usize].merit(btc::ir::Keep::Eval).unwrap()))
            .collect();
        let kept = train::keep_best(&dir, "chase_cow", "nr_ee", &tried).unwrap();
        for (r, m) in &tried {
            assert!(
                !m.better_than(&tried[kept as usize].1),
                "restart {r} did better"
            );
            if *r < kept {
                assert!(
                    tried[kept as usize].1.better_than(m),
                    "an earlier equal restart"
                );
            }
        }
        let read = |stem: &str| std::fs::read(dir.join(format!("{stem}.btp"))).unwrap();
        assert_eq!(
            read("chase_cow.nr_ee"),
            read(&train::stem("chase_cow", "nr_ee", Some(kept)))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn an_episode_env_is_the_training_env_one_episode_at_a_time() {
    let tree = compiled_minecraft();
    let p = &tree.program;
    let worlds = btc::Worlds::embedded();
    let driver = worlds.of(p).unwrap();
    let make = |seed| {
        driver
            .episode_env(&tree, "chase_cow", "nr_ee", None, seed)
            .unwrap()
    };
    let (m, _, _) = mission(2);
    let chase = p.action_by_name("chase_cow").unwrap();
    let mut reference = TrainEnv::new(&m, chase, cfg(p, chase, "nr_ee"), 7).unwrap();
    let mut env = make(3);
    assert_eq!(env.reset(Some(7)).unwrap(), reference.observe());
    let mut rng = btc::rng::Rng::new(1);
    let (mut ends, mut final_obs) = (0, 0);
    for _ in 0..20_000 {
        let a = rng.below(6) as usize;
        let (s, r) = (env.step(a).unwrap(), reference.step(a).unwrap());
        assert_eq!(
            (s.reward, s.terminated, s.truncated),
            (r.reward, r.terminated, r.truncated)
        );
        assert_eq!(s.obs, r.obs);
        if s.terminated || s.truncated {
            ends += 1;
            final_obs += s.final_obs.is_some() as u32;
            // After an end, `reset()` is where the training env already is.
            assert_eq!(env.reset(None).unwrap(), r.obs);
        }
    }
    assert!(
        ends > 10 && final_obs == ends,
        "{ends} ends, {final_obs} with a final observation"
    );
    // A reset mid-episode starts the next world; a seeded one, always the same world.
    let first = reference_first(&m, p, chase);
    env.step(0).unwrap();
    assert_ne!(env.reset(None).unwrap(), first);
    assert_eq!(make(9).reset(Some(7)).unwrap(), first);
    assert_eq!(env.reset(Some(7)).unwrap(), first);
    assert!(env.step(6).is_err(), "outside the action space");
    assert!(driver
        .episode_env(&tree, "eat_cow", "nr_ee", None, 0)
        .is_err());
}

fn reference_first(m: &Mission<Minecraft>, p: &btc::ir::Program, chase: ActionId) -> Vec<f32> {
    TrainEnv::new(m, chase, cfg(p, chase, "nr_ee"), 7)
        .unwrap()
        .observe()
}

#[test]
fn external_policies_act_as_the_trained_ones_they_wrap() {
    use btc::eval::{Configs, EvalOptions};
    use btc::runtime::{ExternalPolicy, Pick};
    struct Greedy(Policy);
    impl ExternalPolicy for Greedy {
        fn pick(&self, obs: &[f32]) -> usize {
            self.0.greedy(obs)
        }
    }
    let tree = compiled_minecraft();
    let p = &tree.program;
    let worlds = btc::Worlds::embedded();
    let driver = worlds.of(p).unwrap();
    let scenario = btc::options::ScenarioRef::Numbered(2);
    let places =
        |dir: &str| btc::project::places(&tree.path, p, &scenario, Some(dir.into())).unwrap();
    let o = EvalOptions::new(places("policies/minecraft"))
        .episodes(60)
        .unwrap()
        .seed(5)
        .configs(Configs::One("nr_ee".into()))
        .pick(Pick::Greedy);
    let chase = Greedy(Policy::load(Path::new("policies/minecraft/chase_cow.nr_ee.btp")).unwrap());
    let outside = driver
        .evaluate_external(&tree, &o, &[("chase_cow", &chase)])
        .unwrap();
    let inside = driver.evaluate(&tree, &o, None, None).unwrap();
    assert_eq!(outside.report.rows, inside.report.rows);
    let err = |policies: &[(&str, &dyn ExternalPolicy)], o: &EvalOptions| {
        driver.evaluate_external(&tree, o, policies).err().unwrap()
    };
    assert!(err(&[("eat_cow", &chase)], &o).contains("not a learned action"));
    let all = o.clone().configs(Configs::All);
    assert!(err(&[("chase_cow", &chase)], &all).contains("one configuration"));
    let elsewhere = EvalOptions::new(places("target/no-such-folder"))
        .episodes(60)
        .unwrap()
        .seed(5)
        .configs(Configs::One("nr_ee".into()))
        .pick(Pick::Greedy);
    assert!(
        err(&[("chase_cow", &chase)], &elsewhere).contains("no trained policy for defeat_hostile")
    );
}

/// `shaping = -dist(cow)` adds `gamma * phi(s') - phi(s)` to each of the learner's transitions, with
/// `phi(s')` the potential where the learner acts next, and 0 at a terminal state; the world runs
/// the same with and without it.
#[test]
fn shaping_adds_the_potential_difference_to_each_transition() {
    let dir = std::env::temp_dir().join(format!("btc-shaping-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tree = dir.join("shaped.bts");
    let actions = std::fs::canonicalize("actions/minecraft.bts").unwrap();
    std::fs::write(
        &tree,
        format!(
            "world minecraft\nuse \"{}\"\ngoal safe_from_fire, safe_from_hostiles, not_hungry\n\
             learn {{\n  action chase_cow {{ scenario = 2  shaping = -dist(cow) }}\n  config standard {{ m_acc = 0 }}\n}}\n",
            actions.display()
        ),
    )
    .unwrap();
    let c = btc::compile_file(&tree).unwrap();
    let (p, bt) = c.output.unwrap();
    let m = Mission::<Minecraft>::new(&p, &bt, scenario(2)).unwrap();
    let chase = p.action_by_name("chase_cow").unwrap();
    let shaped = cfg(&p, chase, "standard");
    assert_eq!(shaped.shaping.as_ref().unwrap().source, "-dist(cow)");
    let mut plain = shaped.clone();
    plain.shaping = None;
    let (sensor, _) = VOCABULARY.sensor("dist").unwrap();
    let cow = 2; // `entity`: fire, hostile, cow, ...
    let slot = VOCABULARY.slot(sensor, cow).0 as usize;
    let phi = |env: &TrainEnv<Minecraft>| -btc::world::World::sensors(env.world())[slot];
    let gamma = shaped.ppo.gamma;
    let mut a = TrainEnv::new(&m, chase, shaped, 9).unwrap();
    let mut b = TrainEnv::new(&m, chase, plain, 9).unwrap();
    let (mut checked, mut ends) = (0, 0);
    for k in 0..400 {
        if k % 50 == 49 {
            // The cow next to the agent: this step reaches the postcondition, a terminal state.
            for env in [&mut a, &mut b] {
                let me = env.world().agent.pos;
                env.world_mut().cows[0].pos = Pos::new(me.x + 1, me.z);
            }
        }
        let before = phi(&a);
        let action = [2, 0, 2, 1, 2, 2, 3][k % 7];
        let (sa, sb) = (a.step(action).unwrap(), b.step(action).unwrap());
        assert_eq!(sa.obs, sb.obs, "the same world either way");
        assert_eq!((sa.terminated, sa.truncated), (sb.terminated, sb.truncated));
        if sa.truncated {
            continue;
        }
        let next = if sa.terminated { 0.0 } else { phi(&a) };
        ends += sa.terminated as u32;
        let want = sb.reward as f64 + gamma * next - before;
        // The step says which part of its reward is shaping, for the log's unshaped return.
        assert!((sa.shaping as f64 - (gamma * next - before)).abs() < 1e-3);
        assert_eq!(sb.shaping, 0.0);
        assert!(
            (sa.reward as f64 - want).abs() < 1e-3,
            "step {k}: {} != {want}",
            sa.reward
        );
        checked += 1;
    }
    assert!(checked > 300 && ends > 0, "{checked} steps, {ends} ends");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `scenario = [1, 2]`: each world of a training stream is drawn from one of the missions, by
/// its seed: both scenarios come up, the same seed draws the same ones, and one scenario alone
/// is the stream it always was.
#[test]
fn a_scenario_list_draws_each_world_from_the_seed() {
    let (p, bt) = minecraft();
    let (m1, m2) = (
        Mission::<Minecraft>::new(&p, &bt, scenario(1)).unwrap(),
        Mission::<Minecraft>::new(&p, &bt, scenario(2)).unwrap(),
    );
    let fight = p.action_by_name("defeat_hostile").unwrap();
    let c = cfg(&p, fight, "standard");
    let drawn = |missions: Vec<&Mission<Minecraft>>, seed: u64| {
        let mut env = TrainEnv::across(missions, fight, c.clone(), seed).unwrap();
        let mut names = vec![env.scenario_name().to_string()];
        let mut first_obs = vec![env.observation()];
        for _ in 0..16 {
            env.next_world().unwrap();
            names.push(env.scenario_name().to_string());
            first_obs.push(env.observation());
        }
        (names, first_obs)
    };
    let (names, _) = drawn(vec![&m1, &m2], 3);
    let (one, two) = (m1.scenario.name(), m2.scenario.name());
    assert!(
        names.iter().any(|n| n == one) && names.iter().any(|n| n == two),
        "{names:?}"
    );
    assert_eq!(drawn(vec![&m1, &m2], 3), drawn(vec![&m1, &m2], 3));
    assert_ne!(drawn(vec![&m1, &m2], 3).0, drawn(vec![&m1, &m2], 4).0);
    // One mission: the stream `TrainEnv::new` gives.
    let mut alone = TrainEnv::new(&m1, fight, c.clone(), 3).unwrap();
    let (_, obs) = drawn(vec![&m1], 3);
    assert_eq!(alone.observation(), obs[0]);
    alone.next_world().unwrap();
    assert_eq!(alone.observation(), obs[1]);
}
