//! PPO (clipped surrogate, GAE, value loss, entropy bonus, per-minibatch advantage normalisation,
//! gradient-norm clipping, Adam, orthogonal init) on libtorch, with separate 64-64 tanh actor and
//! critic as Stable-Baselines3's MlpPolicy.
//!
//! Only the update runs in libtorch; rollouts use the plain-Rust copy of the networks (`Policy`).
//! Between updates a model is plain data (`Model`: its parameters, Adam's moments and step count),
//! so that `update_group` can update several models of one shape in the same tensor ops: a 64-sample
//! minibatch costs mostly per-op overhead, which is then paid once for the group instead of once per
//! model. The models never mix: each one's loss depends only on its own weights and minibatch, and its
//! gradient clipping and Adam step are computed per model, so a model trains exactly as it would alone.

use super::policy::{Mlp, Policy, PolicyMeta};
use crate::ir::PpoParams;
use crate::world::minecraft::sim::Rng;
use tch::{Kind, Tensor};

pub const HIDDEN: [usize; 2] = [64, 64];
const H0: usize = HIDDEN[0];
const H1: usize = HIDDEN[1];
const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;

/// Where each parameter block lies in a model's flat parameter vector, and its shape for `k` models
/// side by side. Actor and critic are separate networks, evaluated together: both first layers as one
/// `x @ w1` with `w1: [obs, 2*H0]` (actor columns first), the rest as batched matrix products over an
/// axis of 2 (actor, critic); the critic's 1-wide head is padded to the actor's width, and the padding
/// never receives gradient.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    obs: usize,
    actions: usize,
}

impl Layout {
    /// Per block: (offset, length) in the flat vector.
    fn blocks(&self) -> [(usize, usize); 6] {
        let sizes = [
            self.obs * 2 * H0,
            2 * H0,
            2 * H0 * H1,
            2 * H1,
            2 * H1 * self.actions,
            2 * self.actions,
        ];
        let mut off = 0;
        sizes.map(|n| {
            let b = (off, n);
            off += n;
            b
        })
    }

    fn len(&self) -> usize {
        self.blocks().iter().map(|b| b.1).sum()
    }

    /// Block shapes for `k` models: `[k, obs, 2H0]`, `[k, 1, 2H0]`, `[2k, H0, H1]`, `[2k, 1, H1]`,
    /// `[2k, H1, A]`, `[2k, 1, A]`.
    fn shapes(&self, k: i64) -> [Vec<i64>; 6] {
        let (o, a, h0, h1) = (self.obs as i64, self.actions as i64, H0 as i64, H1 as i64);
        [
            vec![k, o, 2 * h0],
            vec![k, 1, 2 * h0],
            vec![2 * k, h0, h1],
            vec![2 * k, 1, h1],
            vec![2 * k, h1, a],
            vec![2 * k, 1, a],
        ]
    }
}

/// One model between updates: weights, Adam's first and second moments, and Adam's step count.
#[derive(Clone, Debug, PartialEq)]
struct Model {
    theta: Vec<f32>,
    m: Vec<f32>,
    v: Vec<f32>,
    steps: u64,
}

/// A model with its hyperparameters.
pub struct Ppo {
    model: Model,
    layout: Layout,
    p: PpoParams,
    pub actor_sizes: Vec<usize>,
    pub critic_sizes: Vec<usize>,
}

/// One rollout: `n` steps of observations, actions, their log-probabilities and values.
#[derive(Default)]
pub struct Rollout {
    pub obs: Vec<f32>,
    pub actions: Vec<i64>,
    pub logp: Vec<f32>,
    pub values: Vec<f32>,
    pub rewards: Vec<f32>,
    pub dones: Vec<bool>,
}

impl Rollout {
    pub fn len(&self) -> usize {
        self.actions.len()
    }
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
    pub fn clear(&mut self) {
        *self = Rollout::default();
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
}

/// What one model's update consumes: its rollout with advantages and returns, and the generator that
/// shuffles its minibatches.
pub struct Batch<'a> {
    pub rollout: &'a Rollout,
    pub adv: &'a [f32],
    pub returns: &'a [f32],
    pub rng: &'a mut Rng,
}

