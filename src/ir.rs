//! The checked program: names resolved to ids, expressions typed and compiled to sensor slots.
//! Everything after the checker (chaining, ACCs, specs, ticking) works on this, never on the AST.

use crate::kinds::{Kind, Memory};
use crate::source::Span;
pub use crate::world::TrainingScenario;
use crate::world::{SkillRef, Slot, Vocabulary};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct CondId(pub u32);

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct ActionId(pub u32);

/// A node of a tree, chained or written by hand. Algorithm 1 builds only reactive Sequences and
/// Fallbacks, conditions and actions; the rest come from `tree` items (see `docs/semantics.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    /// Reactive (BT.CPP's `ReactiveSequence`): every tick from its first child.
    Sequence,
    /// Reactive (BT.CPP's `ReactiveFallback`).
    Fallback,
    /// BT.CPP's `Sequence`: resumes at the child that was Running.
    MemorySequence,
    /// BT.CPP's `Fallback`: resumes at the child that was Running.
    MemoryFallback,
    /// Succeeds once `success` children have, fails once that is out of reach.
    Parallel {
        success: u32,
    },
    Decorator(Decorator),
    Condition(CondId),
    Action(ActionId),
}

/// A node with one child that changes what the child returns, or how often it is ticked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decorator {
    /// Ticks the child again after a Failure, up to this many attempts.
    Retry(u32),
    /// Ticks the child again after a Success, until it has succeeded this many times.
    Repeat(u32),
    /// Fails, halting the child, on the tick this many ticks after the child started running.
    Timeout(u32),
    Inverter,
    ForceSuccess,
    ForceFailure,
}

impl Node {
    /// Whether the node keeps something from one tick to the next (which child was running, how
    /// many attempts or ticks have passed): a tree without such nodes ticks every tick afresh.
    pub fn remembers(self) -> bool {
        self.kind()
            .is_some_and(|(k, _)| k.info().memory == Memory::Remembers)
    }

    /// An inner node's kind and its number (0 for a kind without one); `None` for a leaf.
    pub fn kind(self) -> Option<(Kind, u32)> {
        Some(match self {
            Node::Sequence => (Kind::Sequence, 0),
            Node::Fallback => (Kind::Fallback, 0),
            Node::MemorySequence => (Kind::MemorySequence, 0),
            Node::MemoryFallback => (Kind::MemoryFallback, 0),
            Node::Parallel { success } => (Kind::Parallel, success),
            Node::Decorator(d) => match d {
                Decorator::Retry(n) => (Kind::Retry, n),
                Decorator::Repeat(n) => (Kind::Repeat, n),
                Decorator::Timeout(n) => (Kind::Timeout, n),
                Decorator::Inverter => (Kind::Inverter, 0),
                Decorator::ForceSuccess => (Kind::ForceSuccess, 0),
                Decorator::ForceFailure => (Kind::ForceFailure, 0),
            },
            Node::Condition(_) | Node::Action(_) => return None,
        })
    }

    /// The inner node of this kind and number (ignored by a kind without one).
    pub fn inner(kind: Kind, number: u32) -> Node {
        match kind {
            Kind::Sequence => Node::Sequence,
            Kind::Fallback => Node::Fallback,
            Kind::MemorySequence => Node::MemorySequence,
            Kind::MemoryFallback => Node::MemoryFallback,
            Kind::Parallel => Node::Parallel { success: number },
            Kind::Retry => Node::Decorator(Decorator::Retry(number)),
            Kind::Repeat => Node::Decorator(Decorator::Repeat(number)),
            Kind::Timeout => Node::Decorator(Decorator::Timeout(number)),
            Kind::Inverter => Node::Decorator(Decorator::Inverter),
            Kind::ForceSuccess => Node::Decorator(Decorator::ForceSuccess),
            Kind::ForceFailure => Node::Decorator(Decorator::ForceFailure),
        }
    }
}

/// How a node kind is written in each of btc's formats ([`crate::kinds::KINDS`]' row), and its one
/// number, if any, with that number's name (a port in BT.CPP).
pub struct Spelling {
    pub keyword: &'static str,
    pub btcpp: &'static str,
    pub dot: &'static str,
    pub text: &'static str,
    pub number: Option<(&'static str, u32)>,
}

pub use crate::syntax::TICK_MS;

impl Node {
    /// The spelling of an inner node (`None` for conditions and actions, which are written by
    /// their names).
    pub fn spelling(self) -> Option<Spelling> {
        let (kind, number) = self.kind()?;
        let k = kind.info();
        Some(Spelling {
            keyword: k.keyword,
            btcpp: k.btcpp,
            dot: k.dot,
            text: k.text,
            number: k.number.map(|n| (n.name, number)),
        })
    }
}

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
    /// Whether the expression reads some sensor (else its value is known without a world).
    pub fn reads_sensors(&self) -> bool {
        match self {
            Expr::Const(_) => false,
            Expr::Read(_) => true,
            Expr::Not(e) | Expr::Neg(e) => e.reads_sensors(),
            Expr::Add(l, r) | Expr::Sub(l, r) | Expr::Cmp(_, l, r) => {
                l.reads_sensors() || r.reads_sensors()
            }
            Expr::And(es) | Expr::Or(es) => es.iter().any(Expr::reads_sensors),
        }
    }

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
    /// What it was made from, if it is a grounding of a parameterised condition.
    pub grounding: Option<Grounding>,
}

