//! The minecraft-like world: a walled grid arena with fire, hostiles, cows and apple trees.
//! Its rules (and their numbers) are documented in `docs/minecraft-world.md`.
//!
//! By concern: `rules` (numbers and kinds), `arena` (a scenario's static layout), `sim` (dynamics),
//! `sense` (sensors and observation), `skills` (scripted skills), `render`, `scenario` (files).

pub mod arena;
pub mod render;
pub mod rules;
pub mod scenario;
pub mod sense;
pub mod sim;
pub mod skills;

pub use arena::Arena;
pub use rules::{Control, Kind};
pub use scenario::Scenario;
pub use sim::Minecraft;
pub use skills::{Act, Skill};

use super::vocab::{
    Nouns, OutcomeSpec, Param, RewardSpec, SensorSpec, Sign, SkillSpec, Ty, Vocabulary,
};
use std::sync::Arc;

/// Entity kinds, in the order their sensor slots are laid out.
pub const ENTITIES: &[&str] = &["fire", "hostile", "cow", "apple", "tree"];
/// Item kinds, in inventory order.
pub const ITEMS: &[&str] = &["sword", "food", "materials", "crafting_table"];
/// The noun lists' places in `VOCABULARY.nouns`.
const ENTITY: usize = 0;
const ITEM: usize = 1;

pub const VOCABULARY: Vocabulary = Vocabulary {
    name: "minecraft",
    sensors: &[
        SensorSpec {
            name: "dist",
            param: Param::Noun(ENTITY),
            ty: Ty::Num,
            doc: "distance in cells to the nearest entity of the kind (1000 if there is none)",
        },
        SensorSpec {
            name: "visible",
            param: Param::Noun(ENTITY),
            ty: Ty::Bool,
            doc: "an entity of the kind is within view range with a clear line of sight",
        },
        SensorSpec {
            name: "has",
            param: Param::Noun(ITEM),
            ty: Ty::Bool,
            doc: "the inventory holds at least one of the item",
        },
        SensorSpec {
            name: "count",
            param: Param::Noun(ITEM),
            ty: Ty::Num,
            doc: "how many of the item the inventory holds",
        },
        SensorSpec {
            name: "health",
            param: Param::None,
            ty: Ty::Num,
            doc: "the agent's health, 0 to 20",
        },
        SensorSpec {
            name: "hunger",
            param: Param::None,
            ty: Ty::Num,
            doc: "the agent's hunger, 0 (full) to 20 (starving)",
        },
        SensorSpec {
            name: "attacked",
            param: Param::None,
            ty: Ty::Bool,
            doc: "a hostile is chasing the agent",
        },
    ],
    skills: &[
        SkillSpec {
            name: "flee",
            param: Param::Noun(ENTITY),
            doc: "walk the shortest path to the nearest tile far enough from every entity of the kind",
        },
        SkillSpec {
            name: "fight",
            param: Param::Noun(ENTITY),
            doc: "approach the nearest entity of the kind and attack it when adjacent",
        },
        SkillSpec {
            name: "approach",
            param: Param::Noun(ENTITY),
            doc: "walk the shortest path to the nearest entity of the kind, blind to hazards",
        },
        SkillSpec {
            name: "explore",
            param: Param::None,
            doc: "walk towards the arena's least recently seen quarter",
        },
        SkillSpec {
            name: "pick",
            param: Param::Noun(ENTITY),
            doc: "take an item from an adjacent entity (an apple from a tree)",
        },
        SkillSpec {
            name: "eat",
            param: Param::None,
            doc: "eat one food",
        },
        SkillSpec {
            name: "craft",
            param: Param::Noun(ITEM),
            doc: "craft the item from materials (a sword also needs a crafting table)",
        },
        SkillSpec {
            name: "gather",
            param: Param::Noun(ENTITY),
            doc: "walk to the nearest entity of the kind and collect materials from it",
        },
    ],
    nouns: &[
        Nouns {
            kind: "entity",
            names: ENTITIES,
        },
        Nouns {
            kind: "item",
            names: ITEMS,
        },
    ],
    primitive_actions: &[
        "turn_left",
        "turn_right",
        "move_forward",
        "move_backward",
        "stay",
        "attack",
    ],
    observation: &[
        "fire: distance/50, direction cos and sin mapped to [0,1]",
        "hostile: distance/50, direction cos and sin mapped to [0,1]",
        "target: distance/50, direction cos and sin mapped to [0,1]",
        "health/20",
        "hostile health/20",
        "hostile chasing (0/1)",
        "target visible (0/1)",
        "hunger/20",
        "has food (0/1)",
        "has sword (0/1)",
        "11x11 grid round the agent, rotated to its heading: 0 floor, 0.5 wall, 1 fire",
    ],
    observation_size: 9 + 7 + 121,
    outcomes: &[OutcomeSpec {
        name: "died",
        doc: "the agent's health reached 0",
    }],
    outcome_heading: "deaths",
    rewards: &[
        RewardSpec {
            setting: "m_damage",
            doc: "per point of damage the agent dealt to hostiles",
            sign: Sign::NonNegative,
            why: "this coefficient cannot be negative",
        },
        RewardSpec {
            setting: "m_death",
            doc: "on death",
            sign: Sign::NonPositive,
            why: "dying must not pay",
        },
    ],
    // 2: the repair after an ACC violation is charged to the step that caused it.
    version: "minecraft-2",
};

