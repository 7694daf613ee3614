//! PPO (clipped surrogate, GAE, value loss, entropy bonus, per-minibatch advantage normalisation,
//! gradient-norm clipping, orthogonal init) on libtorch, with separate 64-64 tanh actor and critic as
//! Stable-Baselines3's MlpPolicy. Only the update runs in libtorch; rollouts use the plain-Rust copy
//! of the networks (`Policy`), refreshed after every update.

use super::policy::{Mlp, Policy, PolicyMeta};
use crate::ir::PpoParams;
use crate::world::minecraft::sim::Rng;
use tch::nn::{self, OptimizerConfig};
use tch::{Kind, Tensor};

pub const HIDDEN: [usize; 2] = [64, 64];

/// The actor and the critic are separate networks (no shared weights), but they are evaluated
/// together: their first layers as one `[128, obs]` linear map, the rest as batched matrix products
/// over a leading axis of 2 (the critic's 1-wide head padded to the actor's width; the padding never
/// receives gradient). Half the tensor ops of two separate MLPs, and op overhead is what a 64-sample
/// minibatch costs.
pub struct Ppo {
    _vs: nn::VarStore,
    /// `[2*H0, obs]` and `[2*H0]`: both first layers, actor rows first.
    w1: Tensor,
    b1: Tensor,
    /// `[2, H0, H1]` and `[2, 1, H1]`, laid out for `h @ w`.
    w2: Tensor,
    b2: Tensor,
    /// `[2, H1, n_actions]` and `[2, 1, n_actions]`; the critic uses column 0.
    w3: Tensor,
    b3: Tensor,
    opt: nn::Optimizer,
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

#[derive(Clone, Copy, Debug, Default)]
pub struct UpdateStats {
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
}

/// A `[rows, cols]` matrix with orthonormal rows or columns, times `gain`: the Q of a QR
/// decomposition of a standard normal matrix, signs fixed by R's diagonal (as torch's `orthogonal_`).
fn orthogonal(rng: &mut Rng, gain: f64, rows: i64, cols: i64) -> Tensor {
    let (n, m) = if rows < cols {
        (cols, rows)
    } else {
        (rows, cols)
    };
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
    (q * gain).contiguous()
}

impl Ppo {
    /// Networks initialised from `seed` (orthogonal: gain sqrt 2 hidden, 0.01 policy head, 1 value head).
    /// The random draws come from our own generator, not libtorch's global one, so that policies
    /// trained side by side in one process cannot disturb each other's initialisation.
    pub fn new(obs: usize, n_actions: usize, p: &PpoParams, seed: u64) -> Ppo {
        let (h0, h1, na) = (HIDDEN[0] as i64, HIDDEN[1] as i64, n_actions as i64);
        let cpu = tch::Device::Cpu;
        let mut rng = Rng::new(seed);
        let mut orth = |gain: f64, out: i64, inp: i64| orthogonal(&mut rng, gain, out, inp);
        let g = 2f64.sqrt();
        let a1 = orth(g, h0, obs as i64);
        let c1 = orth(g, h0, obs as i64);
        let a2 = orth(g, h1, h0);
        let c2 = orth(g, h1, h0);
        let a3 = orth(0.01, na, h1);
        let c3 = orth(1.0, 1, h1);
        let c3_padded = Tensor::cat(&[c3, Tensor::zeros([na - 1, h1], (Kind::Float, cpu))], 0);
        let vs = nn::VarStore::new(cpu);
        let root = vs.root();
        let w1 = root.var_copy("w1", &Tensor::cat(&[a1, c1], 0));
        let b1 = root.var_copy("b1", &Tensor::zeros([2 * h0], (Kind::Float, cpu)));
        let w2 = root.var_copy("w2", &Tensor::stack(&[a2.tr(), c2.tr()], 0).contiguous());
        let b2 = root.var_copy("b2", &Tensor::zeros([2, 1, h1], (Kind::Float, cpu)));
        let w3 = root.var_copy(
            "w3",
            &Tensor::stack(&[a3.tr(), c3_padded.tr()], 0).contiguous(),
        );
        let b3 = root.var_copy("b3", &Tensor::zeros([2, 1, na], (Kind::Float, cpu)));
        let opt = nn::Adam {
            eps: p.adam_eps,
            ..Default::default()
        }
        .build(&vs, p.learning_rate)
        .expect("Adam builds on a CPU var store");
        Ppo {
            _vs: vs,
            w1,
            b1,
            w2,
            b2,
            w3,
            b3,
            opt,
            p: p.clone(),
            actor_sizes: vec![obs, HIDDEN[0], HIDDEN[1], n_actions],
            critic_sizes: vec![obs, HIDDEN[0], HIDDEN[1], 1],
        }
    }

