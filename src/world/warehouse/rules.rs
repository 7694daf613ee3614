//! The warehouse's rules: its numbers, floor cells and controls. Every rule is listed in
//! `docs/warehouse-world.md`; the constants below are the source.

use crate::world::grid::Dir;

/// Within this distance (Euclidean, cells) of a person the safety controller halts every move that
/// does not take the robot farther from the nearest person.
pub const SAFETY_RADIUS: f32 = 2.0;
/// Battery (percent) a move costs.
pub const MOVE_DRAIN: f32 = 0.25;
/// Battery (percent) every tick costs, moving or not.
pub const IDLE_DRAIN: f32 = 0.02;
/// Battery (percent) a tick on the dock's charger adds.
pub const CHARGE_PER_TICK: f32 = 25.0;
pub const FULL_BATTERY: f32 = 100.0;
/// A person steps along their route with probability 1 / PERSON_MOVE_EVERY each tick.
pub const PERSON_MOVE_EVERY: u32 = 2;
/// Reported by `dist(place)` when there is none of the place.
pub const NONE: f64 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tile {
    Floor,
    /// Walls and shelves: nothing enters them.
    Blocked,
    Zone,
    Dock,
}

/// What the robot does this tick: a primitive (the policies' action space) or an interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Move(Dir),
    Stay,
    /// Take a package from an adjacent shelf.
    Pick,
    /// Put the package down in the delivery zone.
    Drop,
    /// Charge on the dock.
    Charge,
}

/// The places sensors and skills take, in the vocabulary's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    Person,
    Package,
    Dock,
    Zone,
}

impl Place {
    pub const ALL: [Place; 4] = [Place::Person, Place::Package, Place::Dock, Place::Zone];
}

/// Why an episode ended, when it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The battery ran flat.
    Stranded,
}
