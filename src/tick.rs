//! The tree interpreter: ticks a chained tree from the root every step (reactively), exactly per
//! Definitions 1-4. A Sequence returns its first non-Success child's status and runs that child's
//! controller; a Fallback its first non-Failure child's. Conditions are Success or Failure;
//! an action leaf reports Running while its controller acts, Failure when it cannot act.

use crate::chain::{Bt, Node};
use crate::ir::{ActionId, CondId, Expr};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Success,
    Failure,
    Running,
}

/// What a node of a [`FlatTree`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    Sequence,
    Fallback,
    Condition(CondId),
    Action(ActionId),
}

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
}

impl FlatTree {
    pub fn new(bt: &Bt) -> FlatTree {
        let order = bt.preorder();
        let mut index = vec![u32::MAX; bt.graph.node_count()];
        for (i, n) in order.iter().enumerate() {
            index[n.index()] = i as u32;
        }
        let succ = crate::acc::succeeds_if(bt);
        let mut t = FlatTree {
            nodes: Vec::with_capacity(order.len()),
            first: Vec::with_capacity(order.len() + 1),
            children: Vec::new(),
            row_first: Vec::with_capacity(order.len()),
            left: Vec::new(),
            rows: Vec::new(),
        };
        for &n in &order {
            t.nodes.push(match bt.node(n) {
                Node::Sequence => NodeKind::Sequence,
                Node::Fallback => NodeKind::Fallback,
                Node::Condition(c) => NodeKind::Condition(c),
                Node::Action(a) => NodeKind::Action(a),
            });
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
        t
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Per node, how many nodes its subtree has unfolded (each use of a shared subtree counted),
    /// saturating at `cap`.
    pub fn unfolded_sizes(&self, cap: u64) -> Vec<u64> {
        // A shared child may come before a later parent in depth-first order: children first, by
        // an explicit post-order walk.
        const TODO: u64 = u64::MAX;
        let mut size = vec![TODO; self.nodes.len()];
        let mut stack = vec![0u32];
        while let Some(&n) = stack.last() {
            let (lo, hi) = (
                self.first[n as usize] as usize,
                self.first[n as usize + 1] as usize,
            );
            let kids = &self.children[lo..hi];
            match kids.iter().find(|&&k| size[k as usize] == TODO) {
                Some(&k) => stack.push(k),
                None => {
                    let sum = kids
                        .iter()
                        .map(|&k| size[k as usize])
                        .fold(1u64, |a, b| a.saturating_add(b));
                    size[n as usize] = sum.min(cap);
                    stack.pop();
                }
            }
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

/// Per-run scratch space, reused across ticks so that a tick allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Ticker {
    stack: Vec<(u32, u32)>,
    /// Condition values this tick: 0 unknown, 1 false, 2 true.
    cache: Vec<u8>,
    /// The running action's path conditions (Definition 5, before its own preconditions are taken
    /// out): what every child to its left under each Sequence above it stands for, root first.
    path_acc: Vec<CondId>,
}

impl Ticker {
    pub fn new() -> Ticker {
        Ticker::default()
    }

    /// One tick from the root. Conditions read `sensors`; `leaf` is asked for each action the tick
    /// reaches and returns its status (Running when it acts this tick). Returns the root's status.
    pub fn tick(
        &mut self,
        tree: &FlatTree,
        conditions: &[Expr],
        sensors: &[f64],
        mut leaf: impl FnMut(ActionId) -> Status,
    ) -> Status {
        self.cache.clear();
        self.cache.resize(conditions.len(), 0);
        self.stack.clear();
        self.stack.push((0, 0));
        let mut ret: Option<Status> = None;
        while let Some(&mut (n, ref mut next)) = self.stack.last_mut() {
            match tree.nodes[n as usize] {
                NodeKind::Condition(c) => {
                    let slot = &mut self.cache[c.0 as usize];
                    if *slot == 0 {
                        *slot = 1 + conditions[c.0 as usize].holds(sensors) as u8;
                    }
                    ret = Some(if *slot == 2 {
                        Status::Success
                    } else {
                        Status::Failure
                    });
                    self.stack.pop();
                }
                NodeKind::Action(a) => {
                    let status = leaf(a);
                    if status == Status::Running {
                        // Only for the one leaf a tick runs: its occurrence's path, from the stack.
                        self.path_acc.clear();
                        let ancestors = &self.stack[..self.stack.len() - 1];
                        for &(p, next) in ancestors {
                            if tree.nodes[p as usize] == NodeKind::Sequence {
                                let slot = (tree.first[p as usize] + next - 1) as usize;
                                let row = tree.row_first[p as usize] as usize;
                                let end = row + tree.left[slot] as usize;
                                self.path_acc.extend_from_slice(&tree.rows[row..end]);
                            }
                        }
                    }
                    ret = Some(status);
                    self.stack.pop();
                }
                kind => {
                    let go_on = if kind == NodeKind::Sequence {
                        Status::Success
                    } else {
                        Status::Failure
                    };
                    if let Some(r) = ret.take() {
                        if r != go_on {
                            ret = Some(r);
                            self.stack.pop();
                            continue;
                        }
                    }
                    let (lo, hi) = (tree.first[n as usize], tree.first[n as usize + 1]);
                    if lo + *next == hi {
                        ret = Some(go_on);
                        self.stack.pop();
                        continue;
                    }
                    let child = tree.children[(lo + *next) as usize];
                    *next += 1;
                    self.stack.push((child, 0));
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
