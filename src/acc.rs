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
        let union = |out: &[Vec<CondId>]| -> Vec<CondId> {
            kids.iter()
                .flat_map(|k| out[k.index()].iter().copied())
                .collect()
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

/// Every action occurrence of the unfolded tree in tick order (depth-first, left to right), with
/// its ACCs in path order; an error past [`MAX_ACC_ENTRIES`].
pub fn occurrences(bt: &Bt, p: &Program) -> Result<Vec<Occurrence>, String> {
    let succ = succeeds_if(bt, p);
    let mut out = Vec::new();
    let mut entries = 0usize;
    // The conditions to the left on the path, and per open node its children and the path's length
    // when it was entered.
    let mut path: Vec<CondId> = Vec::new();
    let mut stack: Vec<(NodeId, Vec<NodeId>, usize, usize)> =
        vec![(bt.root, bt.children(bt.root), 0, 0)];
    let mut seen = vec![u32::MAX; p.conditions.len()];
    while let Some((n, kids, next, base)) = stack.last_mut() {
        if *next == kids.len() {
            path.truncate(*base);
            stack.pop();
            continue;
        }
        if bt.node(*n) == Node::Sequence && *next > 0 {
            path.extend(succ[kids[*next - 1].index()].iter().copied());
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
                out.push(Occurrence {
                    node: k,
                    action: a,
                    acc,
                });
            }
            Node::Condition(_) => {}
            _ => {
                let len = path.len();
                stack.push((k, bt.children(k), 0, len));
            }
        }
    }
    Ok(out)
}

/// The ACCs of an action over all its occurrences: their union (one policy serves every occurrence,
/// so it must respect each one's constraints), ordered by where the tick first meets each condition.
/// Computed on the graph, without unfolding it, by walking up from the action's nodes: under a
/// Sequence, the children left of the highest child reached from below are the union's.
pub fn acc_of(bt: &Bt, p: &Program, action: ActionId) -> Vec<CondId> {
    AccTables::new(bt, p).acc_of(p, action)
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
    /// Each Sequence's children in tick order (empty for other nodes).
    seq_children: Vec<Vec<NodeId>>,
    /// Per node, what the Sequences above it put to the left of it, on every path from the root.
    above: Vec<Above>,
    links: Vec<Link>,
}

/// What lies above a node: nothing, or one entry of [`AccTables::links`].
type Above = Option<u32>;

/// One step of what lies above a node: the children left of position `upto` of Sequence `seq`
/// (some of which stand for conditions), and what lies above `seq`; or several such, one per
/// parent of a shared node.
enum Link {
    Left { seq: NodeId, upto: u32, rest: Above },
    Union(Vec<u32>),
}

impl AccTables {
    pub fn new(bt: &Bt, p: &Program) -> AccTables {
        use petgraph::visit::EdgeRef;
        use petgraph::Direction;
        let mut first_seen = vec![usize::MAX; p.conditions.len()];
        for (i, n) in bt.preorder().into_iter().enumerate() {
            if let Node::Condition(c) = bt.node(n) {
                let f = &mut first_seen[c.0 as usize];
                *f = (*f).min(i);
            }
        }
        let mut action_nodes = vec![Vec::new(); p.actions.len()];
        let mut seq_children = vec![Vec::new(); bt.graph.node_count()];
        for n in bt.graph.node_indices() {
            match bt.node(n) {
                Node::Action(a) => action_nodes[a.0 as usize].push(n),
                Node::Sequence => seq_children[n.index()] = bt.children(n),
                _ => {}
            }
        }
        let succ = succeeds_if(bt, p);
        // Per Sequence, the first child whose success stands for some condition: a node at or
        // before it has nothing to its left there.
        let first_constraining: Vec<u32> = seq_children
            .iter()
            .map(|kids| {
                kids.iter()
                    .position(|k| !succ[k.index()].is_empty())
                    .map_or(u32::MAX, |i| i as u32)
            })
            .collect();
        let order = petgraph::algo::toposort(&bt.graph, None).expect("backchain builds a DAG");
        let mut above: Vec<Above> = vec![None; bt.graph.node_count()];
        let mut links = Vec::new();
        for &n in &order {
            let mut from: Vec<u32> = Vec::new();
            for e in bt.graph.edges_directed(n, Direction::Incoming) {
                let (parent, at) = (e.source(), *e.weight());
                let rest = above[parent.index()];
                let link = if bt.node(parent) == Node::Sequence
                    && at > first_constraining[parent.index()]
                {
                    links.push(Link::Left {
                        seq: parent,
                        upto: at,
                        rest,
                    });
                    Some(links.len() as u32 - 1)
                } else {
                    rest
                };
                if let Some(l) = link {
                    if !from.contains(&l) {
                        from.push(l);
                    }
                }
            }
            above[n.index()] = match from.len() {
                0 => None,
                1 => Some(from[0]),
                _ => {
                    links.push(Link::Union(from));
                    Some(links.len() as u32 - 1)
                }
            };
        }
        AccTables {
            succ,
            first_seen,
            action_nodes,
            seq_children,
            above,
            links,
        }
    }

    /// [`acc_of`], from these tables: the union over every path from the root to each of the
    /// action's nodes of what the Sequences on it have to its left.
    pub fn acc_of(&self, p: &Program, action: ActionId) -> Vec<CondId> {
        let mut union: std::collections::BTreeSet<CondId> = Default::default();
        let mut seen: std::collections::HashSet<u32> = Default::default();
        let mut stack: Vec<u32> = self.action_nodes[action.0 as usize]
            .iter()
            .filter_map(|n| self.above[n.index()])
            .collect();
        while let Some(l) = stack.pop() {
            if !seen.insert(l) {
                continue;
            }
            match &self.links[l as usize] {
                Link::Left { seq, upto, rest } => {
                    for k in &self.seq_children[seq.index()][..*upto as usize] {
                        union.extend(self.succ[k.index()].iter().copied());
                    }
                    stack.extend(*rest);
                }
                Link::Union(ls) => stack.extend(ls.iter().copied()),
            }
        }
        let pre = &p.action(action).pre;
        let mut acc: Vec<CondId> = union
            .into_iter()
            .filter(|c| !pre.iter().any(|(q, _)| q == c))
            .collect();
        acc.sort_by_key(|c| self.first_seen[c.0 as usize]);
        acc
    }
}
