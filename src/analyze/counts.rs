//! The figures of an analysis and how they are counted: a watcher per episode ([`EpisodeWatch`]),
//! summed in episode order ([`Collect`]) into one [`ConfigAnalysis`] per configuration.

use crate::acc::AccTables;
use crate::chain::Bt;
use crate::emit::MAX_UNFOLDED;
use crate::eval::{Episode, Watch};
use crate::ir::{ActionId, CondId, Program};
use crate::options::ScenarioRef;
use crate::runtime::{Decision, Mission, Run, Stepped};
use crate::tick::{FlatTree, Status, Ticker};
use crate::world::World;
use serde::Serialize;
use std::collections::BTreeMap;

/// An analysis: each configuration's figures over the same episodes.
#[derive(Debug, Serialize)]
pub struct Analysis {
    pub world: String,
    pub scenario: serde_json::Value,
    pub episodes: usize,
    pub seed: u64,
    /// What the world calls its terminal outcome (minecraft's `deaths`).
    pub outcome: String,
    /// The tree as the report draws it (see [`super::html::tree_nodes`]).
    pub tree: Vec<super::html::TreeNode>,
    pub configs: Vec<ConfigAnalysis>,
    /// Configurations left out for want of policies.
    pub notes: Vec<String>,
}

/// How episodes ended.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Endings {
    /// The root returned Success.
    pub success: u64,
    /// The world's terminal outcome (minecraft's death).
    pub outcome: u64,
    /// Neither, by the step limit.
    pub step_limit: u64,
}

impl Endings {
    fn add(&mut self, ep: &Episode) {
        match (ep.success, ep.died) {
            (true, _) => self.success += 1,
            (false, true) => self.outcome += 1,
            (false, false) => self.step_limit += 1,
        }
    }
}

/// What an action (or one occurrence of it) did over the episodes.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Figures {
    /// Runs of consecutive ticks in which it was the running leaf.
    pub activations: u64,
    /// Ticks in which it was the running leaf.
    pub ticks: u64,
    /// Activations after which (after one of whose steps) every postcondition held.
    pub reached_post: u64,
    /// Ticks those activations took to reach it, in all.
    pub ticks_to_post: u64,
    /// Ticks in which the tick reached it and it returned Failure.
    pub failures: u64,
    /// ACC violations it began (an ACC of the occurrence that ran turned false after its step).
    pub violations: u64,
    /// Ticks those violations lasted, in all.
    pub violation_ticks: u64,
}

impl Figures {
    fn add(&mut self, o: &Figures) {
        self.activations += o.activations;
        self.ticks += o.ticks;
        self.reached_post += o.reached_post;
        self.ticks_to_post += o.ticks_to_post;
        self.failures += o.failures;
        self.violations += o.violations;
        self.violation_ticks += o.violation_ticks;
    }
}

#[derive(Debug, Serialize)]
pub struct ActionFigures {
    pub action: String,
    pub learned: bool,
    #[serde(flatten)]
    pub figures: Figures,
    /// Per occurrence, where the tree holds the action more than once.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub occurrences: Vec<Occurrence>,
}

#[derive(Debug, Serialize)]
pub struct Occurrence {
    /// The occurrence's node in the report's tree (`Analysis::tree`).
    pub node: usize,
    #[serde(flatten)]
    pub figures: Figures,
}

/// The violations of one ACC begun by one action.
#[derive(Debug, Serialize)]
pub struct ViolationFigures {
    pub action: String,
    pub acc: String,
    /// Episodes with at least one.
    pub episodes: u64,
    pub count: u64,
    /// Ticks they lasted, in all.
    pub ticks: u64,
    /// What ran while they lasted, most ticks first: the repair.
    pub repair: Vec<Repair>,
}

#[derive(Debug, Serialize)]
pub struct Repair {
    /// `None`: no action ran (the tick's root returned without one).
    pub action: Option<String>,
    pub ticks: u64,
}

