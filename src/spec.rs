//! RL problem specs (Definition 6): one per learned action and configuration, from the checked
//! program, the chained tree and its ACCs. Serialised with serde (RON by default, or JSON).

use crate::acc::AccTables;
use crate::chain::Bt;
use crate::ir::{CondId, EvalSettings, Keep, PpoParams, Program, TrainingScenario};
use crate::options::Pick;
use serde::Serialize;

#[derive(Debug, Serialize)]
pub struct Specs {
    pub world: String,
    pub specs: Vec<RlSpec>,
}

/// An action's training scenarios as its spec writes them: one as `2` or `"band.ron"` (as specs
/// were before lists), several as `[1, 2]` or `[2, "band.ron"]`.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Scenarios {
    One(TrainingScenario),
    List(Vec<TrainingScenario>),
}

impl Scenarios {
    pub fn listed(&self) -> &[TrainingScenario] {
        match self {
            Scenarios::One(n) => std::slice::from_ref(n),
            Scenarios::List(ns) => ns,
        }
    }

    pub fn of(ns: &[TrainingScenario]) -> Option<Scenarios> {
        match ns {
            [] => None,
            [n] => Some(Scenarios::One(n.clone())),
            _ => Some(Scenarios::List(ns.to_vec())),
        }
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CondSpec {
    pub name: String,
    pub expr: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Reward {
    /// Given when the postcondition holds after the step.
    pub m_p: f64,
    /// Given when any ACC is false after the step (and the postcondition does not hold).
    pub m_acc: f64,
    /// Given otherwise.
    pub m_t: f64,
    /// The world's own terms, added on top (an extension; all 0 is Definition 6), by their settings'
    /// names: minecraft's `m_damage` per point of damage dealt to hostiles, `m_death` on death.
    pub world: Vec<(&'static str, f64)>,
}

/// As a struct whose fields are `m_p`, `m_acc`, `m_t` and then the world's settings, so a spec reads
/// the same whichever world declares the terms.
impl Serialize for Reward {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Reward", 3 + self.world.len())?;
        st.serialize_field("m_p", &self.m_p)?;
        st.serialize_field("m_acc", &self.m_acc)?;
        st.serialize_field("m_t", &self.m_t)?;
        for (name, v) in &self.world {
            st.serialize_field(name, v)?;
        }
        st.end()
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Termination {
    pub on_postcondition: bool,
    /// On any of the world's terminal outcomes (`Vocabulary::outcomes`: minecraft's death, the
    /// warehouse's flat battery); the name is minecraft's, kept so that specs and fingerprints stay as they were.
    pub on_death: bool,
    pub max_steps: u32,
    pub on_acc_violation: bool,
    /// Ending an episode on an ACC violation never resets the world: the tree repairs the ACC and
    /// the next episode starts when the action runs again.
    pub reset_world_on_acc_violation: bool,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObservationSpace {
    pub size: usize,
    pub fields: Vec<String>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ActionSpace {
    pub discrete: usize,
    pub actions: Vec<String>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RlSpec {
    pub action: String,
    /// For a grounding of a parameterised action, which one: each grounding trains a policy of
    /// its own. Left out for a ground action, so that its spec (and fingerprint) is as it was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grounding: Option<GroundingSpec>,
    pub config: String,
    pub preconditions: Vec<CondSpec>,
    pub postcondition: Vec<CondSpec>,
    pub acc: Vec<CondSpec>,
    pub reward: Reward,
    /// `shaping = EXPR` as written: after each step the reward gains `gamma * phi(s') - phi(s)`,
    /// with `phi` this expression over the sensors and 0 at a terminal state. Left out when unset,
    /// so specs (and fingerprints) without it are as they were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shaping: Option<String>,
    pub termination: Termination,
    /// The training scenario's number, or the list drawn from (`[1, 2]`); `null` when none is given.
    pub scenario: Option<Scenarios>,
    pub timesteps: u64,
    /// Training runs from different seeds, the best kept; left out when 1.
    #[serde(skip_serializing_if = "is_one")]
    pub restarts: u32,
    /// Evaluation during training; left out when the run is not evaluated, so that specs (and
    /// fingerprints) without it are as they were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluation: Option<EvalSpec>,
    pub ppo: PpoParams,
    /// The skill that runs the action until a policy is trained.
    pub scripted_skill: String,
    pub observation: ObservationSpace,
    pub action_space: ActionSpace,
}

/// How a run is evaluated while it trains, and whether its evaluations choose the policy kept.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EvalSpec {
    /// Environment steps between evaluations: one follows the rollout that reaches each multiple.
    pub every: u64,
    pub episodes: u32,
    pub decisions: Pick,
    pub keep: Keep,
}

impl EvalSpec {
    fn of(e: &EvalSettings) -> Option<EvalSpec> {
        Some(EvalSpec {
            every: e.every()?,
            episodes: e.episodes,
            decisions: e.pick,
            keep: e.keep,
        })
    }
}

/// The parameterised action a learned grounding was made from, and its nouns. A policy per
/// grounding, not one policy with the noun in its observation: the worlds' observations already
/// describe the target of the skill's noun (minecraft's `target` fields), a grounding's episodes
/// are its own (its own pre- and postconditions and ACCs), and a ground table's learned action
/// trains exactly as it did.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GroundingSpec {
    pub of: String,
    /// Each parameter and its noun.
    pub args: Vec<(String, String)>,
}

fn is_one(n: &u32) -> bool {
    *n == 1
}

pub fn specs(p: &Program, bt: &Bt) -> Specs {
    let cond = |c: CondId| CondSpec {
        name: p.cond(c).name.clone(),
        expr: p.cond(c).source.clone(),
    };
    let w = p.world;
    let mut out = Vec::new();
    let tables = AccTables::new(bt, p);
    for l in &p.learned {
        let a = p.action(l.action);
        let acc: Vec<CondSpec> = tables.acc_of(p, l.action).into_iter().map(cond).collect();
        for c in &l.configs {
            out.push(RlSpec {
                action: a.name.clone(),
                grounding: a.grounding.as_ref().map(|g| GroundingSpec {
                    of: g.head.clone(),
                    args: g.args.clone(),
                }),
                config: c.name.clone(),
                preconditions: a.pre.iter().map(|(c, _)| cond(*c)).collect(),
                postcondition: a.post.iter().map(|c| cond(*c)).collect(),
                acc: acc.clone(),
                reward: Reward {
                    m_p: c.m_p,
                    m_acc: c.m_acc,
                    m_t: c.m_t,
                    world: w
                        .rewards
                        .iter()
                        .zip(&c.world_rewards)
                        .map(|(r, v)| (r.setting, *v))
                        .collect(),
                },
                shaping: c.shaping.as_ref().map(|s| s.source.clone()),
                termination: Termination {
                    on_postcondition: true,
                    on_death: true,
                    max_steps: c.max_steps,
                    on_acc_violation: c.end_on_acc,
                    reset_world_on_acc_violation: false,
                },
                scenario: Scenarios::of(&c.scenarios),
                timesteps: c.timesteps,
                restarts: c.restarts,
                evaluation: EvalSpec::of(&c.eval),
                ppo: c.ppo.clone(),
                scripted_skill: w.skill_name(a.skill),
                observation: ObservationSpace {
                    size: w.observation_size,
                    fields: w.observation.iter().map(|s| s.to_string()).collect(),
                },
                action_space: ActionSpace {
                    discrete: w.primitive_actions.len(),
                    actions: w.primitive_actions.iter().map(|s| s.to_string()).collect(),
                },
            });
        }
    }
    Specs {
        world: w.name.to_string(),
        specs: out,
    }
}
