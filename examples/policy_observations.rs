//! Observations a trained minecraft policy meets in real episodes, with the logits and value btc's
//! own inference gives for each: one JSON line `{"obs":[…],"logits":[…],"value":[v]}` per step, for checking an
//! exported model against btc (`scripts/test-onnx.sh`).
//! `cargo run --example policy_observations -- TREE POLICY.btp STEPS [SEED]`.

use btc::rl::env::{Env, TrainEnv};
use btc::runtime::policy::Policy;
use btc::runtime::Mission;
use btc::world::minecraft::Minecraft;
use std::io::Write;
use std::path::Path;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [tree, policy, steps, rest @ ..] = args.as_slice() else {
        return Err("usage: policy_observations TREE POLICY.btp STEPS [SEED]".into());
    };
    let steps: usize = steps.parse().map_err(|_| "STEPS: a number")?;
    let seed: u64 = rest.first().and_then(|s| s.parse().ok()).unwrap_or(0);
    let tree = Path::new(tree);
    let c = btc::compile_file(tree)?;
    if c.has_errors() {
        return Err(c.render_diags(btc::diag::Paint::Plain));
    }
    let (p, bt) = c.output.expect("no errors, so a program");
    let policy = Policy::load(Path::new(policy))?;
    let action = p
        .action_by_name(&policy.meta.action)
        .ok_or_else(|| format!("the tree has no action `{}`", policy.meta.action))?;
    let cfg = p
        .learned(action)
        .and_then(|l| l.configs.iter().find(|c| c.name == policy.meta.config))
        .ok_or_else(|| format!("no configuration `{}`", policy.meta.config))?
        .clone();
    if cfg.scenarios.is_empty() {
        return Err("the learn block names no scenario".into());
    }
    let missions = cfg
        .scenarios
        .iter()
        .map(|n| {
            let world = &btc::world::minecraft::VOCABULARY;
            let scenario = btc::project::training_scenario::<Minecraft>(tree, world, n)?;
            Mission::new(&p, &bt, scenario)
        })
        .collect::<Result<Vec<Mission<Minecraft>>, String>>()?;
    let mut env = TrainEnv::across(missions.iter().collect(), action, cfg, seed)?;
    let mut rng = btc::rng::Rng::new(seed);
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for _ in 0..steps {
        let obs = env.observe();
        let logits = policy.actor.forward(&obs);
        let value = policy.critic.forward(&obs);
        let line = serde_json::json!({ "obs": obs, "logits": logits, "value": value });
        writeln!(out, "{line}").map_err(|e| e.to_string())?;
        let (a, _) = policy.sample(&obs, &mut rng);
        env.step(a)?;
    }
    out.flush().map_err(|e| e.to_string())
}