/// An undo loop: in one episode, an action began a violation of one of its ACCs, the same
/// actions repaired it, and the action ran and broke the same ACC again, `cycles` >= 2 times.
#[derive(Debug, Serialize)]
pub struct UndoLoop {
    pub action: String,
    pub acc: String,
    /// The actions that ran while each violation lasted, in the order they first ran.
    pub repair: Vec<String>,
    /// Episodes caught in it.
    pub episodes: u64,
    /// Violations in those episodes, in all.
    pub cycles: u64,
    /// The most in one episode.
    pub most_cycles: u64,
    /// How the episodes caught in it ended.
    pub ended: Endings,
}

/// An action worth learning, by the ticks its violations and failures cost.
#[derive(Debug, Serialize)]
pub struct Candidate {
    pub action: String,
    /// `violation_ticks + failure_ticks`.
    pub cost: u64,
    pub violation_ticks: u64,
    /// Ticks in which it returned Failure.
    pub failure_ticks: u64,
    /// Its ACCs (Definition 5, over its occurrences) and postconditions.
    pub accs: Vec<String>,
    pub post: Vec<String>,
    /// The tree's learn block already trains it.
    pub learned: bool,
    /// A `learn` block for the action: the paper's four configurations in the analysed scenario.
    pub learn: String,
}

#[derive(Debug, Serialize)]
pub struct ConfigAnalysis {
    pub config: String,
    pub ended: Endings,
    /// Ticks in all, over the episodes.
    pub ticks: u64,
    pub actions: Vec<ActionFigures>,
    /// Most violation ticks first.
    pub violations: Vec<ViolationFigures>,
    /// Most episodes first.
    pub loops: Vec<UndoLoop>,
    /// Most costly first; actions that cost nothing are left out.
    pub learn: Vec<Candidate>,
    /// Per node of the report's tree: violations begun there and Failures returned there.
    pub node_violations: Vec<u64>,
    pub node_failures: Vec<u64>,
}

/// How an occurrence is told apart: by its node in the unfolded tree (each use of a shared subtree
/// apart), or, where that tree is too large to draw, by its node in the shared tree.
pub(crate) struct Keys {
    pub(crate) sizes: Vec<u64>,
    /// Per unfolded node, its node in the shared tree and its parent; `None` past
    /// [`MAX_UNFOLDED`] nodes, and the report's tree is the shared one.
    pub(crate) unfolded: Option<Vec<(u32, Option<usize>)>>,
}

impl Keys {
    pub(crate) fn new(tree: &FlatTree) -> Keys {
        // Capped, the sizes are exact wherever the unfolded tree is drawn, and bounded elsewhere.
        let sizes = tree.unfolded_sizes(MAX_UNFOLDED + 1);
        Keys {
            sizes,
            unfolded: tree.unfolded(MAX_UNFOLDED as usize),
        }
    }

    /// The report tree's nodes.
    pub(crate) fn len(&self, tree: &FlatTree) -> usize {
        self.unfolded.as_ref().map_or(tree.len(), Vec::len)
    }

    /// The tick replayed on the flat tree, each node reached told to `visit` with its report
    /// node, its node in the flat tree and its status. A tree with memory is ticked again on
    /// `again`, the episode's own ticker, which must hear every tick of the episode in order.
    pub(crate) fn replay<W: World>(
        &self,
        again: &mut Ticker,
        run: &Run<W>,
        ran: Option<ActionId>,
        mut visit: impl FnMut(usize, u32, Status),
    ) {
        let tree = &run.mission.tree;
        let cond = |c: CondId| run.evaluated(c).unwrap_or(false);
        let unfolded = self.unfolded.is_some();
        if !tree.replayable() {
            let leaf = |a: ActionId| {
                if Some(a) == ran {
                    Status::Running
                } else if run.succeeded().contains(&a) {
                    Status::Success
                } else {
                    Status::Failure
                }
            };
            again.tick_unfolded(tree, &self.sizes, cond, leaf, |n, at, st| {
                // Past the unfolded tree's size, the shared tree's nodes name the occurrences.
                visit(if unfolded { at as usize } else { n as usize }, n, st)
            });
            return;
        }
        match unfolded {
            true => tree.replay(&self.sizes, cond, ran, visit),
            false => tree.replay(&self.sizes, cond, ran, |_, n, st| visit(n as usize, n, st)),
        }
    }
}

