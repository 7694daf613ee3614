//! Scenarios as data: an arena layout plus randomised start ranges, read from RON files in
//! `scenarios/`, so users can add their own without touching code.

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
pub enum FireShape {
    /// Fire along the inside of the walls, `width` cells deep.
    Ring { width: i32 },
    /// A plus sign centred at (x, z) with arms of `arm` cells.
    Plus { x: i32, z: i32, arm: i32 },
    /// One fire tile.
    Tile { x: i32, z: i32 },
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Place {
    pub x: Range,
    pub z: Range,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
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
pub struct TreeStart {
    pub x: Range,
    pub z: Range,
    #[serde(default)]
    pub apples: u8,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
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
    fn from_ron(text: &str) -> Result<Scenario, String> {
        let s: Scenario = ron::from_str(text).map_err(|e| e.to_string())?;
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
    fn validate(&self) -> Result<(), String> {
        if !(3..=200).contains(&self.half) {
            return Err(format!(
                "`half` must be between 3 and 200, got {}",
                self.half
            ));
        }
        let h = self.half;
        let check = |what: &str, r: Range| {
            if r.0 > r.1 || r.0 < -h || r.1 > h {
                Err(format!(
                    "{what} range ({}, {}) must be ordered and lie within -{h}..={h}",
                    r.0, r.1
                ))
            } else {
                Ok(())
            }
        };
        check("agent x", self.agent.x)?;
        check("agent z", self.agent.z)?;
        for m in &self.hostiles {
            check("hostile x", m.x)?;
            check("hostile z", m.z)?;
            if !(m.health > 0.0 && m.health <= 10_000.0) {
                return Err(format!(
                    "hostile `health` must be in (0, 10000], got {}",
                    m.health
                ));
            }
        }
        for m in &self.cows {
            check("cow x", m.x)?;
            check("cow z", m.z)?;
        }
        for t in &self.trees {
            check("tree x", t.x)?;
            check("tree z", t.z)?;
        }
        if self.max_steps == 0 {
            return Err("`max_steps` must be > 0".into());
        }
        Ok(())
    }
}
