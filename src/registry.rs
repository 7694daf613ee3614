//! Worlds registered by name, as BehaviorTree.CPP's factory registers node types: the checker
//! resolves a `world NAME` line through a [`Worlds`], and running or training a compiled tree goes
//! through the world's [`Driver`], an object-safe shell over the generic runtime, so each world's
//! hot paths stay monomorphic while the binary picks a world at run time. Training has a registry
//! of its own, [`crate::rl::sweep::Trainers`], so that a binary that only compiles and runs links
//! no libtorch.

use crate::compiled::Compiled;
use crate::eval::{self, EvalOptions, Evaluation, Render};
use crate::ir::Program;
use crate::rl::env::{self, EpisodeEnv};
use crate::runtime::ExternalPolicy;
use crate::world::{minecraft, warehouse, Vocabulary, World};
use std::marker::PhantomData;
use std::sync::Arc;

/// What the library does with a compiled tree in one world.
pub trait Driver: Send + Sync {
    fn vocabulary(&self) -> &'static Vocabulary;
    /// `btc run`: see [`eval::evaluate`].
    fn evaluate(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        render: Option<&mut Render>,
        trace: Option<&mut dyn std::io::Write>,
    ) -> Result<Evaluation, String>;
    /// `btc run --btlog`: see [`eval::btlog`].
    fn btlog(&self, c: &Compiled, o: &EvalOptions) -> Result<Vec<u8>, String>;
    /// One configuration with policies from outside btc: see [`eval::evaluate_external`].
    fn evaluate_external(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        policies: &[(&str, &dyn ExternalPolicy)],
    ) -> Result<Evaluation, String>;
    /// A learned action's training environment: see [`env::episode_env`].
    fn episode_env(
        &self,
        c: &Compiled,
        action: &str,
        config: &str,
        scenario: Option<&crate::options::ScenarioRef>,
        seed: u64,
    ) -> Result<Box<dyn EpisodeEnv>, String>;
}

/// The driver of a world type registered with a vocabulary.
struct Of<W> {
    world: &'static Vocabulary,
    of: PhantomData<fn() -> W>,
}

impl<W> Of<W> {
    /// A tree checked against another registration's vocabulary cannot run here: its slots and
    /// skills index another world's.
    fn runs(&self, p: &Program) -> Result<(), String> {
        if std::ptr::eq(p.world, self.world) {
            return Ok(());
        }
        Err(format!(
            "a tree of world `{}` cannot run in world `{}`",
            p.world.name, self.world.name
        ))
    }
}

impl<W: World> Driver for Of<W>
where
    W::Scenario: Sync,
    crate::runtime::Mission<W>: Sync,
{
    fn vocabulary(&self) -> &'static Vocabulary {
        self.world
    }
    fn evaluate(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        render: Option<&mut Render>,
        trace: Option<&mut dyn std::io::Write>,
    ) -> Result<Evaluation, String> {
        self.runs(&c.program)?;
        eval::evaluate::<W>(c, o, render, trace)
    }
    fn btlog(&self, c: &Compiled, o: &EvalOptions) -> Result<Vec<u8>, String> {
        self.runs(&c.program)?;
        eval::btlog::<W>(c, o)
    }
    fn evaluate_external(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        policies: &[(&str, &dyn ExternalPolicy)],
    ) -> Result<Evaluation, String> {
        self.runs(&c.program)?;
        eval::evaluate_external::<W>(c, o, policies)
    }
    fn episode_env(
        &self,
        c: &Compiled,
        action: &str,
        config: &str,
        scenario: Option<&crate::options::ScenarioRef>,
        seed: u64,
    ) -> Result<Box<dyn EpisodeEnv>, String> {
        self.runs(&c.program)?;
        env::episode_env::<W>(c, action, config, scenario, seed)
            .map(|e| Box::new(e) as Box<dyn EpisodeEnv>)
    }
}

/// The worlds a tree may name.
pub struct Worlds {
    drivers: Vec<Arc<dyn Driver>>,
}

impl Worlds {
    /// No worlds at all.
    pub fn empty() -> Worlds {
        Worlds {
            drivers: Vec::new(),
        }
    }

    /// The worlds btc embeds: `minecraft` and `warehouse`.
    pub fn embedded() -> Worlds {
        let mut w = Worlds::empty();
        w.register::<minecraft::Minecraft>(&minecraft::VOCABULARY)
            .and_then(|w| w.register::<warehouse::Warehouse>(&warehouse::VOCABULARY))
            .expect("the embedded worlds have distinct names");
        w
    }

    /// Adds world `W` as `world`, the vocabulary it hands the checker and the learner, under the
    /// vocabulary's name. The vocabulary is checked first ([`Vocabulary::problems`]): one with
    /// problems, or a name already taken, is refused with every problem listed.
    pub fn register<W: World>(&mut self, world: &'static Vocabulary) -> Result<&mut Worlds, String>
    where
        W::Scenario: Sync,
        crate::runtime::Mission<W>: Sync,
    {
        let mut problems = crate::world::registration_problems::<W>(world);
        if self.get(world.name).is_some() {
            problems.push(format!(
                "a world named `{}` is registered already",
                world.name
            ));
        }
        if !problems.is_empty() {
            return Err(crate::world::refused(world.name, &problems));
        }
        self.drivers.push(Arc::new(Of::<W> {
            world,
            of: PhantomData,
        }));
        Ok(self)
    }

    pub fn get(&self, name: &str) -> Option<&dyn Driver> {
        self.drivers
            .iter()
            .find(|d| d.vocabulary().name == name)
            .map(|d| d.as_ref())
    }

    /// The driver of the world a compiled program targets.
    pub fn of(&self, p: &Program) -> Result<&dyn Driver, String> {
        self.get(p.world.name)
            .ok_or_else(|| format!("world `{}` is not registered", p.world.name))
    }

    /// As [`Worlds::of`], a handle that outlives the borrow of the registry (a registry behind a
    /// lock can be released while the world runs).
    pub fn shared(&self, p: &Program) -> Result<Arc<dyn Driver>, String> {
        self.drivers
            .iter()
            .find(|d| d.vocabulary().name == p.world.name)
            .cloned()
            .ok_or_else(|| format!("world `{}` is not registered", p.world.name))
    }

    pub fn vocabularies(&self) -> Vec<&'static Vocabulary> {
        self.drivers.iter().map(|d| d.vocabulary()).collect()
    }

    pub fn names(&self) -> Vec<&'static str> {
        self.drivers.iter().map(|d| d.vocabulary().name).collect()
    }
}
