//! Trees written by hand (`tree NAME { NODE }`): each node's kind and arguments, every name
//! resolved to an action, a condition or another tree, calls that loop refused, and a Parallel
//! that could run two actions in one tick refused; `main` becomes the root.

use super::{duplicate, items, Cx, Defined};
use crate::diag::{did_you_mean, Diag};
use crate::ir::{self, Node, Written};
use crate::kinds::{self, Arity, Kind};
use crate::source::Span;
use crate::syntax::ast::{self, Item, NodeArg, TreeNode};
use std::collections::HashMap;

use crate::names::MAIN_TREE;

/// The largest number a node takes (attempts, cycles, ticks, a Parallel's successes): BT.CPP
/// reads them as `int`, and a Timeout's milliseconds must fit too.
pub const MAX_NODE_NUMBER: u32 = 1_000_000;

impl<'a> Cx<'a> {
    /// Every file's trees, checked: `(trees, main)`, `main` the index of the tree named `main`.
    /// `None` when some error leaves no trees to build.
    /// `first_goal`: where the root file's goals begin, if it has any.
    pub(super) fn trees(
        &mut self,
        first_goal: Option<Span>,
    ) -> Option<(Vec<ir::Tree>, Option<usize>)> {
        let decls: Vec<&'a ast::TreeDecl> = items(self.loaded)
            .filter_map(|i| match i {
                Item::Tree(t) => Some(&**t),
                _ => None,
            })
            .collect();
        let mut ok = true;
        let mut by_name: HashMap<&'a str, usize> = HashMap::new();
        let mut kept: Vec<&'a ast::TreeDecl> = Vec::new();
        for t in &decls {
            let name = t.name.name.as_str();
            if let Some(&i) = by_name.get(name) {
                self.diags
                    .push(duplicate(Defined::Tree, &t.name, kept[i].name.span));
                ok = false;
                continue;
            }
            let clash = self
                .conds
                .get(name)
                .map(|c| ("condition", c.1))
                .or_else(|| self.actions.get(name).map(|a| ("action", a.1)));
            if let Some((what, at)) = clash {
                self.diags.push(
                    Diag::error(
                        "E0030",
                        t.name.span,
                        format!("tree `{name}` has the name of a {what}"),
                    )
                    .label("this tree")
                    .secondary(at, format!("the {what} is defined here"))
                    .hint(
                        "a name in a tree means one thing: rename the tree or the {what}"
                            .replace("{what}", what),
                    ),
                );
                ok = false;
                continue;
            }
            by_name.insert(name, kept.len());
            kept.push(t);
        }
        let mut trees = Vec::with_capacity(kept.len());
        for t in &kept {
            let body = match t.body.as_slice() {
                [one] => self.written(one, &by_name),
                many => {
                    let d = Diag::error(
                        "E0090",
                        t.name.span,
                        format!("tree `{}` has {} root nodes", t.name.name, many.len()),
                    )
                    .label("a tree is one node")
                    .hint(if many.is_empty() {
                        "give it a node, e.g. `sequence { … }`".to_string()
                    } else {
                        "wrap them in the composite that should tick them, e.g. `sequence { … }`"
                            .to_string()
                    });
                    self.diags.push(d);
                    None
                }
            };
            match body {
                Some(body) => trees.push(ir::Tree {
                    name: t.name.name.clone(),
                    body,
                    span: t.name.span,
                }),
                None => ok = false,
            }
        }
        if !ok {
            return None;
        }
        let order = self.no_loops(&trees)?;
        let main = by_name.get(MAIN_TREE).copied();
        if let (Some(m), Some(goal)) = (main, first_goal) {
            self.diags.push(
                Diag::error("E0096", trees[m].span, "a tree file has one root: its goals or `tree main`")
                    .label("`main` is the root of a hand-written tree")
                    .secondary(goal, "and the goals are another")
                    .hint("write the goals inside `main` as `achieve(GOAL)` nodes, in order, under a `sequence`"),
            );
            return None;
        }
        if !self.parallels_run_one_action(&trees, &order) {
            return None;
        }
        self.unused(&trees, main, first_goal);
        Some((trees, main))
    }

