//! Training's registry: a world's sweep behind an object, by world name.

use super::{merge, plan, train, PlannedJob, Progress, TrainOptions, TrainReport};
use crate::compiled::Compiled;
use crate::factory::{Of, Register, Registered, Registry, Use};
use crate::world::World;
use std::path::PathBuf;

/// Training, per world: the same [`Registry`] as [`crate::Worlds`], of [`Sweep`]s, which is what
/// `btc-train` hands a compiled tree to (see [`crate::factory`] for why it is a registry apart).
pub type Trainers = Registry<dyn Sweep>;

/// A world's sweep, behind an object so that the registry holds worlds of any type: see [`plan`],
/// [`train`] and [`merge`].
pub trait Sweep: Registered + Send + Sync {
    fn plan(&self, c: &Compiled, o: &TrainOptions) -> Result<Vec<PlannedJob>, String>;
    fn train(
        &self,
        c: &Compiled,
        o: &TrainOptions,
        progress: &dyn Progress,
    ) -> Result<TrainReport, String>;
    fn merge(
        &self,
        c: &Compiled,
        o: &TrainOptions,
        from: &[PathBuf],
    ) -> Result<TrainReport, String>;
}

impl<W: World> Sweep for Of<W> {
    fn plan(&self, c: &Compiled, o: &TrainOptions) -> Result<Vec<PlannedJob>, String> {
        self.admits(&c.program, Use::Train)?;
        plan::<W>(c, o)
    }
    fn train(
        &self,
        c: &Compiled,
        o: &TrainOptions,
        progress: &dyn Progress,
    ) -> Result<TrainReport, String> {
        self.admits(&c.program, Use::Train)?;
        train::<W>(c, o, progress)
    }
    fn merge(
        &self,
        c: &Compiled,
        o: &TrainOptions,
        from: &[PathBuf],
    ) -> Result<TrainReport, String> {
        self.admits(&c.program, Use::Train)?;
        merge::<W>(c, o, from)
    }
}

impl Register for Trainers {
    fn register<W: World>(
        &mut self,
        world: &'static crate::world::Vocabulary,
    ) -> Result<&mut Trainers, String> {
        Trainers::register::<W>(self, world)
    }
}

impl Trainers {
    /// Adds training for world `W`, registered as `world` (see [`crate::Worlds::register`]).
    pub fn register<W: World>(
        &mut self,
        world: &'static crate::world::Vocabulary,
    ) -> Result<&mut Trainers, String> {
        self.add::<W>(world, std::sync::Arc::new(Of::<W>::new(world)))
    }

    /// Training for the worlds btc embeds: see [`crate::factory::embedded`].
    pub fn embedded() -> Trainers {
        let mut t = Trainers::empty();
        crate::factory::embedded(&mut t);
        t
    }
}