/// A `[rows, cols]` matrix with orthonormal rows or columns, times `gain`: the Q of a QR
/// decomposition of a standard normal matrix, signs fixed by R's diagonal (as torch's `orthogonal_`).
/// Row-major.
fn orthogonal(rng: &mut Rng, gain: f64, rows: usize, cols: usize) -> Vec<f32> {
    let (n, m) = (rows.max(cols) as i64, rows.min(cols) as i64);
    let normal: Vec<f32> = (0..n * m)
        .map(|_| {
            // Box-Muller on two uniforms in (0, 1].
            let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
            let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
        })
        .collect();
    let a = Tensor::from_slice(&normal).view([n, m]);
    let (q, r) = Tensor::linalg_qr(&a, "reduced");
    let q = q * r.diag(0).sign().unsqueeze(0);
    let q = if rows < cols { q.tr() } else { q };
    Vec::<f32>::try_from(&(q * gain).contiguous().reshape([-1])).expect("f32 matrix")
}

impl Ppo {
    /// Networks initialised from `seed` (orthogonal: gain sqrt 2 hidden, 0.01 policy head, 1 value
    /// head; zero biases). The draws come from our own generator, not libtorch's global one, so that
    /// policies trained side by side cannot disturb each other's initialisation.
    pub fn new(obs: usize, n_actions: usize, p: &PpoParams, seed: u64) -> Ppo {
        let layout = Layout {
            obs,
            actions: n_actions,
        };
        let mut rng = Rng::new(seed);
        let g = 2f64.sqrt();
        // Drawn in the order actor 1, critic 1, actor 2, critic 2, actor head, critic head.
        let a1 = orthogonal(&mut rng, g, H0, obs);
        let c1 = orthogonal(&mut rng, g, H0, obs);
        let a2 = orthogonal(&mut rng, g, H1, H0);
        let c2 = orthogonal(&mut rng, g, H1, H0);
        let a3 = orthogonal(&mut rng, 0.01, n_actions, H1);
        let c3 = orthogonal(&mut rng, 1.0, 1, H1);
        let mut ppo = Ppo {
            model: Model {
                theta: vec![0.0; layout.len()],
                m: vec![0.0; layout.len()],
                v: vec![0.0; layout.len()],
                steps: 0,
            },
            layout,
            p: p.clone(),
            actor_sizes: vec![obs, H0, H1, n_actions],
            critic_sizes: vec![obs, H0, H1, 1],
        };
        let zeros = |n: usize| vec![0.0; n];
        let actor = [(a1, zeros(H0)), (a2, zeros(H1)), (a3, zeros(n_actions))];
        let critic = [(c1, zeros(H0)), (c2, zeros(H1)), (c3, zeros(1))];
        ppo.set_weights(&actor, &critic);
        ppo
    }

    /// Writes torch-layout (`[out][in]`, row-major) layers into the flat vector.
    fn set_weights(&mut self, actor: &[(Vec<f32>, Vec<f32>)], critic: &[(Vec<f32>, Vec<f32>)]) {
        let (obs, na) = (self.layout.obs, self.layout.actions);
        let [w1, b1, w2, b2, w3, b3] = self.layout.blocks();
        let t = &mut self.model.theta;
        t.iter_mut().for_each(|x| *x = 0.0);
        for (k, net) in [actor, critic].into_iter().enumerate() {
            let head = if k == 0 { na } else { 1 };
            // w1[i][k*H0 + o] = layer0[o][i]
            for o in 0..H0 {
                for i in 0..obs {
                    t[w1.0 + i * 2 * H0 + k * H0 + o] = net[0].0[o * obs + i];
                }
                t[b1.0 + k * H0 + o] = net[0].1[o];
            }
            // w2[k][i][o] = layer1[o][i]
            for o in 0..H1 {
                for i in 0..H0 {
                    t[w2.0 + k * H0 * H1 + i * H1 + o] = net[1].0[o * H0 + i];
                }
                t[b2.0 + k * H1 + o] = net[1].1[o];
            }
            // w3[k][i][o] = layer2[o][i], o < head
            for o in 0..head {
                for i in 0..H1 {
                    t[w3.0 + k * H1 * na + i * na + o] = net[2].0[o * H1 + i];
                }
                t[b3.0 + k * na + o] = net[2].1[o];
            }
        }
    }