    fn written(&mut self, node: &TreeNode, trees: &HashMap<&str, usize>) -> Option<Written> {
        match node {
            TreeNode::Achieve { cond, span } => {
                let c = self.cond_ref(cond)?;
                Some(Written::Achieve(c, *span))
            }
            TreeNode::Name(name) => self.leaf(name, trees),
            TreeNode::Inner {
                kind,
                args,
                children,
                span,
            } => {
                let node = self.node_kind(kind, args.as_deref(), children.len(), trees);
                // Children are checked even when the node is not, so that all errors show.
                let kids: Vec<Option<Written>> =
                    children.iter().map(|k| self.written(k, trees)).collect();
                let node = node?;
                let kids: Option<Vec<Written>> = kids.into_iter().collect();
                Some(Written::Node(node, kids?, *span))
            }
        }
    }

    fn leaf(&mut self, name: &ast::Atom, trees: &HashMap<&str, usize>) -> Option<Written> {
        let n = name.name.as_str();
        if let Some(&(c, _)) = self.conds.get(n) {
            return Some(Written::Node(Node::Condition(c), Vec::new(), name.span));
        }
        if let Some(&(a, _)) = self.actions.get(n) {
            return Some(Written::Node(Node::Action(a), Vec::new(), name.span));
        }
        if let Some(&t) = trees.get(n) {
            return Some(Written::Call(t, name.span));
        }
        if self.imports_failed || !name.args.is_empty() {
            return None;
        }
        let mut d = Diag::error("E0093", name.span, format!("unknown name `{n}` in a tree"))
            .label("no action, condition or tree has this name");
        let names = self
            .conds
            .keys()
            .chain(self.actions.keys())
            .chain(trees.keys())
            .copied();
        d = if let Some(k) = Kind::by_keyword(n) {
            let args = match k.info().number {
                Some(num) if num.named => format!("({} = K)", num.name),
                Some(_) => "(N)".to_string(),
                None => String::new(),
            };
            d.hint(format!(
                "`{n}` is a node kind: give it its children, `{n}{args} {{ … }}`"
            ))
        } else if let Some(m) = did_you_mean(n, names) {
            d.hint(format!("did you mean `{m}`?"))
        } else {
            d.hint("a leaf names an action or a condition of the table, or another `tree`")
        };
        self.diags.push(d);
        None
    }

