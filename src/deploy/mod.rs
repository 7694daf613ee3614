//! `btc export --bundle`: what a robot needs to run a trained tree inside BehaviorTree.CPP, as
//! files: the XML with every learned node bound to its model (in the `TreeNodesModel`'s metadata,
//! and, in a second file, as ports), one ONNX actor per learned action with its metadata, the
//! world's observation spec, the conditions as data, test vectors recorded from real episodes, and
//! a manifest with every file's SHA-256. docs/deploy.md says what each holds.

pub mod conditions;
mod coverage;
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

/// The bundle's file of test vectors for its conditions.
const CONDITION_VECTORS: &str = "vectors/conditions.json";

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

/// What the learned nodes read and write on the blackboard: keyed by the action's file stem, so
/// that a grounding's (`chase(cow)`: `chase-cow_observation`) is a plain key too.
fn entries(action: &str) -> (String, String) {
    let stem = crate::names::file_stem(action);
    (format!("{stem}_observation"), format!("{stem}_command"))
}

/// The observation layout's id, in the models' metadata and the manifest: the world's
/// observation (its version and size) a policy was trained on.
pub fn observation_layout(world: &crate::world::Vocabulary) -> String {
    format!(
        "{}/{}/{}",
        world.name, world.version, world.observation_size
    )
}

