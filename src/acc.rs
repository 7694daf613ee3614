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
use std::collections::HashMap;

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
/// itself, a Fallback its first child's, a Sequence all its children's.
pub fn succeeds_if(bt: &Bt) -> Vec<Vec<CondId>> {
    let order = petgraph::algo::toposort(&bt.graph, None).expect("backchain builds a DAG");
    let mut out: Vec<Vec<CondId>> = vec![Vec::new(); bt.graph.node_count()];
    for &n in order.iter().rev() {
        out[n.index()] = match bt.node(n) {
            Node::Condition(c) => vec![c],
            Node::Fallback => bt
                .children(n)
                .first()
                .map_or(Vec::new(), |f| out[f.index()].clone()),
            Node::Sequence => bt
                .children(n)
                .iter()
                .flat_map(|k| out[k.index()].iter().copied())
                .collect(),
            Node::Action(_) => Vec::new(),
        };
    }
    out
}

/// Every action occurrence of the unfolded tree in tick order (depth-first, left to right), with
/// its ACCs in path order; an error past [`MAX_ACC_ENTRIES`].
pub fn occurrences(bt: &Bt, p: &Program) -> Result<Vec<Occurrence>, String> {
    let succ = succeeds_if(bt);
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
    AccTables::new(bt, p).acc_of(bt, p, action)
}

/// What [`acc_of`] needs of the whole graph, computed once for any number of actions: what each
/// node's success implies, and where the tick first meets each condition. Each action's ACCs then
/// cost only the part of the graph above its nodes.
pub struct AccTables {
    succ: Vec<Vec<CondId>>,
    first_seen: Vec<usize>,
    /// Each action's nodes in the graph.
    action_nodes: Vec<Vec<NodeId>>,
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
        for n in bt.graph.node_indices() {
            if let Node::Action(a) = bt.node(n) {
                action_nodes[a.0 as usize].push(n);
            }
        }
        AccTables {
            succ: succeeds_if(bt),
            first_seen,
            action_nodes,
        }
    }

    /// [`acc_of`], from these tables.
    pub fn acc_of(&self, bt: &Bt, p: &Program, action: ActionId) -> Vec<CondId> {
        use petgraph::visit::EdgeRef;
        use petgraph::Direction;
        // Per node reached from below: the highest child index reached, +1. Action nodes are
        // leaves, so a node is first reached once, when its entry is made: then its parents wait.
        let mut reached: HashMap<NodeId, u32> = HashMap::new();
        let mut stack: Vec<NodeId> = self.action_nodes[action.0 as usize].clone();
        while let Some(n) = stack.pop() {
            for e in bt.graph.edges_directed(n, Direction::Incoming) {
                let (parent, here) = (e.source(), *e.weight() + 1);
                match reached.entry(parent) {
                    std::collections::hash_map::Entry::Vacant(v) => {
                        v.insert(here);
                        stack.push(parent);
                    }
                    std::collections::hash_map::Entry::Occupied(mut o) => {
                        let r = o.get_mut();
                        *r = (*r).max(here);
                    }
                }
            }
        }
        let mut union: std::collections::BTreeSet<CondId> = Default::default();
        for (&n, &r) in &reached {
            if bt.node(n) != Node::Sequence || r < 2 {
                continue;
            }
            let kids = bt.children(n);
            for k in &kids[..r as usize - 1] {
                union.extend(self.succ[k.index()].iter().copied());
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
