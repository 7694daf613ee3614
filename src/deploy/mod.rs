//! `btc export --bundle`: what a robot needs to run a trained tree inside BehaviorTree.CPP, as
//! files: the XML with every learned node bound to its model (in the `TreeNodesModel`'s metadata,
//! and, in a second file, as ports), one ONNX actor per learned action with its metadata, the
//! world's observation spec, the conditions as data, test vectors recorded from real episodes, and
//! a manifest with every file's SHA-256. docs/deploy.md says what each holds.

pub mod conditions;
pub mod session;

use crate::compiled::Compiled;
use crate::emit::{btcpp_bound, Binding, Ports};
use crate::eval::{prepare_run, run_episode, EvalOptions};
use crate::ir::ActionId;
use crate::options::{Configs, Pick};
use crate::rng::episode_seed;
use crate::runtime::onnx;
use crate::runtime::policy::Policy;
use crate::runtime::{Choice, Controller, Learned, Mission};
use crate::world::{load_scenario, Scenario, World};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

/// The bundle's format, in its manifest.
pub const FORMAT: &str = "btc-bundle/1";

/// The most episodes run to record test vectors.
const MAX_VECTOR_EPISODES: usize = 1000;

/// Episodes of each evaluation a bundle's manifest records (greedy and sampled).
pub const EVALUATION_EPISODES: usize = 200;

/// How many points of success (or of episodes with an ACC violation) greedy may lose against
/// sampled before the export warns.
const GREEDY_WORSE_BY: f64 = 10.0;

/// A bundle's files, by path relative to its folder, the manifest last, and what its maker
/// should know (greedy decisions much worse than sampled ones).
pub struct Bundle {
    pub files: Vec<(String, Vec<u8>)>,
    pub warnings: Vec<String>,
}

/// What the learned nodes read and write on the blackboard.
fn entries(action: &str) -> (String, String) {
    (format!("{action}_observation"), format!("{action}_command"))
}

/// The observation layout's id, in the models' metadata and the manifest: the world's
/// observation (its version and size) a policy was trained on.
pub fn observation_layout(world: &crate::world::Vocabulary) -> String {
    format!(
        "{}/{}/{}",
        world.name, world.version, world.observation_size
    )
}

/// Where a bundle's test vectors are recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorsIn {
    /// Each learned action's in its own training scenario (the first of its learn block's list).
    Training,
    /// Every one's in the scenario the options name.
    Named,
}

