//! Backward chaining (the paper's Algorithm 1): goals in a Sequence, and every condition under a
//! Sequence that some actions achieve replaced by `Fallback(C, Seq(Pre(A1), A1), …)`, recursively.
//!
//! The result is held in petgraph with explicit child order (edge weights). A condition's expansion
//! is built once and shared by every parent that needs it, so shared preconditions cost one subtree,
//! not one per use: the graph is a DAG whose unfolding is the paper's tree. An expansion that meets
//! a chaining cycle depends on the path above it, but only on which conditions of its own strongly
//! connected component are on it: it is built once per such set, which keeps cyclic tables
//! polynomial where rebuilding per use was exponential. Expansion runs on an explicit stack, so a
//! long chain costs no call depth.

use crate::diag::{Diag, Diags};
use crate::ir::{ActionId, CondId, Program, Written};
pub use crate::ir::{Decorator, Node};
use crate::source::Span;
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::EdgeRef;
use petgraph::Direction;
use std::collections::{HashMap, HashSet};

pub type NodeId = NodeIndex<u32>;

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
        children_in(&self.graph, n)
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

fn children_in(graph: &DiGraph<Node, u32>, n: NodeId) -> Vec<NodeId> {
    let mut es: Vec<(u32, NodeId)> = graph
        .edges_directed(n, Direction::Outgoing)
        .map(|e| (*e.weight(), e.target()))
        .collect();
    es.sort_unstable();
    es.into_iter().map(|(_, t)| t).collect()
}

/// The most nodes backward chaining builds: past this, a table is refused with E0086 rather than
/// run out of memory (a node is a few dozen bytes; the shipped trees have about 40).
pub const MAX_NODES: usize = 500_000;

/// The most work chaining does, counted in expansions started (built or found built): densely
/// cyclic tables unfold into many, and are refused (E0086) past this.
pub const MAX_WORK: usize = 100_000_000;

/// At most this many chaining cycles are reported one by one (W0071); further cuts are counted.
pub const MAX_CYCLE_REPORTS: usize = 100;

/// The most nodes visited, over a whole table, while looking for the cycles a reused expansion cuts
/// under a new path (see `Chainer::walk_reused`); past it, cuts are counted and no longer listed.
pub const MAX_CYCLE_WALK: usize = 1_000_000;

/// Builds the backward-chained tree of `p`'s goals. Warns about goals no action achieves and cycles;
/// a tree past [`MAX_NODES`] is an error (E0086), and the tree returned is then incomplete.
pub fn backchain(p: &Program, diags: &mut Diags) -> Bt {
    let mut achievers = vec![Vec::new(); p.conditions.len()];
    for (i, a) in p.actions.iter().enumerate() {
        for c in &a.post {
            achievers[c.0 as usize].push(ActionId(i as u32));
        }
    }
    let scc = components(p, &achievers);
    let mut scc_size = vec![0usize; scc.iter().map(|&c| c as usize + 1).max().unwrap_or(0)];
    for &c in &scc {
        scc_size[c as usize] += 1;
    }
    let components = scc_size.len();
    let mut ch = Chainer {
        p,
        graph: DiGraph::new(),
        achievers,
        scc,
        scc_size,
        leaf: vec![None; p.conditions.len()],
        memo: HashMap::new(),
        salt: {
            let mut rng = crate::rng::Rng::new(0x5EED_C4A1);
            (0..p.conditions.len())
                .map(|_| (rng.next_u64(), rng.next_u64()))
                .collect()
        },
        on_path_sums: Vec::new(),
        on_path: vec![0; p.conditions.len()],
        path: Vec::new(),
        frames: Vec::new(),
        cycles: HashSet::new(),
        cuts_in: HashMap::new(),
        cuts: 0,
        unlisted: false,
        walk_left: MAX_CYCLE_WALK,
        work: 0,
        too_big: false,
        diags,
    };
    ch.on_path_sums = vec![(0, 0, 0); components];
    if let Some(main) = p.main {
        let root = ch.written(&p.trees[main].body);
        return ch.finish_tree(root);
    }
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
        let n = ch.expand(g, span);
        ch.graph.add_edge(root, n, i as u32);
        if ch.too_big {
            ch.diags.push(
                Diag::error(
                    "E0086",
                    span,
                    format!("backward chaining builds more than {MAX_NODES} nodes or {MAX_WORK} steps"),
                )
                .label("chaining this goal went past the limit")
                .hint("the table's chaining cycles or shared preconditions unfold into too large a tree; split the table or break its cycles"),
            );
            break;
        }
    }
    ch.finish_tree(root)
}

