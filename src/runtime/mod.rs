//! The one runtime under `btc run` and training: a compiled tree ticking in a world, generic over
//! [`World`]. A [`Mission`] is what a tree needs to run in a scenario; a [`Run`] is one episode in
//! progress: it ticks the tree (asking a [`Controller`] for each action the tick reaches), steps the
//! world, and tracks ACC violations. The evaluation and the learner drive the same `Run`.

pub mod blob;
pub mod onnx;
pub mod policy;

use crate::chain::Bt;
use crate::ir::{ActionId, CondId, Expr, Program};
use crate::rng::Rng;
use crate::tick::{FlatTree, Status, Ticker};
use crate::world::{Act, Vocabulary, World};
use policy::Policy;
use std::sync::Arc;

/// What a compiled tree needs to run in one scenario: the flat tree, its conditions, each action's
/// skill, ACCs and postconditions, and the scenario with its shared layout.
pub struct Mission<W: World> {
    pub tree: FlatTree,
    pub conditions: Vec<Expr>,
    pub condition_names: Vec<String>,
    pub action_names: Vec<String>,
    pub skills: Vec<W::Skill>,
    /// Postconditions of each action, by action id.
    pub post: Vec<Vec<CondId>>,
    /// Preconditions of each action, by action id.
    pub pre: Vec<Vec<CondId>>,
    pub scenario: W::Scenario,
    pub layout: Arc<W::Layout>,
    /// The vocabulary the tree was checked against: the world's registration it runs in.
    pub world: &'static Vocabulary,
    /// The sensor frame's length: `world.slot_count()`.
    slots: usize,
}

impl<W: World> Mission<W> {
    pub fn new(p: &Program, bt: &Bt, scenario: W::Scenario) -> Result<Mission<W>, String> {
        let layout = Arc::new(W::layout(p.world, &scenario));
        Ok(Mission {
            world: p.world,
            slots: p.world.slot_count(),
            tree: FlatTree::new(bt, p),
            conditions: p.conditions.iter().map(|c| c.expr.clone()).collect(),
            condition_names: p.conditions.iter().map(|c| c.name.clone()).collect(),
            action_names: p.actions.iter().map(|a| a.name.clone()).collect(),
            skills: p.actions.iter().map(|a| W::skill(a.skill)).collect(),
            post: p.actions.iter().map(|a| a.post.clone()).collect(),
            pre: p
                .actions
                .iter()
                .map(|a| a.pre.iter().map(|(c, _)| *c).collect())
                .collect(),
            scenario,
            layout,
        })
    }

    /// A fresh episode's world.
    pub fn world(&self, seed: u64) -> W {
        W::reset(&self.scenario, &self.layout, seed)
    }

    pub fn action_name(&self, a: ActionId) -> &str {
        &self.action_names[a.0 as usize]
    }

    /// Whether every condition of `cs` holds in `sensors`.
    pub fn all_hold(&self, cs: &[CondId], sensors: &[f64]) -> bool {
        cs.iter()
            .all(|c| self.conditions[c.0 as usize].holds(sensors))
    }
}

/// A controller's answer for an action the tick reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice<C> {
    /// The action acts with this control (it is Running).
    Do(C),
    /// The action cannot act (Failure).
    Fail,
    /// The action is Running, and the caller acts for it: the tick stops there (training's policy).
    Hand,
}

impl<C> From<Act<C>> for Choice<C> {
    fn from(a: Act<C>) -> Choice<C> {
        match a {
            Act::Do(c) => Choice::Do(c),
            Act::Fail => Choice::Fail,
        }
    }
}

/// Decides each tick's control for the action the tree is running.
pub trait Controller<W: World> {
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control>;
}

/// Every action runs its scripted skill.
pub struct Scripted;

impl<W: World> Controller<W> for Scripted {
    #[inline]
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control> {
        world.act(m.skills[action.0 as usize]).into()
    }
}

pub use crate::options::Pick;

/// Actions with a trained policy act on it; the rest run their skills.
pub struct Learned<'p> {
    /// By action id.
    pub policies: Vec<Option<&'p Policy>>,
    pub pick: Pick,
    rng: Rng,
    obs: Vec<f32>,
}

