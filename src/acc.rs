//! Active Constraint Conditions (Definition 5): for each action occurrence, the conditions other
//! than its own preconditions that must return Success for it to execute.
//!
//! An action runs only if, at every Sequence above it, every child to its left returned Success.
//! A condition child succeeds when its condition holds; a PPA `Fallback(C, …)` child, once done,
//! succeeds because C holds, so C is what must stay true. Children of Fallbacks to the action's left
//! must *fail*, which constrains nothing. The graph shares subtrees, but ACCs belong to the
//! occurrences of Algorithm 1's tree, its unfolding: a shared action has one entry per path to it.

use crate::chain::{Bt, Node, NodeId};
use crate::ir::{ActionId, CondId, Program};

#[derive(Clone, Debug, PartialEq)]
pub struct Occurrence {
    pub node: NodeId,
    pub action: ActionId,
    /// In path order: root first, left to right.
    pub acc: Vec<CondId>,
    /// Why the tick can never reach this occurrence and have it act, if it cannot.
    pub never_acts: Option<NeverActs>,
}

/// Why an occurrence of an action can never act: what its path asks of the same tick cannot all
/// hold at once. Such an occurrence constrains nothing, so its ACCs are left out of the action's
/// RL problem (an action's own postcondition would otherwise be a constraint of its own).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NeverActs {
    /// The condition must hold (a reactive Sequence above succeeded on it) and must be false (a
    /// reactive Fallback above tried it first and went on).
    Contradiction(CondId),
    /// Every postcondition of the action holds on its path: reached, it returns Success at once.
    PostHolds,
}

impl NeverActs {
    /// Says why, in words, for diagnostics and tables.
    pub fn describe(self, p: &Program) -> String {
        match self {
            NeverActs::Contradiction(c) => {
                let c = &p.cond(c).name;
                format!("`{c}` holds on its path (a Sequence above succeeded on it), and a Fallback above runs it only when `{c}` is false")
            }
            NeverActs::PostHolds => {
                "every postcondition of the action holds on its path, so it returns Success without acting".to_string()
            }
        }
    }

    /// Says why in a few words, for a table's column.
    pub fn short(self, p: &Program) -> String {
        match self {
            NeverActs::Contradiction(c) => {
                format!("`{}` must hold above it and be false", p.cond(c).name)
            }
            NeverActs::PostHolds => "its postconditions hold on its path".to_string(),
        }
    }
}

/// Decides [`NeverActs`] for one path: `held` the conditions its reactive Sequences need true
/// (marked `stamp` in `marks`), `failed` those its reactive Fallbacks need false.
fn never_acts(
    held: &[CondId],
    failed: &[CondId],
    post: &[CondId],
    marks: &mut [u32],
    stamp: u32,
) -> Option<NeverActs> {
    for &c in held {
        marks[c.0 as usize] = stamp;
    }
    if let Some(&c) = failed.iter().find(|c| marks[c.0 as usize] == stamp) {
        return Some(NeverActs::Contradiction(c));
    }
    (!post.is_empty() && post.iter().all(|c| marks[c.0 as usize] == stamp))
        .then_some(NeverActs::PostHolds)
}

/// The most entries (occurrences plus their ACCs) an ACC table may have: a tree whose unfolding is
/// larger is refused rather than listed.
pub const MAX_ACC_ENTRIES: usize = 10_000_000;

