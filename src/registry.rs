//! The worlds a tree may name ([`Worlds`], a [`Registry`]): the checker resolves a `world NAME`
//! line through it, and running a compiled tree goes through the world's [`Driver`], an
//! object-safe shell over the generic runtime, so each world's hot paths stay monomorphic while
//! the binary picks a world at run time. Training's registry is `rl::sweep::Trainers`, the same
//! [`Registry`] of another object (see [`crate::factory`] for why there are two).

use crate::analyze::{self, html::Replay, html::TreeNode, Analysis};
use crate::compiled::Compiled;
use crate::deploy::session::Session;
use crate::deploy::{self, Bundle, VectorsIn};
use crate::eval::{self, EvalOptions, Evaluation, OverRuns, Render};
use crate::factory::{self, Of, Register, Registered, Registry, Use};
use crate::rl::env::{self, EpisodeEnv};
use crate::runtime::ExternalPolicy;
use crate::world::{Vocabulary, World};
use std::sync::Arc;

/// What the library does with a compiled tree in one world.
pub trait Driver: Registered + Send + Sync {
    /// `btc run`: see [`eval::evaluate`].
    fn evaluate(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        render: Option<&mut Render>,
        trace: Option<&mut dyn std::io::Write>,
    ) -> Result<Evaluation, String>;
    /// `btc run --over-runs`: see [`eval::evaluate_over_runs`].
    fn evaluate_over_runs(&self, c: &Compiled, o: &EvalOptions) -> Result<OverRuns, String>;
    /// `btc analyze`: see [`analyze::analyze`].
    fn analyze(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        replay: &[usize],
    ) -> Result<(Analysis, Vec<Replay>), String>;
    /// `btc run --html`: see [`analyze::replays`].
    fn replays(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        episodes: &[usize],
    ) -> Result<(Vec<TreeNode>, Vec<Replay>), String>;
    /// `btc run --btlog`: see [`eval::btlog`].
    fn btlog(&self, c: &Compiled, o: &EvalOptions) -> Result<Vec<u8>, String>;
    /// An episode stepped from outside (a bundle's parity check): see [`deploy::session::session`].
    fn session(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        episode: usize,
    ) -> Result<Box<dyn Session>, String>;
    /// `btc export --bundle`: see [`deploy::bundle`].
    fn bundle(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        vectors: usize,
        vectors_in: VectorsIn,
    ) -> Result<Bundle, String>;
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

impl<W: World> Driver for Of<W> {
    fn evaluate(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        render: Option<&mut Render>,
        trace: Option<&mut dyn std::io::Write>,
    ) -> Result<Evaluation, String> {
        self.admits(&c.program, Use::Run)?;
        eval::evaluate::<W>(c, o, render, trace)
    }
    fn evaluate_over_runs(&self, c: &Compiled, o: &EvalOptions) -> Result<OverRuns, String> {
        self.admits(&c.program, Use::Run)?;
        eval::evaluate_over_runs::<W>(c, o)
    }
    fn analyze(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        replay: &[usize],
    ) -> Result<(Analysis, Vec<Replay>), String> {
        self.admits(&c.program, Use::Run)?;
        analyze::analyze::<W>(c, o, replay)
    }
    fn replays(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        episodes: &[usize],
    ) -> Result<(Vec<TreeNode>, Vec<Replay>), String> {
        self.admits(&c.program, Use::Run)?;
        analyze::replays::<W>(c, o, episodes)
    }
    fn btlog(&self, c: &Compiled, o: &EvalOptions) -> Result<Vec<u8>, String> {
        self.admits(&c.program, Use::Run)?;
        eval::btlog::<W>(c, o)
    }
    fn session(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        episode: usize,
    ) -> Result<Box<dyn Session>, String> {
        self.admits(&c.program, Use::Run)?;
        deploy::session::session::<W>(c, o, episode)
    }
    fn bundle(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        vectors: usize,
        vectors_in: VectorsIn,
    ) -> Result<Bundle, String> {
        self.admits(&c.program, Use::Run)?;
        deploy::bundle::<W>(c, o, vectors, vectors_in)
    }
    fn evaluate_external(
        &self,
        c: &Compiled,
        o: &EvalOptions,
        policies: &[(&str, &dyn ExternalPolicy)],
    ) -> Result<Evaluation, String> {
        self.admits(&c.program, Use::Run)?;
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
        self.admits(&c.program, Use::Run)?;
        env::episode_env::<W>(c, action, config, scenario, seed)
            .map(|e| Box::new(e) as Box<dyn EpisodeEnv>)
    }
}

/// The worlds a tree may name, each with its driver.
pub type Worlds = Registry<dyn Driver>;

impl Register for Worlds {
    fn register<W: World>(&mut self, world: &'static Vocabulary) -> Result<&mut Worlds, String> {
        Worlds::register::<W>(self, world)
    }
}

impl Worlds {
    /// Adds world `W` as `world`, the vocabulary it hands the checker and the learner, under the
    /// vocabulary's name; refused with every problem listed (see [`Registry::add`]).
    pub fn register<W: World>(
        &mut self,
        world: &'static Vocabulary,
    ) -> Result<&mut Worlds, String> {
        self.add::<W>(world, Arc::new(Of::<W>::new(world)))
    }

    /// The worlds btc embeds: see [`factory::embedded`].
    pub fn embedded() -> Worlds {
        let mut w = Worlds::empty();
        factory::embedded(&mut w);
        w
    }
}
