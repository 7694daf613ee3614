//! The warehouse's vocabulary: what its `.bts` files and policies may use.

use crate::world::vocab::{
    Bounds, Nouns, OutcomeSpec, Param, RewardSpec, SensorSpec, Sign, SkillSpec, Ty, Vocabulary,
};

/// Places, in the order their sensor slots are laid out.
pub const PLACES: &[&str] = &["person", "package", "dock", "zone"];
const PLACE: usize = 0;

pub static VOCABULARY: Vocabulary = Vocabulary {
    name: "warehouse",
    sensors: &[
        SensorSpec {
            name: "dist",
            param: Param::Noun(PLACE),
            ty: Ty::Num,
            doc: "distance in cells to the nearest person, shelf holding a package, dock or zone cell (1000 if there is none)",
        },
        SensorSpec {
            name: "at",
            param: Param::Noun(PLACE),
            ty: Ty::Bool,
            doc: "next to a person, next to a shelf holding a package, on the dock, in the zone",
        },
        SensorSpec {
            name: "battery",
            param: Param::None,
            ty: Ty::Num,
            doc: "the battery's charge, 0 to 100",
        },
        SensorSpec {
            name: "carrying",
            param: Param::None,
            ty: Ty::Bool,
            doc: "the robot holds a package",
        },
        SensorSpec {
            name: "delivered",
            param: Param::None,
            ty: Ty::Num,
            doc: "packages delivered so far this episode",
        },
        SensorSpec {
            name: "halted",
            param: Param::None,
            ty: Ty::Bool,
            doc: "the safety controller refused the robot's last move",
        },
    ],
    skills: &[
        SkillSpec {
            name: "go_to",
            param: Param::Noun(PLACE),
            doc: "drive the shortest way round shelves and people to the place, blind to the safety radius",
        },
        SkillSpec {
            name: "back_off",
            param: Param::Noun(PLACE),
            doc: "step to the free neighbour farthest from the nearest of the place; stand still if none is farther",
        },
        SkillSpec {
            name: "pick",
            param: Param::None,
            doc: "take the package from an adjacent shelf",
        },
        SkillSpec {
            name: "drop",
            param: Param::None,
            doc: "put the package down in the delivery zone",
        },
        SkillSpec {
            name: "charge",
            param: Param::None,
            doc: "charge on the dock",
        },
        SkillSpec {
            name: "wait",
            param: Param::None,
            doc: "stand still",
        },
    ],
    nouns: &[Nouns {
        kind: "place",
        names: PLACES,
    }],
    primitive_actions: &["north", "east", "south", "west", "stay"],
    observation: &[
        "nearest person: dx/15, dz/15 in [-1,1], distance/15, the step they take next (dx, dz)",
        "second nearest person: the same (0, 0, 1, 0, 0 if none)",
        "target (the skill's place): dx/30, dz/30, distance/30",
        "dock: dx/30, dz/30, distance/30",
        "battery/100",
        "carrying (0/1)",
        "halted (0/1)",
        "within the safety radius of a person (0/1)",
        "7x7 grid round the robot, north up: 0 floor, 0.5 wall or shelf, 1 person",
    ],
    observation_size: 10 + 6 + 4 + 49,
    // Offsets over their scale cut to [-1, 1], a person's next step -1, 0 or 1, distances cut
    // at 1; the battery over its full charge, flags and grid cells in [0, 1].
    observation_bounds: &[
        Bounds {
            entries: 10 + 6,
            low: -1.0,
            high: 1.0,
        },
        Bounds {
            entries: 4 + 49,
            low: 0.0,
            high: 1.0,
        },
    ],
    outcomes: &[OutcomeSpec {
        name: "stranded",
        doc: "the battery ran flat",
    }],
    outcome_heading: "stranded",
    rewards: &[RewardSpec {
        setting: "m_stranded",
        doc: "on running the battery flat",
        sign: Sign::NonPositive,
        why: "running the battery flat must not pay",
    }],
    version: "warehouse-1",
    figures: &[],
    scenarios: &[
        (1, include_str!("../../../scenarios/warehouse/1.ron")),
        (2, include_str!("../../../scenarios/warehouse/2.ron")),
    ],
};