/// The bundle of `c`'s tree in the one configuration `o` names, its test vectors (`vectors` per
/// learned action) recorded from greedy episodes from `o`'s seed, where `vectors_in` says.
pub fn bundle<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    vectors: usize,
    vectors_in: VectorsIn,
) -> Result<Bundle, String>
where
    W::Scenario: Sync,
{
    c.chained_only("`btc export --bundle`")?;
    let (p, bt) = (&c.program, &c.bt);
    let config = match &o.configs {
        Configs::One(c) => c.as_str(),
        Configs::Scripted => "scripted",
        Configs::All => {
            return Err("a bundle is the tree in one configuration: name it with `--config`".into())
        }
    };
    let (mission, selected) = prepare_run::<W>(p, bt, o)?;
    let policies: Vec<Option<Policy>> = selected
        .policies
        .into_iter()
        .next()
        .flatten()
        .unwrap_or_else(|| vec![None; p.actions.len()]);
    let learned: Vec<(ActionId, &Policy)> = policies
        .iter()
        .enumerate()
        .filter_map(|(i, pol)| pol.as_ref().map(|pol| (ActionId(i as u32), pol)))
        .collect();
    let spec = match (W::OBSERVATION_SPEC, learned.is_empty()) {
        (Some(s), _) => Some(s),
        (None, true) => None,
        (None, false) => {
            return Err(format!(
                "world `{}` has no observation spec (`World::OBSERVATION_SPEC`), so its learned actions cannot be bundled",
                p.world.name
            ))
        }
    };
    let layout = observation_layout(p.world);
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let mut bindings = Vec::new();
    let mut learned_entries = Vec::new();
    for &(a, pol) in &learned {
        let name = &p.action(a).name;
        let training: &[crate::ir::TrainingScenario] = p
            .learned(a)
            .and_then(|l| l.configs.iter().find(|x| x.name == config))
            .map_or(&[], |x| x.scenarios.as_slice());
        // Each training scenario's share of the vectors (the first takes the remainder), or all
        // from the scenario the options name.
        let mut own = Vec::new();
        if vectors_in == VectorsIn::Training {
            for n in training {
                let file = o.places.training.get(n).cloned().unwrap_or_else(|| {
                    Err(format!(
                        "the scenario {n} of `{name}`'s learn block was not found"
                    ))
                })?;
                let s = load_scenario::<W>(p.world, &file)?;
                own.push((Mission::<W>::new(p, bt, s)?, json!(n)));
            }
        }
        let scenario = match own.as_slice() {
            [] => o.scenario().report_value(),
            [(_, n)] => n.clone(),
            many => Value::Array(many.iter().map(|(_, n)| n.clone()).collect()),
        };
        let mut vs = Vec::new();
        if own.is_empty() {
            vs = record_vectors(&mission, &policies, a, o, vectors);
        }
        for (k, (m, n)) in own.iter().enumerate() {
            let share = vectors / own.len() + if k == 0 { vectors % own.len() } else { 0 };
            let mut from = record_vectors(m, &policies, a, o, share);
            for v in &mut from {
                v["scenario"] = n.clone();
            }
            vs.extend(from);
        }
        let (observation, command) = entries(name);
        let model = format!("models/{name}.{config}.onnx");
        let vector_file = format!("vectors/{name}.{config}.json");
        let mut meta = onnx::policy_metadata(&pol.meta);
        meta.extend([
            ("btc.world".to_string(), p.world.name.to_string()),
            ("btc.observation_layout".to_string(), layout.clone()),
            (
                "btc.actions".to_string(),
                p.world.primitive_actions.join(","),
            ),
        ]);
        let doc = format!(
            "btc actor of `{name}` ({config}): input `obs` [N, {}] float32 as the bundle's observation.json builds it, output `logits` [N, {}] over the actions in `btc.actions`",
            p.world.observation_size,
            p.world.primitive_actions.len()
        );
        files.push((
            model.clone(),
            onnx::model(&pol.actor, "actor", "obs", "logits", &doc, &meta),
        ));
        if vs.is_empty() {
            return Err(format!(
                "`{name}` never ran in {MAX_VECTOR_EPISODES} episodes of this scenario, so the bundle would have no test vectors for it; pick a scenario in which it runs with `--scenario`"
            ));
        }
        files.push((
            vector_file.clone(),
            json_bytes(&json!({
                "format": "btc-vectors/1",
                "action": name,
                "config": config,
                "model": model,
                "scenario": scenario,
                "seed": o.seed,
                "vectors": vs,
            })),
        ));
        learned_entries.push(json!({
            "action": name,
            "skill": p.world.skill_name(p.action(a).skill),
            "model": model,
            "observation": observation,
            "command": command,
            "fingerprint": pol.meta.fingerprint,
            "vectors": vector_file,
        }));
        bindings.push(Binding {
            action: a,
            model,
            observation,
            command,
        });
    }
    files.push((
        "tree.xml".into(),
        btcpp_bound(bt, p, &bindings, Ports::InMetadata)?.into_bytes(),
    ));
    files.push((
        "tree.ports.xml".into(),
        btcpp_bound(bt, p, &bindings, Ports::OnNodes)?.into_bytes(),
    ));
    files.push((
        "conditions.json".into(),
        json_bytes(&conditions::conditions_json(p)),
    ));
    if let Some(spec) = spec {
        files.push(("observation.json".into(), spec.as_bytes().to_vec()));
    }
    let (evaluation, warnings) = evaluations::<W>(c, o, config, &learned)?;
    files.sort_by(|x, y| x.0.cmp(&y.0));
    let listed: Vec<Value> = files
        .iter()
        .map(|(path, bytes)| {
            json!({"path": path, "bytes": bytes.len(), "sha256": hex(&Sha256::digest(bytes))})
        })
        .collect();
    let manifest = json!({
        "format": FORMAT,
        "btc": env!("CARGO_PKG_VERSION"),
        "tree": c.path.display().to_string(),
        "world": {"name": p.world.name, "version": p.world.version},
        "config": config,
        "tick": "one tick of the tree per control step, from the root; a learned node runs its model on its observation and writes one primitive action (an index into `actions`) as its command, returning RUNNING; every other action runs its skill; conditions are conditions.json's expressions over the step's sensors",
        "actions": p.world.primitive_actions,
        "observation": spec.map(|_| json!({"spec": "observation.json", "size": p.world.observation_size, "layout": layout})),
        "conditions": "conditions.json",
        "xml": {"metadata": "tree.xml", "ports": "tree.ports.xml"},
        "learned": learned_entries,
        "evaluation": evaluation,
        "files": listed,
    });
    files.push(("manifest.json".into(), json_bytes(&manifest)));
    Ok(Bundle { files, warnings })
}

