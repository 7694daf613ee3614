//! Scenarios as data: an arena layout plus randomised start ranges, read from RON files in
//! `scenarios/`, so users can add their own without touching code.

use super::rules::{MAX_HEALTH, MAX_HUNGER};
use crate::world::{Key, ScenarioError, ScenarioErrors};
use serde::{Deserialize, Serialize};

/// An inclusive integer range a start coordinate is drawn from (uniformly).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub struct Range(pub i32, pub i32);

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
pub enum Facing {
    North,
    East,
    South,
    West,
    /// Drawn at random per episode.
    Any,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum FireShape {
    /// Fire along the inside of the walls, `width` cells deep.
    Ring { width: i32 },
    /// A plus sign centred at (x, z) with arms of `arm` cells.
    Plus { x: i32, z: i32, arm: i32 },
    /// One fire tile.
    Tile { x: i32, z: i32 },
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Place {
    pub x: Range,
    pub z: Range,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AgentStart {
    pub x: Range,
    pub z: Range,
    pub facing: Facing,
    #[serde(default = "full_health")]
    pub health: f32,
    #[serde(default)]
    pub hunger: f32,
    #[serde(default)]
    pub sword: bool,
    #[serde(default)]
    pub food: u16,
    #[serde(default)]
    pub materials: u16,
    #[serde(default)]
    pub crafting_table: bool,
}

fn full_health() -> f32 {
    20.0
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HostileStart {
    pub x: Range,
    pub z: Range,
    /// Already chasing the agent at the start.
    #[serde(default)]
    pub awake: bool,
    /// Its health at the start (sword hits take 5).
    #[serde(default = "hostile_health")]
    pub health: f32,
}

fn hostile_health() -> f32 {
    super::rules::HOSTILE_HEALTH
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TreeStart {
    pub x: Range,
    pub z: Range,
    #[serde(default)]
    pub apples: u8,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Interior half-extent: x and z run over -half..=half, walls lie just outside.
    pub half: i32,
    #[serde(default)]
    pub fire: Vec<FireShape>,
    pub agent: AgentStart,
    #[serde(default)]
    pub hostiles: Vec<HostileStart>,
    #[serde(default)]
    pub cows: Vec<Place>,
    #[serde(default)]
    pub trees: Vec<TreeStart>,
    /// Step limit of an evaluation episode.
    pub max_steps: u32,
}

impl crate::world::Scenario for Scenario {
    fn from_ron(text: &str) -> Result<Scenario, ScenarioErrors> {
        let s: Scenario = crate::world::parse_ron(text)?;
        s.validate()?;
        Ok(s)
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn max_steps(&self) -> u32 {
        self.max_steps
    }

    fn contents(&self) -> String {
        let mut s = self.clone();
        s.name.clear();
        s.description.clear();
        serde_json::to_string(&s).expect("scenarios serialise")
    }
}

impl Scenario {
    /// Every number in range, every count within its limit.
    fn validate(&self) -> Result<(), ScenarioErrors> {
        use Key::{Field as F, Index as I};
        // Every other check reads positions against the arena's size.
        if !(3..=MAX_HALF).contains(&self.half) {
            return Err(ScenarioError::limit(
                &[F("half")],
                format!("`half` must be between 3 and {MAX_HALF}, got {}", self.half),
                "the arena's side is 2 * half + 3 cells, walls included",
            )
            .into());
        }
        let mut errors = ScenarioErrors(Vec::new());
        let h = self.half;
        let inside = |v: i32| (-h..=h).contains(&v);
        let range = |path: &[Key], what: &str, r: Range| {
            if r.0 > r.1 || !inside(r.0) || !inside(r.1) {
                Err(ScenarioError::range(
                    path,
                    format!(
                        "{what} range ({}, {}) must be ordered and lie within -{h}..={h}",
                        r.0, r.1
                    ),
                    "start ranges are inclusive and lie inside the walls",
                ))
            } else {
                Ok(())
            }
        };
        for (i, f) in self.fire.iter().enumerate() {
            let at = [F("fire"), I(i)];
            let ok = match *f {
                FireShape::Ring { width } => (0..=h + 1).contains(&width),
                FireShape::Plus { x, z, arm } => {
                    inside(x) && inside(z) && (0..=2 * h).contains(&arm)
                }
                FireShape::Tile { x, z } => inside(x) && inside(z),
            };
            if !ok {
                errors.push(ScenarioError::range(
                    &at,
                    format!("fire shape {f:?} does not fit the arena (half {h})"),
                    format!(
                        "centres lie within -{h}..={h}; a ring is 0..={} deep, an arm 0..={} long",
                        h + 1,
                        2 * h
                    ),
                ));
            }
        }
        let a = &self.agent;
        errors
            .0
            .extend(range(&[F("agent"), F("x")], "agent x", a.x).err());
        errors
            .0
            .extend(range(&[F("agent"), F("z")], "agent z", a.z).err());
        if !(a.health > 0.0 && a.health <= MAX_HEALTH) {
            errors.push(ScenarioError::range(
                &[F("agent"), F("health")],
                format!(
                    "agent `health` must be in (0, {MAX_HEALTH}], got {}",
                    a.health
                ),
                "health is 0 to 20; at 0 the agent is dead",
            ));
        }
        if !(0.0..=MAX_HUNGER).contains(&a.hunger) {
            errors.push(ScenarioError::range(
                &[F("agent"), F("hunger")],
                format!(
                    "agent `hunger` must be in [0, {MAX_HUNGER}], got {}",
                    a.hunger
                ),
                "hunger is 0 (full) to 20 (starving)",
            ));
        }
        for (field, v) in [("food", a.food), ("materials", a.materials)] {
            if v > MAX_ITEMS {
                errors.push(ScenarioError::limit(
                    &[F("agent"), F(field)],
                    format!("agent `{field}` must be at most {MAX_ITEMS}, got {v}"),
                    "an inventory holds a few of each item",
                ));
            }
        }
        for (field, n) in [
            ("hostiles", self.hostiles.len()),
            ("cows", self.cows.len()),
            ("trees", self.trees.len()),
        ] {
            if n > MAX_ENTITIES {
                errors.push(ScenarioError::limit(
                    &[F(field)],
                    format!("at most {MAX_ENTITIES} {field}, got {n}"),
                    "every entity is simulated each tick",
                ));
            }
        }
        for (i, m) in self.hostiles.iter().enumerate() {
            errors
                .0
                .extend(range(&[F("hostiles"), I(i), F("x")], "hostile x", m.x).err());
            errors
                .0
                .extend(range(&[F("hostiles"), I(i), F("z")], "hostile z", m.z).err());
            if !(m.health > 0.0 && m.health <= 10_000.0) {
                errors.push(ScenarioError::range(
                    &[F("hostiles"), I(i), F("health")],
                    format!("hostile `health` must be in (0, 10000], got {}", m.health),
                    "sword hits take 5, fists 1",
                ));
            }
        }
        for (i, m) in self.cows.iter().enumerate() {
            errors
                .0
                .extend(range(&[F("cows"), I(i), F("x")], "cow x", m.x).err());
            errors
                .0
                .extend(range(&[F("cows"), I(i), F("z")], "cow z", m.z).err());
        }
        for (i, t) in self.trees.iter().enumerate() {
            errors
                .0
                .extend(range(&[F("trees"), I(i), F("x")], "tree x", t.x).err());
            errors
                .0
                .extend(range(&[F("trees"), I(i), F("z")], "tree z", t.z).err());
        }
        // Room for every entity is counted over valid start ranges only.
        if errors.0.is_empty() {
            errors.0.extend(self.check_room().err());
        }
        errors.into_result()
    }

    /// Every entity's start range (agent, hostiles, cows, trees, in that order, as the episode
    /// draws them), with its place in the file.
    fn starts(&self) -> Vec<(Vec<Key>, Range, Range)> {
        use Key::{Field as F, Index as I};
        let a = &self.agent;
        let mut v = vec![(vec![F("agent")], a.x, a.z)];
        v.extend(
            self.hostiles
                .iter()
                .enumerate()
                .map(|(i, m)| (vec![F("hostiles"), I(i)], m.x, m.z)),
        );
        v.extend(
            self.cows
                .iter()
                .enumerate()
                .map(|(i, m)| (vec![F("cows"), I(i)], m.x, m.z)),
        );
        v.extend(
            self.trees
                .iter()
                .enumerate()
                .map(|(i, t)| (vec![F("trees"), I(i)], t.x, t.z)),
        );
        v
    }

    /// The start ranges leave every entity a cell of its own: no two entities are placed on one
    /// another. Ranges may overlap; what is refused is a set of entities whose ranges hold fewer
    /// cells than there are entities (a matching of entities to cells, Hall's condition).
    fn check_room(&self) -> Result<(), ScenarioError> {
        let starts = self.starts();
        let cells = |x: Range, z: Range| (x.1 - x.0 + 1) as i64 * (z.1 - z.0 + 1) as i64;
        // An entity with more cells than there are entities always finds one free: only the
        // others need matching.
        let many = starts.len() as i64;
        let small: Vec<usize> = (0..starts.len())
            .filter(|&i| cells(starts[i].1, starts[i].2) < many)
            .collect();
        let mut owner: std::collections::HashMap<(i32, i32), usize> = Default::default();
        for &e in &small {
            let mut seen = std::collections::HashSet::new();
            if !augment(e, &starts, &mut owner, &mut seen) {
                let (path, x, z) = &starts[e];
                return Err(ScenarioError::range(
                    path,
                    format!(
                        "no cell is left for this entity: its start range x {}..={}, z {}..={} is \
                         taken by entities listed before it, so they would stand on one another",
                        x.0, x.1, z.0, z.1
                    ),
                    "every entity needs a cell of its own; widen or move the start ranges",
                ));
            }
        }
        Ok(())
    }
}

/// Kuhn's augmenting path: finds entity `e` a cell of its range, moving earlier owners along.
fn augment(
    e: usize,
    starts: &[(Vec<Key>, Range, Range)],
    owner: &mut std::collections::HashMap<(i32, i32), usize>,
    seen: &mut std::collections::HashSet<(i32, i32)>,
) -> bool {
    let (_, x, z) = &starts[e];
    for cz in z.0..=z.1 {
        for cx in x.0..=x.1 {
            if !seen.insert((cx, cz)) {
                continue;
            }
            let free = match owner.get(&(cx, cz)) {
                None => true,
                Some(&o) => augment(o, starts, owner, seen),
            };
            if free {
                owner.insert((cx, cz), e);
                return true;
            }
        }
    }
    false
}

/// The largest arena: `half` at most this (403 x 403 cells, walls included).
pub const MAX_HALF: i32 = 200;
/// At most this many hostiles, cows and trees each.
pub const MAX_ENTITIES: usize = 100;
/// At most this much food or materials at the start.
pub const MAX_ITEMS: u16 = 1000;
