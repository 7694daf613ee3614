//! Implementations registered by world name, as BehaviorTree.CPP's factory registers node types.
//! One generic [`Registry`] that running ([`crate::Worlds`], of `dyn Driver`) and training
//! (`rl::sweep::Trainers`, of `dyn Sweep`) instantiate with their own object type, and one list
//! of the worlds btc embeds ([`embedded`]) that both fill themselves from. They are two registries
//! so that nothing in the `btc` binary (which compiles and runs) refers to libtorch, and the
//! linker leaves it out; a world is written once and listed once.

use crate::ir::Program;
use crate::world::{hosted, minecraft, warehouse, Vocabulary, World};
use std::marker::PhantomData;
use std::sync::Arc;

/// What a registry holds: an object that knows the registration it serves.
pub trait Registered {
    fn vocabulary(&self) -> &'static Vocabulary;
}

/// What a registry does with a world type: [`crate::Worlds`] and `Trainers` say it by making their
/// object for `W` and handing it to [`Registry::add`].
pub trait Register {
    /// Adds world `W` as `world`, the vocabulary it hands the checker and the learner, under the
    /// vocabulary's name; refused with every problem listed (see [`Registry::add`]).
    fn register<W: World>(&mut self, world: &'static Vocabulary) -> Result<&mut Self, String>;
}

/// The worlds btc embeds, `minecraft` and `warehouse`, added to `r`, then the world files this
/// process has read (`world NAME in "FILE.py"`, see [`hosted`]), which were checked as they were.
pub fn embedded<R: Register>(r: &mut R) {
    r.register::<minecraft::Minecraft>(&minecraft::VOCABULARY)
        .and_then(|r| r.register::<warehouse::Warehouse>(&warehouse::VOCABULARY))
        .expect("the embedded worlds register");
    for v in hosted::all() {
        r.register::<hosted::HostedWorld>(v)
            .expect("a world file's world registers: it was checked when it was read");
    }
}

/// Objects of type `D`, one per registered world, found by the world's name.
pub struct Registry<D: ?Sized> {
    entries: Vec<Arc<D>>,
}

impl<D: ?Sized + Registered> Registry<D> {
    /// No worlds at all.
    pub fn empty() -> Registry<D> {
        Registry {
            entries: Vec::new(),
        }
    }

    /// Adds `entry`, world `W`'s object, registered as `world`. The registration is checked first
    /// ([`crate::world::registration_problems`]); one with problems, or a name already taken, is
    /// refused with every problem listed, and nothing is added.
    pub fn add<W: World>(
        &mut self,
        world: &'static Vocabulary,
        entry: Arc<D>,
    ) -> Result<&mut Registry<D>, String> {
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
        self.entries.push(entry);
        Ok(self)
    }

    pub fn get(&self, name: &str) -> Option<&D> {
        self.entries
            .iter()
            .find(|d| d.vocabulary().name == name)
            .map(|d| d.as_ref())
    }

    /// The object of the world a compiled program targets.
    pub fn of(&self, p: &Program) -> Result<&D, String> {
        self.get(p.world.name)
            .ok_or_else(|| format!("world `{}` is not registered", p.world.name))
    }

    /// As [`Registry::of`], a handle that outlives the borrow of the registry (a registry behind a
    /// lock can be released while the world runs).
    pub fn shared(&self, p: &Program) -> Result<Arc<D>, String> {
        self.entries
            .iter()
            .find(|d| d.vocabulary().name == p.world.name)
            .cloned()
            .ok_or_else(|| format!("world `{}` is not registered", p.world.name))
    }

    pub fn vocabularies(&self) -> Vec<&'static Vocabulary> {
        self.entries.iter().map(|d| d.vocabulary()).collect()
    }

    pub fn names(&self) -> Vec<&'static str> {
        self.entries.iter().map(|d| d.vocabulary().name).collect()
    }
}

/// What a registration is asked to do with a tree, for the refusal's words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Use {
    Run,
    Train,
}

/// World type `W` as registered with one vocabulary: what each registry's object is.
pub struct Of<W> {
    pub world: &'static Vocabulary,
    of: PhantomData<fn() -> W>,
}

impl<W> Of<W> {
    pub fn new(world: &'static Vocabulary) -> Of<W> {
        Of {
            world,
            of: PhantomData,
        }
    }

    /// A tree checked against another registration's vocabulary cannot run or train here: its
    /// slots and skills index another world's.
    pub fn admits(&self, p: &Program, to: Use) -> Result<(), String> {
        if std::ptr::eq(p.world, self.world) {
            return Ok(());
        }
        let verb = match to {
            Use::Run => "run",
            Use::Train => "be trained",
        };
        Err(format!(
            "a tree of world `{}` cannot {verb} in world `{}`",
            p.world.name, self.world.name
        ))
    }
}

impl<W> Registered for Of<W> {
    fn vocabulary(&self) -> &'static Vocabulary {
        self.world
    }
}