/// The minecraft world's part of a trace line.
#[derive(serde::Serialize)]
pub struct Trace {
    /// x, z, health, hunger.
    pub agent: (i32, i32, f32, f32),
    /// x, z, awake.
    pub hostiles: Vec<(i32, i32, bool)>,
    pub cows: Vec<(i32, i32)>,
}

impl super::World for Minecraft {
    type Scenario = Scenario;
    type Layout = Arena;
    type Control = Control;
    type Skill = Skill;
    type Trace = Trace;

    fn vocabulary() -> &'static Vocabulary {
        &VOCABULARY
    }
    fn layout(scenario: &Scenario) -> Arena {
        Arena::build(scenario)
    }
    fn reset(scenario: &Scenario, layout: &Arc<Arena>, seed: u64) -> Minecraft {
        Minecraft::new(scenario, layout.clone(), seed)
    }
    #[inline]
    fn sensors(&self) -> &[f64] {
        &self.sensors
    }
    fn skill(r: super::SkillRef) -> Skill {
        Skill::from_ref(r)
    }
    #[inline]
    fn act(&mut self, skill: Skill) -> Act {
        skill.act(self)
    }
    fn primitive(i: usize) -> Control {
        Control::PRIMITIVES[i]
    }
    fn idle() -> Control {
        Control::Stay
    }
    fn observe(&self, about: Skill, out: &mut [f32]) {
        self.observation(about.target(), out)
    }
    #[inline]
    fn step(&mut self, control: Control) {
        self.advance(control)
    }
    fn tick(&self) -> u32 {
        self.tick
    }
    fn outcome(&self) -> Option<usize> {
        self.outcome.map(|o| o as usize)
    }
    fn reward_terms(&self, out: &mut [f64]) {
        out[0] = self.damage_dealt as f64;
        out[1] = self.outcome.is_some() as u8 as f64;
    }
    fn trace(&self) -> Trace {
        Trace {
            agent: (
                self.agent.pos.x,
                self.agent.pos.z,
                self.agent.health,
                self.agent.hunger,
            ),
            hostiles: self
                .hostiles
                .iter()
                .map(|h| (h.pos.x, h.pos.z, h.awake))
                .collect(),
            cows: self.cows.iter().map(|c| (c.pos.x, c.pos.z)).collect(),
        }
    }
    fn render(&self) -> String {
        self.draw()
    }
    fn status(&self) -> String {
        format!(
            "health={:.1} hunger={:.1}",
            self.agent.health, self.agent.hunger
        )
    }
}
