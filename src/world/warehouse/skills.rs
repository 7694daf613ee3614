//! The scripted skills of the warehouse: each turns the state into one [`Control`] per tick, or
//! reports that it cannot act (the action then returns Failure).

use super::rules::{Control, Place, Tile};
use super::sim::Warehouse;
use crate::world::grid::{Dir, Pos};

/// A warehouse skill's answer for this tick.
pub type Act = crate::world::Act<Control>;

/// The warehouse skills, in the vocabulary's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Skill {
    GoTo(Place),
    BackOff(Place),
    Pick,
    Drop,
    Charge,
    Wait,
}

/// The place a checked call's argument names (an index into the vocabulary's places).
fn place(arg: u16) -> Place {
    Place::ALL[arg as usize]
}

impl Skill {
    /// Each skill by the vocabulary's name for it, in the vocabulary's order ([`World::SKILLS`]).
    ///
    /// [`World::SKILLS`]: crate::world::World::SKILLS
    pub const TABLE: &'static [crate::world::SkillEntry<Skill>] = &[
        ("go_to", |a| Skill::GoTo(place(a))),
        ("back_off", |a| Skill::BackOff(place(a))),
        ("pick", |_| Skill::Pick),
        ("drop", |_| Skill::Drop),
        ("charge", |_| Skill::Charge),
        ("wait", |_| Skill::Wait),
    ];

    /// The place the skill is about, for a learned policy's observation.
    pub fn target(self) -> Place {
        match self {
            Skill::GoTo(p) | Skill::BackOff(p) => p,
            Skill::Pick => Place::Package,
            Skill::Charge => Place::Dock,
            Skill::Drop | Skill::Wait => Place::Zone,
        }
    }

    pub fn act(self, w: &mut Warehouse) -> Act {
        match self {
            Skill::GoTo(p) => go_to(w, p),
            Skill::BackOff(p) => back_off(w, p),
            Skill::Pick if !w.robot.carrying && w.package_next_to().is_some() => {
                Act::Do(Control::Pick)
            }
            Skill::Drop if w.robot.carrying && w.in_zone() => Act::Do(Control::Drop),
            Skill::Charge if w.robot.pos == w.layout.dock => Act::Do(Control::Charge),
            Skill::Wait => Act::Do(Control::Stay),
            Skill::Pick | Skill::Drop | Skill::Charge => Act::Fail,
        }
    }
}

/// The cells from which the robot has reached a place: next to a person or a package's shelf, on
/// the dock, in the zone.
fn goal_cells(w: &Warehouse, place: Place) -> Vec<Pos> {
    match place {
        Place::Person | Place::Package => w
            .cells_of(place)
            .into_iter()
            .flat_map(|c| Dir::ALL.map(|d| c.step(d)))
            .filter(|&p| w.layout.tile(p) != Tile::Blocked)
            .collect(),
        Place::Dock | Place::Zone => w.cells_of(place),
    }
}

/// The shortest way (4-connected, round shelves and people, blind to the safety radius) to the
/// place; among equally short first steps the one along the longer axis towards the nearest goal.
fn go_to(w: &mut Warehouse, place: Place) -> Act {
    let me = w.robot.pos;
    let goals = goal_cells(w, place);
    if goals.is_empty() {
        return Act::Fail;
    }
    if goals.contains(&me) {
        return Act::Do(Control::Stay);
    }
    let mut router = std::mem::take(&mut w.router);
    let mut people_at = std::mem::take(&mut w.people_at);
    let l = &*w.layout;
    let people = w.people.iter().map(|h| l.idx(h.pos()));
    let act = people_at.with(l.cells(), people, |people_at| {
        let free = |q: Pos| l.tile(q) != Tile::Blocked && !people_at[l.idx(q)];
        let descent = router.descent(l, &goals, me, |q| q == me || free(q));
        let goal = goals
            .iter()
            .min_by_key(|g| g.manhattan(me))
            .copied()
            .unwrap_or(me);
        let prefer_x = (goal.x - me.x).abs() >= (goal.z - me.z).abs();
        descent.map_or(Act::Fail, |descent| {
            Dir::ALL
                .into_iter()
                .zip(descent.downhill)
                .filter(|&(d, down)| down && free(me.step(d)))
                .map(|(d, _)| d)
                .max_by_key(|d| (matches!(d, Dir::East | Dir::West) == prefer_x) as u8)
                .map_or(Act::Fail, |d| Act::Do(Control::Move(d)))
        })
    });
    w.people_at = people_at;
    w.router = router;
    act
}

/// A step away from the nearest cell of the place, to the free neighbour farthest from it; standing
/// still when no step gets farther.
fn back_off(w: &Warehouse, place: Place) -> Act {
    let cells = w.cells_of(place);
    if cells.is_empty() {
        return Act::Fail;
    }
    let away = |p: Pos| {
        cells
            .iter()
            .map(|c| c.dist(p))
            .fold(f32::INFINITY, f32::min)
    };
    let me = w.robot.pos;
    let now = away(me);
    Dir::ALL
        .into_iter()
        .map(|d| (d, me.step(d)))
        .filter(|&(_, q)| w.free(q) && away(q) > now)
        .max_by(|a, b| away(a.1).total_cmp(&away(b.1)))
        .map_or(Act::Do(Control::Stay), |(d, _)| Act::Do(Control::Move(d)))
}
