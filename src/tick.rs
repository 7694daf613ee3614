//! The tree interpreter: ticks a tree from the root every step. On chained trees this is exactly
//! Definitions 1-4: a Sequence returns its first non-Success child's status and runs that child's
//! controller; a Fallback its first non-Failure child's. Conditions are Success or Failure; an
//! action leaf reports Success when its postconditions hold (the caller says so), Running while its
//! controller acts, Failure when it cannot act. The nodes of hand-written trees (memory
//! composites, Parallel, decorators) tick as BehaviorTree.CPP v4 ticks them; `docs/semantics.md`
//! writes each down, and the conformance test checks them against BT.CPP itself.
//!
//! What a node remembers is kept per node and is good only while the node is running: it holds
//! if the node returned Running on the tick before and nothing halted it since. Halting is
//! therefore lazy, a node not ticked is halted by not being ticked, except where BT.CPP halts a
//! node that has just returned Running (a Parallel that completes) or re-ticks a subtree it has
//! just reset (Retry, Repeat): those two say so explicitly.

use crate::chain::{Bt, Decorator, Node};
use crate::ir::{ActionId, CondId, Expr, Program};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Success,
    Failure,
    Running,
}

/// What a node of a [`FlatTree`] is: the graph's [`Node`].
pub type NodeKind = Node;

/// A chained tree flattened for ticking: nodes in depth-first order, children as index ranges.
/// Shared subtrees stay shared.
#[derive(Clone, Debug)]
pub struct FlatTree {
    nodes: Vec<NodeKind>,
    /// `children[first[n]..first[n + 1]]` are node n's children.
    first: Vec<u32>,
    children: Vec<u32>,
    /// Per node, what a Success of each of its children stands for, the children's lists one after
    /// the other from `row_first[n]`; `left[s]`, for child slot `s` (an index into `children`), is
    /// how much of the row its left siblings take: the ACC contribution of the Sequence at that point.
    row_first: Vec<u32>,
    left: Vec<u32>,
    rows: Vec<CondId>,
    /// Some node [`Node::remembers`]: ticks then keep per-node memory.
    remembers: bool,
    /// Every node is a reactive Sequence or Fallback, a condition or an action.
    reactive: bool,
}

