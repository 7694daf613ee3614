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

    fn param_count(sizes: &[usize]) -> usize {
        sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
    }
}

/// A dot product in eight independent lanes, which the compiler turns into SIMD (a single running
/// sum would have to be added in order).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            lanes[i] += x[i] * y[i];
        }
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

/// FNV-1a, 64 bits: a stable hash (std's is not stable across releases).
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The fingerprint of a spec trained in world version `version`, in a scenario with `contents`
/// ([`crate::world::Scenario::contents`]): a policy trained for it fits it exactly. Editing the
/// arena or its start ranges retires the policies trained in it; renaming it does not.
pub fn fingerprint(spec: &RlSpec, version: &str, training: Option<&str>) -> String {
    let text = serde_json::to_string(spec).expect("specs serialise");
    let arena = training.unwrap_or_default();
    format!(
        "{:016x}",
        fnv(format!("{version}\n{text}\n{arena}").as_bytes())
    )
}

const MAGIC: &str = "btc-policy 1";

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
        let mut out = format!(
            "{MAGIC}\n{}\n",
            serde_json::to_string(&self.meta).expect("meta serialises")
        )
        .into_bytes();
        for mlp in [&self.actor, &self.critic] {
            for (w, b) in &mlp.layers {
                for v in w.iter().chain(b) {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        out
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Policy, String> {
        let mut lines = bytes.splitn(3, |b| *b == b'\n');
        if lines.next() != Some(MAGIC.as_bytes()) {
            return Err("not a btc policy file".into());
        }
        let meta: PolicyMeta = serde_json::from_slice(lines.next().ok_or("truncated policy file")?)
            .map_err(|e| format!("bad policy header: {e}"))?;
        let data = lines.next().ok_or("truncated policy file")?;
        let need = 4 * (Mlp::param_count(&meta.actor_sizes) + Mlp::param_count(&meta.critic_sizes));
        if data.len() != need {
            return Err(format!(
                "policy file holds {} bytes of weights, expected {need}",
                data.len()
            ));
        }
        let mut floats = data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        let mut mlp = |sizes: &[usize]| Mlp {
            sizes: sizes.to_vec(),
            layers: sizes
                .windows(2)
                .map(|w| {
                    let wt: Vec<f32> = floats.by_ref().take(w[0] * w[1]).collect();
                    let b: Vec<f32> = floats.by_ref().take(w[1]).collect();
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
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
        Policy::from_bytes(&bytes).map_err(|e| format!("`{}`: {e}", path.display()))
    }

    pub fn save(&self, path: &Path) -> Result<(), String> {
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)
                .map_err(|e| format!("cannot create `{}`: {e}", d.display()))?;
        }
        crate::atomic_write(path, &self.to_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
    }
}

/// The file stem of a training run's policy, log and checkpoint: `ACTION.CONFIG`, or
/// `ACTION.CONFIG.rN` for restart N.
pub fn stem(action: &str, config: &str, restart: Option<u32>) -> String {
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

/// Loads a policy for `spec` (trained in world version `version`, in a scenario with `training`
/// contents), refusing one trained for another spec, training scenario or world version.
pub fn load_for(
    dir: &Path,
    spec: &RlSpec,
    version: &str,
    training: Option<&str>,
) -> Result<Policy, String> {
    let path = policy_path(dir, &spec.action, &spec.config);
    let p = Policy::load(&path)?;
    let want = fingerprint(spec, version, training);
    if p.meta.fingerprint != want || p.meta.world_version != version {
        return Err(format!(
            "`{}` was trained for another spec, training scenario or world (fingerprint {} in {}, this tree needs {want} in {version}); retrain it: btc train --action {} --config {}",
            path.display(),
            p.meta.fingerprint,
            p.meta.world_version,
            spec.action,
            spec.config
        ));
    }
    Ok(p)
}