/// The mission of training scenario `n`, as the run's options found it (`whose`: which learn
/// block names it, for the error, or nothing).
fn training_mission<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    n: &crate::ir::TrainingScenario,
    whose: &str,
) -> Result<Mission<W>, String> {
    let file = o
        .places
        .training
        .get(n)
        .cloned()
        .unwrap_or_else(|| Err(format!("the training scenario {n} {whose}was not found")))?;
    let s = load_scenario::<W>(c.program.world, &file)?;
    Mission::<W>::new(&c.program, &c.bt, s)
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
                let m = training_mission::<W>(c, o, n, &format!("of `{name}`'s learn block "))?;
                own.push((m, json!(n)));
            }
        }
        let scenario = match own.as_slice() {
            [] => o.scenario().report_value(),
            [(_, n)] => n.clone(),
            many => Value::Array(many.iter().map(|(_, n)| n.clone()).collect()),
        };
        let mut vs = Vec::new();
        if own.is_empty() {
            vs = record_vectors(&mission, &policies, Records::Action(a), o, vectors);
        }
        for (k, (m, n)) in own.iter().enumerate() {
            let share = vectors / own.len() + if k == 0 { vectors % own.len() } else { 0 };
            let mut from = record_vectors(m, &policies, Records::Action(a), o, share);
            for v in &mut from {
                v["scenario"] = n.clone();
            }
            vs.extend(from);
        }
        let (observation, command) = entries(name);
        let file = crate::names::file_stem(name);
        let model = format!("models/{file}.{config}.onnx");
        let vector_file = format!("vectors/{file}.{config}.json");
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
    // Every bundle's conditions checked on their own, a scripted one's too: from every action's
    // decisions in the bundle's scenario and (unless `--scenario` names the one) in every scenario
    // the tree's learn blocks train in, an equal share each, chosen to find each condition true
    // and false.
    let mut places: Vec<(Value, Option<Mission<W>>)> = vec![(o.scenario().report_value(), None)];
    if vectors_in == VectorsIn::Training {
        for n in (p.learned.iter().flat_map(|l| &l.configs)).flat_map(|c| &c.scenarios) {
            if places.iter().any(|(v, _)| *v == json!(n)) {
                continue;
            }
            places.push((json!(n), Some(training_mission::<W>(c, o, n, "")?)));
        }
    }
    let mut condition_vectors = Vec::new();
    for (k, (n, m)) in places.iter().enumerate() {
        let share = vectors / places.len() + if k == 0 { vectors % places.len() } else { 0 };
        let m = m.as_ref().unwrap_or(&mission);
        for mut v in record_vectors(m, &policies, Records::Conditions, o, share) {
            v["scenario"] = n.clone();
            condition_vectors.push(v);
        }
    }
    if condition_vectors.is_empty() {
        return Err(format!(
            "no action ran in {MAX_VECTOR_EPISODES} episodes of this scenario, so the bundle would have no condition vectors; pick a scenario in which the tree acts with `--scenario`"
        ));
    }
    files.push((
        CONDITION_VECTORS.into(),
        json_bytes(&json!({
            "format": "btc-condition-vectors/1",
            "config": config,
            "scenario": Value::Array(places.iter().map(|(n, _)| n.clone()).collect()),
            "seed": o.seed,
            "vectors": condition_vectors,
        })),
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
    // What every action node checks before it acts, as btc's tick does: in a chained tree the
    // fallback above an action has checked it already; a tree written by hand may not have.
    let postconditions: serde_json::Map<String, Value> = (p.actions.iter())
        .map(|a| {
            let names: Vec<&str> = a.post.iter().map(|&c| p.cond(c).name.as_str()).collect();
            (a.name.clone(), json!(names))
        })
        .collect();
    let manifest = json!({
        "format": FORMAT,
        "btc": env!("CARGO_PKG_VERSION"),
        "tree": c.path.display().to_string(),
        "world": {"name": p.world.name, "version": p.world.version},
        "config": config,
        "tick": "one tick of the tree per control step, from the root; an action node whose `postconditions` all hold returns SUCCESS and does nothing; otherwise a learned node runs its model on its observation and writes one primitive action (an index into `actions`) as its command, returning RUNNING, and every other action runs its skill; conditions are conditions.json's expressions over the step's sensors",
        "postconditions": postconditions,
        "actions": p.world.primitive_actions,
        "observation": spec.map(|_| json!({"spec": "observation.json", "size": p.world.observation_size, "layout": layout})),
        "conditions": "conditions.json",
        "condition_vectors": CONDITION_VECTORS,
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

/// Which decisions a [`Recording`] keeps, and what of them.
#[derive(Clone, Copy, PartialEq)]
enum Records {
    /// Each of this learned action's: the sensors, the conditions' values on them, the world's
    /// observation state, the observation and the model's logits.
    Action(ActionId),
    /// Every action's: the sensors and the conditions' values on them.
    Conditions,
}

/// Runs `Learned` greedy and keeps what a deployed node sees, as `of` says: of each episode's
/// candidate decisions (one in `stride`, none taken before) a uniform sample of `per_episode`,
/// drawn as they come (a reservoir, from the episode's own generator), so that no stretch of an
/// episode (its first approach, one facing) makes up its share.
struct Recording<'p> {
    inner: Learned<'p>,
    of: Records,
    episode: usize,
    /// The action's decisions so far in this episode, the candidates among them, the sample kept
    /// of those (with the decision each is), at most how many, and one decision in how many is a
    /// candidate.
    decisions: usize,
    candidates: usize,
    sample: Vec<(usize, Value)>,
    per_episode: usize,
    stride: usize,
    rng: crate::rng::Rng,
    /// The (episode, decision) of every vector kept: a second pass over the episodes takes none
    /// twice.
    taken: std::collections::HashSet<(usize, usize)>,
    obs: Vec<f32>,
    /// The sensor slots' names, as the vectors key them.
    slot_keys: Vec<String>,
}

impl Recording<'_> {
    fn vector<W: World>(
        &mut self,
        m: &Mission<W>,
        world: &mut W,
        learned: Option<(ActionId, &Policy)>,
    ) -> Value {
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
        let mut kept = json!({
            "episode": self.episode,
            "sensors": named,
            "conditions": values,
        });
        if let Some((action, pol)) = learned {
            let skill = m.skills[action.0 as usize];
            self.obs.resize(m.world.observation_size, 0.0);
            world.observe(skill, &mut self.obs);
            kept["state"] = world.observation_state(skill);
            kept["observation"] = json!(self.obs);
            kept["logits"] = json!(pol.actor.forward(&self.obs));
        }
        kept
    }
}

impl<W: World> Controller<W> for Recording<'_> {
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control> {
        let recorded = match self.of {
            Records::Action(of) if of == action => self.inner.policies[action.0 as usize].map(Some),
            Records::Action(_) => None,
            Records::Conditions => Some(None),
        };
        if let Some(pol) = recorded {
            let at = self.decisions;
            self.decisions += 1;
            if at.is_multiple_of(self.stride) && !self.taken.contains(&(self.episode, at)) {
                let c = self.candidates;
                self.candidates += 1;
                let slot = if c < self.per_episode {
                    Some(c)
                } else {
                    let r = self.rng.next_u64() % (c as u64 + 1);
                    (r < self.per_episode as u64).then_some(r as usize)
                };
                if let Some(slot) = slot {
                    let v = self.vector(m, world, pol.map(|p| (action, p)));
                    if slot == self.sample.len() {
                        self.sample.push((at, v));
                    } else {
                        self.sample[slot] = (at, v);
                    }
                }
            }
        }
        self.inner.control(m, action, world)
    }
}

fn record_vectors<W: World>(
    m: &Mission<W>,
    policies: &[Option<Policy>],
    of: Records,
    o: &EvalOptions,
    cap: usize,
) -> Vec<Value> {
    let max_steps = o.max_steps.unwrap_or(m.scenario.max_steps());
    // Recorded spread as below, then the vectors chosen from them for what they cover.
    let pool = cap + (3 * cap).min(VECTOR_POOL_EXTRA);
    let mut rec = Recording {
        inner: Learned::new(
            policies.iter().map(Option::as_ref).collect(),
            Pick::Greedy,
            0,
        ),
        of,
        episode: 0,
        decisions: 0,
        candidates: 0,
        sample: Vec::new(),
        per_episode: cap,
        stride: 1,
        rng: crate::rng::Rng::new(0),
        taken: Default::default(),
        obs: Vec::new(),
        slot_keys: (conditions::slot_names(m.world).iter())
            .map(conditions::slot_key)
            .collect(),
    };
    let mut kept: Vec<Value> = Vec::new();
    // Spread over episodes and over each one: at most `cap / 32` vectors (at least one) an
    // episode, drawn from its decisions one in every `VECTOR_STRIDE`; then, if episodes ran out
    // first, the rest from every decision left.
    for (per_episode, stride) in [(cap.div_ceil(32), VECTOR_STRIDE), (cap, 1)] {
        rec.per_episode = per_episode;
        rec.stride = stride;
        for i in 0..MAX_VECTOR_EPISODES {
            if kept.len() >= pool || crate::interrupt::requested() {
                break;
            }
            let seed = episode_seed(o.seed, i);
            rec.episode = i;
            rec.decisions = 0;
            rec.candidates = 0;
            rec.rng = crate::rng::Rng::new(seed ^ VECTOR_DRAWS);
            run_episode(m, m.world(seed), &mut rec, max_steps, &mut ());
            let mut sample = std::mem::take(&mut rec.sample);
            sample.sort_by_key(|(at, _)| *at);
            for (at, v) in sample {
                rec.taken.insert((i, at));
                kept.push(v);
            }
        }
        if kept.len() >= pool || kept.is_empty() {
            break;
        }
    }
    if kept.is_empty() && of == Records::Conditions {
        // No action ran (the goals held from the start): the conditions as each episode starts.
        for i in 0..pool.min(MAX_VECTOR_EPISODES) {
            rec.episode = i;
            let mut world = m.world(episode_seed(o.seed, i));
            kept.push(rec.vector(m, &mut world, None));
        }
    }
    kept.truncate(pool);
    let values = match of {
        Records::Action(_) => coverage::observation,
        Records::Conditions => coverage::conditions_and_sensors,
    };
    coverage::select(kept, cap, values)
}

/// Mixed into an episode's seed for the draws of its test vectors, apart from the world's.
const VECTOR_DRAWS: u64 = 0x7e57_7ec7_0a5d_5eed;

/// How many decisions beyond the vectors asked for are recorded to choose them from (at most).
const VECTOR_POOL_EXTRA: usize = 1024;

/// A test vector is taken at one decision in this many of a learned action's.
const VECTOR_STRIDE: usize = 7;
