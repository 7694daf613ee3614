//! Active Constraint Conditions (Definition 5): for each action occurrence, the conditions other
//! than its own preconditions that must return Success for it to execute.
//!
//! An action runs only if, at every Sequence above it, every child to its left returned Success.
//! A condition child succeeds when its condition holds; a PPA `Fallback(C, …)` child, once done,
//! succeeds because C holds, so C is what must stay true. Children of Fallbacks to the action's left
//! must *fail*, which constrains nothing. Where a shared subtree is reached along several paths, its
//! ACCs are those that hold on every path: what must be true for it to execute at all.

use crate::chain::{Bt, Node, NodeId};
use crate::ir::{ActionId, CondId, Program};

#[derive(Clone, Debug, PartialEq)]
pub struct Occurrence {
    pub node: NodeId,
    pub action: ActionId,
    /// Root first, left to right.
    pub acc: Vec<CondId>,
}

/// Every action occurrence in tick order (depth-first, left to right), with its ACCs.
pub fn occurrences(bt: &Bt, p: &Program) -> Vec<Occurrence> {
    let order = bt.preorder();
    // Conditions are ordered by where the tick first meets them: root first, left to right.
    let mut first_seen = vec![usize::MAX; p.conditions.len()];
    for (i, &n) in order.iter().enumerate() {
        if let Node::Condition(c) = bt.node(n) {
            let f = &mut first_seen[c.0 as usize];
            *f = (*f).min(i);
        }
    }
    let mut required = required_success(bt);
    order
        .into_iter()
        .filter_map(|n| match bt.node(n) {
            Node::Action(a) => {
                let pre = &p.action(a).pre;
                let mut acc: Vec<CondId> = required[n.index()]
                    .take()
                    .unwrap_or_default()
                    .into_iter()
                    .filter(|c| !pre.iter().any(|(q, _)| q == c))
                    .collect();
                acc.sort_by_key(|c| first_seen[c.0 as usize]);
                Some(Occurrence {
                    node: n,
                    action: a,
                    acc,
                })
            }
            _ => None,
        })
        .collect()
}

/// The ACCs of an action over all its occurrences (their union, in order of first appearance):
/// one policy serves every occurrence, so it must respect each one's constraints.
pub fn acc_of(bt: &Bt, p: &Program, action: ActionId) -> Vec<CondId> {
    let mut out = Vec::new();
    for o in occurrences(bt, p)
        .into_iter()
        .filter(|o| o.action == action)
    {
        for c in o.acc {
            if !out.contains(&c) {
                out.push(c);
            }
        }
    }
    out
}

/// For action nodes, the conditions (sorted by id) that must hold for the tick to reach them;
/// `None` for other nodes, whose sets are dropped once passed on to their children.
fn required_success(bt: &Bt) -> Vec<Option<Vec<CondId>>> {
    let order = petgraph::algo::toposort(&bt.graph, None).expect("backchain builds a DAG");
    let mut req: Vec<Option<Vec<CondId>>> = vec![None; bt.graph.node_count()];
    req[bt.root.index()] = Some(Vec::new());
    for n in order {
        let node = bt.node(n);
        if matches!(node, Node::Action(_) | Node::Condition(_)) {
            continue;
        }
        let Some(mut running) = req[n.index()].take() else {
            continue;
        };
        for k in bt.children(n) {
            let slot = &mut req[k.index()];
            *slot = Some(match slot.take() {
                None => running.clone(),
                Some(v) => intersect(&v, &running),
            });
            if node == Node::Sequence {
                for c in succeeds_if(bt, k) {
                    if let Err(i) = running.binary_search(&c) {
                        running.insert(i, c);
                    }
                }
            }
        }
    }
    req
}

fn intersect(a: &[CondId], b: &[CondId]) -> Vec<CondId> {
    let (mut i, mut j, mut out) = (0, 0, Vec::new());
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                out.push(a[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out
}

/// The conditions whose truth a Success of this subtree stands for.
fn succeeds_if(bt: &Bt, n: NodeId) -> Vec<CondId> {
    match bt.node(n) {
        Node::Condition(c) => vec![c],
        Node::Fallback => bt
            .children(n)
            .first()
            .map_or(Vec::new(), |&f| succeeds_if(bt, f)),
        Node::Sequence => bt
            .children(n)
            .into_iter()
            .flat_map(|k| succeeds_if(bt, k))
            .collect(),
        Node::Action(_) => Vec::new(),
    }
}
