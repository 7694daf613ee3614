//! Printers for a chained tree: Graphviz DOT (the paper's Figure 1 with `acc_of`), an indented
//! text tree, the ACC table, and BehaviorTree.CPP XML ([`btcpp`]). Node names follow depth-first
//! order, so output is stable.

mod btcpp;
mod bts;
pub use btcpp::{btcpp, btcpp_bound, btlog_xml, Binding, Ports, MAIN_TREE, MAX_UNFOLDED};
pub use bts::tree_items;

use crate::acc::{acc_of, occurrences};
use crate::chain::{Bt, Node, NodeId};
use crate::ir::{ActionId, Program};
use crate::kinds::Arity;
use serde::Serialize;
use std::fmt::Write;

fn dot_escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// The tree as data (`--emit tree --format json`): every node of the chained graph once, by id
/// (depth-first order, a shared node at its first use), with its children's ids in tick order.
#[derive(Serialize)]
pub struct TreeJson {
    pub root: usize,
    pub nodes: Vec<NodeJson>,
}

#[derive(Serialize)]
pub struct NodeJson {
    pub id: usize,
    /// `sequence`, `fallback`, `condition` or `action`.
    pub kind: &'static str,
    /// The condition's or action's name; absent for composites.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Only for actions: whether a `learn` block trains it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learned: Option<bool>,
    /// Only for composites.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub children: Option<Vec<usize>>,
    /// A node's one number, named as the language names it: a Parallel's `success`, a Retry's
    /// `attempts`, a Repeat's `cycles`, a Timeout's `ticks`.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub number: Option<std::collections::BTreeMap<&'static str, u32>>,
}

pub fn tree_json(bt: &Bt, p: &Program) -> TreeJson {
    let order = bt.preorder();
    let mut id = vec![usize::MAX; bt.graph.node_count()];
    for (i, n) in order.iter().enumerate() {
        id[n.index()] = i;
    }
    let nodes = order
        .iter()
        .enumerate()
        .map(|(i, &n)| {
            let kids = || Some(bt.children(n).iter().map(|k| id[k.index()]).collect());
            let (kind, name, learned, children) = match bt.node(n) {
                Node::Condition(c) => ("condition", Some(p.cond(c).name.clone()), None, None),
                Node::Action(a) => (
                    "action",
                    Some(p.action(a).name.clone()),
                    Some(p.learned(a).is_some()),
                    None,
                ),
                inner => (
                    inner.spelling().expect("an inner node").keyword,
                    None,
                    None,
                    kids(),
                ),
            };
            let number = bt
                .node(n)
                .spelling()
                .and_then(|s| s.number)
                .map(|(k, v)| [(k, v)].into_iter().collect());
            NodeJson {
                id: i,
                kind,
                name,
                learned,
                children,
                number,
            }
        })
        .collect();
    TreeJson { root: 0, nodes }
}

/// Graphviz DOT. With `acc_of`, that action is a double box, its postconditions double ovals and
/// its ACCs highlighted, as in the paper's Figure 1.
pub fn dot(bt: &Bt, p: &Program, acc_for: Option<ActionId>) -> String {
    let order = bt.preorder();
    let mut name = vec![usize::MAX; bt.graph.node_count()];
    for (i, n) in order.iter().enumerate() {
        name[n.index()] = i;
    }
    let (accs, posts) = match acc_for {
        Some(a) => (acc_of(bt, p, a), p.action(a).post.clone()),
        None => (Vec::new(), Vec::new()),
    };
    let mut s = String::from("digraph bt {\n  ordering=out;\n  node [fontname=\"Helvetica\"];\n");
    for &n in &order {
        let attrs = match bt.node(n) {
            Node::Condition(c) => {
                let mut a = format!("label=\"{}\", shape=ellipse", dot_escape(&p.cond(c).name));
                if posts.contains(&c) {
                    a.push_str(", peripheries=2, color=red");
                } else if accs.contains(&c) {
                    a.push_str(", style=filled, fillcolor=palegreen");
                }
                a
            }
            Node::Action(act) => {
                let learned = p.learned(act).is_some();
                let label = if learned {
                    format!("{} (learned)", p.action(act).name)
                } else {
                    p.action(act).name.clone()
                };
                let mut a = format!("label=\"{}\", shape=box", dot_escape(&label));
                if acc_for == Some(act) {
                    a.push_str(", peripheries=2, style=filled, fillcolor=yellow");
                } else if learned {
                    a.push_str(", style=\"filled,bold\", fillcolor=lightblue");
                }
                a
            }
            inner => {
                let shape = match inner.kind().expect("an inner node").0.info().arity {
                    Arity::Some => "square",
                    Arity::One => "diamond",
                };
                format!("label=\"{}\", shape={shape}", inner_label(inner))
            }
        };
        let _ = writeln!(s, "  n{} [{attrs}];", name[n.index()]);
    }
    for &n in &order {
        for k in bt.children(n) {
            let _ = writeln!(s, "  n{} -> n{};", name[n.index()], name[k.index()]);
        }
    }
    s.push_str("}\n");
    s
}