    /// The node `KIND(ARGS)` with `children` children, its number checked.
    fn node_kind(
        &mut self,
        kind: &ast::Ident,
        args: Option<&[NodeArg]>,
        children: usize,
        trees: &HashMap<&str, usize>,
    ) -> Option<Node> {
        let Some(node_kind) = Kind::by_keyword(&kind.name) else {
            let n = kind.name.as_str();
            let mut d = Diag::error("E0091", kind.span, format!("unknown node kind `{n}`"))
                .label("not a composite or a decorator");
            let is_name =
                self.conds.contains_key(n) || self.actions.contains_key(n) || trees.contains_key(n);
            d = if is_name {
                d.hint(format!("`{n}` is a leaf: write it without `{{ … }}`"))
            } else if let Some(m) = did_you_mean(n, kinds::keywords()) {
                d.hint(format!("did you mean `{m}`?"))
            } else {
                d.hint(format!(
                    "the node kinds are {}",
                    kinds::keywords().collect::<Vec<_>>().join(", ")
                ))
            };
            self.diags.push(d);
            return None;
        };
        let info = node_kind.info();
        let decorator = info.arity == Arity::One;
        let count_ok = if decorator {
            children == 1
        } else {
            children >= 1
        };
        if !count_ok {
            let what = if decorator {
                "exactly one child"
            } else {
                "at least one child"
            };
            self.diags.push(
                Diag::error(
                    "E0090",
                    kind.span,
                    format!("`{}` has {children} children", kind.name),
                )
                .label(format!("`{}` takes {what}", kind.name))
                .hint(if decorator && children > 1 {
                    format!(
                        "wrap the children in a composite: `{} {{ sequence {{ … }} }}`",
                        kind.name
                    )
                } else {
                    "give it its children inside the braces".to_string()
                }),
            );
            return None;
        }
        let args = args.unwrap_or(&[]);
        let bad = |cx: &mut Cx, at: Span, label: String, hint: String| {
            cx.diags.push(
                Diag::error("E0092", at, format!("bad arguments to `{}`", kind.name))
                    .label(label)
                    .hint(hint),
            );
            None
        };
        let Some(number) = info.number else {
            return match args.first() {
                Some(a) => bad(
                    self,
                    a.span,
                    format!("`{}` takes no arguments", kind.name),
                    format!("write `{} {{ … }}`", kind.name),
                ),
                None => Some(Node::inner(node_kind, 0)),
            };
        };
        let usage = number.usage;
        let [arg] = args else {
            let at = args.get(1).map_or(kind.span, |a| a.span);
            return bad(
                self,
                at,
                format!("`{}` takes one number", kind.name),
                format!("write {usage}"),
            );
        };
        // A Parallel's number is named, the decorators' is not: `parallel(2)` reads as "two at once".
        let named = number.named;
        match (&arg.key, named) {
            (Some(k), true) if k.name != number.name => {
                return bad(
                    self,
                    k.span,
                    format!("`{}` has no argument `{}`", kind.name, k.name),
                    format!("write {usage}"),
                )
            }
            (None, true) => {
                return bad(
                    self,
                    arg.span,
                    "the number is not named".into(),
                    format!("write {usage}"),
                )
            }
            (Some(k), false) => {
                return bad(
                    self,
                    k.span,
                    "the number is not named".into(),
                    format!("write {usage}"),
                )
            }
            _ => {}
        }
        let v = arg.value;
        let max = if named {
            children as u32
        } else {
            MAX_NODE_NUMBER
        };
        if !(v.fract() == 0.0 && v >= 1.0 && v <= f64::from(max)) {
            let range = if named {
                format!("a whole number from 1 to its {children} children")
            } else {
                format!("a whole number from 1 to {MAX_NODE_NUMBER}")
            };
            return bad(
                self,
                arg.span,
                format!("`{v}` is not {range}"),
                format!("write {usage}"),
            );
        }
        Some(Node::inner(node_kind, v as u32))
    }

    /// E0094 for every tree that calls itself, through others or directly; without loops, the
    /// trees in an order where each comes after those it calls.
    fn no_loops(&mut self, trees: &[ir::Tree]) -> Option<Vec<usize>> {
        let calls: Vec<Vec<(usize, Span)>> = trees.iter().map(|t| calls_in(&t.body)).collect();
        // 0 unvisited, 1 on the path, 2 done; iterative depth-first search.
        let mut state = vec![0u8; trees.len()];
        let mut ok = true;
        let mut order = Vec::with_capacity(trees.len());
        for start in 0..trees.len() {
            if state[start] != 0 {
                continue;
            }
            let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
            state[start] = 1;
            while let Some(&mut (t, ref mut next)) = stack.last_mut() {
                if *next == calls[t].len() {
                    state[t] = 2;
                    order.push(t);
                    stack.pop();
                    continue;
                }
                let (callee, at) = calls[t][*next];
                *next += 1;
                match state[callee] {
                    0 => {
                        state[callee] = 1;
                        stack.push((callee, 0));
                    }
                    1 => {
                        ok = false;
                        let from = stack.iter().position(|&(s, _)| s == callee).unwrap_or(0);
                        let path: Vec<&str> = stack[from..]
                            .iter()
                            .map(|&(s, _)| trees[s].name.as_str())
                            .chain(std::iter::once(trees[callee].name.as_str()))
                            .collect();
                        self.diags.push(
                            Diag::error(
                                "E0094",
                                at,
                                format!("tree `{}` calls itself", trees[callee].name),
                            )
                            .label(format!("the loop: {}", path.join(" -> ")))
                            .secondary(trees[callee].span, "defined here")
                            .hint("a tree is a finite tree: loop with `repeat(N)`, or let the tick re-run it"),
                        );
                    }
                    _ => {}
                }
            }
        }
        ok.then_some(order)
    }

