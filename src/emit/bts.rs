//! `tree` items as `.bts` text: what `btc import` writes of a BehaviorTree.CPP file, indented
//! four spaces a level, a node with one leaf child on one line.

use crate::syntax::ast::{TreeDecl, TreeNode};
use std::fmt::Write;

/// The trees, one item each, separated by blank lines.
pub fn tree_items(trees: &[&TreeDecl]) -> String {
    let mut s = String::new();
    for (i, t) in trees.iter().enumerate() {
        if i > 0 {
            s.push('\n');
        }
        let _ = writeln!(s, "tree {} {{", t.name.name);
        for n in &t.body {
            node(n, 1, &mut s);
        }
        s.push_str("}\n");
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

/// Iterative: an imported tree may nest as deep as BT.CPP allows.
fn node(root: &TreeNode, depth: usize, s: &mut String) {
    // (node, depth, whether its closing brace is due)
    let mut stack = vec![(root, depth, false)];
    while let Some((n, depth, close)) = stack.pop() {
        let pad = "    ".repeat(depth);
        if close {
            let _ = writeln!(s, "{pad}}}");
            continue;
        }
        match n {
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