impl<'p> Learned<'p> {
    pub fn new(policies: Vec<Option<&'p Policy>>, pick: Pick, seed: u64) -> Learned<'p> {
        Learned {
            policies,
            pick,
            rng: Rng::new(seed),
            obs: Vec::new(),
        }
    }
}

impl<W: World> Controller<W> for Learned<'_> {
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control> {
        let skill = m.skills[action.0 as usize];
        match self.policies[action.0 as usize] {
            Some(p) => {
                self.obs.resize(m.world.observation_size, 0.0);
                world.observe(skill, &mut self.obs);
                let a = match self.pick {
                    Pick::Greedy => p.greedy(&self.obs),
                    Pick::Sample => p.sample(&self.obs, &mut self.rng).0,
                };
                Choice::Do(W::primitive(a))
            }
            None => world.act(skill).into(),
        }
    }
}

/// A policy btc does not run itself (a Python callable, a Stable-Baselines3 model): it maps a
/// learned action's observation to one of the world's primitive actions.
pub trait ExternalPolicy: Sync {
    fn pick(&self, obs: &[f32]) -> usize;
}

/// Actions with an external policy act on it; the rest as `Learned` has them act.
pub struct External<'p> {
    /// By action id.
    pub policies: Vec<Option<&'p dyn ExternalPolicy>>,
    pub rest: Learned<'p>,
    obs: Vec<f32>,
}

impl<'p> External<'p> {
    pub fn new(policies: Vec<Option<&'p dyn ExternalPolicy>>, rest: Learned<'p>) -> External<'p> {
        External {
            policies,
            rest,
            obs: Vec::new(),
        }
    }
}

impl<W: World> Controller<W> for External<'_> {
    fn control(&mut self, m: &Mission<W>, action: ActionId, world: &mut W) -> Choice<W::Control> {
        match self.policies[action.0 as usize] {
            Some(p) => {
                self.obs.resize(m.world.observation_size, 0.0);
                world.observe(m.skills[action.0 as usize], &mut self.obs);
                Choice::Do(W::primitive(p.pick(&self.obs)))
            }
            None => self.rest.control(m, action, world),
        }
    }
}

/// What one tick of the tree decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision<C> {
    pub root: Status,
    /// The action the tick ran, with its control (`None`: handed to the caller).
    pub chosen: Option<(ActionId, Option<C>)>,
}

/// What one world step did to the ACCs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stepped {
    /// An ACC of the action that just ran turned false (a violation began).
    pub violation_began: bool,
    /// Some violation is open after the step.
    pub violating: bool,
}

/// One episode of a mission in progress.
pub struct Run<'m, W: World> {
    pub mission: &'m Mission<W>,
    pub world: W,
    /// World steps since the episode began: the runtime counts them, so no world need.
    ticks: u32,
    ticker: Ticker,
    /// The sensor frame conditions read this tick: skills may change the world's memory as the tick
    /// runs (explore's waypoint), so conditions read a copy.
    frame: Vec<f64>,
    /// ACCs now violated, each with the action whose ACC it is: each turned false right after
    /// that action ran, and stays open until it holds again.
    open: Vec<(CondId, ActionId)>,
    /// Per action, the ACCs of its occurrence that ran last (Definition 5 on that occurrence's
    /// own path): what a step under it must keep true, and what training charges it for.
    ran_acc: Vec<Vec<CondId>>,
    /// The actions the last tick reached with their postconditions true, in the order reached.
    succeeded: Vec<ActionId>,
}