/// The conditions whose truth a Success of each node stands for (by node index): a condition
/// itself, an action its postconditions (it succeeds when they hold), a Sequence all its
/// children's, a Fallback what all of its children's have in common (a PPA's: its condition, which
/// every achiever's branch also stands for). Of the nodes of hand-written trees: a memory Sequence
/// and a Parallel that needs every child stand for all their children's (once they succeed they
/// start afresh, so a reactive Sequence above re-checks all of it every tick), a Retry, Repeat or
/// Timeout for its child's, and an Inverter, a Force or a Parallel that needs fewer than all for
/// nothing: a negation or a choice is not a set of conditions that hold.
pub fn succeeds_if(bt: &Bt, p: &Program) -> Vec<Vec<CondId>> {
    use crate::chain::Decorator;
    let order = petgraph::algo::toposort(&bt.graph, None).expect("backchain builds a DAG");
    let mut out: Vec<Vec<CondId>> = vec![Vec::new(); bt.graph.node_count()];
    for &n in order.iter().rev() {
        let kids = bt.children(n);
        // Each condition once: a subtree called twice under one Sequence would otherwise double
        // the list at every level of a shared tree (2^30 entries for 30 levels of 1 KB).
        let union = |out: &[Vec<CondId>]| -> Vec<CondId> {
            let mut u: Vec<CondId> = Vec::new();
            let mut seen = std::collections::HashSet::new();
            for c in kids.iter().flat_map(|k| out[k.index()].iter().copied()) {
                if seen.insert(c) {
                    u.push(c);
                }
            }
            u
        };
        out[n.index()] = match bt.node(n) {
            Node::Condition(c) => vec![c],
            Node::Action(a) => p.action(a).post.clone(),
            Node::Fallback | Node::MemoryFallback => match kids.split_first() {
                None => Vec::new(),
                Some((first, rest)) => out[first.index()]
                    .iter()
                    .copied()
                    .filter(|c| rest.iter().all(|k| out[k.index()].contains(c)))
                    .collect(),
            },
            Node::Sequence | Node::MemorySequence => union(&out),
            Node::Parallel { success } if success as usize == kids.len() => union(&out),
            Node::Parallel { .. } => Vec::new(),
            Node::Decorator(Decorator::Retry(_) | Decorator::Repeat(_) | Decorator::Timeout(_)) => {
                out[kids[0].index()].clone()
            }
            Node::Decorator(
                Decorator::Inverter | Decorator::ForceSuccess | Decorator::ForceFailure,
            ) => Vec::new(),
        };
    }
    out
}

/// A node of the unfolding being walked: it, its children, the next to visit, and the lengths of
/// the path's held and failed conditions when it was entered.
type Open = (NodeId, Vec<NodeId>, usize, (usize, usize));

/// Every action occurrence of the unfolded tree in tick order (depth-first, left to right), with
/// its ACCs in path order; an error past [`MAX_ACC_ENTRIES`].
pub fn occurrences(bt: &Bt, p: &Program) -> Result<Vec<Occurrence>, String> {
    let succ = succeeds_if(bt, p);
    let mut out = Vec::new();
    let mut entries = 0usize;
    // The conditions to the left on the path, and per open node its children and the path's length
    // when it was entered.
    // `failed`: the conditions that reactive Fallbacks on the path tried first (they were false).
    let mut path: Vec<CondId> = Vec::new();
    let mut failed: Vec<CondId> = Vec::new();
    let mut stack: Vec<Open> = vec![(bt.root, bt.children(bt.root), 0, (0, 0))];
    let mut seen = vec![u32::MAX; p.conditions.len()];
    let mut marks = vec![u32::MAX; p.conditions.len()];
    while let Some((n, kids, next, base)) = stack.last_mut() {
        if *next == kids.len() {
            path.truncate(base.0);
            failed.truncate(base.1);
            stack.pop();
            continue;
        }
        match bt.node(*n) {
            Node::Sequence if *next > 0 => {
                path.extend(succ[kids[*next - 1].index()].iter().copied());
            }
            Node::Fallback if *next > 0 => {
                if let Node::Condition(c) = bt.node(kids[*next - 1]) {
                    failed.push(c);
                }
            }
            _ => {}
        }
        let k = kids[*next];
        *next += 1;
        match bt.node(k) {
            Node::Action(a) => {
                let stamp = out.len() as u32;
                let pre = &p.action(a).pre;
                let mut acc = Vec::new();
                for &c in &path {
                    if seen[c.0 as usize] != stamp && !pre.iter().any(|(q, _)| *q == c) {
                        seen[c.0 as usize] = stamp;
                        acc.push(c);
                    }
                }
                entries += 1 + acc.len();
                if entries > MAX_ACC_ENTRIES {
                    return Err(format!(
                        "the tree unfolds into more than {MAX_ACC_ENTRIES} action occurrences and ACCs (Algorithm 1's tree lists each shared subtree once per use); the ACC table is not listed"
                    ));
                }
                let never = never_acts(&path, &failed, &p.action(a).post, &mut marks, stamp);
                out.push(Occurrence {
                    node: k,
                    action: a,
                    acc,
                    never_acts: never,
                });
            }
            Node::Condition(_) => {}
            _ => {
                let lens = (path.len(), failed.len());
                stack.push((k, bt.children(k), 0, lens));
            }
        }
    }
    Ok(out)
}

