//! `tree` items as `.bts` text: what `btc import` writes of a BehaviorTree.CPP file, indented
//! four spaces a level, a node with one leaf child on one line.

use crate::syntax::ast::{TreeDecl, TreeNode};
use std::fmt::Write;

/// How deep a node is written in its tree item before it becomes a tree of its own: a `.bts`
/// file nests at most 64 braces, BT.CPP's XML 250 levels.
const MAX_WRITTEN_DEPTH: usize = 48;

/// The trees, one item each, separated by blank lines. A part nested deeper than
/// [`MAX_WRITTEN_DEPTH`] is written as a tree of its own, `TREE_partK`, called where it stood:
/// called once, it ticks and remembers as it did in place.
pub fn tree_items(trees: &[&TreeDecl]) -> String {
    let mut s = String::new();
    for (i, t) in trees.iter().enumerate() {
        if i > 0 {
            s.push('\n');
        }
        let _ = writeln!(s, "tree {} {{", t.name.name);
        let mut parts: Vec<&TreeNode> = Vec::new();
        for n in &t.body {
            node(n, 1, &t.name.name, &mut parts, &mut s);
        }
        s.push_str("}\n");
        let mut k = 0;
        while k < parts.len() {
            let _ = writeln!(s, "\ntree {}_part{} {{", t.name.name, k + 1);
            let part = parts[k];
            node(part, 1, &t.name.name, &mut parts, &mut s);
            s.push_str("}\n");
            k += 1;
        }
    }
    s
}

fn head(n: &TreeNode) -> String {
    match n {
        TreeNode::Inner { kind, args, .. } => {
            let mut h = kind.name.clone();
            if let Some(args) = args {
                let list: Vec<String> = args
                    .iter()
                    .map(|a| match &a.key {
                        Some(k) => format!("{} = {}", k.name, a.value),
                        None => format!("{}", a.value),
                    })
                    .collect();
                let _ = write!(h, "({})", list.join(", "));
            }
            h
        }
        TreeNode::Achieve { cond, .. } => format!("achieve({})", cond.name),
        TreeNode::Name(n) => n.name.clone(),
    }
}

/// Iterative: an imported tree may nest as deep as BT.CPP allows. A node past
/// [`MAX_WRITTEN_DEPTH`] is written as a call of the next of `parts`, a tree of `tree`'s.
fn node<'t>(
    root: &'t TreeNode,
    depth: usize,
    tree: &str,
    parts: &mut Vec<&'t TreeNode>,
    s: &mut String,
) {
    // (node, depth, whether its closing brace is due)
    let mut stack = vec![(root, depth, false)];
    while let Some((n, depth, close)) = stack.pop() {
        let pad = "    ".repeat(depth);
        if close {
            let _ = writeln!(s, "{pad}}}");
            continue;
        }
        match n {
            TreeNode::Inner { .. } if depth > MAX_WRITTEN_DEPTH => {
                parts.push(n);
                let _ = writeln!(s, "{pad}{tree}_part{}", parts.len());
            }
            TreeNode::Inner { children, .. } => match children.as_slice() {
                [leaf @ (TreeNode::Name(_) | TreeNode::Achieve { .. })] => {
                    let _ = writeln!(s, "{pad}{} {{ {} }}", head(n), head(leaf));
                }
                _ => {
                    let _ = writeln!(s, "{pad}{} {{", head(n));
                    stack.push((n, depth, true));
                    for k in children.iter().rev() {
                        stack.push((k, depth + 1, false));
                    }
                }
            },
            _ => {
                let _ = writeln!(s, "{pad}{}", head(n));
            }
        }
    }
}
