//! One of btc's own worlds stepped from outside, as a robot's controller steps its robot: a
//! deployed tree (BehaviorTree.CPP with a bundle's models) reads its sensors and observation
//! state, calls its skills and steps it with the commands it chose. The bundle's parity check
//! drives btc's worlds this way and compares each tick with `btc run --greedy`.

use crate::compiled::Compiled;
use crate::eval::{prepare_run, EvalOptions};
use crate::ir::ActionId;
use crate::rng::episode_seed;
use crate::runtime::Mission;
use crate::world::{Act, World};

/// What a tick's command is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// The control the last successful [`Session::act`] gave (a scripted action's skill).
    Skill,
    /// One of the world's primitive actions, by index (a learned action's choice).
    Primitive(usize),
    /// No action ran: the world's idle control.
    Idle,
}

/// An episode of a world, stepped from outside. Object-safe: the Python package holds one for
/// any registered world.
pub trait Session {
    /// The sensor frame, in slot order (the bundle's `conditions.json` names the slots).
    fn sensors(&self) -> Vec<f64>;
    /// [`World::observation_state`] for a learned action of the tree.
    fn state(&self, action: &str) -> Result<serde_json::Value, String>;
    /// [`World::observe`] for a learned action of the tree: btc's own observation.
    fn observe(&self, action: &str) -> Result<Vec<f32>, String>;
    /// Asks `action`'s skill for this tick's control: `false` when it cannot act (Failure);
    /// otherwise the control is kept for [`Command::Skill`].
    fn act(&mut self, action: &str) -> Result<bool, String>;
    /// The control `command` stands for, as btc's trace writes it (`None` for `Idle`).
    fn control(&self, command: Command) -> Result<Option<String>, String>;
    /// Steps the world under `command`.
    fn step(&mut self, command: Command) -> Result<(), String>;
    /// Whether the episode ended in one of the world's terminal outcomes.
    fn ended(&self) -> bool;
    /// The episode's step limit (the scenario's, or the options').
    fn max_steps(&self) -> u32;
}

struct Steered<W: World> {
    mission: Mission<W>,
    world: W,
    pending: Option<W::Control>,
    max_steps: u32,
}

impl<W: World> Steered<W> {
    fn action(&self, name: &str) -> Result<ActionId, String> {
        (self.mission.action_names.iter().position(|n| n == name))
            .map(|i| ActionId(i as u32))
            .ok_or_else(|| format!("the tree has no action `{name}`"))
    }
    fn resolve(&self, command: Command) -> Result<W::Control, String> {
        match command {
            Command::Skill => self
                .pending
                .ok_or_else(|| "no skill gave a control this tick".to_string()),
            Command::Primitive(i) if i < self.mission.world.primitive_actions.len() => {
                Ok(W::primitive(i))
            }
            Command::Primitive(i) => Err(format!(
                "primitive action {i} is out of range: the world has {}",
                self.mission.world.primitive_actions.len()
            )),
            Command::Idle => Ok(W::idle()),
        }
    }
}

impl<W: World> Session for Steered<W> {
    fn sensors(&self) -> Vec<f64> {
        self.world.sensors().to_vec()
    }
    fn state(&self, action: &str) -> Result<serde_json::Value, String> {
        let a = self.action(action)?;
        Ok(self
            .world
            .observation_state(self.mission.skills[a.0 as usize]))
    }
    fn observe(&self, action: &str) -> Result<Vec<f32>, String> {
        let a = self.action(action)?;
        let mut out = vec![0.0; self.mission.world.observation_size];
        self.world
            .observe(self.mission.skills[a.0 as usize], &mut out);
        Ok(out)
    }
    fn act(&mut self, action: &str) -> Result<bool, String> {
        let a = self.action(action)?;
        Ok(match self.world.act(self.mission.skills[a.0 as usize]) {
            Act::Do(c) => {
                self.pending = Some(c);
                true
            }
            Act::Fail => false,
        })
    }
    fn control(&self, command: Command) -> Result<Option<String>, String> {
        Ok(match command {
            Command::Idle => None,
            c => Some(format!("{:?}", self.resolve(c)?)),
        })
    }
    fn step(&mut self, command: Command) -> Result<(), String> {
        let c = self.resolve(command)?;
        self.world.step(c);
        self.pending = None;
        Ok(())
    }
    fn ended(&self) -> bool {
        self.world.outcome().is_some()
    }
    fn max_steps(&self) -> u32 {
        self.max_steps
    }
}

/// Episode `episode` of the run `o` names (its world drawn as `btc run` draws it), to be stepped
/// from outside.
pub fn session<W: World>(
    c: &Compiled,
    o: &EvalOptions,
    episode: usize,
) -> Result<Box<dyn Session>, String>
where
    W::Scenario: Sync,
{
    let (mission, _) = prepare_run::<W>(&c.program, &c.bt, o)?;
    let world = mission.world(episode_seed(o.seed, episode));
    let max_steps = o
        .max_steps
        .unwrap_or(crate::world::Scenario::max_steps(&mission.scenario));
    Ok(Box::new(Steered {
        mission,
        world,
        pending: None,
        max_steps,
    }))
}