    /// The networks as a plain-Rust policy.
    pub fn policy(&self, meta: PolicyMeta) -> Policy {
        let (obs, na) = (self.layout.obs, self.layout.actions);
        let [w1, b1, w2, b2, w3, b3] = self.layout.blocks();
        let t = &self.model.theta;
        let net = |k: usize, sizes: &[usize]| {
            let head = sizes[3];
            let l0 = (0..H0 * obs)
                .map(|j| t[w1.0 + (j % obs) * 2 * H0 + k * H0 + j / obs])
                .collect();
            let l1 = (0..H1 * H0)
                .map(|j| t[w2.0 + k * H0 * H1 + (j % H0) * H1 + j / H0])
                .collect();
            let l2 = (0..head * H1)
                .map(|j| t[w3.0 + k * H1 * na + (j % H1) * na + j / H1])
                .collect();
            Mlp {
                sizes: sizes.to_vec(),
                layers: vec![
                    (l0, t[b1.0 + k * H0..b1.0 + (k + 1) * H0].to_vec()),
                    (l1, t[b2.0 + k * H1..b2.0 + (k + 1) * H1].to_vec()),
                    (l2, t[b3.0 + k * na..b3.0 + k * na + head].to_vec()),
                ],
            }
        };
        Policy {
            meta,
            actor: net(0, &self.actor_sizes),
            critic: net(1, &self.critic_sizes),
        }
    }

    /// Loads weights from a saved policy (to resume training). Adam starts afresh.
    pub fn load(&mut self, p: &Policy) -> Result<(), String> {
        if p.actor.sizes != self.actor_sizes || p.critic.sizes != self.critic_sizes {
            return Err("checkpoint network shapes differ".into());
        }
        self.set_weights(&p.actor.layers, &p.critic.layers);
        let n = self.layout.len();
        self.model.m = vec![0.0; n];
        self.model.v = vec![0.0; n];
        self.model.steps = 0;
        Ok(())
    }

    pub fn params(&self) -> &PpoParams {
        &self.p
    }

    /// Whether `update_group` can update `self` and `other` together: their networks and update
    /// settings agree (`reward_scale` acts on the rollouts only, so it may differ).
    pub fn groups_with(&self, other: &Ppo) -> bool {
        let update = |p: &PpoParams| PpoParams {
            reward_scale: 1.0,
            ..p.clone()
        };
        self.layout == other.layout && update(&self.p) == update(&other.p)
    }
}

