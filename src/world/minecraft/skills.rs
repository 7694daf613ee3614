//! The scripted skills that non-learned actions run. Each turns the world's state into one
//! [`Control`] per tick, or reports that it cannot act (the action then returns Failure).

use super::rules::{Control, Item, Kind, Tile};
use super::sim::Minecraft;
use crate::world::grid::{Dir, Pos, UNREACHED};

/// A minecraft skill's answer for this tick.
pub type Act = crate::world::Act<Control>;

/// The minecraft skills, in the vocabulary's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Skill {
    Flee(Kind),
    Fight(Kind),
    Approach(Kind),
    Explore,
    Pick(Kind),
    Eat,
    Craft(Item),
    Gather(Kind),
}

const ITEMS: [Item; 4] = [
    Item::Sword,
    Item::Food,
    Item::Materials,
    Item::CraftingTable,
];

/// The entity a checked call's argument names (an index into the vocabulary's entities).
fn kind(arg: u16) -> Kind {
    Kind::ALL[arg as usize]
}

impl Skill {
    /// Each skill by the vocabulary's name for it, in the vocabulary's order ([`World::SKILLS`]).
    ///
    /// [`World::SKILLS`]: crate::world::World::SKILLS
    pub const TABLE: &'static [crate::world::SkillEntry<Skill>] = &[
        ("flee", |a| Skill::Flee(kind(a))),
        ("fight", |a| Skill::Fight(kind(a))),
        ("approach", |a| Skill::Approach(kind(a))),
        ("explore", |_| Skill::Explore),
        ("pick", |a| Skill::Pick(kind(a))),
        ("eat", |_| Skill::Eat),
        ("craft", |a| Skill::Craft(ITEMS[a as usize])),
        ("gather", |a| Skill::Gather(kind(a))),
    ];

    /// The entity kind the skill is about, for a learned policy's observation.
    pub fn target(self) -> Kind {
        match self {
            Skill::Flee(k)
            | Skill::Fight(k)
            | Skill::Approach(k)
            | Skill::Pick(k)
            | Skill::Gather(k) => k,
            Skill::Explore | Skill::Eat | Skill::Craft(_) => Kind::Cow,
        }
    }

    pub fn act(self, w: &mut Minecraft) -> Act {
        match self {
            Skill::Flee(Kind::Fire) => flee_fire(w),
            Skill::Flee(k) => match w.nearest(k) {
                Some((p, _)) => step_away(w, p),
                None => Act::Fail,
            },
            Skill::Fight(k) => fight(w, k),
            Skill::Approach(k) => match w.nearest(k) {
                Some((p, _)) => approach(w, p),
                None => Act::Fail,
            },
            Skill::Explore => explore(w),
            Skill::Pick(_) => {
                if w.trees
                    .iter()
                    .any(|t| t.apples > 0 && t.pos.manhattan(w.agent.pos) == 1)
                {
                    Act::Do(Control::Pick)
                } else {
                    Act::Fail
                }
            }
            Skill::Eat => {
                if w.agent.food > 0 {
                    Act::Do(Control::Eat)
                } else {
                    Act::Fail
                }
            }
            Skill::Craft(i) => Act::Do(Control::Craft(i)),
            Skill::Gather(k) => match w.nearest(k) {
                Some((p, _)) if p.manhattan(w.agent.pos) == 1 => Act::Do(Control::Gather),
                Some((p, _)) => approach(w, p),
                None => Act::Fail,
            },
        }
    }
}

/// The control that moves the agent one cell in direction `d`: forward or backward when the
/// heading allows, otherwise a turn towards it.
fn move_towards(facing: Dir, d: Dir) -> Control {
    if d == facing {
        Control::Forward
    } else if d == facing.back() {
        Control::Backward
    } else if d == facing.right() {
        Control::TurnRight
    } else {
        Control::TurnLeft
    }
}

fn face(facing: Dir, d: Dir) -> Control {
    if d == facing.left() {
        Control::TurnLeft
    } else {
        Control::TurnRight
    }
}