/// An activation in progress: the action, its report node, the tick it began, whether its
/// postconditions have held.
struct Activation {
    action: ActionId,
    node: usize,
    start: u32,
    reached: bool,
}

/// A violation open in the episode.
struct Open {
    acc: CondId,
    by: ActionId,
    node: usize,
    /// The step after which it opened.
    since: u32,
    /// Ticks each action ran while it lasted, in the order they first ran.
    repair: Vec<(Option<ActionId>, u64)>,
}

/// A violation over: what began it, how long it lasted, what ran meanwhile.
struct Closed {
    acc: CondId,
    by: ActionId,
    ticks: u64,
    repair: Vec<(Option<ActionId>, u64)>,
}

/// One episode's figures, gathered as it runs.
pub(crate) struct EpisodeWatch<'m, W: World> {
    mission: &'m Mission<W>,
    keys: &'m Keys,
    /// Ticks the tree again along the episode, for a tree with memory.
    again: Ticker,
    actions: Vec<Figures>,
    nodes: BTreeMap<usize, Figures>,
    failures_at: BTreeMap<usize, u64>,
    now: Option<Activation>,
    open: Vec<Open>,
    closed: Vec<Closed>,
    ended: Option<Episode>,
    ticks: u64,
}

impl<'m, W: World> EpisodeWatch<'m, W> {
    pub(crate) fn new(mission: &'m Mission<W>, keys: &'m Keys) -> Self {
        EpisodeWatch {
            mission,
            keys,
            again: Ticker::new(),
            actions: vec![Figures::default(); mission.action_names.len()],
            nodes: BTreeMap::new(),
            failures_at: BTreeMap::new(),
            now: None,
            open: Vec::new(),
            closed: Vec::new(),
            ended: None,
            ticks: 0,
        }
    }

    fn both(&mut self, a: ActionId, node: usize, f: impl Fn(&mut Figures)) {
        f(&mut self.actions[a.0 as usize]);
        f(self.nodes.entry(node).or_default());
    }

    /// The episode ended as `ep` says: the open violations last to its end.
    pub(crate) fn finish(&mut self, ep: &Episode) {
        self.now = None;
        for o in std::mem::take(&mut self.open) {
            self.close(o, ep.steps);
        }
        self.ended = Some(ep.clone());
    }

    fn close(&mut self, o: Open, step: u32) {
        let ticks = u64::from(step - o.since);
        self.both(o.by, o.node, |f| f.violation_ticks += ticks);
        self.closed.push(Closed {
            acc: o.acc,
            by: o.by,
            ticks,
            repair: o.repair,
        });
    }
}

impl<W: World> Watch<W> for EpisodeWatch<'_, W> {
    fn decided(&mut self, run: &Run<W>, _t: u32, d: &Decision<W::Control>) {
        let t = self.ticks as u32;
        self.ticks += 1;
        let ran = d.chosen.map(|(a, _)| a);
        let tree = &run.mission.tree;
        let mut running = None;
        let mut failed = Vec::new();
        self.keys.replay(&mut self.again, run, ran, |node, n, st| {
            if let Some(a) = tree.action_at(n) {
                match st {
                    Status::Running => running = Some((a, node)),
                    Status::Failure => failed.push((a, node)),
                    Status::Success => {}
                }
            }
        });
        for (a, node) in failed {
            self.both(a, node, |f| f.failures += 1);
            *self.failures_at.entry(node).or_default() += 1;
        }
        for o in &mut self.open {
            match o.repair.iter_mut().find(|(a, _)| *a == ran) {
                Some((_, n)) => *n += 1,
                None => o.repair.push((ran, 1)),
            }
        }
        let same = matches!((&self.now, running), (Some(n), Some((a, node))) if n.action == a && n.node == node);
        if !same {
            self.now = running.map(|(action, node)| Activation {
                action,
                node,
                start: t,
                reached: false,
            });
            if let Some((a, node)) = running {
                self.both(a, node, |f| f.activations += 1);
            }
        }
        if let Some((a, node)) = running {
            self.both(a, node, |f| f.ticks += 1);
        }
    }

    fn stepped(&mut self, run: &Run<W>, t: u32, _s: Stepped) {
        let m = self.mission;
        let sensors = run.world.sensors();
        if let Some(now) = &mut self.now {
            if !now.reached && m.all_hold(&m.post[now.action.0 as usize], sensors) {
                now.reached = true;
                let (a, node, took) = (now.action, now.node, u64::from(t - now.start + 1));
                self.both(a, node, |f| {
                    f.reached_post += 1;
                    f.ticks_to_post += took;
                });
            }
        }
        let still = run.open_violations();
        let (keep, over): (Vec<Open>, Vec<Open>) = std::mem::take(&mut self.open)
            .into_iter()
            .partition(|o| still.iter().any(|&(c, _)| c == o.acc));
        self.open = keep;
        for o in over {
            self.close(o, t);
        }
        for &(acc, by) in still {
            if self.open.iter().any(|o| o.acc == acc) {
                continue;
            }
            // A violation begins only after the step of the action whose ACC it is, which is the
            // activation running now.
            let node = self.now.as_ref().map_or(usize::MAX, |n| n.node);
            self.both(by, node, |f| f.violations += 1);
            self.open.push(Open {
                acc,
                by,
                node,
                since: t,
                repair: Vec::new(),
            });
        }
    }
}

