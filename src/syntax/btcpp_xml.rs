//! BehaviorTree.CPP v4 XML → the AST of `tree` items, for `use "tree.xml"` and `btc import`.
//! Every `<BehaviorTree>` becomes a `tree` (the one to execute is `main`), every node the node
//! kind of the same semantics (docs/semantics.md), every leaf a name that the checker resolves
//! against the table, so that an unknown ID is reported at its line and column in the XML.

use super::ast::{
    grounded_name, Ast, Atom, Ident, Item, NodeArg, SourceFormat, TreeDecl, TreeNode,
};
use super::TICK_MS;
use crate::diag::{Diag, Diags};
use crate::kinds::{Kind, KINDS};
use crate::source::{FileId, Span};

/// Attributes BT.CPP's editors write that say nothing of how a node ticks: dropped.
const COSMETIC: &[&str] = &["name", "_uid", "_fullpath", "_description"];

/// The most elements one XML file may hold: a file of text a person or an editor writes.
pub const MAX_XML_NODES: u32 = 1_000_000;

/// The deepest a node may be below its `<BehaviorTree>`: BT.CPP 4.9 refuses XML nested past 256
/// levels, and reading (and checking) a tree recurses once a level.
pub const MAX_XML_DEPTH: usize = 250;

struct Cx<'d> {
    file: FileId,
    diags: &'d mut Diags,
    main: String,
}

/// The trees of a BT.CPP v4 file; errors for what btc cannot read, at their place.
pub fn parse_xml(file: FileId, text: &str, diags: &mut Diags) -> Ast {
    let options = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_XML_NODES,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = match roxmltree::Document::parse_with_options(text, options) {
        Ok(d) => d,
        Err(e) => {
            let pos = e.pos();
            let at = offset_of(text, pos.row, pos.col);
            let end = at + text[at..].chars().next().map_or(0, char::len_utf8);
            diags.push(
                Diag::error("E0097", Span::new(file, at, end), "not well-formed XML")
                    .label(e.to_string())
                    .hint("a BehaviorTree.CPP file is XML: `<root BTCPP_format=\"4\">` holding `<BehaviorTree ID=\"…\">` elements"),
            );
            return Ast::default();
        }
    };
    let root = doc.root_element();
    let mut cx = Cx {
        file,
        diags,
        main: String::new(),
    };
    if root.tag_name().name() != "root" {
        cx.error(
            root,
            "the document element is not `<root>`",
            "BehaviorTree.CPP files start `<root BTCPP_format=\"4\">`",
        );
        return Ast::default();
    }
    if let Some(v) = root.attribute("BTCPP_format") {
        if v != "4" {
            cx.error(root, &format!("BTCPP_format `{v}`"), "btc reads BehaviorTree.CPP's format 4 (convert older files with BT.CPP's own tools)");
            return Ast::default();
        }
    }
    let trees: Vec<roxmltree::Node> = root
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "BehaviorTree")
        .collect();
    cx.main = match (root.attribute("main_tree_to_execute"), trees.as_slice()) {
        (Some(m), _) => m.to_string(),
        (None, [only]) => only.attribute("ID").unwrap_or_default().to_string(),
        (None, _) => {
            cx.error(
                root,
                "which tree to execute is not said",
                "name it: `<root BTCPP_format=\"4\" main_tree_to_execute=\"ID\">`",
            );
            return Ast::default();
        }
    };
    if !trees
        .iter()
        .any(|t| t.attribute("ID") == Some(cx.main.as_str()))
    {
        let main = cx.main.clone();
        cx.error(
            root,
            &format!("no `<BehaviorTree ID=\"{main}\">` to execute"),
            "main_tree_to_execute names one of the file's trees",
        );
        return Ast::default();
    }
    for n in root.children().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "BehaviorTree" | "TreeNodesModel" => {}
            other => cx.error(n, &format!("`<{other}>` in `<root>`"), "btc reads `<BehaviorTree>` elements (and skips `<TreeNodesModel>`, BT.CPP's list of leaf kinds)"),
        }
    }
    let errors_before = cx.diags.count();
    let mut items = Vec::new();
    for t in trees {
        if t.attribute("ID").is_none() {
            cx.error(
                t,
                "a `<BehaviorTree>` without an ID",
                "give it `ID=\"NAME\"`",
            );
            continue;
        };
        let Some(name) = cx.tree_name(t, "ID") else {
            continue;
        };
        let body: Vec<TreeNode> = t
            .children()
            .filter(|n| n.is_element())
            .filter_map(|n| cx.node(n, 1))
            .collect();
        items.push(Item::Tree(Box::new(TreeDecl {
            name,
            body,
            span: cx.span(t),
        })));
    }
    if cx.diags.count() > errors_before {
        // A tree read in part would only add errors about what is missing from it.
        return Ast::default();
    }
    Ast {
        items,
        format: SourceFormat::BtcppXml,
    }
}