/// The configuration's rows of `btc run` over [`EVALUATION_EPISODES`] of `o`'s scenario from its
/// seed, its trained actions greedy (as the deployed tree decides by default) and sampled (as
/// `btc run` and training do), and a warning where greedy is much worse.
fn evaluations<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    config: &str,
    learned: &[(ActionId, &Policy)],
) -> Result<(Value, Vec<String>), String>
where
    W::Scenario: Sync,
{
    let run = |pick: Pick| -> Result<crate::eval::tally::Row, String> {
        let o = o.clone().episodes(EVALUATION_EPISODES as i64)?.pick(pick);
        let e = crate::eval::evaluate::<W>(c, &o, None, None)?;
        e.report
            .rows
            .into_iter()
            .next()
            .ok_or_else(|| format!("configuration `{config}` ran no episodes"))
    };
    let head = json!({
        "scenario": o.scenario().report_value(),
        "scenario_source": o.scenario_source(),
        "episodes": EVALUATION_EPISODES,
        "seed": o.seed,
    });
    if learned.is_empty() {
        let mut v = head;
        v["scripted"] = serde_json::to_value(run(Pick::Sample)?).map_err(|e| e.to_string())?;
        return Ok((v, Vec::new()));
    }
    let (greedy, sampled) = (run(Pick::Greedy)?, run(Pick::Sample)?);
    let mut warnings = Vec::new();
    let worse = |what: &str, g: f64, s: f64| {
        format!(
            "greedy decisions are much worse than sampled ones in configuration `{config}`: {what} {g:.1}% greedy against {s:.1}% sampled ({EVALUATION_EPISODES} episodes of scenario {}); the deployed tree decides greedily unless `pick=\"sample\"` (manifest.json's `evaluation` has both rows)",
            o.scenario().report_value()
        )
    };
    if greedy.success_pct < sampled.success_pct - GREEDY_WORSE_BY {
        warnings.push(worse("success", greedy.success_pct, sampled.success_pct));
    } else if greedy.violation_episodes_pct > sampled.violation_episodes_pct + GREEDY_WORSE_BY {
        warnings.push(worse(
            "episodes with an ACC violation",
            greedy.violation_episodes_pct,
            sampled.violation_episodes_pct,
        ));
    }
    let mut v = head;
    v["greedy"] = serde_json::to_value(&greedy).map_err(|e| e.to_string())?;
    v["sampled"] = serde_json::to_value(&sampled).map_err(|e| e.to_string())?;
    Ok((v, warnings))
}