/// A node of a hand-written tree still to build: it, its parent and its position there, and the
/// called tree it is the body of (when that tree is built once and shared).
type Pending<'w> = (&'w Written, Option<(NodeId, u32)>, Option<usize>);

impl<'a> Chainer<'a> {
    /// A hand-written tree: its nodes as written, each `achieve(C)` C's expansion, shared as
    /// goals' are, and a called tree in place of each call: built once and shared when nothing in
    /// it remembers, else built again for each use, as each use keeps its own memory. Iterative:
    /// calls may nest far deeper than one body.
    fn written(&mut self, body: &Written) -> NodeId {
        let p = self.p;
        let remembers = trees_that_remember(p);
        let mut built: Vec<Option<NodeId>> = vec![None; p.trees.len()];
        // (node, its parent and position there, the called tree it is the body of)
        let mut todo: Vec<Pending> = vec![(body, None, None)];
        let mut root = None;
        // A tree built once per call (it remembers) is one text: its warnings are said once.
        let mut warned: HashSet<Span> = HashSet::new();
        while let Some((w, parent, body_of)) = todo.pop() {
            let n = match w {
                Written::Call(t, _) => match built[*t] {
                    Some(n) => n,
                    None => {
                        let share = (!remembers[*t]).then_some(*t);
                        todo.push((&p.trees[*t].body, parent, share));
                        continue;
                    }
                },
                Written::Achieve(c, span) => {
                    if self.achievers[c.0 as usize].is_empty() && warned.insert(*span) {
                        let cond = p.cond(*c);
                        self.diags.push(
                            Diag::warning(
                                "W0070",
                                *span,
                                format!("no action achieves `{}`", cond.name),
                            )
                            .label("this `achieve` stays a bare check")
                            .secondary(cond.span, "condition defined here")
                            .hint(format!(
                                "add an action with `post: {}`, or write the condition itself",
                                cond.name
                            )),
                        );
                    }
                    self.expand(*c, *span)
                }
                Written::Node(node, kids, _) => {
                    let n = self.add(*node);
                    for (i, k) in kids.iter().enumerate().rev() {
                        todo.push((k, Some((n, i as u32)), None));
                    }
                    n
                }
            };
            if let Some(t) = body_of {
                built[t] = Some(n);
            }
            match parent {
                Some((at, i)) => {
                    self.graph.add_edge(at, n, i);
                }
                None => root = Some(n),
            }
            if self.too_big {
                self.diags.push(
                    Diag::error(
                        "E0086",
                        w.span(),
                        format!("the tree has more than {MAX_NODES} nodes or chaining took {MAX_WORK} steps"),
                    )
                    .label("building this node went past the limit")
                    .hint("trees called from many places are built once per call: call fewer, or chain less"),
                );
                break;
            }
        }
        root.unwrap_or_else(|| self.add(Node::Sequence))
    }

    /// The tree rooted at `root`, with the warning for cycles cut past those listed.
    fn finish_tree(mut self, root: NodeId) -> Bt {
        let p = self.p;
        let ch = &mut self;
        if ch.unlisted {
            let span = p
                .goals
                .first()
                .map(|g| g.1)
                .or_else(|| p.main.map(|m| p.trees[m].span))
                .unwrap_or(Span::new(p.conditions[0].span.file, 0, 0));
            ch.diags.push(
            Diag::warning(
                "W0071",
                span,
                format!(
                    "chaining cut cycles {} times in all; only the {} above are listed",
                    ch.cuts,
                    ch.cycles.len()
                ),
            )
            .label("chaining these goals cut more cycles")
            .hint(format!(
                "the table is densely cyclic; at most {MAX_CYCLE_REPORTS} cycles are listed, and the cycles above show its shape"
            )),
        );
        }
        Bt {
            graph: self.graph,
            root,
        }
    }
}