impl FlatTree {
    pub fn new(bt: &Bt, p: &Program) -> FlatTree {
        let order = bt.preorder();
        let mut index = vec![u32::MAX; bt.graph.node_count()];
        for (i, n) in order.iter().enumerate() {
            index[n.index()] = i as u32;
        }
        let succ = crate::acc::succeeds_if(bt, p);
        let mut t = FlatTree {
            nodes: Vec::with_capacity(order.len()),
            first: Vec::with_capacity(order.len() + 1),
            children: Vec::new(),
            row_first: Vec::with_capacity(order.len()),
            left: Vec::new(),
            rows: Vec::new(),
            remembers: false,
            reactive: false,
        };
        for &n in &order {
            t.nodes.push(bt.node(n));
            t.remembers |= bt.node(n).remembers();
            t.first.push(t.children.len() as u32);
            t.children
                .extend(bt.children(n).into_iter().map(|k| index[k.index()]));
            t.row_first.push(t.rows.len() as u32);
            let mut taken = 0;
            for k in bt.children(n) {
                t.left.push(taken);
                t.rows.extend_from_slice(&succ[k.index()]);
                taken += succ[k.index()].len() as u32;
            }
        }
        t.first.push(t.children.len() as u32);
        t.reactive = t.nodes.iter().all(|n| {
            matches!(
                n,
                Node::Sequence | Node::Fallback | Node::Condition(_) | Node::Action(_)
            )
        });
        t
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether every node is a reactive Sequence or Fallback, a condition or an action: what
    /// [`FlatTree::replay`] can replay from a tick's condition values and the action it ran.
    pub fn replayable(&self) -> bool {
        self.reactive
    }

    /// Per node, how many nodes its subtree has unfolded (each use of a shared subtree counted),
    /// saturating at `cap`.
    pub fn unfolded_sizes(&self, cap: u64) -> Vec<u64> {
        // A shared child may come before a later parent in depth-first order: children first, by
        // an explicit post-order walk, each frame with the next of its children to look at (a
        // node with many children is not searched from its first child again after each one).
        const TODO: u64 = u64::MAX;
        let mut size = vec![TODO; self.nodes.len()];
        let mut stack = vec![(0u32, self.first[0])];
        while let Some(&mut (n, ref mut next)) = stack.last_mut() {
            let hi = self.first[n as usize + 1];
            while *next < hi && size[self.children[*next as usize] as usize] != TODO {
                *next += 1;
            }
            if *next < hi {
                let k = self.children[*next as usize];
                stack.push((k, self.first[k as usize]));
                continue;
            }
            let lo = self.first[n as usize] as usize;
            let sum = self.children[lo..hi as usize]
                .iter()
                .map(|&k| size[k as usize])
                .fold(1u64, |a, b| a.saturating_add(b));
            size[n as usize] = sum.min(cap);
            stack.pop();
        }
        size
    }

    /// The status of every node of the unfolded tree (depth-first order, each use of a shared
    /// subtree apart) in a tick whose conditions had the values `cond` gives and in which the
    /// action `ran` ran (every other action reached failed), `None` for those the tick did not
    /// reach: the tick of [`Ticker::tick`] replayed node by node, for logs. `sizes` is
    /// [`FlatTree::unfolded_sizes`].
    pub fn unfolded_statuses(
        &self,
        sizes: &[u64],
        cond: impl Fn(CondId) -> bool,
        ran: Option<ActionId>,
    ) -> Vec<Option<Status>> {
        let mut out = vec![None; sizes[0] as usize];
        self.replay(sizes, cond, ran, |at, _, st| out[at] = Some(st));
        out
    }

    /// The tick [`FlatTree::unfolded_statuses`] replays, told node by node to `visit` (its
    /// unfolded index, its node here, its status), in the order the tick reached them for
    /// leaves, a composite when it returns: only the nodes reached, however large the tree.
    pub fn replay(
        &self,
        sizes: &[u64],
        cond: impl Fn(CondId) -> bool,
        ran: Option<ActionId>,
        mut visit: impl FnMut(usize, u32, Status),
    ) {
        // (node, its unfolded index, its next child's slot, that child's unfolded index)
        let mut stack: Vec<(u32, usize, u32, usize)> = vec![(0, 0, self.first[0], 1)];
        let mut ret: Option<Status> = None;
        let leaf = |n: u32| match self.nodes[n as usize] {
            NodeKind::Condition(c) => Some(if cond(c) {
                Status::Success
            } else {
                Status::Failure
            }),
            NodeKind::Action(a) => Some(if Some(a) == ran {
                Status::Running
            } else {
                Status::Failure
            }),
            _ => None,
        };
        if let Some(s) = leaf(0) {
            visit(0, 0, s);
            return;
        }
        while let Some(&mut (n, at, ref mut slot, ref mut child_at)) = stack.last_mut() {
            let go_on = if self.nodes[n as usize] == NodeKind::Sequence {
                Status::Success
            } else {
                Status::Failure
            };
            let done = match ret.take() {
                Some(r) if r != go_on => Some(r),
                _ if *slot == self.first[n as usize + 1] => Some(go_on),
                _ => None,
            };
            if let Some(r) = done {
                visit(at, n, r);
                ret = Some(r);
                stack.pop();
                continue;
            }
            let k = self.children[*slot as usize];
            let k_at = *child_at;
            *slot += 1;
            *child_at += sizes[k as usize] as usize;
            match leaf(k) {
                Some(st) => {
                    visit(k_at, k, st);
                    ret = Some(st);
                }
                None => stack.push((k, k_at, self.first[k as usize], k_at + 1)),
            }
        }
    }

    /// The node here of each node of the unfolded tree, in depth-first order (each use of a
    /// shared subtree apart), with the unfolded index of its parent (`None` for the root);
    /// `None` when the unfolded tree has more than `cap` nodes.
    pub fn unfolded(&self, cap: usize) -> Option<Vec<(u32, Option<usize>)>> {
        let mut out = Vec::new();
        let mut stack = vec![(0u32, None)];
        while let Some((n, parent)) = stack.pop() {
            if out.len() == cap {
                return None;
            }
            let at = out.len();
            out.push((n, parent));
            let (lo, hi) = (
                self.first[n as usize] as usize,
                self.first[n as usize + 1] as usize,
            );
            stack.extend(self.children[lo..hi].iter().rev().map(|&k| (k, Some(at))));
        }
        Some(out)
    }

    /// Node `n`'s children, in order.
    pub fn children_of(&self, n: u32) -> impl Iterator<Item = u32> + '_ {
        let (lo, hi) = (
            self.first[n as usize] as usize,
            self.first[n as usize + 1] as usize,
        );
        self.children[lo..hi].iter().copied()
    }

