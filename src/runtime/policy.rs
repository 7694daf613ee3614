//! Trained policies without libtorch: 64-64 tanh actor and critic MLPs evaluated in plain Rust
//! (inference is a few matrix-vector products, cheaper than any tensor call), and the `.btp` file
//! that holds them with a fingerprint of the spec they were trained for.

use crate::rng::Rng;
use crate::spec::RlSpec;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A dense tanh MLP; the last layer is linear. Weights are row-major `[out][in]`, as torch's.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    pub sizes: Vec<usize>,
    pub layers: Vec<(Vec<f32>, Vec<f32>)>,
}

impl Mlp {
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut cur = x.to_vec();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            let (n_in, n_out) = (self.sizes[i], self.sizes[i + 1]);
            let mut next = b.clone();
            for (o, out) in next.iter_mut().enumerate() {
                *out += dot(&w[o * n_in..(o + 1) * n_in], &cur);
            }
            if i + 1 < self.layers.len() {
                next.iter_mut().for_each(|v| *v = v.tanh());
            }
            debug_assert_eq!(next.len(), n_out);
            cur = next;
        }
        cur
    }

    /// How many weights and biases layers of these sizes have; `None` past any sane size.
    fn param_count(sizes: &[usize]) -> Option<usize> {
        if sizes.len() < 2 || sizes.iter().any(|&n| n == 0 || n > MAX_LAYER) {
            return None;
        }
        Some(sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum())
    }
}

