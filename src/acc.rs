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
    let required = required_success(bt);
    bt.preorder()
        .into_iter()
        .filter_map(|n| match bt.node(n) {
            Node::Action(a) => {
                let pre = &p.action(a).pre;
                let acc = required[n.index()]
                    .iter()
                    .flatten()
                    .copied()
                    .filter(|c| !pre.iter().any(|(q, _)| q == c))
                    .collect();
                Some(Occurrence { node: n, action: a, acc })
            }
            _ => None,
        })
        .collect()
}

/// The ACCs of an action over all its occurrences (their union, in order of first appearance):
/// one policy serves every occurrence, so it must respect each one's constraints.
pub fn acc_of(bt: &Bt, p: &Program, action: ActionId) -> Vec<CondId> {
    let mut out = Vec::new();
    for o in occurrences(bt, p).into_iter().filter(|o| o.action == action) {
        for c in o.acc {
            if !out.contains(&c) {
                out.push(c);
            }
        }
    }
    out
}

/// For each node, the conditions that must hold for the tick to reach it (`None`: unreachable).
fn required_success(bt: &Bt) -> Vec<Option<Vec<CondId>>> {
    let order = petgraph::algo::toposort(&bt.graph, None).expect("backchain builds a DAG");
    let mut req: Vec<Option<Vec<CondId>>> = vec![None; bt.graph.node_count()];
    req[bt.root.index()] = Some(Vec::new());
    for n in order {
        let Some(here) = req[n.index()].clone() else { continue };
        let kids = bt.children(n);
        let mut running = here;
        for k in kids {
            merge(&mut req[k.index()], &running);
            if bt.node(n) == Node::Sequence {
                for c in succeeds_if(bt, k) {
                    if !running.contains(&c) {
                        running.push(c);
                    }
                }
            }
        }
    }
    req
}

/// Intersects `into` with `with`, keeping `into`'s order.
fn merge(into: &mut Option<Vec<CondId>>, with: &[CondId]) {
    match into {
        None => *into = Some(with.to_vec()),
        Some(v) => v.retain(|c| with.contains(c)),
    }
}

/// The conditions whose truth a Success of this subtree stands for.
fn succeeds_if(bt: &Bt, n: NodeId) -> Vec<CondId> {
    match bt.node(n) {
        Node::Condition(c) => vec![c],
        Node::Fallback => bt.children(n).first().map_or(Vec::new(), |&f| succeeds_if(bt, f)),
        Node::Sequence => bt.children(n).into_iter().flat_map(|k| succeeds_if(bt, k)).collect(),
        Node::Action(_) => Vec::new(),
    }
}