/// The ACCs of an action over its occurrences that can act: their union (one policy serves every
/// occurrence, so it must respect each one's constraints), ordered by where the tick first meets
/// each condition. Computed on the graph, without unfolding it ([`AccTables::live`]).
pub fn acc_of(bt: &Bt, p: &Program, action: ActionId) -> Vec<CondId> {
    AccTables::new(bt, p).acc_of(p, action)
}

/// W0073 for each learned action with occurrences that can never act (their ACCs are left out
/// of its RL problem), or with none that can act (training would never reach it).
pub fn check_learned(bt: &Bt, p: &Program, diags: &mut crate::diag::Diags) {
    use crate::diag::Diag;
    if p.learned.is_empty() {
        return;
    }
    let tables = AccTables::new(bt, p);
    for l in &p.learned {
        let live = tables.live(p, l.action);
        let Some(&why) = live.never.first() else {
            continue;
        };
        let a = p.action(l.action);
        let all = live.acting + live.never.len();
        let (message, hint) = if live.acting == 0 {
            (
                format!("no occurrence of learned action `{}` can act", a.name),
                "training would never reach it: learn an action the tree runs, or change the table so that its precondition is not already achieved above it".to_string(),
            )
        } else {
            (
                format!(
                    "{} of the {all} occurrences of learned action `{}` can never act",
                    live.never.len(),
                    a.name
                ),
                "its RL problem leaves their ACCs out (they would hold its own postcondition as a constraint); `btc compile --emit acc` marks each".to_string(),
            )
        };
        diags.push(
            Diag::warning("W0073", l.span, message)
                .label(format!("one never acts: {}", why.describe(p)))
                .secondary(a.span, "action defined here")
                .hint(hint),
        );
    }
}

/// The most path steps [`AccTables::live`] walks for one action before it gives up deciding which
/// occurrences can act (shared preconditions can give an action exponentially many paths).
pub const MAX_LIVE_WALK: usize = 2_000;

/// What [`AccTables::live`] found of an action's occurrences.
#[derive(Clone, Debug, PartialEq)]
pub struct Live {
    /// The union of the ACCs of the occurrences that can act, ordered as [`acc_of`] orders.
    pub acc: Vec<CondId>,
    /// How many of its occurrences can act, and why each of the others cannot (in the order met).
    pub acting: usize,
    pub never: Vec<NeverActs>,
    /// Whether the walk decided it: past [`MAX_LIVE_WALK`] every occurrence counts as acting, and
    /// `acc` is [`AccTables::union_of`].
    pub decided: bool,
}

/// What [`acc_of`] needs of the whole graph, computed once for any number of actions: what each
/// node's success implies, where the tick first meets each condition, and per node what lies
/// above it. An action's ACCs then cost the Sequences above it that have conditions to the left of
/// its branch, not every node above it (a 20,000-deep chain costs each action nothing to climb).
pub struct AccTables {
    succ: Vec<Vec<CondId>>,
    first_seen: Vec<usize>,
    /// Each action's nodes in the graph.
    action_nodes: Vec<Vec<NodeId>>,
    /// Each reactive Sequence's and Fallback's children in tick order (empty for other nodes).
    kids: Vec<Vec<NodeId>>,
    /// Per node, its condition if it is a condition check.
    condition: Vec<Option<CondId>>,
    /// What the Sequences above each node put to its left: all [`AccTables::union_of`] climbs
    /// (a chain's Sequences have nothing to the left of the branch below, so it climbs little).
    held: Links,
    /// What the Sequences and the Fallbacks above each node put to its left: what
    /// [`AccTables::live`] climbs.
    all: Links,
}