    /// Logits `[B, n_actions]` and values `[B]` of a batch of observations.
    fn forward(&self, x: &Tensor) -> (Tensor, Tensor) {
        let b = x.size()[0];
        let h0 = HIDDEN[0] as i64;
        let h = x.linear(&self.w1, Some(&self.b1)).tanh(); // [B, 2*H0]
        let h = h.view([b, 2, h0]).transpose(0, 1); // [2, B, H0]
        let h = self.b2.baddbmm(&h, &self.w2, 1.0, 1.0).tanh(); // [2, B, H1]
        let out = self.b3.baddbmm(&h, &self.w3, 1.0, 1.0); // [2, B, A]
        (out.get(0), out.get(1).select(1, 0))
    }

    /// The networks as a plain-Rust policy.
    pub fn policy(&self, meta: PolicyMeta) -> Policy {
        let v = |t: &Tensor| {
            Vec::<f32>::try_from(&t.detach().contiguous().reshape([-1])).expect("f32 parameters")
        };
        let h0 = HIDDEN[0] as i64;
        let na = self.actor_sizes[3] as i64;
        let net = |k: i64, sizes: &[usize], head: i64| Mlp {
            sizes: sizes.to_vec(),
            layers: vec![
                (
                    v(&self.w1.narrow(0, k * h0, h0)),
                    v(&self.b1.narrow(0, k * h0, h0)),
                ),
                (v(&self.w2.get(k).tr()), v(&self.b2.get(k))),
                (
                    v(&self.w3.get(k).narrow(1, 0, head).tr()),
                    v(&self.b3.get(k).narrow(1, 0, head)),
                ),
            ],
        };
        Policy {
            meta,
            actor: net(0, &self.actor_sizes, na),
            critic: net(1, &self.critic_sizes, 1),
        }
    }

    /// Loads weights from a saved policy (to resume training).
    pub fn load(&mut self, p: &Policy) -> Result<(), String> {
        if p.actor.sizes != self.actor_sizes || p.critic.sizes != self.critic_sizes {
            return Err("checkpoint network shapes differ".into());
        }
        let h0 = HIDDEN[0] as i64;
        let (obs, h1, na) = (
            self.actor_sizes[0] as i64,
            HIDDEN[1] as i64,
            self.actor_sizes[3] as i64,
        );
        let t = |x: &[f32], shape: &[i64]| Tensor::from_slice(x).view(shape);
        tch::no_grad(|| {
            for (k, m, head) in [(0i64, &p.actor, na), (1, &p.critic, 1)] {
                self.w1
                    .narrow(0, k * h0, h0)
                    .copy_(&t(&m.layers[0].0, &[h0, obs]));
                self.b1
                    .narrow(0, k * h0, h0)
                    .copy_(&t(&m.layers[0].1, &[h0]));
                self.w2.get(k).copy_(&t(&m.layers[1].0, &[h1, h0]).tr());
                self.b2.get(k).copy_(&t(&m.layers[1].1, &[1, h1]));
                self.w3
                    .get(k)
                    .narrow(1, 0, head)
                    .copy_(&t(&m.layers[2].0, &[head, h1]).tr());
                self.b3
                    .get(k)
                    .narrow(1, 0, head)
                    .copy_(&t(&m.layers[2].1, &[1, head]));
            }
        });
        Ok(())
    }