impl Cx<'_> {
    fn span(&self, n: roxmltree::Node) -> Span {
        let r = n.range();
        Span::new(self.file, r.start, r.end)
    }

    /// The element's tag name, where it is written (after `<`).
    fn tag_span(&self, n: roxmltree::Node) -> Span {
        let start = n.range().start + 1;
        Span::new(self.file, start, start + n.tag_name().name().len())
    }

    fn attr_span(&self, n: roxmltree::Node, key: &str) -> Span {
        match n.attributes().find(|a| a.name() == key) {
            Some(a) => {
                let r = a.range_value();
                Span::new(self.file, r.start, r.end)
            }
            None => self.tag_span(n),
        }
    }

    fn error(&mut self, n: roxmltree::Node, what: &str, hint: &str) {
        let d = Diag::error(
            "E0097",
            self.tag_span(n),
            format!("cannot read this BehaviorTree.CPP XML: {what}"),
        )
        .label("here")
        .hint(hint.to_string());
        self.diags.push(d);
    }

    fn error_at(&mut self, at: Span, what: &str, hint: &str) {
        self.diags.push(
            Diag::error(
                "E0097",
                at,
                format!("cannot read this BehaviorTree.CPP XML: {what}"),
            )
            .label("here")
            .hint(hint.to_string()),
        );
    }

    /// A tree's name from attribute `key` (`main` for the tree to execute), checked as a name.
    fn tree_name(&mut self, n: roxmltree::Node, key: &str) -> Option<Ident> {
        let Some(id) = n.attribute(key) else {
            let tag = n.tag_name().name();
            self.error(
                n,
                &format!("`<{tag}>` without an `{key}`"),
                &format!("name the tree: `{key}=\"NAME\"`"),
            );
            return None;
        };
        let span = self.attr_span(n, key);
        let name = if id == self.main {
            crate::names::MAIN_TREE
        } else {
            id
        };
        if crate::names::check_name("tree", name).is_err()
            || (id != self.main && name == crate::names::MAIN_TREE)
        {
            self.error_at(span, &format!("the tree ID `{id}` is not a name btc can use"), "tree IDs other than the one executed become `tree` names: letters, digits and `_`, not a keyword, not `main`");
            return None;
        }
        Some(Ident {
            name: name.to_string(),
            span,
        })
    }

    /// Refuses every attribute of `n` outside `allowed` and the cosmetic ones.
    fn only(&mut self, n: roxmltree::Node, allowed: &[&str]) -> bool {
        let mut ok = true;
        for a in n.attributes() {
            if !allowed.contains(&a.name()) && !COSMETIC.contains(&a.name()) {
                ok = false;
                let r = a.range();
                let at = Span::new(self.file, r.start, r.start + a.name().len());
                let tag = n.tag_name().name().to_string();
                self.error_at(at, &format!("`<{tag}>` with `{}`", a.name()), &if allowed.is_empty() {
                    "btc reads no ports or attributes on this node (ports of a leaf belong to the deployed bundle's binding, `btc export --bundle`)".to_string()
                } else {
                    format!("btc reads {} here", allowed.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", "))
                });
            }
        }
        ok
    }

    /// A leaf by its tag, its ports (other than the cosmetic attributes) the nouns of a grounding
    /// of a parameterised condition or action (`<close_to x="cow"/>` is `close_to(cow)`), in the
    /// order written: the checker matches them with the parameters.
    fn leaf_with_ports(&mut self, n: roxmltree::Node) -> Option<TreeNode> {
        let tag = n.tag_name().name().to_string();
        let mut args = Vec::new();
        let mut ports = Vec::new();
        let mut ok = true;
        for a in n.attributes() {
            if COSMETIC.contains(&a.name()) {
                continue;
            }
            let r = a.range();
            let key = Ident {
                name: a.name().to_string(),
                span: Span::new(self.file, r.start, r.start + a.name().len()),
            };
            if ["model", "observation", "command"].contains(&a.name()) {
                ok = false;
                self.error_at(key.span, &format!("`<{tag}>` with `{}`", a.name()), "a learned node's `model`, `observation` and `command` belong to the deployed bundle's binding (`btc export --bundle`), not to the tree btc reads");
                continue;
            }
            let value = a.value();
            let vspan = a.range_value();
            let vspan = Span::new(self.file, vspan.start, vspan.end);
            let is_name = value
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && value.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            if value.starts_with('{') {
                ok = false;
                self.error_at(vspan, &format!("`<{tag}>` with `{}` read from the blackboard (`{value}`)", key.name), "btc grounds a parameterised node when it compiles, so a port's noun is written in the XML (`x=\"cow\"`), not read from a blackboard entry while the tree runs");
                continue;
            }
            if !is_name {
                ok = false;
                self.error_at(vspan, &format!("`<{tag}>` with `{}=\"{value}\"`", key.name), "a port of a leaf gives a parameterised node its noun: a name of the world's noun lists");
                continue;
            }
            args.push(Ident {
                name: value.to_string(),
                span: vspan,
            });
            ports.push(key);
        }
        if !ok {
            return None;
        }
        let head = Ident {
            name: tag,
            span: self.tag_span(n),
        };
        if args.is_empty() {
            return Some(TreeNode::Name(Atom::ground(head)));
        }
        let span = self.span(n);
        Some(TreeNode::Name(Atom {
            name: grounded_name(&head.name, args.iter().map(|a| a.name.as_str())),
            span: Span::new(self.file, head.span.start as usize, span.end as usize),
            args: args.into(),
            ports: ports.into(),
        }))
    }

    /// A whole number attribute, or `None` with an error.
    fn number(&mut self, n: roxmltree::Node, key: &str) -> Option<i64> {
        let span = self.attr_span(n, key);
        let Some(v) = n.attribute(key) else {
            let tag = n.tag_name().name().to_string();
            self.error(
                n,
                &format!("`<{tag}>` without `{key}`"),
                &format!("give it `{key}=\"N\"`"),
            );
            return None;
        };
        match v.trim().parse::<i64>() {
            Ok(x) => Some(x),
            Err(_) => {
                self.error_at(
                    span,
                    &format!("`{key}=\"{v}\"` is not a whole number"),
                    "btc reads numbers, not blackboard entries `{…}`, in these ports",
                );
                None
            }
        }
    }

    /// The node `n`, `depth` levels below its `<BehaviorTree>`.
    fn node(&mut self, n: roxmltree::Node, depth: usize) -> Option<TreeNode> {
        let tag = n.tag_name().name();
        if depth > MAX_XML_DEPTH {
            self.error(n, &format!("nodes nested more than {MAX_XML_DEPTH} levels below their tree"), "BehaviorTree.CPP 4.9 and later refuse such files too: split the tree into `<SubTree>`s");
            return None;
        }
        let span = self.span(n);
        let kids: Vec<roxmltree::Node> = n.children().filter(|k| k.is_element()).collect();
        let leaf_name = |cx: &mut Cx, n: roxmltree::Node, key: Option<&str>| -> Option<TreeNode> {
            let (name, at) = match key {
                Some(k) => (n.attribute(k)?.to_string(), cx.attr_span(n, k)),
                None => (n.tag_name().name().to_string(), cx.tag_span(n)),
            };
            Some(TreeNode::Name(Atom::ground(Ident { name, span: at })))
        };
        match tag {
            "Action" | "Condition" => {
                if !self.only(n, &["ID"]) {
                    return None;
                }
                if n.attribute("ID").is_none() {
                    self.error(
                        n,
                        &format!("`<{tag}>` without an ID"),
                        "name the leaf: `ID=\"NAME\"`",
                    );
                    return None;
                }
                self.no_children(n, &kids)?;
                leaf_name(self, n, Some("ID"))
            }
            "SubTree" => {
                if !self.only(n, &["ID"]) {
                    return None;
                }
                self.no_children(n, &kids)?;
                let name = self.tree_name(n, "ID")?;
                Some(TreeNode::Name(Atom::ground(name)))
            }
            _ => {
                let Some(node_kind) = Kind::by_btcpp(tag) else {
                    // A leaf: an action or a condition of the table, by its tag.
                    if !kids.is_empty() {
                        let known: Vec<&str> = KINDS.iter().map(|k| k.btcpp).collect();
                        self.error(
                            n,
                            &format!("BT.CPP node `{tag}` has no btc counterpart"),
                            &format!("btc reads {}, SubTree, and leaves", known.join(", ")),
                        );
                        return None;
                    }
                    return self.leaf_with_ports(n);
                };
                // Its own attributes first, then every child, so that all errors show.
                let args = self.args(n, node_kind, kids.len());
                let children: Vec<TreeNode> = kids
                    .iter()
                    .filter_map(|k| self.node(*k, depth + 1))
                    .collect();
                if children.len() != kids.len() {
                    return None;
                }
                let args = args?;
                Some(TreeNode::Inner {
                    kind: Ident {
                        name: node_kind.info().keyword.to_string(),
                        span: self.tag_span(n),
                    },
                    args,
                    children,
                    span,
                })
            }
        }
    }

    fn no_children(&mut self, n: roxmltree::Node, kids: &[roxmltree::Node]) -> Option<()> {
        if let Some(k) = kids.first() {
            let tag = n.tag_name().name().to_string();
            self.error(
                *k,
                &format!("a child inside `<{tag}>`"),
                "leaves and SubTrees have no children",
            );
            return None;
        }
        Some(())
    }

    /// The node's numbers as the language writes them; BT.CPP's defaults where it has them.
    fn args(
        &mut self,
        n: roxmltree::Node,
        kind: Kind,
        children: usize,
    ) -> Option<Option<Vec<NodeArg>>> {
        let arg = |key: Option<&str>, value: i64, at: Span| {
            Some(Some(vec![NodeArg {
                key: key.map(|k| Ident {
                    name: k.to_string(),
                    span: at,
                }),
                value: value as f64,
                span: at,
            }]))
        };
        match kind {
            Kind::Parallel => {
                if !self.only(n, &["success_count", "failure_count"]) {
                    return None;
                }
                let count = |cx: &mut Cx, key: &str, default: i64| -> Option<i64> {
                    let v = if n.attribute(key).is_some() {
                        cx.number(n, key)?
                    } else {
                        default
                    };
                    // BT.CPP: a negative count is counted from the number of children.
                    Some(if v < 0 { children as i64 + v + 1 } else { v })
                };
                let success = count(self, "success_count", -1)?;
                let failure = count(self, "failure_count", 1)?;
                if failure != children as i64 - success + 1 {
                    let at = self.attr_span(n, "failure_count");
                    self.error_at(at, &format!("a Parallel of {children} children with success_count {success} and failure_count {failure}"), &format!("btc's `parallel(success = K)` fails once K is out of reach: failure_count = {}", children as i64 - success + 1));
                    return None;
                }
                arg(Some("success"), success, self.attr_span(n, "success_count"))
            }
            Kind::Retry | Kind::Repeat => {
                let key = kind.info().number.expect("a number").btcpp_port;
                if !self.only(n, &[key]) {
                    return None;
                }
                let v = self.number(n, key)?;
                arg(None, v, self.attr_span(n, key))
            }
            Kind::Timeout => {
                if !self.only(n, &["msec"]) {
                    return None;
                }
                let v = self.number(n, "msec")?;
                let at = self.attr_span(n, "msec");
                if v <= 0 || v % i64::from(TICK_MS) != 0 {
                    self.error_at(at, &format!("`msec=\"{v}\"` is not a whole number of btc ticks"), &format!("btc's tick stands for {TICK_MS} ms: write a positive multiple of {TICK_MS}"));
                    return None;
                }
                arg(None, v / i64::from(TICK_MS), at)
            }
            _ => {
                if !self.only(n, &[]) {
                    return None;
                }
                Some(None)
            }
        }
    }
}

/// The byte offset of 1-based `row` and `col` (characters) in `text`.
fn offset_of(text: &str, row: u32, col: u32) -> usize {
    let line_start = text
        .split_inclusive('\n')
        .take(row.saturating_sub(1) as usize)
        .map(str::len)
        .sum::<usize>();
    let line = &text[line_start.min(text.len())..];
    line_start
        + line
            .char_indices()
            .nth(col.saturating_sub(1) as usize)
            .map_or(line.len(), |(i, _)| i)
}