/// Per node, what the composites above it put to the left of it, on every path from the root.
struct Links {
    above: Vec<Above>,
    links: Vec<Link>,
}

/// Which composites' left children [`Links`] follows.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sides {
    /// Reactive Sequences' (what holds).
    Sequences,
    /// Reactive Sequences' and reactive Fallbacks' (what holds, and what failed).
    Both,
}

impl Links {
    fn new(bt: &Bt, order: &[NodeId], first_constraining: &[u32], sides: Sides) -> Links {
        use petgraph::visit::EdgeRef;
        use petgraph::Direction;
        let mut above: Vec<Above> = vec![None; bt.graph.node_count()];
        let mut links = Vec::new();
        for &n in order {
            let mut from: Vec<Above> = Vec::new();
            for e in bt.graph.edges_directed(n, Direction::Incoming) {
                let (parent, at) = (e.source(), *e.weight());
                let rest = above[parent.index()];
                let side = match (bt.node(parent), sides) {
                    (Node::Sequence, _) => Some(Left::Succeeded),
                    (Node::Fallback, Sides::Both) => Some(Left::Failed),
                    _ => None,
                };
                let link = match side {
                    Some(side) if at > first_constraining[parent.index()] => {
                        links.push(Link::Left {
                            node: parent,
                            upto: at,
                            side,
                            rest,
                        });
                        Some(links.len() as u32 - 1)
                    }
                    _ => rest,
                };
                if !from.contains(&link) {
                    from.push(link);
                }
            }
            above[n.index()] = match from.len() {
                0 => None,
                1 => from[0],
                _ => {
                    links.push(Link::Union(from));
                    Some(links.len() as u32 - 1)
                }
            };
        }
        Links { above, links }
    }
}

/// What lies above a node: nothing, or one entry of [`AccTables::links`].
type Above = Option<u32>;

/// What the children to the left of a branch must have returned for the tick to reach it.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Left {
    /// Under a reactive Sequence: Success, so what each stands for holds.
    Succeeded,
    /// Under a reactive Fallback: Failure, so each condition check among them is false.
    Failed,
}

/// One step of what lies above a node: the children left of position `upto` of Sequence or
/// Fallback `node` (some of which stand for conditions), and what lies above `node`; or several
/// such, one per parent of a shared node.
enum Link {
    Left {
        node: NodeId,
        upto: u32,
        side: Left,
        rest: Above,
    },
    /// A shared node's parents' (`None`: a path with nothing to the left on it).
    Union(Vec<Above>),
}

impl AccTables {
    pub fn new(bt: &Bt, p: &Program) -> AccTables {
        let mut first_seen = vec![usize::MAX; p.conditions.len()];
        for (i, n) in bt.preorder().into_iter().enumerate() {
            if let Node::Condition(c) = bt.node(n) {
                let f = &mut first_seen[c.0 as usize];
                *f = (*f).min(i);
            }
        }
        let mut action_nodes = vec![Vec::new(); p.actions.len()];
        let mut kids = vec![Vec::new(); bt.graph.node_count()];
        let mut condition = vec![None; bt.graph.node_count()];
        for n in bt.graph.node_indices() {
            match bt.node(n) {
                Node::Action(a) => action_nodes[a.0 as usize].push(n),
                Node::Sequence | Node::Fallback => kids[n.index()] = bt.children(n),
                Node::Condition(c) => condition[n.index()] = Some(c),
                _ => {}
            }
        }
        let succ = succeeds_if(bt, p);
        // Per Sequence, the first child whose success stands for some condition, per Fallback its
        // first condition check: a node at or before it has nothing to its left there.
        let first_constraining: Vec<u32> = bt
            .graph
            .node_indices()
            .map(|n| {
                let ks = &kids[n.index()];
                let at = match bt.node(n) {
                    Node::Sequence => ks.iter().position(|k| !succ[k.index()].is_empty()),
                    Node::Fallback => ks.iter().position(|k| condition[k.index()].is_some()),
                    _ => None,
                };
                at.map_or(u32::MAX, |i| i as u32)
            })
            .collect();
        let order = petgraph::algo::toposort(&bt.graph, None).expect("backchain builds a DAG");
        let held = Links::new(bt, &order, &first_constraining, Sides::Sequences);
        let all = Links::new(bt, &order, &first_constraining, Sides::Both);
        AccTables {
            succ,
            first_seen,
            action_nodes,
            kids,
            condition,
            held,
            all,
        }
    }

