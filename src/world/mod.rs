//! Worlds behind one trait. A world declares its vocabulary (for the checker and the learner), reads
//! its own scenario files, and simulates: reset from a scenario and a seed, fill the sensor slots,
//! turn a skill into a control, give a learned action its observation, step. The runtime, the
//! evaluation and the learner are generic over [`World`]; nothing here knows the `.bts` syntax.
//! The registry module picks a world by name.

pub mod grid;
pub mod minecraft;
pub mod vocab;
pub mod warehouse;

pub use vocab::{
    Nouns, OutcomeSpec, Param, RewardSpec, SensorSpec, Sign, SkillRef, SkillSpec, Slot, Ty,
    Vocabulary,
};

use std::path::Path;
use std::sync::Arc;

/// A skill's answer for this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Act<C> {
    Do(C),
    /// The skill has nothing to act on (no target, no food, …): its action returns Failure.
    Fail,
}

/// What a world's scenario files parse into.
pub trait Scenario: Clone + Send + Sync + Sized + 'static {
    /// Parses and validates a scenario file's text.
    fn from_ron(text: &str) -> Result<Self, String>;
    fn name(&self) -> &str;
    /// The step limit of an evaluation episode.
    fn max_steps(&self) -> u32;
    /// Everything a policy trained in the scenario depends on, as stable text (its name and
    /// description left out): part of a policy's fingerprint.
    fn contents(&self) -> String;

    /// Reads and validates a scenario file.
    fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read scenario `{}`: {e}", path.display()))?;
        Self::from_ron(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Reads a scenario file of any world.
pub fn load_scenario<S: Scenario>(path: &Path) -> Result<S, String> {
    S::load(path)
}

/// A simulated world. One value is one episode's state; everything random in it flows from the
/// seed it was reset with.
pub trait World: Sized + Send + 'static {
    type Scenario: Scenario;
    /// What every episode of a scenario shares, built once (an arena's static layout).
    type Layout: Send + Sync + 'static;
    /// What the agent does in one tick: a primitive of the policies' action space or an interaction
    /// only scripted skills use.
    type Control: Copy + std::fmt::Debug + Send + 'static;
    /// A checked skill reference, decoded once per mission.
    type Skill: Copy + Send + Sync + 'static;
    /// The world's part of a `--trace` line.
    type Trace: serde::Serialize;

    fn vocabulary() -> &'static Vocabulary;
    fn layout(scenario: &Self::Scenario) -> Self::Layout;
    /// A fresh episode of the scenario, with its random starts drawn from `seed`.
    fn reset(scenario: &Self::Scenario, layout: &Arc<Self::Layout>, seed: u64) -> Self;
    /// The sensor frame, laid out as the vocabulary's slots ([`Vocabulary::slot`]).
    fn sensors(&self) -> &[f64];
    fn skill(r: SkillRef) -> Self::Skill;
    /// This tick's control of a scripted skill. Skills may keep memory in the world (a waypoint).
    fn act(&mut self, skill: Self::Skill) -> Act<Self::Control>;
    /// Primitive `i` of the policies' Discrete action space (`vocabulary().primitive_actions`).
    fn primitive(i: usize) -> Self::Control;
    /// The control of a tick in which no action runs.
    fn idle() -> Self::Control;
    /// A learned action's observation (`vocabulary().observation_size` floats); `about` is the
    /// action's skill, whose argument says what the action is about.
    fn observe(&self, about: Self::Skill, out: &mut [f32]);
    fn step(&mut self, control: Self::Control);
    /// Ticks since the episode began.
    fn tick(&self) -> u32;
    /// The terminal outcome the episode ended in (an index into `vocabulary().outcomes`), if any.
    fn outcome(&self) -> Option<usize>;
    /// The amounts of `vocabulary().rewards` the last step earned, in that order.
    fn reward_terms(&self, out: &mut [f64]);
    fn trace(&self) -> Self::Trace;
    /// The world as text, for `--render`.
    fn render(&self) -> String;
    /// One line of the agent's state under a rendered frame.
    fn status(&self) -> String;
}
