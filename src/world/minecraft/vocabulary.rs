//! The minecraft world's vocabulary: what its `.bts` files and policies may use.

use crate::world::vocab::{
    Bounds, Nouns, OutcomeSpec, Param, RewardSpec, SensorSpec, Sign, SkillSpec, Ty, Vocabulary,
};

/// Entity kinds, in the order their sensor slots are laid out.
pub const ENTITIES: &[&str] = &["fire", "hostile", "cow", "apple", "tree"];
/// Item kinds, in inventory order.
pub const ITEMS: &[&str] = &["sword", "food", "materials", "crafting_table"];
/// The noun lists' places in `VOCABULARY.nouns`.
const ENTITY: usize = 0;
const ITEM: usize = 1;

pub static VOCABULARY: Vocabulary = Vocabulary {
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
        "hostile health / its health at the start (0 when none)",
        "hostile chasing (0/1)",
        "target visible (0/1)",
        "hunger/20",
        "has food (0/1)",
        "has sword (0/1)",
        "11x11 grid round the agent, rotated to its heading: 0 floor, 0.5 wall, 1 fire",
    ],
    observation_size: 9 + 7 + 121,
    // Distances are cut at 1, directions mapped to [0, 1], health and hunger over their maxima
    // (scenarios are checked to lie within them), flags 0 or 1, grid cells 0, 0.5 or 1.
    observation_bounds: &[Bounds {
        entries: 9 + 7 + 121,
        low: 0.0,
        high: 1.0,
    }],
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
    figures: &[],
    scenarios: &[
        (1, include_str!("../../../scenarios/1.ron")),
        (2, include_str!("../../../scenarios/2.ron")),
    ],
};