/// Per tree of `p`, whether a node in it, or in a tree it calls, remembers (`Node::remembers`):
/// callees first, by an explicit depth-first walk (calls do not loop; the checker refuses that).
fn trees_that_remember(p: &Program) -> Vec<bool> {
    fn walk(w: &Written, known: &[bool], calls: &mut Vec<usize>) -> bool {
        match w {
            Written::Node(node, kids, _) => {
                let mut any = node.remembers();
                for k in kids {
                    any |= walk(k, known, calls);
                }
                any
            }
            Written::Call(t, _) => {
                calls.push(*t);
                known[*t]
            }
            Written::Achieve(..) => false,
        }
    }
    let n = p.trees.len();
    let mut known = vec![false; n];
    // 0 not seen, 1 its callees pending, 2 done
    let mut state = vec![0u8; n];
    for start in 0..n {
        let mut stack = vec![start];
        while let Some(&t) = stack.last() {
            match state[t] {
                0 => {
                    state[t] = 1;
                    let mut calls = Vec::new();
                    walk(&p.trees[t].body, &known, &mut calls);
                    stack.extend(calls.into_iter().filter(|&c| state[c] == 0));
                }
                1 => {
                    known[t] = walk(&p.trees[t].body, &known, &mut Vec::new());
                    state[t] = 2;
                    stack.pop();
                }
                _ => {
                    stack.pop();
                }
            }
        }
    }
    known
}