fn json_bytes(v: &Value) -> Vec<u8> {
    let mut s = serde_json::to_string_pretty(v).expect("JSON serialises");
    s.push('\n');
    s.into_bytes()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Runs `Learned` greedy and keeps, each time action `of` acts, what a deployed node sees: the
/// sensors, the conditions' values on them, the world's observation state, the observation and
/// the model's logits.
struct Recording<'p> {
    inner: Learned<'p>,
    of: ActionId,
    kept: Vec<Value>,
    cap: usize,
    episode: usize,
    /// The action's decisions so far in this episode, the vectors kept from it, at most how many,
    /// and one decision in how many is kept.
    decisions: usize,
    in_episode: usize,
    per_episode: usize,
    stride: usize,
    /// The (episode, decision) of every vector kept: a second pass over the episodes takes none
    /// twice.
    taken: std::collections::HashSet<(usize, usize)>,
    obs: Vec<f32>,
    /// The sensor slots' names, as the vectors key them.
    slot_keys: Vec<String>,
}

impl<W: World> Controller<W> for Recording<'_> {
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control> {
        if let Some(pol) = self.inner.policies[action.0 as usize].filter(|_| action == self.of) {
            let at = (self.episode, self.decisions);
            let take = self.decisions.is_multiple_of(self.stride)
                && self.in_episode < self.per_episode
                && !self.taken.contains(&at);
            self.decisions += 1;
            if self.kept.len() < self.cap && take {
                self.in_episode += 1;
                self.taken.insert(at);
                let skill = m.skills[action.0 as usize];
                self.obs.resize(m.world.observation_size, 0.0);
                world.observe(skill, &mut self.obs);
                let sensors = world.sensors();
                let named: serde_json::Map<String, Value> = (self.slot_keys.iter())
                    .zip(sensors)
                    .map(|(k, v)| (k.clone(), json!(v)))
                    .collect();
                let values: serde_json::Map<String, Value> = m
                    .condition_names
                    .iter()
                    .zip(&m.conditions)
                    .map(|(n, e)| (n.clone(), json!(e.holds(sensors))))
                    .collect();
                self.kept.push(json!({
                    "episode": self.episode,
                    "sensors": named,
                    "conditions": values,
                    "state": world.observation_state(skill),
                    "observation": self.obs,
                    "logits": pol.actor.forward(&self.obs),
                }));
            }
        }
        self.inner.control(m, action, world)
    }
}

fn record_vectors<W: World>(
    m: &Mission<W>,
    policies: &[Option<Policy>],
    of: ActionId,
    o: &EvalOptions,
    cap: usize,
) -> Vec<Value> {
    let max_steps = o.max_steps.unwrap_or(m.scenario.max_steps());
    let mut rec = Recording {
        inner: Learned::new(
            policies.iter().map(Option::as_ref).collect(),
            Pick::Greedy,
            0,
        ),
        of,
        kept: Vec::new(),
        cap,
        episode: 0,
        decisions: 0,
        in_episode: 0,
        per_episode: cap,
        stride: 1,
        taken: Default::default(),
        obs: Vec::new(),
        slot_keys: (conditions::slot_names(m.world).iter())
            .map(conditions::slot_key)
            .collect(),
    };
    // Spread over episodes and over each one: at most `cap / 32` vectors (at least one) an
    // episode, a decision in every `VECTOR_STRIDE`, so that no one episode or stretch of one
    // (one facing, one approach) makes up the vectors; then, if episodes ran out first, the rest
    // from every decision.
    for (per_episode, stride) in [(cap.div_ceil(32), VECTOR_STRIDE), (cap, 1)] {
        rec.per_episode = per_episode;
        rec.stride = stride;
        for i in 0..MAX_VECTOR_EPISODES {
            if rec.kept.len() >= cap || crate::interrupt::requested() {
                break;
            }
            rec.episode = i;
            rec.decisions = 0;
            rec.in_episode = 0;
            run_episode(
                m,
                m.world(episode_seed(o.seed, i)),
                &mut rec,
                max_steps,
                &mut (),
            );
        }
        if rec.kept.len() >= cap || rec.kept.is_empty() {
            break;
        }
    }
    rec.kept.truncate(cap);
    rec.kept
}

/// A test vector is taken at one decision in this many of a learned action's.
const VECTOR_STRIDE: usize = 7;