/// A dot product in eight independent lanes, which the compiler turns into SIMD (a single running
/// sum would have to be added in order).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let ((ca, ra), (cb, rb)) = (a.as_chunks::<8>(), b.as_chunks::<8>());
    let tail: f32 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    // The eight lanes written out on arrays, the same sums in the same order as a loop over them:
    // at the tests' opt-level 1 a loop (or an iterator's `next`) stays a call, checked at every
    // index, and was most of a debug `btc export --bundle`'s time (85% in `forward`).
    let mut k = 0;
    while k < ca.len().min(cb.len()) {
        let (x, y) = (&ca[k], &cb[k]);
        lanes[0] += x[0] * y[0];
        lanes[1] += x[1] * y[1];
        lanes[2] += x[2] * y[2];
        lanes[3] += x[3] * y[3];
        lanes[4] += x[4] * y[4];
        lanes[5] += x[5] * y[5];
        lanes[6] += x[6] * y[6];
        lanes[7] += x[7] * y[7];
        k += 1;
    }
    lanes.iter().sum::<f32>() + tail
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyMeta {
    pub action: String,
    pub config: String,
    /// Hash of the RL spec, its training scenario and the world version the policy was trained for.
    pub fingerprint: String,
    pub world_version: String,
    pub seed: u64,
    /// Environment steps trained.
    pub timesteps: u64,
    pub actor_sizes: Vec<usize>,
    pub critic_sizes: Vec<usize>,
    /// Mean episode reward over the last 100 episodes when saved.
    pub mean_reward: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Policy {
    pub meta: PolicyMeta,
    pub actor: Mlp,
    pub critic: Mlp,
}

use super::blob::{self, fnv};

/// The widest layer a policy file may describe (the observation included).
const MAX_LAYER: usize = 1 << 16;

/// Observation labels corrected after policies were trained under them, each with the text the
/// fingerprint still hashes: a label says what a field holds, so correcting one retires no policy.
const LABELS_AS_FIRST_HASHED: &[(&str, &str)] = &[(
    "hostile health / its health at the start (0 when none)",
    "hostile health/20",
)];

/// The fingerprint of a spec trained in world version `version`, in a scenario with `contents`
/// ([`crate::world::Scenario::contents`]): a policy trained for it fits it exactly. Editing the
/// arena or its start ranges retires the policies trained in it; renaming it does not.
pub fn fingerprint(spec: &RlSpec, version: &str, training: Option<&str>) -> String {
    let text = if spec
        .observation
        .fields
        .iter()
        .any(|f| LABELS_AS_FIRST_HASHED.iter().any(|(now, _)| f == now))
    {
        let mut first = spec.clone();
        for f in &mut first.observation.fields {
            if let Some((_, was)) = LABELS_AS_FIRST_HASHED.iter().find(|(now, _)| f == now) {
                *f = was.to_string();
            }
        }
        serde_json::to_string(&first)
    } else {
        serde_json::to_string(spec)
    }
    .expect("specs serialise");
    let arena = training.unwrap_or_default();
    format!(
        "{:016x}",
        fnv(format!("{version}\n{text}\n{arena}").as_bytes())
    )
}

/// What [`fingerprint`] reads of an action's training scenarios: one scenario's contents as they
/// are, several in the order listed, each on lines of its own between NUL lines.
pub fn training_contents(scenarios: &[String]) -> String {
    scenarios.join("\n\u{0}\n")
}

/// The `.btp` format: see [`blob`]; the header is the [`PolicyMeta`], the floats the actor's
/// layers then the critic's, each layer's weights (row-major `[out][in]`) then its biases.
const MAGIC: &str = "btc-policy 2";

impl Policy {
    /// Softmax of the actor's logits.
    pub fn probs(&self, obs: &[f32]) -> Vec<f32> {
        let logits = self.actor.forward(obs);
        let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let exp: Vec<f32> = logits.iter().map(|l| (l - max).exp()).collect();
        let sum: f32 = exp.iter().sum();
        exp.into_iter().map(|e| e / sum).collect()
    }

    /// Samples an action; returns it with its log-probability.
    pub fn sample(&self, obs: &[f32], rng: &mut Rng) -> (usize, f32) {
        let p = self.probs(obs);
        let u = (rng.next_u64() >> 11) as f32 / (1u64 << 53) as f32;
        let mut acc = 0.0;
        let mut pick = p.len() - 1;
        for (i, q) in p.iter().enumerate() {
            acc += q;
            if u < acc {
                pick = i;
                break;
            }
        }
        (pick, p[pick].max(1e-30).ln())
    }

    /// The most probable action: u(x) = argmax_a, as Definition 6 runs a trained action.
    pub fn greedy(&self, obs: &[f32]) -> usize {
        let logits = self.actor.forward(obs);
        (0..logits.len()).fold(0, |best, i| if logits[i] > logits[best] { i } else { best })
    }

    pub fn value(&self, obs: &[f32]) -> f32 {
        self.critic.forward(obs)[0]
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let floats = [&self.actor, &self.critic]
            .into_iter()
            .flat_map(|mlp| mlp.layers.iter().flat_map(|(w, b)| w.iter().chain(b)));
        blob::write(MAGIC, &self.meta, floats)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Policy, String> {
        let (meta, floats): (PolicyMeta, Vec<f32>) = blob::read(
            bytes,
            MAGIC,
            "this btc reads `btc-policy 2` (checksummed) policies only; retrain it",
        )?;
        let bad_sizes = || {
            format!(
                "layer sizes {:?} and {:?} describe no network btc can run",
                meta.actor_sizes, meta.critic_sizes
            )
        };
        let (Some(na), Some(nc)) = (
            Mlp::param_count(&meta.actor_sizes),
            Mlp::param_count(&meta.critic_sizes),
        ) else {
            return Err(bad_sizes());
        };
        if meta.actor_sizes[0] != meta.critic_sizes[0] || meta.critic_sizes.last() != Some(&1) {
            return Err(bad_sizes());
        }
        if floats.len() != na + nc {
            return Err(format!(
                "holds {} weights, its layer sizes need {}",
                floats.len(),
                na + nc
            ));
        }
        let mut it = floats.into_iter();
        let mut mlp = |sizes: &[usize]| Mlp {
            sizes: sizes.to_vec(),
            layers: sizes
                .windows(2)
                .map(|w| {
                    let wt: Vec<f32> = it.by_ref().take(w[0] * w[1]).collect();
                    let b: Vec<f32> = it.by_ref().take(w[1]).collect();
                    (wt, b)
                })
                .collect(),
        };
        let actor = mlp(&meta.actor_sizes);
        let critic = mlp(&meta.critic_sizes);
        Ok(Policy {
            meta,
            actor,
            critic,
        })
    }

    pub fn load(path: &Path) -> Result<Policy, String> {
        let bytes = crate::files::read(path, crate::files::Kind::Policy)?;
        Policy::from_bytes(&bytes).map_err(|e| format!("`{}`: {e}", path.display()))
    }

    pub fn save(&self, path: &Path) -> Result<(), String> {
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)
                .map_err(|e| format!("cannot create `{}`: {e}", d.display()))?;
        }
        crate::files::atomic_write(path, &self.to_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
    }
}

/// The file stem of a training run's policy, log and checkpoint: `ACTION.CONFIG`, or
/// `ACTION.CONFIG.rN` for restart N.
pub fn stem(action: &str, config: &str, restart: Option<u32>) -> String {
    let action = crate::names::file_stem(action);
    match restart {
        None => format!("{action}.{config}"),
        Some(r) => format!("{action}.{config}.r{r}"),
    }
}

/// The policy file of a stem under a policy folder.
pub fn stem_path(dir: &Path, stem: &str) -> std::path::PathBuf {
    dir.join(format!("{stem}.btp"))
}

/// Where the policy of an action and configuration lives under a policy folder (the one `btc run`
/// reads; training writes it under the same name).
pub fn policy_path(dir: &Path, action: &str, config: &str) -> std::path::PathBuf {
    stem_path(dir, &stem(action, config, None))
}

/// Loads the policy at `path` for `spec` (trained in world version `version`, in a scenario with
/// `training` contents), refusing one trained for another spec, training scenario or world version, one whose
/// header names another action or configuration, and one whose networks do not fit the spec's
/// observation and action spaces. `retrain` is the command that would retrain it.
pub fn load_for(
    path: &Path,
    spec: &RlSpec,
    version: &str,
    training: Option<&str>,
    retrain: &str,
) -> Result<Policy, String> {
    let p = Policy::load(path)?;
    let m = &p.meta;
    let at = path.display();
    if m.action != spec.action || m.config != spec.config {
        return Err(format!(
            "`{at}` holds the policy of `{}` in configuration `{}`, not of `{}` in `{}`; retrain it: {retrain}",
            m.action, m.config, spec.action, spec.config
        ));
    }
    let (obs, actions) = (spec.observation.size, spec.action_space.discrete);
    if m.actor_sizes.first() != Some(&obs)
        || m.actor_sizes.last() != Some(&actions)
        || m.critic_sizes.first() != Some(&obs)
    {
        return Err(format!(
            "`{at}`'s networks ({:?} and {:?}) do not fit this spec's {obs} observations and {actions} actions; retrain it: {retrain}",
            m.actor_sizes, m.critic_sizes
        ));
    }
    let want = fingerprint(spec, version, training);
    if m.fingerprint != want || m.world_version != version {
        return Err(format!(
            "`{at}` was trained for another spec, training scenario or world (fingerprint {} in {}, this tree needs {want} in {version}); retrain it: {retrain}",
            m.fingerprint, m.world_version,
        ));
    }
    Ok(p)
}
