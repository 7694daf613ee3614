//! The minecraft-like world: a walled grid arena with fire, hostiles, cows and apple trees.
//! Its rules (and their numbers) are documented in `docs/minecraft-world.md`.
//!
//! By concern: `vocabulary`, `rules` (numbers and kinds), `arena` (a scenario's static layout), `sim` (dynamics),
//! `sense` (sensors and observation), `skills` (scripted skills), `render`, `scenario` (files).

pub mod arena;
pub mod render;
pub mod rules;
pub mod scenario;
pub mod sense;
pub mod sim;
pub mod skills;
pub mod vocabulary;

pub use arena::Arena;
pub use rules::{Control, Kind};
pub use scenario::Scenario;
pub use sim::Minecraft;
pub use skills::{Act, Skill};
pub use vocabulary::VOCABULARY;

use super::vocab::Vocabulary;
use std::sync::Arc;

/// The minecraft world's part of a trace line.
#[derive(serde::Serialize)]
pub struct Trace {
    pub agent: AgentTrace,
    pub hostiles: Vec<HostileTrace>,
    pub cows: Vec<super::grid::Pos>,
}

#[derive(serde::Serialize)]
pub struct AgentTrace {
    pub x: i32,
    pub z: i32,
    pub health: f32,
    pub hunger: f32,
}

#[derive(serde::Serialize)]
pub struct HostileTrace {
    pub x: i32,
    pub z: i32,
    pub awake: bool,
}

impl super::World for Minecraft {
    type Scenario = Scenario;
    type Layout = Arena;
    type Control = Control;
    type Skill = Skill;
    type Trace = Trace;

    fn layout(_: &'static Vocabulary, scenario: &Scenario) -> Arena {
        Arena::build(scenario)
    }
    fn reset(scenario: &Scenario, layout: &Arc<Arena>, seed: u64) -> Minecraft {
        Minecraft::new(scenario, layout.clone(), seed)
    }
    #[inline]
    fn sensors(&self) -> &[f64] {
        &self.sensors
    }
    const SKILLS: &'static [super::SkillEntry<Skill>] = Skill::TABLE;
    #[inline]
    fn act(&mut self, skill: Skill) -> Act {
        skill.act(self)
    }
    const PRIMITIVES: &'static [(&'static str, Control)] = &[
        ("turn_left", Control::TurnLeft),
        ("turn_right", Control::TurnRight),
        ("move_forward", Control::Forward),
        ("move_backward", Control::Backward),
        ("stay", Control::Stay),
        ("attack", Control::Attack),
    ];
    fn idle() -> Control {
        Control::Stay
    }
    fn observe(&self, about: Skill, out: &mut [f32]) {
        self.observation(about.target(), out)
    }
    const OBSERVATION_SPEC: Option<&'static str> = Some(include_str!("observation.json"));
    fn observation_state(&self, about: Skill) -> serde_json::Value {
        Minecraft::observation_state(self, about.target())
    }
    #[inline]
    fn step(&mut self, control: Control) {
        self.advance(control)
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
            agent: AgentTrace {
                x: self.agent.pos.x,
                z: self.agent.pos.z,
                health: self.agent.health,
                hunger: self.agent.hunger,
            },
            hostiles: self
                .hostiles
                .iter()
                .map(|h| HostileTrace {
                    x: h.pos.x,
                    z: h.pos.z,
                    awake: h.awake,
                })
                .collect(),
            cows: self.cows.iter().map(|c| c.pos).collect(),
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
    fn backdrop(&self, out: &mut Vec<crate::world::Shape>) {
        self.draw_backdrop(out)
    }
    fn shapes(&self, out: &mut Vec<crate::world::Shape>) {
        self.draw_shapes(out)
    }
}
