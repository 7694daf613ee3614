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
//! For the same reason the loss's gradient is derived by hand (`loss_gradient`, a dozen tensor ops)
//! instead of by autograd, whose graph bookkeeping cost more than the arithmetic; the unit tests below
//! check it against autograd's, and `clip_and_step` against torch's `clip_grad_norm_` and Adam.

use crate::ir::PpoParams;
use crate::rng::Rng;
use crate::runtime::policy::{Mlp, Policy, PolicyMeta};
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
    /// `K` models' flat parameters `theta: [K, P]` as the six blocks of `shapes(K)`, each its own
    /// contiguous tensor.
    fn split(&self, theta: &Tensor, k: i64) -> Vec<Tensor> {
        self.blocks()
            .iter()
            .zip(&self.shapes(k))
            .map(|(&(off, len), shape)| {
                theta
                    .narrow(1, off as i64, len as i64)
                    .contiguous()
                    .view(shape.as_slice())
            })
            .collect()
    }
}

/// One model between updates, all a checkpoint needs to go on training it: weights (in the update's
/// flat layout), Adam's first and second moments, and Adam's step count.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub theta: Vec<f32>,
    pub m: Vec<f32>,
    pub v: Vec<f32>,
    pub steps: u64,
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

    /// The model's whole training state (to checkpoint it).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Goes on from a checkpointed training state, Adam's moments and step count included.
    pub fn restore(&mut self, model: Model) -> Result<(), String> {
        let n = self.layout.len();
        if [&model.theta, &model.m, &model.v]
            .iter()
            .any(|x| x.len() != n)
        {
            return Err(format!(
                "its networks hold {}, {} and {} numbers of state, this spec's networks {n} each",
                model.theta.len(),
                model.m.len(),
                model.v.len()
            ));
        }
        self.model = model;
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
    let plen = layout.len() as i64;
    let stacked = |f: &dyn Fn(&Model) -> &[f32]| {
        let all: Vec<f32> = ppos.iter().flat_map(|p| f(&p.model).to_vec()).collect();
        Tensor::from_slice(&all).view([ki, plen])
    };
    let theta = stacked(&|m| &m.theta);
    let mut adam_m = stacked(&|m| &m.m);
    let mut adam_v = stacked(&|m| &m.v);
    let params = layout.split(&theta, ki);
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
    let bs = (p.batch_size as usize).max(1);
    let actions = layout.actions as i64;
    let onehot_all = act_all.one_hot(actions).to_kind(Kind::Float);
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
        let onehot_e = onehot_all.index_select(0, &idx).view([ki, ni, actions]);
        let logp_e = logp_all.index_select(0, &idx).view([ki, ni]);
        let adv_e = normalised(&adv_all.index_select(0, &idx).view([ki, ni]), bs);
        let ret_e = ret_all.index_select(0, &idx).view([ki, ni]);
        for start in (0..n).step_by(bs) {
            let len = bs.min(n - start) as i64;
            let s = start as i64;
            let mb = Minibatch {
                obs: obs_e.narrow(1, s, len),
                actions: act_e.narrow(1, s, len),
                onehot: onehot_e.narrow(1, s, len),
                old_logp: logp_e.narrow(1, s, len),
                adv: adv_e.narrow(1, s, len),
                returns: ret_e.narrow(1, s, len),
            };
            // The logs report the last epoch's losses: only its minibatches compute them.
            let keep = if last { Stats::Kept } else { Stats::Skipped };
            let (g, stats) = loss_gradient(&params, &mb, &p, keep);
            let steps: Vec<u64> = ppos
                .iter_mut()
                .map(|ppo| {
                    ppo.model.steps += 1;
                    ppo.model.steps
                })
                .collect();
            clip_and_step(g, &mut adam_m, &mut adam_v, &params, &blocks, &steps, &p);
            if let Some(stats) = stats {
                let _ = sums.g_add_(&stats);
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

/// One optimiser step of `K` models, each with its own Adam step count (`steps`, this step
/// included): clip each model's whole gradient `g: [K, P]` to norm `max_grad_norm` (as torch's
/// `clip_grad_norm_`), then Adam (as torch's): m <- lerp(m, g, 1 - b1), v <- lerp(v, g^2, 1 - b2),
/// w <- w - lr/bc1 * m / (sqrt(v)/sqrt(bc2) + eps), the last written as w + m / d with
/// d = -(sqrt(v)/sqrt(bc2) + eps) * bc1/lr, all in place.
fn clip_and_step(
    g: Tensor,
    adam_m: &mut Tensor,
    adam_v: &mut Tensor,
    params: &[Tensor],
    blocks: &[(usize, usize)],
    steps: &[u64],
    p: &PpoParams,
) {
    let k = steps.len();
    let g = g.contiguous();
    let plen = blocks.iter().map(|b| b.1).sum::<usize>();
    // One pass over each model's weights in plain Rust instead of eight libtorch passes over all of
    // them (norm, scale, two lerps, square, sqrt, scale, shift, addcdiv): at these sizes the passes'
    // dispatch and memory traffic cost more than their arithmetic.
    let (g, m, v) = unsafe { (floats(&g), floats_mut(adam_m), floats_mut(adam_v)) };
    assert!(g.len() == k * plen && m.len() == g.len() && v.len() == g.len());
    let mut ws: Vec<&mut [f32]> = params.iter().map(|w| unsafe { floats_mut(w) }).collect();
    let (b1, b2) = ((1.0 - BETA1) as f32, (1.0 - BETA2) as f32);
    for (j, &t) in steps.iter().enumerate() {
        let row = j * plen..(j + 1) * plen;
        let norm = g[row.clone()]
            .iter()
            .map(|&x| x as f64 * x as f64)
            .sum::<f64>()
            .sqrt();
        let coef = (p.max_grad_norm / (norm + 1e-6)).min(1.0) as f32;
        let step_size = p.learning_rate / (1.0 - BETA1.powi(t as i32));
        let bc2_sqrt = (1.0 - BETA2.powi(t as i32)).sqrt();
        let scale = (-1.0 / (bc2_sqrt * step_size)) as f32;
        let shift = (-p.adam_eps / step_size) as f32;
        for (w, &(off, len)) in ws.iter_mut().zip(blocks) {
            let at = j * plen + off;
            let (g, m, v) = (&g[at..at + len], &mut m[at..at + len], &mut v[at..at + len]);
            let w = &mut w[j * len..(j + 1) * len];
            for i in 0..len {
                let gi = g[i] * coef;
                m[i] += b1 * (gi - m[i]);
                v[i] += b2 * (gi * gi - v[i]);
                // MKL's square root was slow on zeros; 1e-30 moves no denominator by more than
                // 1e-15/sqrt(bc2), far below eps.
                let d = (v[i] + 1e-30).sqrt() * scale + shift;
                w[i] += m[i] / d;
            }
        }
    }
}

/// A contiguous CPU float tensor's elements.
///
/// # Safety
/// Nothing else may write the tensor while the slice lives.
unsafe fn floats(t: &Tensor) -> &[f32] {
    assert!(t.is_contiguous() && t.kind() == Kind::Float && t.device() == tch::Device::Cpu);
    std::slice::from_raw_parts(t.data_ptr() as *const f32, t.numel())
}

/// A contiguous CPU float tensor's elements, to write in place.
///
/// # Safety
/// Nothing else may read or write the tensor while the slice lives.
#[allow(clippy::mut_from_ref)]
unsafe fn floats_mut(t: &Tensor) -> &mut [f32] {
    assert!(t.is_contiguous() && t.kind() == Kind::Float && t.device() == tch::Device::Cpu);
    std::slice::from_raw_parts_mut(t.data_ptr() as *mut f32, t.numel())
}

/// One minibatch of `K` models, `B` rows each: observations `[K, B, obs]`, actions `[K, B]` and
/// their one-hot rows `[K, B, A]`, the rollout's log-probabilities, normalised advantages and
/// returns `[K, B]`.
struct Minibatch {
    obs: Tensor,
    actions: Tensor,
    onehot: Tensor,
    old_logp: Tensor,
    adv: Tensor,
    returns: Tensor,
}

/// Advantages `[K, N]` normalised per minibatch of `bs` consecutive rows (mean 0, sample standard
/// deviation 1, as SB3), all minibatches in one pass; a minibatch of one row is left as it is.
fn normalised(adv: &Tensor, bs: usize) -> Tensor {
    let (k, n) = (adv.size()[0], adv.size()[1]);
    let bs = bs as i64;
    let norm =
        |a: &Tensor| (a - a.mean_dim(-1, true, Kind::Float)) / (a.std_dim(-1, true, true) + 1e-8);
    let full = n / bs * bs;
    let mut parts = Vec::with_capacity(2);
    if full > 0 {
        let a = adv.narrow(1, 0, full).reshape([k, full / bs, bs]);
        parts.push(if bs > 1 { norm(&a) } else { a }.reshape([k, full]));
    }
    if full < n {
        let a = adv.narrow(1, full, n - full);
        parts.push(if n - full > 1 { norm(&a) } else { a });
    }
    Tensor::cat(&parts, 1)
}

/// Activations of `K` models on `x: [K, B, obs]`: the first layers `[K, B, 2*H0]` (actor's columns
/// first), the same rearranged as `[2K, B, H0]`, the second layers `[2K, B, H1]`, and the heads
/// `[K, 2, B, A]` (actor's logits, critic's value in column 0).
struct Forward {
    h1: Tensor,
    h1r: Tensor,
    h2: Tensor,
    out: Tensor,
}

fn forward(params: &[Tensor], x: &Tensor, actions: i64) -> Forward {
    let (k, b) = (x.size()[0], x.size()[1]);
    let h0 = H0 as i64;
    let h1 = params[1].baddbmm(x, &params[0], 1.0, 1.0).tanh();
    let h1r = h1
        .view([k, b, 2, h0])
        .permute([0, 2, 1, 3])
        .reshape([2 * k, b, h0]);
    let h2 = params[3].baddbmm(&h1r, &params[2], 1.0, 1.0).tanh();
    let out = params[5]
        .baddbmm(&h2, &params[4], 1.0, 1.0)
        .view([k, 2, b, actions]);
    Forward { h1, h1r, h2, out }
}

/// Whether a minibatch's update also reports its losses.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stats {
    Kept,
    Skipped,
}

/// The gradient `[K, P]` (each model's flat parameter layout) of each model's PPO loss
/// `-mean(min(r*A, clip(r)*A)) - ent_coef * mean(entropy) + vf_coef * mean((R - V)^2)` on its
/// minibatch, derived by hand: autograd's bookkeeping cost more than the arithmetic at these sizes,
/// and the hand-derived backward pass is a dozen tensor operations. `loss_gradient_matches_autograd`
/// checks it against libtorch's autograd. With [`Stats::Kept`], also the per-model means `[5, K]`
/// of policy loss, value loss, entropy, approximate KL and clip fraction.
fn loss_gradient(
    params: &[Tensor],
    mb: &Minibatch,
    p: &PpoParams,
    stats: Stats,
) -> (Tensor, Option<Tensor>) {
    let stats = stats == Stats::Kept;
    let (k, b) = (mb.obs.size()[0], mb.obs.size()[1]);
    let a = mb.onehot.size()[2];
    let (h0, clip) = (H0 as i64, p.clip_range);
    let inv_b = 1.0 / b as f64;
    let f = forward(params, &mb.obs, a);
    let logits = f.out.select(1, 0); // [K, B, A]
    let values = f.out.select(1, 1).select(2, 0); // [K, B]
    let logp_all = logits.log_softmax(-1, Kind::Float);
    let probs = logp_all.exp();
    let logp = logp_all
        .gather(2, &mb.actions.unsqueeze(2), false)
        .squeeze_dim(2);
    let ratio = (&logp - &mb.old_logp).exp();
    let unclipped = &mb.adv * &ratio;
    let clipped = &mb.adv * ratio.clamp(1.0 - clip, 1.0 + clip);
    // d(-mean(min(u, c)))/d(logp) = -u/B where the unclipped term is the smaller (on a tie, inside
    // the clip range, both branches' gradients add up to the unclipped one's), 0 where the clipped
    // one is; and d(logp)/d(logits) = onehot - probs.
    let g = unclipped.masked_fill(&unclipped.gt_tensor(&clipped), 0.0) * inv_b;
    let mut d_logits = (&probs - &mb.onehot) * g.unsqueeze(2);
    let entropy = (stats || p.ent_coef != 0.0)
        .then(|| -(&probs * &logp_all).sum_dim_intlist(-1, false, Kind::Float));
    if p.ent_coef != 0.0 {
        // d(entropy)/d(logits) = -probs * (logp + entropy).
        let e = entropy.as_ref().expect("computed when ent_coef != 0");
        d_logits += &probs * (&logp_all + e.unsqueeze(2)) * (p.ent_coef * inv_b);
    }
    let d_values = (&values - &mb.returns) * (2.0 * p.vf_coef * inv_b);
    let first_column =
        Tensor::from_slice(&(0..a).map(|i| (i == 0) as i32 as f32).collect::<Vec<_>>());
    let d_out =
        Tensor::stack(&[d_logits, d_values.unsqueeze(2) * first_column], 1).view([2 * k, b, a]);
    // Back through the layers: linear, tanh, linear, tanh, linear.
    let bias = |d: &Tensor| d.sum_dim_intlist(1, true, Kind::Float);
    let dw3 = f.h2.transpose(1, 2).bmm(&d_out);
    let db3 = bias(&d_out);
    let dz2 = Tensor::tanh_backward(&d_out.bmm(&params[4].transpose(1, 2)), &f.h2);
    let dw2 = f.h1r.transpose(1, 2).bmm(&dz2);
    let db2 = bias(&dz2);
    let dh1 = dz2
        .bmm(&params[2].transpose(1, 2))
        .view([k, 2, b, h0])
        .permute([0, 2, 1, 3])
        .reshape([k, b, 2 * h0]);
    let dz1 = Tensor::tanh_backward(&dh1, &f.h1);
    let dw1 = mb.obs.transpose(1, 2).bmm(&dz1);
    let db1 = bias(&dz1);
    let parts: Vec<Tensor> = [dw1, db1, dw2, db2, dw3, db3]
        .iter()
        .map(|g| g.reshape([k, -1]))
        .collect();
    let grad = Tensor::cat(&parts, 1);
    let stats = stats.then(|| {
        let mean_b = |t: &Tensor| t.mean_dim(1, false, Kind::Float); // [K]
        Tensor::stack(
            &[
                -mean_b(&unclipped.minimum(&clipped)),
                mean_b(&(&mb.returns - &values).square()),
                mean_b(entropy.as_ref().expect("computed with stats")),
                mean_b(&((&ratio - 1.0) - ratio.log())),
                mean_b(&(&ratio - 1.0).abs().gt(clip).to_kind(Kind::Float)),
            ],
            0,
        )
    });
    (grad, stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same loss as `loss_gradient`'s, written plainly and differentiated by autograd.
    fn autograd_gradient(params: &[Tensor], mb: &Minibatch, p: &PpoParams) -> Tensor {
        let params: Vec<Tensor> = params
            .iter()
            .map(|w| w.detach().copy().set_requires_grad(true))
            .collect();
        let k = mb.obs.size()[0];
        let f = forward(&params, &mb.obs, mb.onehot.size()[2]);
        let logp_all = f.out.select(1, 0).log_softmax(-1, Kind::Float);
        let values = f.out.select(1, 1).select(2, 0);
        let logp = logp_all
            .gather(2, &mb.actions.unsqueeze(2), false)
            .squeeze_dim(2);
        let entropy = -(logp_all.exp() * &logp_all).sum_dim_intlist(-1, false, Kind::Float);
        let ratio = (&logp - &mb.old_logp).exp();
        let c = p.clip_range;
        let surrogate = (&mb.adv * &ratio).minimum(&(&mb.adv * ratio.clamp(1.0 - c, 1.0 + c)));
        let mean_b = |t: &Tensor| t.mean_dim(1, false, Kind::Float);
        let loss = (-mean_b(&surrogate) - p.ent_coef * mean_b(&entropy)
            + p.vf_coef * mean_b(&(&mb.returns - &values).square()))
        .sum(Kind::Float);
        let grads = Tensor::run_backward(&[&loss], &params, false, false);
        let parts: Vec<Tensor> = grads.iter().map(|g| g.reshape([k, -1])).collect();
        Tensor::cat(&parts, 1)
    }

    fn uniform(rng: &mut Rng, n: usize, lo: f32, hi: f32) -> Vec<f32> {
        (0..n)
            .map(|_| lo + (hi - lo) * (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32)
            .collect()
    }

    #[test]
    fn loss_gradient_matches_autograd() {
        let (obs, na, b) = (7usize, 5usize, 33usize);
        for (k, ent_coef) in [(1usize, 0.0), (3, 0.0), (2, 0.01)] {
            let p = PpoParams {
                ent_coef,
                ..PpoParams::default()
            };
            let mut rng = Rng::new(k as u64);
            // Weights other than the initial ones (whose policy head is nearly zero), so that
            // every layer's gradient is far from zero.
            let models: Vec<Ppo> = (0..k)
                .map(|j| {
                    let mut ppo = Ppo::new(obs, na, &p, j as u64);
                    let len = ppo.model.theta.len();
                    let noise = uniform(&mut rng, len, -0.3, 0.3);
                    ppo.model
                        .theta
                        .iter_mut()
                        .zip(noise)
                        .for_each(|(t, e)| *t += e);
                    ppo
                })
                .collect();
            let layout = models[0].layout;
            let ki = k as i64;
            let theta: Vec<f32> = models.iter().flat_map(|m| m.model.theta.clone()).collect();
            let theta = Tensor::from_slice(&theta).view([ki, layout.len() as i64]);
            let params = layout.split(&theta, ki);
            let rows = (k * b) as i64;
            let t = |v: Vec<f32>| Tensor::from_slice(&v).view([ki, b as i64]);
            let actions: Vec<i64> = (0..rows).map(|_| rng.below(na as u32) as i64).collect();
            let actions = Tensor::from_slice(&actions).view([ki, b as i64]);
            let mb = Minibatch {
                obs: Tensor::from_slice(&uniform(&mut rng, k * b * obs, -2.0, 2.0))
                    .view([ki, b as i64, obs as i64]),
                onehot: actions.one_hot(na as i64).to_kind(Kind::Float),
                actions,
                // Old log-probabilities that put some ratios beyond the clip range either way.
                old_logp: t(uniform(&mut rng, k * b, -2.5, -0.8)),
                adv: t(uniform(&mut rng, k * b, -2.0, 2.0)),
                returns: t(uniform(&mut rng, k * b, -3.0, 3.0)),
            };
            let (explicit, _) = loss_gradient(&params, &mb, &p, Stats::Skipped);
            let reference = autograd_gradient(&params, &mb, &p);
            let scale = reference.abs().max().double_value(&[]);
            let err = (&explicit - &reference).abs().max().double_value(&[]);
            assert!(scale > 1e-2, "a gradient to compare: {scale}");
            assert!(
                err <= 1e-5 * scale,
                "k {k}, ent {ent_coef}: max error {err}, scale {scale}"
            );
            // Both sides of the clip range are exercised.
            let f = forward(&params, &mb.obs, na as i64);
            let logp = f
                .out
                .select(1, 0)
                .log_softmax(-1, Kind::Float)
                .gather(2, &mb.actions.unsqueeze(2), false)
                .squeeze_dim(2);
            let ratio = (logp - &mb.old_logp).exp();
            assert!(ratio.gt(1.0 + p.clip_range).any().int64_value(&[]) == 1);
            assert!(ratio.lt(1.0 - p.clip_range).any().int64_value(&[]) == 1);
        }
    }

    /// torch's `clip_grad_norm_` and Adam, in f64 on plain vectors, for one model.
    fn reference_step(
        w: &mut [f64],
        m: &mut [f64],
        v: &mut [f64],
        g: &[f64],
        t: i32,
        p: &PpoParams,
    ) {
        let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let coef = (p.max_grad_norm / (norm + 1e-6)).min(1.0);
        for i in 0..w.len() {
            let gi = g[i] * coef;
            m[i] = BETA1 * m[i] + (1.0 - BETA1) * gi;
            v[i] = BETA2 * v[i] + (1.0 - BETA2) * gi * gi;
            let denom = v[i].sqrt() / (1.0 - BETA2.powi(t)).sqrt() + p.adam_eps;
            w[i] -= p.learning_rate / (1.0 - BETA1.powi(t)) * m[i] / denom;
        }
    }

    #[test]
    fn clip_and_step_is_torch_adam_per_model() {
        let p = PpoParams {
            learning_rate: 0.01,
            ..PpoParams::default()
        };
        let layout = Layout { obs: 3, actions: 2 };
        let (k, n) = (2usize, layout.len());
        let mut rng = Rng::new(7);
        let theta = uniform(&mut rng, k * n, -1.0, 1.0);
        let t = Tensor::from_slice(&theta).view([k as i64, n as i64]);
        let params = layout.split(&t, k as i64);
        let mut adam_m = Tensor::zeros([k as i64, n as i64], (Kind::Float, tch::Device::Cpu));
        let mut adam_v = adam_m.copy();
        let mut w: Vec<f64> = theta.iter().map(|&x| x as f64).collect();
        let (mut m, mut v) = (vec![0.0; k * n], vec![0.0; k * n]);
        // Model 1 starts two steps behind model 0; model 0's gradients are clipped (norm ~ 10),
        // model 1's are not (norm ~ 0.1).
        let mut steps = [2u64, 0];
        for _ in 0..3 {
            let mut g = uniform(&mut rng, k * n, -1.0, 1.0);
            g[..n]
                .iter_mut()
                .for_each(|x| *x *= 10.0 / (n as f32 / 3.0).sqrt());
            g[n..]
                .iter_mut()
                .for_each(|x| *x *= 0.1 / (n as f32 / 3.0).sqrt());
            steps.iter_mut().for_each(|s| *s += 1);
            let gt = Tensor::from_slice(&g).view([k as i64, n as i64]);
            clip_and_step(
                gt,
                &mut adam_m,
                &mut adam_v,
                &params,
                &layout.blocks(),
                &steps,
                &p,
            );
            for (j, &t) in steps.iter().enumerate() {
                let r = j * n..(j + 1) * n;
                let g: Vec<f64> = g[r.clone()].iter().map(|&x| x as f64).collect();
                reference_step(
                    &mut w[r.clone()],
                    &mut m[r.clone()],
                    &mut v[r],
                    &g,
                    t as i32,
                    &p,
                );
            }
        }
        let got: Vec<f32> = {
            let parts: Vec<Tensor> = params.iter().map(|x| x.view([k as i64, -1])).collect();
            Vec::<f32>::try_from(&Tensor::cat(&parts, 1).view([-1])).unwrap()
        };
        let moved = w
            .iter()
            .zip(&theta)
            .map(|(a, &b)| (a - b as f64).abs())
            .fold(0.0, f64::max);
        assert!(moved > 0.01, "the weights moved: {moved}");
        for (i, (&a, &b)) in got.iter().zip(&w).enumerate() {
            assert!((a as f64 - b).abs() < 1e-5, "weight {i}: {a} against {b}");
        }
    }
}