    /// E0095 for a Parallel two of whose children can run an action: a tick runs one action, as
    /// a world steps under one control.
    fn parallels_run_one_action(&mut self, trees: &[ir::Tree], order: &[usize]) -> bool {
        // Whether a tree (by index) can run an action, filled in callees first.
        let mut acts: Vec<bool> = vec![false; trees.len()];
        let achievable: Vec<bool> = {
            let mut a = vec![false; self.conds.len()];
            for item in items(self.loaded) {
                if let Item::Action(act) = item {
                    for c in &act.post {
                        if let Some(&(id, _)) = self.conds.get(c.name.as_str()) {
                            a[id.0 as usize] = true;
                        }
                    }
                }
            }
            a
        };
        let mut ok = true;
        for &t in order {
            let mut bad = Vec::new();
            acts[t] = runs_action(&trees[t].body, &acts, &achievable, &mut bad);
            for (parallel, first, second) in bad {
                ok = false;
                self.diags.push(
                    Diag::error(
                        "E0095",
                        parallel,
                        "two children of this `parallel` can run actions",
                    )
                    .label("a tick runs one action")
                    .secondary(first, "this child can run one")
                    .secondary(second, "and so can this one")
                    .hint("keep the actions in one child; the others may check conditions"),
                );
            }
        }
        ok
    }

    /// W0072 for trees that neither `main` nor another used tree calls.
    fn unused(&mut self, trees: &[ir::Tree], main: Option<usize>, first_goal: Option<Span>) {
        let Some(main) = main else {
            if first_goal.is_some() {
                for t in trees {
                    self.diags.push(
                        Diag::warning("W0072", t.span, format!("tree `{}` is never used", t.name))
                            .label("the goals are this file's root, and they do not call it")
                            .hint("name it `main` to run it, or call it from a `main` tree"),
                    );
                }
            }
            return;
        };
        let mut used = vec![false; trees.len()];
        let mut todo = vec![main];
        used[main] = true;
        while let Some(t) = todo.pop() {
            for (c, _) in calls_in(&trees[t].body) {
                if !std::mem::replace(&mut used[c], true) {
                    todo.push(c);
                }
            }
        }
        for (t, _) in trees.iter().zip(&used).filter(|(_, u)| !**u) {
            self.diags.push(
                Diag::warning("W0072", t.span, format!("tree `{}` is never used", t.name))
                    .label("`main` does not call it")
                    .hint("call it by name where it should run, or remove it"),
            );
        }
    }
}

/// The trees `body` calls, with where.
fn calls_in(body: &Written) -> Vec<(usize, Span)> {
    let mut out = Vec::new();
    let mut stack = vec![body];
    while let Some(w) = stack.pop() {
        match w {
            Written::Call(t, at) => out.push((*t, *at)),
            Written::Node(_, kids, _) => stack.extend(kids.iter().rev()),
            Written::Achieve(..) => {}
        }
    }
    out
}

/// Whether `w` can run an action (`calls`: whether each tree it calls can); Parallels with two
/// such children are added to `bad`. The recursion is as deep as the body's nesting (bounded by
/// the parser).
fn runs_action(
    w: &Written,
    calls: &[bool],
    achievable: &[bool],
    bad: &mut Vec<(Span, Span, Span)>,
) -> bool {
    match w {
        Written::Achieve(c, _) => achievable[c.0 as usize],
        Written::Call(t, _) => calls[*t],
        Written::Node(Node::Action(_), ..) => true,
        Written::Node(node, kids, span) => {
            let runs: Vec<bool> = kids
                .iter()
                .map(|k| runs_action(k, calls, achievable, bad))
                .collect();
            if matches!(node, Node::Parallel { .. }) {
                let mut which = kids
                    .iter()
                    .zip(&runs)
                    .filter(|(_, r)| **r)
                    .map(|(k, _)| k.span());
                if let (Some(a), Some(b)) = (which.next(), which.next()) {
                    bad.push((*span, a, b));
                }
            }
            runs.iter().any(|r| *r)
        }
    }
}
