//! The warehouse: a mobile robot on a warehouse floor with shelves, packages, a delivery zone, a
//! charging dock, a battery that drains as it moves, and people walking their routes. Within a
//! safety radius of a person the robot is halted, as a real safety controller would halt it, and
//! the tree must back off. Its rules are documented in `docs/warehouse-world.md`.
//!
//! By concern: `vocabulary`, `rules` (numbers and kinds), `layout` (a scenario's floor plan), `sim` (dynamics,
//! senses and rendering), `skills` (scripted skills), `scenario` (files).

pub mod layout;
pub mod rules;
pub mod scenario;
pub mod sim;
pub mod skills;
pub mod vocabulary;

pub use layout::Layout;
pub use rules::{Control, Place};
pub use scenario::Scenario;
pub use sim::Warehouse;
pub use skills::{Act, Skill};
pub use vocabulary::VOCABULARY;

use super::vocab::Vocabulary;
use crate::world::grid::Dir;
use std::sync::Arc;

/// The warehouse's part of a trace line.
#[derive(serde::Serialize)]
pub struct Trace {
    pub robot: RobotTrace,
    pub people: Vec<super::grid::Pos>,
}

#[derive(serde::Serialize)]
pub struct RobotTrace {
    pub x: i32,
    pub z: i32,
    pub battery: f32,
    pub carrying: bool,
}

impl super::World for Warehouse {
    type Scenario = Scenario;
    type Layout = Layout;
    type Control = Control;
    type Skill = Skill;
    type Trace = Trace;

    fn layout(_: &'static Vocabulary, scenario: &Scenario) -> Layout {
        Layout::build(scenario)
    }
    fn reset(scenario: &Scenario, layout: &Arc<Layout>, seed: u64) -> Warehouse {
        Warehouse::new(scenario, layout.clone(), seed)
    }
    #[inline]
    fn sensors(&self) -> &[f64] {
        &self.sensors
    }
    const SKILLS: &'static [super::SkillEntry<Skill>] = Skill::TABLE;
    fn act(&mut self, skill: Skill) -> Act {
        skill.act(self)
    }
    const PRIMITIVES: &'static [(&'static str, Control)] = &[
        ("north", Control::Move(Dir::North)),
        ("east", Control::Move(Dir::East)),
        ("south", Control::Move(Dir::South)),
        ("west", Control::Move(Dir::West)),
        ("stay", Control::Stay),
    ];
    fn idle() -> Control {
        Control::Stay
    }
    fn observe(&self, about: Skill, out: &mut [f32]) {
        self.observation(about.target(), out)
    }
    const OBSERVATION_SPEC: Option<&'static str> = Some(include_str!("observation.json"));
    fn observation_state(&self, about: Skill) -> serde_json::Value {
        Warehouse::observation_state(self, about.target())
    }
    fn step(&mut self, control: Control) {
        self.advance(control)
    }
    fn outcome(&self) -> Option<usize> {
        self.outcome.map(|o| o as usize)
    }
    fn reward_terms(&self, out: &mut [f64]) {
        out[0] = self.outcome.is_some() as u8 as f64;
    }
    fn trace(&self) -> Trace {
        let r = &self.robot;
        Trace {
            robot: RobotTrace {
                x: r.pos.x,
                z: r.pos.z,
                battery: r.battery,
                carrying: r.carrying,
            },
            people: self.people.iter().map(|h| h.pos()).collect(),
        }
    }
    fn render(&self) -> String {
        self.draw()
    }
    fn status(&self) -> String {
        format!(
            "battery={:.1} carrying={} delivered={}",
            self.robot.battery, self.robot.carrying, self.robot.delivered
        )
    }
    fn backdrop(&self, out: &mut Vec<crate::world::Shape>) {
        self.draw_backdrop(out)
    }
    fn shapes(&self, out: &mut Vec<crate::world::Shape>) {
        self.draw_shapes(out)
    }
}