#[derive(Debug)]
pub struct Action {
    pub name: String,
    /// In the order written: the order of the sequence they chain into.
    pub pre: Vec<(CondId, Span)>,
    pub post: Vec<CondId>,
    pub skill: SkillRef,
    pub span: Span,
    /// What it was made from, if it is a grounding of a parameterised action.
    pub grounding: Option<Grounding>,
}

/// A grounding of a parameterised condition or action: `close_to(cow)` is `close_to` with
/// `x = cow`. Its name is [`crate::syntax::ast::grounded_name`] of these.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grounding {
    /// The parameterised item's name.
    pub head: String,
    /// Each parameter and its noun, in the parameters' order.
    pub args: Vec<(String, String)>,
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
    /// Evaluation during training (`eval_every`, `eval_episodes`, `eval_decisions`, `keep`); left
    /// out as written where it is the default, so that what is emitted is as it was.
    #[serde(skip_serializing_if = "EvalSettings::is_default")]
    pub eval: EvalSettings,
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
            eval: EvalSettings::default(),
            shaping: None,
        }
    }
}

/// Which of a run's policies is kept under the name `btc run` reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Keep {
    /// The one at the rollout with the best mean training reward of the last 100 episodes.
    #[default]
    Reward,
    /// The one that did best when evaluated: success, then fewer ACC violations, then fewer ticks.
    Eval,
}

/// Evaluation during training, as Stable-Baselines3's `EvalCallback` does it: after the rollout
/// that reaches each multiple of `every` environment steps, the policy runs `episodes` whole-tree
/// episodes of the action's training scenarios, from a seed apart from training's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalSettings {
    /// `eval_every`, as written.
    pub every: Option<u64>,
    pub episodes: u32,
    pub pick: crate::options::Pick,
    pub keep: Keep,
}

/// `EvalCallback`'s defaults: every 10,000 steps, 5 episodes, the most probable primitive.
impl Default for EvalSettings {
    fn default() -> Self {
        EvalSettings {
            every: None,
            episodes: 5,
            pick: crate::options::Pick::Greedy,
            keep: Keep::Reward,
        }
    }
}

impl EvalSettings {
    fn is_default(&self) -> bool {
        *self == EvalSettings::default()
    }

    /// `eval_every` when the run is evaluated: as written, or 10,000 steps where only `keep =
    /// "eval"` asks for it; `None`: no evaluation.
    pub fn every(&self) -> Option<u64> {
        match (self.every, self.keep) {
            (Some(n), _) => Some(n),
            (None, Keep::Eval) => Some(10_000),
            (None, Keep::Reward) => None,
        }
    }
}

#[derive(Debug)]
pub struct Learned {
    pub action: ActionId,
    /// The action's name in the learn block.
    pub span: Span,
    /// One per `config` block, in order (a single `default` without any).
    pub configs: Vec<RlConfig>,
}

/// A node of a tree written by hand, its names resolved.
#[derive(Clone, Debug)]
pub enum Written {
    /// A composite or a decorator with its children, or a condition or an action (no children).
    Node(Node, Vec<Written>, Span),
    /// `achieve(COND)`: COND's backward-chained expansion.
    Achieve(CondId, Span),
    /// Another tree, by its index in [`Program::trees`].
    Call(usize, Span),
}

impl Written {
    pub fn span(&self) -> Span {
        match self {
            Written::Node(_, _, s) | Written::Achieve(_, s) | Written::Call(_, s) => *s,
        }
    }
}

/// `tree NAME { … }`, checked.
#[derive(Clone, Debug)]
pub struct Tree {
    pub name: String,
    pub body: Written,
    /// The name's place.
    pub span: Span,
}

#[derive(Debug)]
pub struct Program {
    pub world: &'static Vocabulary,
    pub conditions: Vec<Condition>,
    pub actions: Vec<Action>,
    pub goals: Vec<(CondId, Span)>,
    pub learned: Vec<Learned>,
    /// Every `tree` of the file and its imports.
    pub trees: Vec<Tree>,
    /// The tree named `main`, the root, in a file without goals.
    pub main: Option<usize>,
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
