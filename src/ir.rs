//! The checked program: names resolved to ids, expressions typed and compiled to sensor slots.
//! Everything after the checker (chaining, ACCs, specs, ticking) works on this, never on the AST.

use crate::source::Span;
pub use crate::world::TrainingScenario;
use crate::world::{SkillRef, Slot, Vocabulary};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct CondId(pub u32);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ActionId(pub u32);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

/// A typed expression over sensor slots. Booleans are 0.0 / 1.0, so one `f64` evaluator serves both.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Const(f64),
    Read(Slot),
    Not(Box<Expr>),
    Neg(Box<Expr>),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Cmp(Cmp, Box<Expr>, Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
}

impl Expr {
    pub fn eval(&self, sensors: &[f64]) -> f64 {
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        match self {
            Expr::Const(v) => *v,
            Expr::Read(s) => sensors[s.0 as usize],
            Expr::Not(e) => b(e.eval(sensors) == 0.0),
            Expr::Neg(e) => -e.eval(sensors),
            Expr::Add(l, r) => l.eval(sensors) + r.eval(sensors),
            Expr::Sub(l, r) => l.eval(sensors) - r.eval(sensors),
            Expr::Cmp(op, l, r) => {
                let (l, r) = (l.eval(sensors), r.eval(sensors));
                b(match op {
                    Cmp::Lt => l < r,
                    Cmp::Le => l <= r,
                    Cmp::Gt => l > r,
                    Cmp::Ge => l >= r,
                    Cmp::Eq => l == r,
                    Cmp::Ne => l != r,
                })
            }
            Expr::And(es) => b(es.iter().all(|e| e.eval(sensors) != 0.0)),
            Expr::Or(es) => b(es.iter().any(|e| e.eval(sensors) != 0.0)),
        }
    }

    pub fn holds(&self, sensors: &[f64]) -> bool {
        self.eval(sensors) != 0.0
    }
}

#[derive(Debug)]
pub struct Condition {
    pub name: String,
    pub expr: Expr,
    /// The source text of the expression, for specs and documentation.
    pub source: String,
    pub span: Span,
}

#[derive(Debug)]
pub struct Action {
    pub name: String,
    /// In the order written: the order of the sequence they chain into.
    pub pre: Vec<(CondId, Span)>,
    pub post: Vec<CondId>,
    pub skill: SkillRef,
    pub span: Span,
}

/// PPO hyperparameters; defaults are Stable-Baselines3's.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct PpoParams {
    pub learning_rate: f64,
    pub n_steps: u32,
    pub batch_size: u32,
    pub n_epochs: u32,
    pub gamma: f64,
    pub gae_lambda: f64,
    pub clip_range: f64,
    pub ent_coef: f64,
    pub vf_coef: f64,
    pub max_grad_norm: f64,
    pub adam_eps: f64,
    /// Rewards are multiplied by this before GAE and the value loss (not in SB3's PPO, whose rewards
    /// are scaled, if at all, by a `VecNormalize` wrapper). With Definition 6's +-1000 rewards the
    /// value loss is ~1e5, and one gradient-norm clip over actor and critic together (as SB3's) then
    /// shrinks the actor's step to almost nothing; a scale leaves the optimal policy as it is.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub reward_scale: f64,
}

fn one() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

impl Default for PpoParams {
    fn default() -> Self {
        PpoParams {
            learning_rate: 3e-4,
            n_steps: 2048,
            batch_size: 64,
            n_epochs: 10,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_range: 0.2,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            adam_eps: 1e-5,
            reward_scale: 1.0,
        }
    }
}

/// One named configuration of a learned action's RL problem (Definition 6).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RlConfig {
    pub name: String,
    pub m_p: f64,
    pub m_t: f64,
    pub m_acc: f64,
    /// The weights of the world's own reward terms (`Vocabulary::rewards`, in that order; minecraft's
    /// `m_damage` and `m_death`): not in Definition 6, all 0 unless set.
    pub world_rewards: Vec<f64>,
    pub end_on_acc: bool,
    /// The scenarios the action trains in (`scenario = N`, `"FILE"` or a list of them; empty: none
    /// given). With several, each training world draws one from its seed.
    pub scenarios: Vec<TrainingScenario>,
    pub max_steps: u32,
    pub timesteps: u64,
    /// Training runs from different seeds; the one with the best mean training reward is kept.
    pub restarts: u32,
    pub ppo: PpoParams,
    /// `shaping = EXPR`: a potential over the sensors added to the reward as `gamma * phi(s') -
    /// phi(s)` (Ng, Harada and Russell 1999); `None` unless set.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shaping: Option<Shaping>,
}

/// A checked `shaping = EXPR`: the potential, and its text as written.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Shaping {
    #[serde(skip)]
    pub expr: Expr,
    pub source: String,
}

impl RlConfig {
    pub fn defaults(name: &str, world: &Vocabulary) -> RlConfig {
        RlConfig {
            name: name.to_string(),
            m_p: 1000.0,
            m_t: -0.1,
            m_acc: 0.0,
            world_rewards: vec![0.0; world.rewards.len()],
            end_on_acc: false,
            scenarios: Vec::new(),
            max_steps: 2500,
            timesteps: 2_000_000,
            restarts: 1,
            ppo: PpoParams::default(),
            shaping: None,
        }
    }
}

#[derive(Debug)]
pub struct Learned {
    pub action: ActionId,
    /// One per `config` block, in order (a single `default` without any).
    pub configs: Vec<RlConfig>,
}

#[derive(Debug)]
pub struct Program {
    pub world: &'static Vocabulary,
    pub conditions: Vec<Condition>,
    pub actions: Vec<Action>,
    pub goals: Vec<(CondId, Span)>,
    pub learned: Vec<Learned>,
}

impl Program {
    pub fn cond(&self, c: CondId) -> &Condition {
        &self.conditions[c.0 as usize]
    }

    pub fn action(&self, a: ActionId) -> &Action {
        &self.actions[a.0 as usize]
    }

    pub fn action_by_name(&self, name: &str) -> Option<ActionId> {
        self.actions
            .iter()
            .position(|a| a.name == name)
            .map(|i| ActionId(i as u32))
    }

    pub fn learned(&self, a: ActionId) -> Option<&Learned> {
        self.learned.iter().find(|l| l.action == a)
    }
}