impl<'m, W: World> Run<'m, W> {
    pub fn new(mission: &'m Mission<W>, world: W) -> Run<'m, W> {
        Run {
            mission,
            world,
            ticks: 0,
            ticker: Ticker::new(),
            frame: Vec::new(),
            open: Vec::new(),
            ran_acc: vec![Vec::new(); mission.action_names.len()],
            succeeded: Vec::new(),
        }
    }

    /// Starts another episode in `world`.
    pub fn restart(&mut self, world: W) {
        self.world = world;
        self.ticks = 0;
        self.open.clear();
        self.ran_acc.iter_mut().for_each(Vec::clear);
        self.ticker.forget();
    }

    /// World steps since the episode began.
    pub fn ticks(&self) -> u32 {
        self.ticks
    }

    /// Ticks the tree once from the root, asking `ctl` for each action the tick reaches.
    pub fn decide(&mut self, ctl: &mut impl Controller<W>) -> Decision<W::Control> {
        self.frame.clear();
        self.frame.extend_from_slice(self.world.sensors());
        // A frame of another length would be read at another world's slots: a bug in the world,
        // named here rather than met as an index out of bounds somewhere in a condition.
        assert_eq!(
            self.frame.len(),
            self.mission.slots,
            "world `{}`: `sensors()` returned {} values, its vocabulary has {} slots",
            self.mission.world.name,
            self.frame.len(),
            self.mission.slots
        );
        let (m, world, frame) = (self.mission, &mut self.world, &self.frame);
        let mut chosen = None;
        let succeeded = &mut self.succeeded;
        succeeded.clear();
        let root = self.ticker.tick(&m.tree, &m.conditions, frame, |a| {
            // Reached with its postconditions true, an action has nothing to do (in a chained
            // tree never: its PPA's condition is one of them, and false when it is reached).
            let post = &m.post[a.0 as usize];
            if !post.is_empty() && m.all_hold(post, frame) {
                succeeded.push(a);
                return Status::Success;
            }
            match ctl.control(m, a, world) {
                Choice::Do(c) => {
                    chosen = Some((a, Some(c)));
                    Status::Running
                }
                Choice::Hand => {
                    chosen = Some((a, None));
                    Status::Running
                }
                Choice::Fail => Status::Failure,
            }
        });
        // Only an action keeps a tree running: an action that returned Running under a root that
        // did not was halted within the tick (a completing Parallel), as BT.CPP halts it, and
        // does not act.
        if root != Status::Running {
            chosen = None;
        }
        if let Some((a, _)) = chosen {
            let pre = &m.pre[a.0 as usize];
            let ran = &mut self.ran_acc[a.0 as usize];
            ran.clear();
            for &c in self.ticker.path_acc() {
                if !pre.contains(&c) && !ran.contains(&c) {
                    ran.push(c);
                }
            }
        }
        Decision { root, chosen }
    }

    /// Steps the world under `action`'s control (the idle control when no action ran) and updates
    /// the open ACC violations: an ACC of the occurrence that ran (the last `decide`'s) that is
    /// false after the step opens one; an open one closes when its condition holds again.
    pub fn step(&mut self, ran: Option<(ActionId, W::Control)>) -> Stepped {
        self.world.step(ran.map_or_else(W::idle, |(_, c)| c));
        self.ticks += 1;
        let m = self.mission;
        let s = self.world.sensors();
        self.open
            .retain(|(c, _)| !m.conditions[c.0 as usize].holds(s));
        let mut began = false;
        if let Some((a, _)) = ran {
            for &c in &self.ran_acc[a.0 as usize] {
                if !self.open.iter().any(|&(o, _)| o == c) && !m.conditions[c.0 as usize].holds(s) {
                    self.open.push((c, a));
                    began = true;
                }
            }
        }
        Stepped {
            violation_began: began,
            violating: !self.open.is_empty(),
        }
    }

    /// The ACC violations open now, in the order they began, each with the action whose ACC it is.
    pub fn open_violations(&self) -> &[(CondId, ActionId)] {
        &self.open
    }

    /// The value a condition had in the last tick, if the tick evaluated it.
    pub fn evaluated(&self, c: CondId) -> Option<bool> {
        self.ticker.evaluated(c)
    }

    /// The actions the last tick reached with their postconditions already true (they returned
    /// Success without acting), in the order reached; never any in a chained tree.
    pub fn succeeded(&self) -> &[ActionId] {
        &self.succeeded
    }

    /// Whether some ACC of the occurrence of `action` that ran last is false now: an occurrence
    /// that never acts never constrains it.
    pub fn acc_violated(&self, action: ActionId) -> bool {
        !self
            .mission
            .all_hold(&self.ran_acc[action.0 as usize], self.world.sensors())
    }

    /// Whether every postcondition of `action` holds now.
    pub fn post_holds(&self, action: ActionId) -> bool {
        self.mission
            .all_hold(&self.mission.post[action.0 as usize], self.world.sensors())
    }
}