#[derive(Default)]
struct ViolationSum {
    episodes: u64,
    count: u64,
    ticks: u64,
    repair: BTreeMap<Option<ActionId>, u64>,
}

#[derive(Default)]
struct LoopSum {
    episodes: u64,
    cycles: u64,
    most: u64,
    ended: Endings,
}

/// The episodes' figures summed, in episode order.
pub(crate) struct Collect {
    actions: Vec<Figures>,
    nodes: BTreeMap<usize, Figures>,
    failures_at: BTreeMap<usize, u64>,
    violations: BTreeMap<(ActionId, CondId), ViolationSum>,
    loops: BTreeMap<(ActionId, CondId, Vec<ActionId>), LoopSum>,
    ended: Endings,
    ticks: u64,
}

impl Collect {
    pub(crate) fn new(p: &Program) -> Collect {
        Collect {
            actions: vec![Figures::default(); p.actions.len()],
            nodes: BTreeMap::new(),
            failures_at: BTreeMap::new(),
            violations: BTreeMap::new(),
            loops: BTreeMap::new(),
            ended: Endings::default(),
            ticks: 0,
        }
    }

    pub(crate) fn add<W: World>(&mut self, w: EpisodeWatch<W>) {
        let Some(ep) = &w.ended else { return };
        self.ended.add(ep);
        self.ticks += w.ticks;
        for (a, f) in self.actions.iter_mut().zip(&w.actions) {
            a.add(f);
        }
        for (n, f) in &w.nodes {
            self.nodes.entry(*n).or_default().add(f);
        }
        for (n, k) in &w.failures_at {
            *self.failures_at.entry(*n).or_default() += k;
        }
        let mut seen = Vec::new();
        let mut cycles: BTreeMap<(ActionId, CondId, Vec<ActionId>), u64> = BTreeMap::new();
        for c in &w.closed {
            let v = self.violations.entry((c.by, c.acc)).or_default();
            if !seen.contains(&(c.by, c.acc)) {
                seen.push((c.by, c.acc));
                v.episodes += 1;
            }
            v.count += 1;
            v.ticks += c.ticks;
            for &(a, k) in &c.repair {
                *v.repair.entry(a).or_default() += k;
            }
            let repair: Vec<ActionId> = c.repair.iter().filter_map(|(a, _)| *a).collect();
            *cycles.entry((c.by, c.acc, repair)).or_default() += 1;
        }
        for (key, k) in cycles.into_iter().filter(|&(_, k)| k >= 2) {
            let l = self.loops.entry(key).or_default();
            l.episodes += 1;
            l.cycles += k;
            l.most = l.most.max(k);
            l.ended.add(ep);
        }
    }

