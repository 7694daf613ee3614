//! Backward chaining (the paper's Algorithm 1): goals in a Sequence, and every condition under a
//! Sequence that some actions achieve replaced by `Fallback(C, Seq(Pre(A1), A1), …)`, recursively.
//!
//! The result is held in petgraph with explicit child order (edge weights). A condition's expansion
//! is built once and shared by every parent that needs it, so shared preconditions cost one subtree,
//! not one per use: the graph is a DAG whose unfolding is the paper's tree. Expansions that met a
//! chaining cycle depend on the path above them and are not shared.

use crate::diag::Diag;
use crate::ir::{ActionId, CondId, Program};
use crate::source::Span;
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use std::collections::HashSet;

pub type NodeId = NodeIndex<u32>;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    Sequence,
    Fallback,
    Condition(CondId),
    Action(ActionId),
}

#[derive(Debug)]
pub struct Bt {
    /// Edge weight: the child's position among its parent's children.
    pub graph: DiGraph<Node, u32>,
    pub root: NodeId,
}

impl Bt {
    pub fn node(&self, n: NodeId) -> Node {
        self.graph[n]
    }

    /// Children in tick order.
    pub fn children(&self, n: NodeId) -> Vec<NodeId> {
        let mut es: Vec<(u32, NodeId)> = self
            .graph
            .edges_directed(n, Direction::Outgoing)
            .map(|e| (*e.weight(), e.target()))
            .collect();
        es.sort_unstable();
        es.into_iter().map(|(_, t)| t).collect()
    }

    /// Nodes in depth-first, left-to-right order, each once (a shared subtree at its first use).
    pub fn preorder(&self) -> Vec<NodeId> {
        let mut seen = vec![false; self.graph.node_count()];
        let mut out = Vec::with_capacity(self.graph.node_count());
        let mut stack = vec![self.root];
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut seen[n.index()], true) {
                continue;
            }
            out.push(n);
            stack.extend(self.children(n).into_iter().rev());
        }
        out
    }
}

/// Builds the backward-chained tree of `p`'s goals. Warns about goals no action achieves and cycles.
pub fn backchain(p: &Program, diags: &mut Vec<Diag>) -> Bt {
    let mut achievers = vec![Vec::new(); p.conditions.len()];
    for (i, a) in p.actions.iter().enumerate() {
        for c in &a.post {
            achievers[c.0 as usize].push(ActionId(i as u32));
        }
    }
    let mut ch = Chainer {
        p,
        graph: DiGraph::new(),
        achievers,
        leaf: vec![None; p.conditions.len()],
        memo: vec![None; p.conditions.len()],
        path: Vec::new(),
        cycles: HashSet::new(),
        diags,
    };
    let root = ch.graph.add_node(Node::Sequence);
    for (i, &(g, span)) in p.goals.iter().enumerate() {
        if ch.achievers[g.0 as usize].is_empty() {
            let c = p.cond(g);
            ch.diags.push(
                Diag::warning(
                    "W0070",
                    span,
                    format!("no action achieves goal `{}`", c.name),
                )
                .label("this goal stays a bare check")
                .secondary(c.span, "condition defined here")
                .hint(format!(
                    "add an action with `post: {}`, or the tree fails whenever the goal is false",
                    c.name
                )),
            );
        }
        let (n, _) = ch.expand(g, span);
        ch.graph.add_edge(root, n, i as u32);
    }
    Bt {
        graph: ch.graph,
        root,
    }
}

struct Chainer<'a> {
    p: &'a Program,
    graph: DiGraph<Node, u32>,
    achievers: Vec<Vec<ActionId>>,
    /// The one check node per condition, shared.
    leaf: Vec<Option<NodeId>>,
    /// The shared expansion of a condition, once built without meeting a cycle.
    memo: Vec<Option<NodeId>>,
    /// Conditions being expanded, outermost first, with the action whose precondition led on.
    path: Vec<(CondId, Option<ActionId>)>,
    cycles: HashSet<Vec<CondId>>,
    diags: &'a mut Vec<Diag>,
}

impl Chainer<'_> {
    fn leaf(&mut self, c: CondId) -> NodeId {
        if let Some(n) = self.leaf[c.0 as usize] {
            return n;
        }
        let n = self.graph.add_node(Node::Condition(c));
        self.leaf[c.0 as usize] = Some(n);
        n
    }

    /// The subtree for condition `c` under a Sequence; `true` when a cycle was cut inside it.
    fn expand(&mut self, c: CondId, used_at: Span) -> (NodeId, bool) {
        if self.achievers[c.0 as usize].is_empty() {
            return (self.leaf(c), false);
        }
        if let Some(pos) = self.path.iter().position(|(x, _)| *x == c) {
            self.report_cycle(pos, c, used_at);
            return (self.leaf(c), true);
        }
        if let Some(n) = self.memo[c.0 as usize] {
            return (n, false);
        }
        let fb = self.graph.add_node(Node::Fallback);
        let check = self.leaf(c);
        self.graph.add_edge(fb, check, 0);
        let mut cut = false;
        let achievers = self.achievers[c.0 as usize].clone();
        for (k, a) in achievers.into_iter().enumerate() {
            let action = self.p.action(a);
            let act = self.graph.add_node(Node::Action(a));
            let option = if action.pre.is_empty() {
                act
            } else {
                let seq = self.graph.add_node(Node::Sequence);
                self.path.push((c, Some(a)));
                for (i, &(pre, span)) in action.pre.iter().enumerate() {
                    let (n, cut_here) = self.expand(pre, span);
                    cut |= cut_here;
                    self.graph.add_edge(seq, n, i as u32);
                }
                self.path.pop();
                self.graph.add_edge(seq, act, action.pre.len() as u32);
                seq
            };
            self.graph.add_edge(fb, option, k as u32 + 1);
        }
        if !cut {
            self.memo[c.0 as usize] = Some(fb);
        }
        (fb, cut)
    }

    fn report_cycle(&mut self, from: usize, c: CondId, used_at: Span) {
        let mut key: Vec<CondId> = self.path[from..].iter().map(|(x, _)| *x).collect();
        let min = key
            .iter()
            .enumerate()
            .min_by_key(|(_, x)| **x)
            .map_or(0, |(i, _)| i);
        key.rotate_left(min);
        if !self.cycles.insert(key) {
            return;
        }
        let p = self.p;
        let mut text = String::new();
        for (x, via) in &self.path[from..] {
            text.push_str(&p.cond(*x).name);
            if let Some(a) = via {
                text.push_str(&format!(" -> [{}] -> ", p.action(*a).name));
            }
        }
        text.push_str(&p.cond(c).name);
        let cond = p.cond(c);
        self.diags.push(
            Diag::warning("W0071", used_at, format!("chaining cycle: {text}"))
                .label(format!("`{}` is already being expanded above; it stays a check here", cond.name))
                .secondary(cond.span, "condition defined here")
                .hint("the tree is finite, but an action on this cycle can only run once its own goal is met another way"),
        );
    }
}