/// DOT's label of an inner node: its symbol, with its number.
fn inner_label(n: Node) -> String {
    let s = n.spelling().expect("an inner node");
    match s.number {
        Some((_, v)) => format!("{} {v}", s.dot),
        None => s.dot.to_string(),
    }
}

/// An indented tree; a shared subtree is printed at its first use and referred to afterwards.
/// The deepest level the text tree indents.
const MAX_INDENT: usize = 32;

pub fn text_tree(bt: &Bt, p: &Program) -> String {
    let mut out = String::new();
    let mut seen = vec![false; bt.graph.node_count()];
    // Iterative so that deep trees cannot overflow the stack.
    let mut stack: Vec<(NodeId, usize)> = vec![(bt.root, 0)];
    while let Some((n, depth)) = stack.pop() {
        // Past 32 levels the depth is written as a number: indentation would grow quadratically.
        let pad = if depth <= MAX_INDENT {
            "  ".repeat(depth)
        } else {
            format!("{}[{depth}] ", "  ".repeat(MAX_INDENT))
        };
        let label = match bt.node(n) {
            Node::Condition(c) => format!("({})", p.cond(c).name),
            Node::Action(a) => {
                let learn = if p.learned(a).is_some() {
                    " *learned*"
                } else {
                    ""
                };
                format!(
                    "[{}] {}{learn}",
                    p.action(a).name,
                    p.world.skill_name(p.action(a).skill)
                )
            }
            inner => {
                let s = inner.spelling().expect("an inner node");
                match s.number {
                    Some((k, v)) => format!("{} ({k} = {v})", s.text),
                    None => s.text.to_string(),
                }
            }
        };
        let kids = bt.children(n);
        if !kids.is_empty() && std::mem::replace(&mut seen[n.index()], true) {
            let _ = writeln!(out, "{pad}{label} (shared, expanded above)");
            continue;
        }
        let _ = writeln!(out, "{pad}{label}");
        for k in kids.into_iter().rev() {
            stack.push((k, depth + 1));
        }
    }
    out
}

#[derive(Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct AccTable {
    pub actions: Vec<AccEntry>,
}

#[derive(Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct AccEntry {
    pub action: String,
    pub pre: Vec<String>,
    pub post: Vec<String>,
    pub acc: Vec<String>,
    pub learn: bool,
    /// Why this occurrence can never act, if it cannot ([`crate::acc::NeverActs`]): its ACCs
    /// are then no part of the action's RL problem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub never_acts: Option<String>,
}

/// One entry per action occurrence of the unfolded tree, in tick order; an error where the
/// unfolding is past [`crate::acc::MAX_ACC_ENTRIES`].
pub fn acc_table(bt: &Bt, p: &Program) -> Result<AccTable, String> {
    let names = |cs: &mut dyn Iterator<Item = crate::ir::CondId>| -> Vec<String> {
        cs.map(|c| p.cond(c).name.clone()).collect()
    };
    Ok(AccTable {
        actions: occurrences(bt, p)?
            .into_iter()
            .map(|o| {
                let a = p.action(o.action);
                AccEntry {
                    action: a.name.clone(),
                    pre: names(&mut a.pre.iter().map(|(c, _)| *c)),
                    post: names(&mut a.post.iter().copied()),
                    acc: names(&mut o.acc.into_iter()),
                    learn: p.learned(o.action).is_some(),
                    never_acts: o.never_acts.map(|n| n.short(p)),
                }
            })
            .collect(),
    })
}

/// The ACC table as aligned text columns.
pub fn acc_text(t: &AccTable) -> String {
    let w = t
        .actions
        .iter()
        .map(|e| e.action.len())
        .max()
        .unwrap_or(6)
        .max(6);
    let mut s = format!("{:w$}  ACCs\n", "action");
    for e in &t.actions {
        let mut mark = if e.learn { " (learned)" } else { "" }.to_string();
        if let Some(why) = &e.never_acts {
            mark += &format!(" (never acts: {why})");
        }
        let acc = if e.acc.is_empty() {
            "-".to_string()
        } else {
            e.acc.join(", ")
        };
        let _ = writeln!(s, "{:w$}  {acc}{mark}", e.action);
    }
    s
}