    /// `n_epochs` passes over the rollout in shuffled minibatches of `batch_size`.
    pub fn update(
        &mut self,
        r: &Rollout,
        adv: &[f32],
        returns: &[f32],
        rng: &mut Rng,
    ) -> UpdateStats {
        let n = r.len();
        let obs_dim = self.actor_sizes[0] as i64;
        let obs = Tensor::from_slice(&r.obs).view([n as i64, obs_dim]);
        let actions = Tensor::from_slice(&r.actions);
        let old_logp = Tensor::from_slice(&r.logp);
        let adv_all = Tensor::from_slice(adv);
        let ret_all = Tensor::from_slice(returns);
        let clip = self.p.clip_range;
        let mut idx: Vec<i64> = (0..n as i64).collect();
        let (mut stats, mut batches) = (UpdateStats::default(), 0.0);
        for epoch in 0..self.p.n_epochs {
            for i in (1..idx.len()).rev() {
                idx.swap(i, rng.below(i as u32 + 1) as usize);
            }
            for chunk in idx.chunks(self.p.batch_size as usize) {
                let b = Tensor::from_slice(chunk);
                let o = obs.index_select(0, &b);
                let a = actions.index_select(0, &b);
                let (logits, values) = self.forward(&o);
                let logp_all = logits.log_softmax(-1, Kind::Float);
                let logp = logp_all.gather(1, &a.unsqueeze(1), false).squeeze_dim(1);
                let entropy = -(logp_all.exp() * &logp_all).sum_dim_intlist(-1, false, Kind::Float);
                let mut adv_b = adv_all.index_select(0, &b);
                if chunk.len() > 1 {
                    adv_b = (&adv_b - adv_b.mean(Kind::Float)) / (adv_b.std(true) + 1e-8);
                }
                let ratio = (&logp - old_logp.index_select(0, &b)).exp();
                let surrogate =
                    (&adv_b * &ratio).minimum(&(&adv_b * ratio.clamp(1.0 - clip, 1.0 + clip)));
                let policy_loss = -surrogate.mean(Kind::Float);
                let value_loss = (ret_all.index_select(0, &b) - &values)
                    .square()
                    .mean(Kind::Float);
                let entropy_loss = -entropy.mean(Kind::Float);
                let loss =
                    &policy_loss + self.p.ent_coef * &entropy_loss + self.p.vf_coef * &value_loss;
                self.opt.zero_grad();
                loss.backward();
                self.opt.clip_grad_norm(self.p.max_grad_norm);
                self.opt.step();
                if epoch + 1 < self.p.n_epochs {
                    continue;
                }
                // Statistics over the last epoch only: reading them costs tensor ops and syncs.
                tch::no_grad(|| {
                    let log_ratio = ratio.log();
                    stats.approx_kl += ((&ratio - 1.0) - log_ratio)
                        .mean(Kind::Float)
                        .double_value(&[]);
                    stats.clip_fraction += (&ratio - 1.0)
                        .abs()
                        .gt(clip)
                        .to_kind(Kind::Float)
                        .mean(Kind::Float)
                        .double_value(&[]);
                    stats.policy_loss += policy_loss.double_value(&[]);
                    stats.value_loss += value_loss.double_value(&[]);
                    stats.entropy += -entropy_loss.double_value(&[]);
                });
                batches += 1.0;
            }
        }
        for v in [
            &mut stats.policy_loss,
            &mut stats.value_loss,
            &mut stats.entropy,
            &mut stats.approx_kl,
            &mut stats.clip_fraction,
        ] {
            *v /= batches;
        }
        stats
    }
}