    /// [`acc_of`], from these tables.
    pub fn acc_of(&self, p: &Program, action: ActionId) -> Vec<CondId> {
        self.live(p, action).acc
    }

    /// The union over every path from the root to each of the action's nodes of what the
    /// Sequences on it have to its left, occurrences that never act included: by the links, each
    /// once, whatever the number of paths.
    pub fn union_of(&self, p: &Program, action: ActionId) -> Vec<CondId> {
        let mut union: std::collections::BTreeSet<CondId> = Default::default();
        let mut seen: std::collections::HashSet<u32> = Default::default();
        let mut stack: Vec<u32> = self.action_nodes[action.0 as usize]
            .iter()
            .filter_map(|n| self.held.above[n.index()])
            .collect();
        while let Some(l) = stack.pop() {
            if !seen.insert(l) {
                continue;
            }
            match &self.held.links[l as usize] {
                Link::Left {
                    node,
                    upto,
                    side,
                    rest,
                } => {
                    if *side == Left::Succeeded {
                        for k in &self.kids[node.index()][..*upto as usize] {
                            union.extend(self.succ[k.index()].iter().copied());
                        }
                    }
                    stack.extend(*rest);
                }
                Link::Union(ls) => stack.extend(ls.iter().flatten().copied()),
            }
        }
        self.ordered(p, action, union)
    }

    /// Over every path up from the action's nodes, each link visited once: the conditions some
    /// path needs true, those some path needs false, and the number of paths (saturating);
    /// `None` past [`MAX_LIVE_WALK`] links.
    #[allow(clippy::type_complexity)]
    fn reach(
        &self,
        action: ActionId,
    ) -> Option<(
        std::collections::BTreeSet<CondId>,
        std::collections::BTreeSet<CondId>,
        usize,
    )> {
        let mut held: std::collections::BTreeSet<CondId> = Default::default();
        let mut failed: std::collections::BTreeSet<CondId> = Default::default();
        let mut paths: std::collections::HashMap<u32, usize> = Default::default();
        // Post-order over the links: a link's paths are known once those above it are.
        let mut stack: Vec<(u32, bool)> = self.action_nodes[action.0 as usize]
            .iter()
            .filter_map(|n| self.all.above[n.index()])
            .map(|l| (l, false))
            .collect();
        let count =
            |a: Above, paths: &std::collections::HashMap<u32, usize>| a.map_or(1, |l| paths[&l]);
        let mut visits = 0usize;
        while let Some((l, done)) = stack.pop() {
            if paths.contains_key(&l) {
                continue;
            }
            visits += 1;
            if visits > 2 * MAX_LIVE_WALK {
                return None;
            }
            let above: Vec<u32> = match &self.all.links[l as usize] {
                Link::Left { rest, .. } => rest.iter().copied().collect(),
                Link::Union(ls) => ls.iter().flatten().copied().collect(),
            };
            if !done {
                stack.push((l, true));
                stack.extend(above.into_iter().map(|a| (a, false)));
                continue;
            }
            let n = match &self.all.links[l as usize] {
                Link::Left {
                    node,
                    upto,
                    side,
                    rest,
                } => {
                    let left = &self.kids[node.index()][..*upto as usize];
                    match side {
                        Left::Succeeded => {
                            for k in left {
                                held.extend(self.succ[k.index()].iter().copied());
                            }
                        }
                        Left::Failed => {
                            failed.extend(left.iter().filter_map(|k| self.condition[k.index()]))
                        }
                    }
                    count(*rest, &paths)
                }
                Link::Union(ls) => ls
                    .iter()
                    .fold(0usize, |n, &a| n.saturating_add(count(a, &paths))),
            };
            paths.insert(l, n);
        }
        let total = self.action_nodes[action.0 as usize]
            .iter()
            .fold(0usize, |n, a| {
                n.saturating_add(count(self.all.above[a.index()], &paths))
            });
        Some((held, failed, total))
    }