    /// The action at node `n`, if it is an action leaf.
    pub fn action_at(&self, n: u32) -> Option<ActionId> {
        match self.nodes[n as usize] {
            NodeKind::Action(a) => Some(a),
            _ => None,
        }
    }

    /// What node `n` is, for drawing: `sequence`, `fallback`, `condition` or `action`, with the
    /// condition's or action's id.
    pub fn kind_at(&self, n: u32) -> NodeKind {
        self.nodes[n as usize]
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Per-run scratch space, reused across ticks so that a tick allocates nothing, and the memory of
/// the nodes that keep some.
#[derive(Clone, Debug, Default)]
pub struct Ticker {
    stack: Vec<Frame>,
    /// The stack of [`Ticker::tick_reactive`]: each open node and how many children it ticked.
    reactive: Vec<(u32, u32)>,
    /// Condition values this tick: 0 unknown, 1 false, 2 true.
    cache: Vec<u8>,
    /// The running action's path conditions (Definition 5, before its own preconditions are taken
    /// out): what every child to its left under each Sequence above it stands for, root first.
    path_acc: Vec<CondId>,
    memory: Memory,
    /// Per child slot, the unfolded size of its left siblings, for the `sizes` they were counted
    /// from (told apart by their length and the root's size, which the caps a caller may pass
    /// change): a child's unfolded index in constant time, where counting its left siblings made
    /// a node with N children cost N^2 a tick.
    offsets: Vec<u64>,
    offsets_of: (usize, u64),
}

/// What the nodes of a tree that [`Node::remembers`] keep between ticks.
#[derive(Clone, Debug, Default)]
struct Memory {
    /// Ticks so far; a node's memory holds when `running_at[n] + 1 == now`.
    now: u64,
    /// Per node, the tick it last returned Running on (`NEVER` once it completed or was halted).
    running_at: Vec<u64>,
    /// Per node: the child a memory composite resumes at, Retry's failures, Repeat's successes,
    /// Timeout's ticks, Parallel's successes.
    count: Vec<u32>,
    /// Per node, Parallel's failures; Retry's and Repeat's 1 when they are running because their
    /// child is, 0 when they yielded between attempts.
    failures: Vec<u32>,
    /// Per child slot (an index into `FlatTree::children`), whether a Parallel's child completed
    /// in this activation: 0 not yet, 1 Success, 2 Failure.
    done: Vec<u8>,
    /// The nodes that returned Running this tick, in that order: a Parallel that completes halts
    /// those its own tick added.
    log: Vec<u32>,
    /// How many open frames are re-ticking a child they have just reset: everything under them is
    /// fresh whatever it returned last tick.
    reset_open: u32,
}

const NEVER: u64 = u64::MAX;

#[derive(Clone, Copy, Debug)]
struct Frame {
    node: u32,
    /// The position of the child being ticked.
    cursor: u32,
    /// Where this node's tick began in `Memory::log`.
    log_at: u32,
    /// Retry and Repeat: whether the child was running before this attempt (BT.CPP's
    /// `prev_status != IDLE`), and whether this is an attempt after a reset within the tick.
    child_was_running: bool,
    resetting: bool,
    /// Its index in the unfolded tree, when the caller asked for them (else 0).
    at: u64,
}

/// What a node does next: tick one of its children, or return.
enum Next {
    Child(u32),
    Done(Status),
}

impl Memory {
    fn running(&self, n: u32) -> bool {
        self.reset_open == 0 && self.running_at[n as usize].wrapping_add(1) == self.now
    }

    fn returned(&mut self, n: u32, st: Status) {
        if st == Status::Running {
            self.running_at[n as usize] = self.now;
            self.log.push(n);
        } else {
            self.running_at[n as usize] = NEVER;
        }
    }
}

impl Ticker {
    pub fn new() -> Ticker {
        Ticker::default()
    }

    /// Forgets what every node remembers: the next tick starts the tree afresh (a new episode).
    pub fn forget(&mut self) {
        // Two ticks on, nothing returned Running "on the tick before".
        self.memory.now = self.memory.now.wrapping_add(2);
    }

    /// One tick from the root. Conditions read `sensors`; `leaf` is asked for each action the tick
    /// reaches and returns its status (Running when it acts this tick). Returns the root's status.
    pub fn tick(
        &mut self,
        tree: &FlatTree,
        conditions: &[Expr],
        sensors: &[f64],
        leaf: impl FnMut(ActionId) -> Status,
    ) -> Status {
        let mut cache = std::mem::take(&mut self.cache);
        cache.clear();
        cache.resize(conditions.len(), 0);
        let root = self.tick_with(
            tree,
            |c| {
                let slot = &mut cache[c.0 as usize];
                if *slot == 0 {
                    *slot = 1 + conditions[c.0 as usize].holds(sensors) as u8;
                }
                *slot == 2
            },
            leaf,
            |_, _| {},
        );
        self.cache = cache;
        root
    }

    /// One tick from the root with every leaf's answer handed in: `cond` says whether a condition
    /// holds (it may be asked more than once a tick), `leaf` what an action returns, and `seen`
    /// hears each node (by index) as it returns, leaves and composites, in the order they do.
    pub fn tick_with(
        &mut self,
        tree: &FlatTree,
        cond: impl FnMut(CondId) -> bool,
        leaf: impl FnMut(ActionId) -> Status,
        mut seen: impl FnMut(u32, Status),
    ) -> Status {
        if tree.reactive {
            return self.tick_reactive(tree, cond, leaf, seen);
        }
        self.tick_general(tree, None, cond, leaf, |n, _, st| seen(n, st))
    }

    /// [`Ticker::tick_with`], each node heard with its index in the unfolded tree (depth-first,
    /// each use of a shared subtree apart; `sizes` is [`FlatTree::unfolded_sizes`]): a replay of a
    /// recorded tick, for trees whose memory [`FlatTree::replay`] cannot rebuild. Ticked along an
    /// episode's records in order, from a fresh ticker, it retraces the episode's ticks.
    pub fn tick_unfolded(
        &mut self,
        tree: &FlatTree,
        sizes: &[u64],
        cond: impl FnMut(CondId) -> bool,
        leaf: impl FnMut(ActionId) -> Status,
        seen: impl FnMut(u32, u64, Status),
    ) -> Status {
        self.tick_general(tree, Some(sizes), cond, leaf, seen)
    }

    /// The tick of every node kind; with `sizes`, each node's unfolded index computed for `seen`.
    fn tick_general(
        &mut self,
        tree: &FlatTree,
        sizes: Option<&[u64]>,
        mut cond: impl FnMut(CondId) -> bool,
        mut leaf: impl FnMut(ActionId) -> Status,
        mut seen: impl FnMut(u32, u64, Status),
    ) -> Status {
        let mem = &mut self.memory;
        if tree.remembers {
            mem.now = mem.now.wrapping_add(1);
            if mem.running_at.len() != tree.nodes.len() {
                mem.running_at = vec![NEVER; tree.nodes.len()];
                mem.count = vec![0; tree.nodes.len()];
                mem.failures = vec![0; tree.nodes.len()];
                mem.done = vec![0; tree.children.len()];
            }
            mem.log.clear();
            mem.reset_open = 0;
        }
        let stack = &mut self.stack;
        stack.clear();
        let frame = |node: u32, at: u64, mem: &Memory| Frame {
            node,
            cursor: 0,
            log_at: mem.log.len() as u32,
            child_was_running: false,
            resetting: false,
            at,
        };
        if let Some(sizes) = sizes {
            let key = (sizes.len(), sizes.first().copied().unwrap_or(0));
            if self.offsets.len() != tree.children.len() || self.offsets_of != key {
                self.offsets.clear();
                for n in 0..tree.nodes.len() {
                    let (lo, hi) = (tree.first[n] as usize, tree.first[n + 1] as usize);
                    let mut left = 0u64;
                    for &k in &tree.children[lo..hi] {
                        self.offsets.push(left);
                        left = left.saturating_add(sizes[k as usize]);
                    }
                }
                self.offsets_of = key;
            }
        }
        let offsets = &self.offsets;
        // The unfolded index of the child at `f.cursor`: past its parent and its left siblings.
        let child_at = |f: &Frame| -> u64 {
            if sizes.is_none() {
                return 0;
            }
            let slot = (tree.first[f.node as usize] + f.cursor) as usize;
            (f.at + 1).saturating_add(offsets[slot])
        };
        // A leaf answers at once, without a frame.
        let mut answer =
            |k: u32, stack: &[Frame], path_acc: &mut Vec<CondId>| match tree.nodes[k as usize] {
                Node::Condition(c) => Some(if cond(c) {
                    Status::Success
                } else {
                    Status::Failure
                }),
                Node::Action(a) => {
                    let status = leaf(a);
                    if status == Status::Running {
                        // Only for the one leaf a tick runs: its occurrence's path, from the stack.
                        path_acc.clear();
                        for f in stack {
                            if tree.nodes[f.node as usize] == Node::Sequence {
                                let slot = (tree.first[f.node as usize] + f.cursor) as usize;
                                let row = tree.row_first[f.node as usize] as usize;
                                let end = row + tree.left[slot] as usize;
                                path_acc.extend_from_slice(&tree.rows[row..end]);
                            }
                        }
                    }
                    Some(status)
                }
                _ => None,
            };
        if let Some(st) = answer(0, stack, &mut self.path_acc) {
            if tree.remembers {
                mem.returned(0, st);
            }
            seen(0, 0, st);
            return st;
        }
        stack.push(frame(0, 0, mem));
        let mut ret: Option<Status> = None;
        loop {
            let top = stack.len() - 1;
            let next = step(tree, mem, &mut stack[top], ret.take());
            match next {
                Next::Child(k) => match answer(k, stack, &mut self.path_acc) {
                    Some(st) => {
                        if tree.remembers {
                            mem.returned(k, st);
                        }
                        seen(k, child_at(&stack[top]), st);
                        ret = Some(st);
                    }
                    None => {
                        let f = frame(k, child_at(&stack[top]), mem);
                        stack.push(f);
                    }
                },
                Next::Done(st) => {
                    let f = stack.pop().expect("a frame is open");
                    if f.resetting {
                        mem.reset_open -= 1;
                    }
                    if tree.remembers {
                        mem.returned(f.node, st);
                    }
                    seen(f.node, f.at, st);
                    if stack.is_empty() {
                        return st;
                    }
                    ret = Some(st);
                }
            }
        }
    }

    /// [`Ticker::tick_with`] for a tree of reactive Sequences and Fallbacks alone (every chained
    /// tree): the same tick, on a stack of two numbers a frame, nothing remembered.
    fn tick_reactive(
        &mut self,
        tree: &FlatTree,
        mut cond: impl FnMut(CondId) -> bool,
        mut leaf: impl FnMut(ActionId) -> Status,
        mut seen: impl FnMut(u32, Status),
    ) -> Status {
        let stack = &mut self.reactive;
        stack.clear();
        stack.push((0, 0));
        let mut ret: Option<Status> = None;
        while let Some(&mut (n, ref mut next)) = stack.last_mut() {
            match tree.nodes[n as usize] {
                Node::Condition(c) => {
                    let st = if cond(c) {
                        Status::Success
                    } else {
                        Status::Failure
                    };
                    seen(n, st);
                    ret = Some(st);
                    stack.pop();
                }
                Node::Action(a) => {
                    let status = leaf(a);
                    if status == Status::Running {
                        // Only for the one leaf a tick runs: its occurrence's path, from the stack.
                        self.path_acc.clear();
                        let ancestors = &stack[..stack.len() - 1];
                        for &(p, next) in ancestors {
                            if tree.nodes[p as usize] == Node::Sequence {
                                let slot = (tree.first[p as usize] + next - 1) as usize;
                                let row = tree.row_first[p as usize] as usize;
                                let end = row + tree.left[slot] as usize;
                                self.path_acc.extend_from_slice(&tree.rows[row..end]);
                            }
                        }
                    }
                    seen(n, status);
                    ret = Some(status);
                    stack.pop();
                }
                kind => {
                    let go_on = if kind == Node::Sequence {
                        Status::Success
                    } else {
                        Status::Failure
                    };
                    if let Some(r) = ret.take() {
                        if r != go_on {
                            seen(n, r);
                            ret = Some(r);
                            stack.pop();
                            continue;
                        }
                    }
                    let (lo, hi) = (tree.first[n as usize], tree.first[n as usize + 1]);
                    if lo + *next == hi {
                        seen(n, go_on);
                        ret = Some(go_on);
                        stack.pop();
                        continue;
                    }
                    let child = tree.children[(lo + *next) as usize];
                    *next += 1;
                    stack.push((child, 0));
                }
            }
        }
        ret.unwrap_or(Status::Success)
    }

    /// The path conditions of the action the last tick ran (see the field), root first; they may
    /// repeat, and include the action's own preconditions.
    pub fn path_acc(&self) -> &[CondId] {
        &self.path_acc
    }

    /// The value a condition had in the last tick, if the tick evaluated it.
    pub fn evaluated(&self, c: CondId) -> Option<bool> {
        match self.cache.get(c.0 as usize) {
            Some(1) => Some(false),
            Some(2) => Some(true),
            _ => None,
        }
    }
}

/// What node `f.node` does when entered (`ret` None) or when the child at `f.cursor` returned
/// `ret`: BT.CPP v4's `tick()` of each kind, one child at a time.
#[inline(always)]
fn step(tree: &FlatTree, mem: &mut Memory, f: &mut Frame, ret: Option<Status>) -> Next {
    use Status::{Failure, Running, Success};
    let n = f.node as usize;
    let (lo, hi) = (tree.first[n], tree.first[n + 1]);
    let len = hi - lo;
    let child = |i: u32| tree.children[(lo + i) as usize];
    match tree.nodes[n] {
        kind @ (Node::Sequence | Node::Fallback) => {
            let go_on = if kind == Node::Sequence {
                Success
            } else {
                Failure
            };
            match ret {
                None if len == 0 => Next::Done(go_on),
                None => Next::Child(child(0)),
                Some(r) if r != go_on => Next::Done(r),
                Some(_) => {
                    f.cursor += 1;
                    if f.cursor == len {
                        Next::Done(go_on)
                    } else {
                        Next::Child(child(f.cursor))
                    }
                }
            }
        }
        kind @ (Node::MemorySequence | Node::MemoryFallback) => {
            let go_on = if kind == Node::MemorySequence {
                Success
            } else {
                Failure
            };
            match ret {
                None => {
                    if !mem.running(f.node) {
                        mem.count[n] = 0;
                    }
                    f.cursor = mem.count[n];
                    if f.cursor == len {
                        Next::Done(go_on)
                    } else {
                        Next::Child(child(f.cursor))
                    }
                }
                Some(Running) => {
                    mem.count[n] = f.cursor;
                    Next::Done(Running)
                }
                Some(r) if r != go_on => Next::Done(r),
                Some(_) => {
                    f.cursor += 1;
                    if f.cursor == len {
                        Next::Done(go_on)
                    } else {
                        Next::Child(child(f.cursor))
                    }
                }
            }
        }
        Node::Parallel { success } => {
            let slots = lo as usize..hi as usize;
            match ret {
                None => {
                    if !mem.running(f.node) {
                        mem.count[n] = 0;
                        mem.failures[n] = 0;
                        mem.done[slots].fill(0);
                    }
                    f.cursor = 0;
                }
                Some(r) => {
                    let slot = (lo + f.cursor) as usize;
                    match r {
                        Success => {
                            mem.done[slot] = 1;
                            mem.count[n] += 1;
                        }
                        Failure => {
                            mem.done[slot] = 2;
                            mem.failures[n] += 1;
                        }
                        Running => {}
                    }
                    let verdict = if mem.count[n] >= success {
                        Some(Success)
                    } else if len - mem.failures[n] < success {
                        Some(Failure)
                    } else {
                        None
                    };
                    if let Some(v) = verdict {
                        // BT.CPP resets the children: those still running are halted.
                        for &h in &mem.log[f.log_at as usize..] {
                            mem.running_at[h as usize] = NEVER;
                        }
                        mem.log.truncate(f.log_at as usize);
                        return Next::Done(v);
                    }
                    f.cursor += 1;
                }
            }
            while f.cursor < len && mem.done[(lo + f.cursor) as usize] != 0 {
                f.cursor += 1;
            }
            if f.cursor == len {
                Next::Done(Running)
            } else {
                Next::Child(child(f.cursor))
            }
        }
        Node::Decorator(d) => {
            let only = child(0);
            match (d, ret) {
                (Decorator::Timeout(ticks), None) => {
                    if !mem.running(f.node) {
                        mem.count[n] = 0;
                    }
                    if mem.count[n] >= ticks {
                        Next::Done(Failure)
                    } else {
                        mem.count[n] += 1;
                        Next::Child(only)
                    }
                }
                (Decorator::Retry(_) | Decorator::Repeat(_), None) => {
                    // Its own memory says whether it was running because the child was (rather
                    // than yielding between attempts): the child may be a shared expansion, whose
                    // own record would tell of another use.
                    let running = mem.running(f.node);
                    if !running {
                        mem.count[n] = 0;
                    }
                    f.child_was_running = running && mem.failures[n] == 1;
                    Next::Child(only)
                }
                (_, None) => Next::Child(only),
                (Decorator::Retry(_) | Decorator::Repeat(_), Some(Running)) => {
                    mem.failures[n] = 1;
                    Next::Done(Running)
                }
                (_, Some(Running)) => Next::Done(Running),
                (Decorator::Retry(attempts), Some(r)) | (Decorator::Repeat(attempts), Some(r))
                    if r == if matches!(d, Decorator::Retry(_)) {
                        Failure
                    } else {
                        Success
                    } =>
                {
                    mem.count[n] += 1;
                    if mem.count[n] >= attempts {
                        return Next::Done(r);
                    }
                    if !f.child_was_running {
                        // BT.CPP yields between attempts of a child that was not running.
                        mem.failures[n] = 0;
                        return Next::Done(Running);
                    }
                    // The child was reset: this attempt starts it, and all below it, afresh.
                    f.child_was_running = false;
                    if !f.resetting {
                        f.resetting = true;
                        mem.reset_open += 1;
                    }
                    Next::Child(only)
                }
                (Decorator::Inverter, Some(r)) => {
                    Next::Done(if r == Success { Failure } else { Success })
                }
                (Decorator::ForceSuccess, Some(_)) => Next::Done(Success),
                (Decorator::ForceFailure, Some(_)) => Next::Done(Failure),
                (_, Some(r)) => Next::Done(r),
            }
        }
        Node::Condition(_) | Node::Action(_) => unreachable!("leaves answer without a frame"),
    }
}