/// Down the arena's precomputed distance-to-safety field: the shortest way out of fire's reach.
fn flee_fire(w: &Minecraft) -> Act {
    let a = &w.arena;
    let me = w.agent.pos;
    let here = a.to_safety[a.idx(me)];
    if here == UNREACHED {
        return Act::Fail;
    }
    if here == 0 {
        return Act::Do(Control::Stay);
    }
    // Mobs block cells too: a step into one would leave the agent standing in the fire.
    let free =
        |p: Pos| a.tile(p) != Tile::Wall && !w.hostiles.iter().chain(&w.cows).any(|m| m.pos == p);
    let best = Dir::ALL
        .into_iter()
        .filter(|d| free(me.step(*d)))
        .min_by_key(|d| a.to_safety[a.idx(me.step(*d))]);
    match best {
        Some(d) => Act::Do(move_towards(w.agent.facing, d)),
        None => Act::Do(Control::Stay),
    }
}

fn step_away(w: &Minecraft, from: Pos) -> Act {
    let me = w.agent.pos;
    let best = Dir::ALL
        .into_iter()
        .filter(|d| w.arena.tile(me.step(*d)) == Tile::Floor)
        .max_by(|a, b| me.step(*a).dist(from).total_cmp(&me.step(*b).dist(from)));
    match best {
        Some(d) => Act::Do(move_towards(w.agent.facing, d)),
        None => Act::Fail,
    }
}

fn fight(w: &mut Minecraft, k: Kind) -> Act {
    let Some((p, _)) = w.nearest(k) else {
        return Act::Fail;
    };
    let me = w.agent.pos;
    if me.manhattan(p) == 1 {
        let d = Dir::ALL
            .into_iter()
            .find(|d| me.step(*d) == p)
            .expect("adjacent");
        return Act::Do(if d == w.agent.facing {
            Control::Attack
        } else {
            face(w.agent.facing, d)
        });
    }
    approach(w, p)
}

/// Shortest path (4-connected, around walls and other entities, through fire: blind to hazards) to a
/// cell next to `target`. Among equally short first steps it takes the one along the longer axis,
/// so that in open ground the path follows the straight line.
fn approach(w: &mut Minecraft, target: Pos) -> Act {
    let me = w.agent.pos;
    if me.manhattan(target) <= 1 {
        return Act::Do(Control::Stay);
    }
    let descent = w.route(|w, occupied, router| {
        let a = &*w.arena;
        let enter =
            |q: Pos| a.tile(q) != Tile::Wall && (q == me || q == target || !occupied[a.idx(q)]);
        router.descent(a, &[target], me, enter)
    });
    let Some(descent) = descent else {
        return Act::Fail;
    };
    let a = &w.arena;
    let (dx, dz) = (target.x - me.x, target.z - me.z);
    let prefer_x = dx.abs() >= dz.abs();
    let best = Dir::ALL
        .into_iter()
        .zip(descent.downhill)
        .filter(|&(d, down)| down && a.tile(me.step(d)) != Tile::Wall)
        .map(|(d, _)| d)
        .max_by_key(|d| {
            let along_x = matches!(d, Dir::East | Dir::West);
            (along_x == prefer_x) as u8 * 2 + (*d == w.agent.facing) as u8
        });
    match best {
        Some(d) => Act::Do(move_towards(w.agent.facing, d)),
        None => Act::Fail,
    }
}

/// Tours the four quadrant centres in turn.
fn explore(w: &mut Minecraft) -> Act {
    let h = w.arena.half / 2;
    let points = [
        Pos::new(h, h),
        Pos::new(-h, h),
        Pos::new(-h, -h),
        Pos::new(h, -h),
    ];
    let mut target = points[w.explore_target % 4];
    if w.agent.pos.manhattan(target) <= 1 {
        w.explore_target += 1;
        target = points[w.explore_target % 4];
    }
    match approach(w, target) {
        Act::Fail => {
            w.explore_target += 1;
            Act::Do(Control::TurnRight)
        }
        act => act,
    }
}