/// Updates several models at once, each on its own rollout: `n_epochs` passes in minibatches of
/// `batch_size` shuffled by the model's own generator. All must group (`Ppo::groups_with`) and their
/// rollouts have the same length.
pub fn update_group(ppos: &mut [&mut Ppo], batches: Vec<Batch>) -> Vec<UpdateStats> {
    assert_eq!(ppos.len(), batches.len());
    assert!(!ppos.is_empty());
    assert!(ppos.iter().all(|p| p.groups_with(ppos[0])));
    let n = batches[0].rollout.len();
    assert!(batches.iter().all(|b| b.rollout.len() == n));
    let k = ppos.len();
    let (layout, p) = (ppos[0].layout, ppos[0].p.clone());
    let (ki, ni, obs) = (k as i64, n as i64, layout.obs as i64);
    let blocks = layout.blocks();
    let shapes = layout.shapes(ki);
    let plen = layout.len() as i64;
    let stacked = |f: &dyn Fn(&Model) -> &[f32]| {
        let all: Vec<f32> = ppos.iter().flat_map(|p| f(&p.model).to_vec()).collect();
        Tensor::from_slice(&all).view([ki, plen])
    };
    let theta = stacked(&|m| &m.theta);
    let mut adam_m = stacked(&|m| &m.m);
    let mut adam_v = stacked(&|m| &m.v);
    let params: Vec<Tensor> = blocks
        .iter()
        .zip(&shapes)
        .map(|(&(off, len), shape)| {
            theta
                .narrow(1, off as i64, len as i64)
                .contiguous()
                .view(shape.as_slice())
                .set_requires_grad(true)
        })
        .collect();
    // Every model's rows one after another: `[K * N, ...]`.
    fn cat<T: Copy>(batches: &[Batch], f: impl for<'b> Fn(&'b Batch) -> &'b [T]) -> Vec<T> {
        batches.iter().flat_map(|b| f(b).iter().copied()).collect()
    }
    let obs_all = Tensor::from_slice(&cat(&batches, |b| &b.rollout.obs)).view([ki * ni, obs]);
    let act_all = Tensor::from_slice(&cat(&batches, |b| &b.rollout.actions));
    let logp_all = Tensor::from_slice(&cat(&batches, |b| &b.rollout.logp));
    let adv_all = Tensor::from_slice(&cat(&batches, |b| b.adv));
    let ret_all = Tensor::from_slice(&cat(&batches, |b| b.returns));
    let mut rngs: Vec<&mut Rng> = batches.into_iter().map(|b| b.rng).collect();
    let clip = p.clip_range;
    let bs = (p.batch_size as usize).max(1);
    let mut perms: Vec<Vec<i64>> = vec![(0..ni).collect(); k];
    let mut sums = Tensor::zeros([5, ki], (Kind::Float, tch::Device::Cpu));
    let mut batches_in_last = 0.0f64;
    for epoch in 0..p.n_epochs {
        let last = epoch + 1 == p.n_epochs;
        for (perm, rng) in perms.iter_mut().zip(rngs.iter_mut()) {
            for i in (1..perm.len()).rev() {
                perm.swap(i, rng.below(i as u32 + 1) as usize);
            }
        }
        let flat: Vec<i64> = perms
            .iter()
            .enumerate()
            .flat_map(|(j, perm)| perm.iter().map(move |&i| j as i64 * ni + i))
            .collect();
        let idx = Tensor::from_slice(&flat);
        let obs_e = obs_all.index_select(0, &idx).view([ki, ni, obs]);
        let act_e = act_all.index_select(0, &idx).view([ki, ni]);
        let logp_e = logp_all.index_select(0, &idx).view([ki, ni]);
        let adv_e = adv_all.index_select(0, &idx).view([ki, ni]);
        let ret_e = ret_all.index_select(0, &idx).view([ki, ni]);
        for start in (0..n).step_by(bs) {
            let len = bs.min(n - start) as i64;
            let s = start as i64;
            let o = obs_e.narrow(1, s, len);
            let (logits, values) = forward(&params, &o, ki, layout.actions as i64);
            let logp_all = logits.log_softmax(-1, Kind::Float); // [K, B, A]
            let logp = logp_all
                .gather(2, &act_e.narrow(1, s, len).unsqueeze(2), false)
                .squeeze_dim(2);
            let entropy = -(logp_all.exp() * &logp_all).sum_dim_intlist(-1, false, Kind::Float);
            let mut adv = adv_e.narrow(1, s, len);
            if len > 1 {
                let mean = adv.mean_dim(1, true, Kind::Float);
                adv = (&adv - mean) / (adv.std_dim(1, true, true) + 1e-8);
            }
            let ratio = (&logp - logp_e.narrow(1, s, len)).exp();
            let surrogate = (&adv * &ratio).minimum(&(&adv * ratio.clamp(1.0 - clip, 1.0 + clip)));
            let mean_b = |t: &Tensor| t.mean_dim(1, false, Kind::Float); // [K]
            let policy_loss = -mean_b(&surrogate);
            let value_loss = mean_b(&(ret_e.narrow(1, s, len) - &values).square());
            let entropy_loss = -mean_b(&entropy);
            let loss = (&policy_loss + p.ent_coef * &entropy_loss + p.vf_coef * &value_loss)
                .sum(Kind::Float);
            let grads = Tensor::run_backward(&[&loss], &params, false, false);
            tch::no_grad(|| {
                let parts: Vec<Tensor> = grads.iter().map(|g| g.reshape([ki, -1])).collect();
                let g = Tensor::cat(&parts, 1); // [K, P]
                                                // Per model: clip the whole gradient's norm (as torch's clip_grad_norm_), then Adam.
                let norm = g.square().sum_dim_intlist(1, true, Kind::Float).sqrt();
                let g = g * (p.max_grad_norm / (norm + 1e-6)).clamp_max(1.0);
                let mut lr_over_bc1 = Vec::with_capacity(k);
                let mut inv_sqrt_bc2 = Vec::with_capacity(k);
                for ppo in ppos.iter_mut() {
                    ppo.model.steps += 1;
                    let t = ppo.model.steps as i32;
                    lr_over_bc1.push((-p.learning_rate / (1.0 - BETA1.powi(t))) as f32);
                    inv_sqrt_bc2.push((1.0 / (1.0 - BETA2.powi(t)).sqrt()) as f32);
                }
                let _ = adam_m.lerp_(&g, 1.0 - BETA1);
                let _ = adam_v.lerp_(&g.square(), 1.0 - BETA2);
                let denom =
                    adam_v.sqrt() * Tensor::from_slice(&inv_sqrt_bc2).view([ki, 1]) + p.adam_eps;
                let step = &adam_m / denom * Tensor::from_slice(&lr_over_bc1).view([ki, 1]);
                for (w, &(off, len)) in params.iter().zip(&blocks) {
                    let _ = w
                        .view([ki, -1])
                        .g_add_(&step.narrow(1, off as i64, len as i64));
                }
                if last {
                    let log_ratio = ratio.log();
                    let kl = mean_b(&((&ratio - 1.0) - log_ratio));
                    let clipped = mean_b(&(&ratio - 1.0).abs().gt(clip).to_kind(Kind::Float));
                    let _ = sums.g_add_(&Tensor::stack(
                        &[
                            policy_loss.detach(),
                            value_loss.detach(),
                            -entropy_loss.detach(),
                            kl,
                            clipped,
                        ],
                        0,
                    ));
                }
            });
            if last {
                batches_in_last += 1.0;
            }
        }
    }
    let theta = tch::no_grad(|| {
        let parts: Vec<Tensor> = params.iter().map(|w| w.view([ki, -1])).collect();
        Tensor::cat(&parts, 1)
    });
    let rows =
        |t: &Tensor| -> Vec<f32> { Vec::<f32>::try_from(&t.contiguous().view([-1])).expect("f32") };
    let (theta, mv, vv) = (rows(&theta), rows(&adam_m), rows(&adam_v));
    let sums = rows(&(sums / batches_in_last.max(1.0)));
    let pl = layout.len();
    ppos.iter_mut()
        .enumerate()
        .map(|(j, ppo)| {
            ppo.model
                .theta
                .copy_from_slice(&theta[j * pl..(j + 1) * pl]);
            ppo.model.m.copy_from_slice(&mv[j * pl..(j + 1) * pl]);
            ppo.model.v.copy_from_slice(&vv[j * pl..(j + 1) * pl]);
            let s = |r: usize| sums[r * k + j] as f64;
            UpdateStats {
                policy_loss: s(0),
                value_loss: s(1),
                entropy: s(2),
                approx_kl: s(3),
                clip_fraction: s(4),
            }
        })
        .collect()
}

/// Logits `[K, B, A]` and values `[K, B]` of `K` models on their minibatches `x: [K, B, obs]`.
fn forward(params: &[Tensor], x: &Tensor, k: i64, actions: i64) -> (Tensor, Tensor) {
    let b = x.size()[1];
    let h0 = H0 as i64;
    let h = params[1].baddbmm(x, &params[0], 1.0, 1.0).tanh(); // [K, B, 2*H0]
    let h = h
        .view([k, b, 2, h0])
        .permute([0, 2, 1, 3])
        .reshape([2 * k, b, h0]); // [2K, B, H0]
    let h = params[3].baddbmm(&h, &params[2], 1.0, 1.0).tanh(); // [2K, B, H1]
    let out = params[5]
        .baddbmm(&h, &params[4], 1.0, 1.0)
        .view([k, 2, b, actions]);
    (out.select(1, 0), out.select(1, 1).select(2, 0))
}