    /// The conditions of `union` but the action's preconditions, where the tick first meets them.
    fn ordered(
        &self,
        p: &Program,
        action: ActionId,
        union: std::collections::BTreeSet<CondId>,
    ) -> Vec<CondId> {
        let pre = &p.action(action).pre;
        let mut acc: Vec<CondId> = union
            .into_iter()
            .filter(|c| !pre.iter().any(|(q, _)| q == c))
            .collect();
        acc.sort_by_key(|c| self.first_seen[c.0 as usize]);
        acc
    }

    /// Which occurrences of `action` can act, and the union of their ACCs: [`occurrences`]'
    /// [`NeverActs`] decided on the graph, one path at a time from each of the action's nodes up
    /// to the root (links, not nodes: only the Sequences and Fallbacks with something to the
    /// left), within [`MAX_LIVE_WALK`] steps.
    pub fn live(&self, p: &Program, action: ActionId) -> Live {
        let post = &p.action(action).post;
        // Each link once: what any path needs true and false, and how many paths there are. With
        // no condition in both, and the postconditions not all needed true, every path acts.
        let undecided = || Live {
            acc: self.union_of(p, action),
            acting: 0,
            never: Vec::new(),
            decided: false,
        };
        let Some((held, failed, paths)) = self.reach(action) else {
            return undecided();
        };
        let posts_held = !post.is_empty() && post.iter().all(|c| held.contains(c));
        if held.is_disjoint(&failed) && !posts_held {
            return Live {
                acc: self.ordered(p, action, held),
                acting: paths,
                never: Vec::new(),
                decided: true,
            };
        }
        let mut marks = vec![u32::MAX; p.conditions.len()];
        let mut union: std::collections::BTreeSet<CondId> = Default::default();
        let (mut acting, mut never) = (0, Vec::new());
        let (mut held, mut failed): (Vec<CondId>, Vec<CondId>) = (Vec::new(), Vec::new());
        let mut walked = 0usize;
        let mut paths = 0u32;
        // Depth first over the paths: what lies above, with the lengths of `held` and `failed`
        // that the path had below it.
        let mut stack: Vec<(Above, usize, usize)> = self.action_nodes[action.0 as usize]
            .iter()
            .rev()
            .map(|n| (self.all.above[n.index()], 0, 0))
            .collect();
        while let Some((above, h, f)) = stack.pop() {
            held.truncate(h);
            failed.truncate(f);
            walked += 1;
            if walked > MAX_LIVE_WALK {
                return undecided();
            }
            let Some(l) = above else {
                match never_acts(&held, &failed, post, &mut marks, paths) {
                    Some(why) => never.push(why),
                    None => {
                        acting += 1;
                        union.extend(held.iter().copied());
                    }
                }
                paths += 1;
                continue;
            };
            match &self.all.links[l as usize] {
                Link::Left {
                    node,
                    upto,
                    side,
                    rest,
                } => {
                    let left = &self.kids[node.index()][..*upto as usize];
                    match side {
                        Left::Succeeded => {
                            for k in left {
                                held.extend(self.succ[k.index()].iter().copied());
                            }
                        }
                        Left::Failed => {
                            failed.extend(left.iter().filter_map(|k| self.condition[k.index()]))
                        }
                    }
                    walked += left.len();
                    stack.push((*rest, held.len(), failed.len()));
                }
                Link::Union(ls) => {
                    stack.extend(ls.iter().rev().map(|&l| (l, held.len(), failed.len())))
                }
            }
        }
        Live {
            acc: self.ordered(p, action, union),
            acting,
            never,
            decided: true,
        }
    }
}