    pub(crate) fn analysis(
        self,
        p: &Program,
        bt: &Bt,
        tree: &FlatTree,
        config: &str,
        scenario: &ScenarioRef,
        keys: &Keys,
    ) -> ConfigAnalysis {
        let action = |a: ActionId| p.action(a).name.clone();
        let cond = |c: CondId| p.cond(c).name.clone();
        let report_nodes = keys.len(tree);
        let node_action = |node: usize| -> Option<ActionId> {
            match &keys.unfolded {
                Some(u) => u.get(node).and_then(|&(n, _)| tree.action_at(n)),
                None => (node < tree.len())
                    .then(|| tree.action_at(node as u32))
                    .flatten(),
            }
        };
        let mut per_action: Vec<Vec<usize>> = vec![Vec::new(); p.actions.len()];
        for n in 0..report_nodes {
            if let Some(a) = node_action(n) {
                per_action[a.0 as usize].push(n);
            }
        }
        let actions = p
            .actions
            .iter()
            .enumerate()
            .map(|(i, a)| ActionFigures {
                action: a.name.clone(),
                learned: p.learned(ActionId(i as u32)).is_some(),
                figures: self.actions[i].clone(),
                occurrences: if per_action[i].len() > 1 {
                    per_action[i]
                        .iter()
                        .map(|&node| Occurrence {
                            node,
                            figures: self.nodes.get(&node).cloned().unwrap_or_default(),
                        })
                        .collect()
                } else {
                    Vec::new()
                },
            })
            .collect();
        let mut violations: Vec<ViolationFigures> = self
            .violations
            .iter()
            .map(|(&(a, c), v)| {
                let mut repair: Vec<Repair> = v
                    .repair
                    .iter()
                    .map(|(r, &ticks)| Repair {
                        action: r.map(action),
                        ticks,
                    })
                    .collect();
                repair.sort_by_key(|r| std::cmp::Reverse(r.ticks));
                ViolationFigures {
                    action: action(a),
                    acc: cond(c),
                    episodes: v.episodes,
                    count: v.count,
                    ticks: v.ticks,
                    repair,
                }
            })
            .collect();
        violations.sort_by(|x, y| y.ticks.cmp(&x.ticks).then(y.count.cmp(&x.count)));
        let mut loops: Vec<UndoLoop> = self
            .loops
            .into_iter()
            .map(|((a, c, r), l)| UndoLoop {
                action: action(a),
                acc: cond(c),
                repair: r.into_iter().map(action).collect(),
                episodes: l.episodes,
                cycles: l.cycles,
                most_cycles: l.most,
                ended: l.ended,
            })
            .collect();
        loops.sort_by(|x, y| {
            (y.episodes, y.ended.step_limit, y.cycles).cmp(&(
                x.episodes,
                x.ended.step_limit,
                x.cycles,
            ))
        });
        let tables = AccTables::new(bt, p);
        let mut learn: Vec<Candidate> = (0..p.actions.len())
            .map(|i| {
                let a = ActionId(i as u32);
                let f = &self.actions[i];
                Candidate {
                    action: action(a),
                    cost: f.violation_ticks + f.failures,
                    violation_ticks: f.violation_ticks,
                    failure_ticks: f.failures,
                    accs: tables.acc_of(p, a).into_iter().map(cond).collect(),
                    post: p.action(a).post.iter().map(|&c| cond(c)).collect(),
                    learned: p.learned(a).is_some(),
                    // None for an action the tree learns already: pasted, it would be E0030.
                    learn: if p.learned(a).is_some() {
                        String::new()
                    } else {
                        super::report::learn_block(p, a, scenario)
                    },
                }
            })
            .filter(|c| c.cost > 0)
            .collect();
        // A stable sort: on a tie, the action defined first.
        learn.sort_by_key(|c| std::cmp::Reverse(c.cost));
        let mut node_violations = vec![0; report_nodes];
        let mut node_failures = vec![0; report_nodes];
        for (&n, f) in &self.nodes {
            if let Some(v) = node_violations.get_mut(n) {
                *v = f.violations;
            }
        }
        for (&n, &k) in &self.failures_at {
            if let Some(v) = node_failures.get_mut(n) {
                *v = k;
            }
        }
        ConfigAnalysis {
            config: config.to_string(),
            ended: self.ended,
            ticks: self.ticks,
            actions,
            violations,
            loops,
            learn,
            node_violations,
            node_failures,
        }
    }
}