/// The strongly connected components of the conditions' graph (an edge from a condition to each
/// precondition of each action achieving it), as a component id per condition: iterative Tarjan.
fn components(p: &Program, achievers: &[Vec<ActionId>]) -> Vec<u32> {
    let n = p.conditions.len();
    let succ = |c: usize| -> Vec<usize> {
        achievers[c]
            .iter()
            .flat_map(|&a| p.action(a).pre.iter().map(|(q, _)| q.0 as usize))
            .collect()
    };
    const NONE: usize = usize::MAX;
    let (mut index, mut low) = (vec![NONE; n], vec![0; n]);
    let mut on_stack = vec![false; n];
    let mut comp = vec![u32::MAX; n];
    let (mut next_index, mut next_comp) = (0, 0u32);
    let mut stack = Vec::new();
    for start in 0..n {
        if index[start] != NONE {
            continue;
        }
        // (node, its successors, the next successor to visit)
        let mut work: Vec<(usize, Vec<usize>, usize)> = vec![(start, succ(start), 0)];
        index[start] = next_index;
        low[start] = next_index;
        next_index += 1;
        stack.push(start);
        on_stack[start] = true;
        while let Some((v, ws, i)) = work.last_mut() {
            let v = *v;
            if *i < ws.len() {
                let w = ws[*i];
                *i += 1;
                if index[w] == NONE {
                    index[w] = next_index;
                    low[w] = next_index;
                    next_index += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    work.push((w, succ(w), 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            work.pop();
            if let Some((u, _, _)) = work.last() {
                low[*u] = low[*u].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    comp[w] = next_comp;
                    if w == v {
                        break;
                    }
                }
                next_comp += 1;
            }
        }
    }
    comp
}

/// A condition and the set of its component's conditions on the path above it (see `memo`).
type MemoKey = (CondId, u32, u64, u64);

/// A condition's expansion in progress: its Fallback, and where among its achievers and their
/// preconditions it is.
struct Frame {
    c: CondId,
    key: MemoKey,
    fb: NodeId,
    /// The achiever being added, and with preconditions its Sequence, action and next precondition.
    k: usize,
    seq: Option<(NodeId, NodeId, usize)>,
    /// Cuts in the tree this expansion unfolds into, so far.
    cuts: u64,
}

struct Chainer<'a> {
    p: &'a Program,
    graph: DiGraph<Node, u32>,
    achievers: Vec<Vec<ActionId>>,
    /// Each condition's strongly connected component, and each component's size.
    scc: Vec<u32>,
    scc_size: Vec<usize>,
    /// The one check node per condition, shared.
    leaf: Vec<Option<NodeId>>,
    /// Built expansions, by condition and the set of conditions of its component on the path
    /// above: an expansion cuts a cycle only at a condition above it that it can reach, and such
    /// a condition reaches it too (it is above), so it is in its component. The set is exactly
    /// what the expansion depends on, and an expansion is built once per set. The set is keyed by
    /// its size and two 64-bit sums of its members' salts, kept up to date as the path grows and
    /// shrinks, so that a key costs the same however long the path (a collision of both sums
    /// and the size has a chance of about 2^-128 per pair of sets).
    memo: HashMap<MemoKey, NodeId>,
    /// Per condition, two random words (from a fixed seed, so the tree is the same every run).
    salt: Vec<(u64, u64)>,
    /// Per component: how many of its conditions are on the path, and their salts' sums.
    on_path_sums: Vec<(u32, u64, u64)>,
    /// Per condition: its place on the path plus one, or 0 when it is not on it.
    on_path: Vec<u32>,
    /// Conditions being expanded, outermost first, with the action whose precondition led on.
    path: Vec<(CondId, Option<ActionId>)>,
    /// The expansions in progress, innermost last (explicit, so depth costs no stack).
    frames: Vec<Frame>,
    /// The cycles reported, each as its conditions from the least one.
    cycles: HashSet<Vec<CondId>>,
    /// Per finished expansion with cuts in its unfolding, how many (a reuse unfolds them again).
    cuts_in: HashMap<NodeId, u64>,
    /// Cuts in the whole unfolded tree.
    cuts: u64,
    /// Some cut's cycle was not looked at: past `MAX_CYCLE_REPORTS` or `MAX_CYCLE_WALK`.
    unlisted: bool,
    walk_left: usize,
    /// Path conditions looked at so far (see `MAX_WORK`).
    work: usize,
    /// Past `MAX_NODES`: chaining stops.
    too_big: bool,
    diags: &'a mut Diags,
}

/// What starting an expansion gave: a node at once, or a frame pushed to build it.
enum Started {
    Done(NodeId),
    Pushed,
}

impl Chainer<'_> {
    fn leaf(&mut self, c: CondId) -> NodeId {
        if let Some(n) = self.leaf[c.0 as usize] {
            return n;
        }
        let n = self.add(Node::Condition(c));
        self.leaf[c.0 as usize] = Some(n);
        n
    }

    fn add(&mut self, n: Node) -> NodeId {
        if self.graph.node_count() >= MAX_NODES {
            self.too_big = true;
        }
        self.graph.add_node(n)
    }

    /// The subtree for condition `c` under a Sequence.
    fn expand(&mut self, c: CondId, used_at: Span) -> NodeId {
        let mut result = match self.start(c, used_at) {
            Started::Done(n) => return n,
            Started::Pushed => None,
        };
        while result.is_none() {
            if let Some(done) = self.advance() {
                result = self.finish(done);
            }
        }
        result.expect("the loop ends with the root expansion built")
    }

    /// Starts expanding `c`: a check, a cut cycle or a built expansion at once, else a new frame.
    fn start(&mut self, c: CondId, used_at: Span) -> Started {
        if self.achievers[c.0 as usize].is_empty() || self.too_big {
            return Started::Done(self.leaf(c));
        }
        if let Some(pos) = self.on_path[c.0 as usize].checked_sub(1) {
            self.count_cuts(1);
            self.report_cycle(pos as usize, c, used_at);
            return Started::Done(self.leaf(c));
        }
        self.work += 1;
        if self.work > MAX_WORK {
            self.too_big = true;
            return Started::Done(self.leaf(c));
        }
        let comp = self.scc[c.0 as usize] as usize;
        // Alone in its component, nothing above can be cut inside: the expansion is the same everywhere.
        let key = if self.scc_size[comp] > 1 {
            let (n, h1, h2) = self.on_path_sums[comp];
            (c, n, h1, h2)
        } else {
            (c, 0, 0, 0)
        };
        if let Some(&n) = self.memo.get(&key) {
            self.reuse(n);
            return Started::Done(n);
        }
        let fb = self.add(Node::Fallback);
        let check = self.leaf(c);
        self.graph.add_edge(fb, check, 0);
        self.frames.push(Frame {
            c,
            key,
            fb,
            k: 0,
            seq: None,
            cuts: 0,
        });
        Started::Pushed
    }

    /// One step of the innermost expansion; its finished frame when it is complete.
    fn advance(&mut self) -> Option<Frame> {
        let p = self.p;
        let top = self.frames.len() - 1;
        let (c, k) = (self.frames[top].c, self.frames[top].k);
        match self.frames[top].seq {
            Some((seq, act, i)) => {
                let a = self.achievers[c.0 as usize][k];
                let pre = &p.action(a).pre;
                if i < pre.len() && !self.too_big {
                    let (q, span) = pre[i];
                    if let Started::Done(n) = self.start(q, span) {
                        self.graph.add_edge(seq, n, i as u32);
                        self.frames[top].seq = Some((seq, act, i + 1));
                    }
                    return None;
                }
                self.pop_path();
                self.graph.add_edge(seq, act, pre.len() as u32);
                let fb = self.frames[top].fb;
                self.graph.add_edge(fb, seq, k as u32 + 1);
                self.frames[top].seq = None;
                self.frames[top].k += 1;
                None
            }
            None if k < self.achievers[c.0 as usize].len() && !self.too_big => {
                let a = self.achievers[c.0 as usize][k];
                let act = self.add(Node::Action(a));
                if p.action(a).pre.is_empty() {
                    let fb = self.frames[top].fb;
                    self.graph.add_edge(fb, act, k as u32 + 1);
                    self.frames[top].k += 1;
                } else {
                    let seq = self.add(Node::Sequence);
                    self.push_path(c, a);
                    self.frames[top].seq = Some((seq, act, 0));
                }
                None
            }
            None => self.frames.pop(),
        }
    }

    /// Records a finished expansion and hands it to the one waiting for it; the outermost's node.
    fn finish(&mut self, done: Frame) -> Option<NodeId> {
        if !self.too_big {
            self.memo.insert(done.key, done.fb);
        }
        if done.cuts > 0 {
            self.cuts_in.insert(done.fb, done.cuts);
        }
        let Some(parent) = self.frames.last_mut() else {
            return Some(done.fb);
        };
        parent.cuts = parent.cuts.saturating_add(done.cuts);
        let (seq, act, i) = parent.seq.expect("a parent waits on a precondition");
        self.graph.add_edge(seq, done.fb, i as u32);
        parent.seq = Some((seq, act, i + 1));
        None
    }

    fn push_path(&mut self, c: CondId, via: ActionId) {
        self.path.push((c, Some(via)));
        self.on_path[c.0 as usize] = self.path.len() as u32;
        let (s1, s2) = self.salt[c.0 as usize];
        let sums = &mut self.on_path_sums[self.scc[c.0 as usize] as usize];
        *sums = (sums.0 + 1, sums.1.wrapping_add(s1), sums.2.wrapping_add(s2));
    }

    fn pop_path(&mut self) {
        let (c, _) = self.path.pop().expect("a pop follows its push");
        self.on_path[c.0 as usize] = 0;
        let (s1, s2) = self.salt[c.0 as usize];
        let sums = &mut self.on_path_sums[self.scc[c.0 as usize] as usize];
        *sums = (sums.0 - 1, sums.1.wrapping_sub(s1), sums.2.wrapping_sub(s2));
    }

    /// Counts `n` cuts in the innermost expansion and the whole tree.
    fn count_cuts(&mut self, n: u64) {
        self.cuts = self.cuts.saturating_add(n);
        if let Some(top) = self.frames.last_mut() {
            top.cuts = top.cuts.saturating_add(n);
        }
    }

    /// A built expansion used again: its cuts are the same conditions (the memo's key), but each
    /// one's cycle runs through the new path above, so it is a cycle of its own to report.
    fn reuse(&mut self, n: NodeId) {
        let Some(&cuts) = self.cuts_in.get(&n) else {
            return;
        };
        self.count_cuts(cuts);
        // Above no path, a reused expansion's cycles all lie inside it, and are reported already.
        if !self.path.is_empty() {
            self.walk_reused(n);
        }
    }

    /// Reports the cycles cut inside the built expansion `root` as seen from the current path: its
    /// unfolding walked on an explicit stack, into the expansions that hold cuts only, on the path
    /// as chaining would have it.
    fn walk_reused(&mut self, root: NodeId) {
        enum Step {
            Expansion(NodeId),
            Pre(NodeId, Span),
            Push(CondId, ActionId),
            Pop,
        }
        let base = self.path.len();
        let mut todo = vec![Step::Expansion(root)];
        while let Some(step) = todo.pop() {
            if self.cycles.len() >= MAX_CYCLE_REPORTS || self.walk_left == 0 {
                self.unlisted = true;
                break;
            }
            self.walk_left -= 1;
            match step {
                Step::Expansion(fb) => {
                    if !self.cuts_in.contains_key(&fb) {
                        continue;
                    }
                    let kids = children_in(&self.graph, fb);
                    let Node::Condition(c) = self.graph[kids[0]] else {
                        unreachable!("an expansion's first child is its condition's check")
                    };
                    for &branch in kids[1..].iter().rev() {
                        if self.graph[branch] != Node::Sequence {
                            continue;
                        }
                        let seq = children_in(&self.graph, branch);
                        let Some(&last) = seq.last() else { continue };
                        let Node::Action(a) = self.graph[last] else {
                            unreachable!("an achiever's Sequence ends in its action")
                        };
                        todo.push(Step::Pop);
                        for (i, &pre) in seq[..seq.len() - 1].iter().enumerate().rev() {
                            todo.push(Step::Pre(pre, self.p.action(a).pre[i].1));
                        }
                        todo.push(Step::Push(c, a));
                    }
                }
                Step::Pre(n, used_at) => match self.graph[n] {
                    Node::Fallback => todo.push(Step::Expansion(n)),
                    // A condition with achievers stays a check under a Sequence only where cut.
                    Node::Condition(q) if !self.achievers[q.0 as usize].is_empty() => {
                        if let Some(pos) = self.on_path[q.0 as usize].checked_sub(1) {
                            self.report_cycle(pos as usize, q, used_at);
                        }
                    }
                    _ => {}
                },
                Step::Push(c, a) => self.push_path(c, a),
                Step::Pop => self.pop_path(),
            }
        }
        while self.path.len() > base {
            self.pop_path();
        }
    }

    fn report_cycle(&mut self, from: usize, c: CondId, used_at: Span) {
        if self.cycles.len() >= MAX_CYCLE_REPORTS {
            self.unlisted = true;
            return;
        }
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
        let cycle = &self.path[from..];
        // A long cycle shows its first and last steps.
        const SHOWN: usize = 8;
        for (i, (x, via)) in cycle.iter().enumerate() {
            if cycle.len() > 2 * SHOWN && i == SHOWN {
                text.push_str(&format!("... ({} more) -> ", cycle.len() - 2 * SHOWN));
            }
            if cycle.len() > 2 * SHOWN && (SHOWN..cycle.len() - SHOWN).contains(&i) {
                continue;
            }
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
