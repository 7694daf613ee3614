//! The minecraft world's rules: its numbers, tiles, controls, items and entity kinds. Every rule is
//! listed in `docs/minecraft-world.md`; the constants below are the source.

pub const MAX_HEALTH: f32 = 20.0;
pub const MAX_HUNGER: f32 = 20.0;
/// Hunger grows by one point every this many ticks.
pub const HUNGER_TICKS: f32 = 300.0;
pub const FIRE_DAMAGE_ON: f32 = 0.5;
pub const FIRE_DAMAGE_NEXT_TO: f32 = 0.1;
pub const HOSTILE_HEALTH: f32 = 80.0;
pub const HOSTILE_DAMAGE: f32 = 0.5;
pub const HOSTILE_COOLDOWN: u16 = 20;
/// An awake hostile steps with probability 1 / HOSTILE_MOVE_EVERY each tick.
pub const HOSTILE_MOVE_EVERY: u32 = 2;
pub const KNOCKBACK: i32 = 2;
/// How many steps of the shortest way round a hostile blocked by fire or walls plans at once.
pub const DETOUR_TICKS: u8 = 10;
/// A hostile wakes when the agent comes this close (Euclidean, cells) in line of sight.
pub const AGGRO_RADIUS: f32 = 7.0;
pub const COW_HEALTH: f32 = 10.0;
/// A cow takes a random step with probability 1 / COW_WANDER each tick.
pub const COW_WANDER: u32 = 8;
pub const SWORD_DAMAGE: f32 = 5.0;
pub const FIST_DAMAGE: f32 = 1.0;
pub const SWORD_DURABILITY: u16 = 100;
pub const ATTACK_COOLDOWN: u16 = 10;
pub const VIEW_RANGE: f32 = 40.0;
/// Eating one food removes this much hunger.
pub const FOOD_VALUE: f32 = 10.0;
pub const MATERIALS_PER_CRAFT: u16 = 3;
/// Reported by `dist(kind)` when no entity of the kind exists.
pub const NO_ENTITY: f64 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tile {
    Floor,
    Wall,
    Fire,
}

/// What the agent does this tick: a primitive (the policies' action space) or an interaction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    TurnLeft,
    TurnRight,
    Forward,
    Backward,
    Stay,
    Attack,
    Eat,
    Craft(Item),
    /// Take an apple from an adjacent tree.
    Pick,
    /// Collect one material from an adjacent tree.
    Gather,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Item {
    Sword,
    Food,
    Materials,
    CraftingTable,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Fire,
    Hostile,
    Cow,
    Apple,
    Tree,
}

impl Kind {
    /// In the vocabulary's entity order.
    pub const ALL: [Kind; 5] = [
        Kind::Fire,
        Kind::Hostile,
        Kind::Cow,
        Kind::Apple,
        Kind::Tree,
    ];
}

/// Why an episode ended, when it has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Died,
}
