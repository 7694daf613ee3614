//! BehaviorTree.CPP v4 XML: the chained tree as BT.CPP runs it, with a `TreeNodesModel` that
//! describes every condition and action for Groot2.
//!
//! The paper's tick semantics (Definitions 1-4: every tick starts at the root and re-evaluates every
//! condition to the left of the running leaf) are BT.CPP's `ReactiveSequence` and
//! `ReactiveFallback`; its plain `Sequence` and `Fallback` resume the running child instead. A subtree
//! the chained graph shares (a condition's expansion needed in several places) is written once, as
//! a `<BehaviorTree ID="SharedN">`, and referenced with `<SubTree ID="SharedN"/>` wherever it is
//! used, so the XML grows with the graph, not with its unfolding.

use crate::chain::{Bt, Node, NodeId};
use crate::ir::{ActionId, Grounding, Program};
use std::collections::HashMap;
use std::fmt::Write;

/// The main tree's ID.
pub const MAIN_TREE: &str = "MainTree";

/// Node IDs BT.CPP registers itself: a condition or action named so would be refused by its factory.
const BUILTIN: &[&str] = &[
    "AlwaysFailure",
    "AlwaysSuccess",
    "AsyncFallback",
    "AsyncSequence",
    "Delay",
    "EntryUpdated",
    "Fallback",
    "ForceFailure",
    "ForceSuccess",
    "IfThenElse",
    "Inverter",
    "KeepRunningUntilFailure",
    "LoopBool",
    "LoopDouble",
    "LoopInt",
    "LoopString",
    "Parallel",
    "ParallelAll",
    "Precondition",
    "ReactiveFallback",
    "ReactiveSequence",
    "Repeat",
    "RetryUntilSuccessful",
    "RunOnce",
    "Script",
    "ScriptCondition",
    "Sequence",
    "SequenceWithMemory",
    "SetBlackboard",
    "Sleep",
    "SkipUnlessUpdated",
    "SubTree",
    "Switch2",
    "Switch3",
    "Switch4",
    "Switch5",
    "Switch6",
    "Timeout",
    "TryCatch",
    "UnsetBlackboard",
    "WaitValueUpdate",
    "WasEntryUpdated",
    "WhileDoElse",
];

/// Element names BT.CPP's XML parser reads as its own tags wherever they stand (`<Action ID=…>`,
/// the compact form of v3, and `<BehaviorTree ID=…>`), so a node of that name is refused ("must
/// have the attribute [ID]", BT.CPP 4.8.2, checked by `scripts/btcpp_reserved.py`); `Root` since
/// BT.CPP 4.8.4.
const RESERVED_TAGS: &[&str] = &[
    "Action",
    "BehaviorTree",
    "Condition",
    "Control",
    "Decorator",
    "Root",
];

/// The deepest element nesting BT.CPP reads (`<root>` is level 1): 4.9 and later refuse XML nested
/// deeper.
pub const MAX_XML_DEPTH: usize = 256;

/// Why a name cannot be a BT.CPP node ID, if it cannot (BT.CPP's `validateModelName` rules).
fn invalid_name(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("it is empty".into());
    }
    if let Some(c) = name
        .chars()
        .find(|c| c.is_whitespace() || "<>&\"'/\\:*?|.".contains(*c))
    {
        return Some(format!("BT.CPP node names may not hold `{c}`"));
    }
    None
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\n' | '\r' | '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// A learned node of a deployed tree bound to its model (`btc export --bundle`): the ONNX file
/// (relative to the XML) and the blackboard entries its observation is read from and its command
/// written to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    pub action: ActionId,
    pub model: String,
    pub observation: String,
    pub command: String,
}

/// Where a deployed tree's bindings stand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ports {
    /// In the `TreeNodesModel`'s metadata only: the XML loads unchanged where a node cannot
    /// declare ports (behaviortreepy's `register_simple_action`).
    InMetadata,
    /// Also as ports on each learned node (`model`, `observation`, `command`), declared in the
    /// `TreeNodesModel`: BT.CPP's own way, for C++ nodes whose `providedPorts()` declare them.
    OnNodes,
}

/// The XML, or why the tree cannot be written so (a name BT.CPP refuses, or two nodes of different
/// kinds under one ID).
pub fn btcpp(bt: &Bt, p: &Program) -> Result<String, String> {
    btcpp_bound(bt, p, &[], Ports::InMetadata)
}

/// [`btcpp`] with each learned node of `bindings` bound to its model, the bindings standing as
/// `ports` says.
pub fn btcpp_bound(
    bt: &Bt,
    p: &Program,
    bindings: &[Binding],
    ports: Ports,
) -> Result<String, String> {
    check_names(bt, p)?;
    if p.goals.is_empty() && p.main.is_none() {
        return Err(
            "the table has no goals, so its tree is an empty ReactiveSequence, which BehaviorTree.CPP refuses; add a `goal` or a `tree main` to export it"
                .into(),
        );
    }
    // Composites with more than one parent become subtrees of their own, named in the order a
    // depth-first walk first meets them.
    let order = bt.preorder();
    let mut parents = vec![0u32; bt.graph.node_count()];
    for &n in &order {
        for k in bt.children(n) {
            parents[k.index()] += 1;
        }
    }
    let mut shared: HashMap<NodeId, usize> = HashMap::new();
    let mut shared_order = Vec::new();
    for &n in &order {
        let composite = bt.node(n).spelling().is_some();
        if composite && parents[n.index()] > 1 && n != bt.root {
            shared.insert(n, shared_order.len() + 1);
            shared_order.push(n);
        }
    }
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"{MAIN_TREE}\">"
    );
    let on_nodes = match ports {
        Ports::OnNodes => bindings,
        Ports::InMetadata => &[],
    };
    let _ = writeln!(s, "  <BehaviorTree ID=\"{MAIN_TREE}\">");
    write_subtree(
        &mut s,
        bt,
        p,
        bt.root,
        Shared::AsSubTrees(&shared),
        on_nodes,
    )?;
    s.push_str("  </BehaviorTree>\n");
    for &n in &shared_order {
        let _ = writeln!(s, "  <BehaviorTree ID=\"Shared{}\">", shared[&n]);
        write_subtree(&mut s, bt, p, n, Shared::AsSubTrees(&shared), on_nodes)?;
        s.push_str("  </BehaviorTree>\n");
    }
    write_model(&mut s, bt, p, bindings, ports);
    s.push_str("</root>\n");
    Ok(s)
}

/// The most nodes a tree unfolded for a replay may have: BT.CPP's logs number nodes with 16 bits.
pub const MAX_UNFOLDED: u64 = u16::MAX as u64;

/// The XML of a Groot2 replay (`btc run --btlog`): as [`btcpp`], but every use of a shared
/// subtree written out in place, each node with the `_uid` (1, 2, … in depth-first order) that the
/// log's records name, as BT.CPP's own logger writes it.
pub fn btlog_xml(bt: &Bt, p: &Program) -> Result<String, String> {
    check_names(bt, p)?;
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"{MAIN_TREE}\">"
    );
    let _ = writeln!(s, "  <BehaviorTree ID=\"{MAIN_TREE}\" _fullpath=\"\">");
    write_subtree(&mut s, bt, p, bt.root, Shared::Unfolded(&mut 0), &[])?;
    s.push_str("  </BehaviorTree>\n");
    write_model(&mut s, bt, p, &[], Ports::InMetadata);
    s.push_str("</root>\n");
    Ok(s)
}

/// How a subtree the graph shares is written.
enum Shared<'a> {
    /// As `<SubTree ID="SharedN"/>`, for these composites (by N).
    AsSubTrees(&'a HashMap<NodeId, usize>),
    /// Every use in place, each node numbered `_uid` from the count given (a replay's XML).
    Unfolded(&'a mut u64),
}

/// `root`'s subtree as the body of a `<BehaviorTree>`.
fn write_subtree(
    s: &mut String,
    bt: &Bt,
    p: &Program,
    root: NodeId,
    mut shared: Shared,
    on_nodes: &[Binding],
) -> Result<(), String> {
    // (node, depth, whether its closing tag is due)
    let mut stack = vec![(root, 2usize, false)];
    while let Some((n, depth, close)) = stack.pop() {
        // `depth` counts `<root>` and `<BehaviorTree>` as 1 and 2 from 0: the element is at level
        // depth + 1. Checked before the line is written, so the XML's lines stay short.
        if depth + 1 > MAX_XML_DEPTH {
            return Err(format!(
                "the tree nests deeper than {MAX_XML_DEPTH} XML levels (a chain of {} nodes below the root at least), and BehaviorTree.CPP 4.9 and later refuse XML nested past {MAX_XML_DEPTH}",
                depth - 1
            ));
        }
        let pad = "  ".repeat(depth);
        let (tag, leaf) = match bt.node(n) {
            Node::Condition(c) => (node_id(&p.cond(c).name, &p.cond(c).grounding), true),
            Node::Action(a) => (node_id(&p.action(a).name, &p.action(a).grounding), true),
            inner => (inner.spelling().expect("an inner node").btcpp, false),
        };
        if close {
            let _ = writeln!(s, "{pad}</{tag}>");
            continue;
        }
        let uid = match &mut shared {
            Shared::AsSubTrees(subtrees) => {
                if let Some(k) = subtrees.get(&n).filter(|_| n != root) {
                    let _ = writeln!(s, "{pad}<SubTree ID=\"Shared{k}\"/>");
                    continue;
                }
                String::new()
            }
            Shared::Unfolded(count) => {
                **count += 1;
                if **count > MAX_UNFOLDED {
                    return Err(format!(
                        "the tree unfolds into more than {MAX_UNFOLDED} nodes, more than a BehaviorTree.CPP log can number"
                    ));
                }
                format!(" _uid=\"{count}\"")
            }
        };
        if leaf {
            let grounding = match bt.node(n) {
                Node::Condition(c) => &p.cond(c).grounding,
                Node::Action(a) => &p.action(a).grounding,
                _ => &None,
            };
            let mut ports = String::new();
            for (param, noun) in grounding.iter().flat_map(|g| &g.args) {
                let _ = write!(ports, " {param}=\"{noun}\"");
            }
            if let Node::Action(a) = bt.node(n) {
                if let Some(b) = on_nodes.iter().find(|b| b.action == a) {
                    let _ = write!(
                        ports,
                        " model=\"{}\" observation=\"{{{}}}\" command=\"{{{}}}\"",
                        xml_escape(&b.model),
                        b.observation,
                        b.command
                    );
                }
            }
            let _ = writeln!(s, "{pad}<{tag}{uid}{ports}/>");
            continue;
        }
        let ports = ports_of(bt.node(n), bt.children(n).len());
        let _ = writeln!(s, "{pad}<{tag}{uid}{ports}>");
        stack.push((n, depth, true));
        for k in bt.children(n).into_iter().rev() {
            stack.push((k, depth + 1, false));
        }
    }
    Ok(())
}

/// The `TreeNodesModel`: each condition in the tree with its expression, each action with its
/// pre- and postconditions and skill, learned ones marked, bound ones with their binding (and
/// their ports declared, where they carry them).
fn write_model(s: &mut String, bt: &Bt, p: &Program, bindings: &[Binding], ports: Ports) {
    let (mut conds, mut acts) = (Vec::new(), Vec::new());
    for n in bt.preorder() {
        match bt.node(n) {
            Node::Condition(c) if !conds.contains(&c) => conds.push(c),
            Node::Action(a) if !acts.contains(&a) => acts.push(a),
            _ => {}
        }
    }
    s.push_str("  <TreeNodesModel>\n");
    // A parameterised condition is one node type, its groundings told apart by their ports.
    let mut written: Vec<&str> = Vec::new();
    for &c in &conds {
        let cond = p.cond(c);
        let Some(g) = &cond.grounding else {
            let _ = writeln!(
                s,
                "    <Condition ID=\"{}\">\n      <MetadataFields>\n        <Metadata description=\"{}\"/>\n      </MetadataFields>\n    </Condition>",
                cond.name,
                xml_escape(&cond.source)
            );
            continue;
        };
        if written.contains(&g.head.as_str()) {
            continue;
        }
        written.push(&g.head);
        let groundings: Vec<String> = conds
            .iter()
            .map(|&k| p.cond(k))
            .filter(|k| k.grounding.as_ref().is_some_and(|h| h.head == g.head))
            .map(|k| format!("{}: {}", k.name, k.source))
            .collect();
        let _ = writeln!(
            s,
            "    <Condition ID=\"{}\">\n      <MetadataFields>\n        <Metadata description=\"{}\"/>\n      </MetadataFields>\n{}    </Condition>",
            g.head,
            xml_escape(&groundings.join("; ")),
            input_ports(g)
        );
    }
    for &a in &acts {
        let act = p.action(a);
        if let Some(g) = &act.grounding {
            if written.contains(&g.head.as_str()) {
                continue;
            }
            written.push(&g.head);
            let groundings: Vec<String> = acts
                .iter()
                .filter(|&&k| {
                    p.action(k)
                        .grounding
                        .as_ref()
                        .is_some_and(|h| h.head == g.head)
                })
                .map(|&k| format!("{}: {}", p.action(k).name, action_description(p, k)))
                .collect();
            // Each bound grounding's binding, named by the grounding: one node type serves them all.
            let bound: Vec<&Binding> = bindings
                .iter()
                .filter(|b| {
                    (p.action(b.action).grounding.as_ref()).is_some_and(|h| h.head == g.head)
                })
                .collect();
            let _ = write!(
                s,
                "    <Action ID=\"{}\">\n      <MetadataFields>\n        <Metadata description=\"{}\"/>\n",
                g.head,
                xml_escape(&groundings.join("; ")),
            );
            for b in &bound {
                let _ = writeln!(
                    s,
                    "        <Metadata grounding=\"{}\" model=\"{}\" observation=\"{}\" command=\"{}\"/>",
                    xml_escape(&p.action(b.action).name),
                    xml_escape(&b.model),
                    b.observation,
                    b.command
                );
            }
            s.push_str("      </MetadataFields>\n");
            s.push_str(&input_ports(g));
            if !bound.is_empty() && ports == Ports::OnNodes {
                s.push_str(BINDING_PORTS);
            }
            s.push_str("    </Action>\n");
            continue;
        }
        let learned = p.learned(a).is_some();
        let description = action_description(p, a);
        let _ = write!(
            s,
            "    <Action ID=\"{}\">\n      <MetadataFields>\n        <Metadata description=\"{}\"/>\n        <Metadata learned=\"{learned}\"/>\n",
            act.name,
            xml_escape(&description)
        );
        let bound = bindings.iter().find(|b| b.action == a);
        if let Some(b) = bound {
            let _ = write!(
                s,
                "        <Metadata model=\"{}\"/>\n        <Metadata observation=\"{}\"/>\n        <Metadata command=\"{}\"/>\n",
                xml_escape(&b.model),
                b.observation,
                b.command
            );
        }
        s.push_str("      </MetadataFields>\n");
        if bound.is_some() && ports == Ports::OnNodes {
            s.push_str(BINDING_PORTS);
        }
        s.push_str("    </Action>\n");
    }
    s.push_str("  </TreeNodesModel>\n");
}

/// The ports of a learned node bound to its model, as its `TreeNodesModel` entry declares them.
const BINDING_PORTS: &str = "      <input_port name=\"model\">the ONNX actor, relative to this file</input_port>\n      <input_port name=\"observation\">the observation vector (float32)</input_port>\n      <output_port name=\"command\">the primitive action chosen (an index into the manifest's action names)</output_port>\n";

/// What the model says of an action: its conditions, skill and whether it learns.
fn action_description(p: &Program, a: ActionId) -> String {
    let act = p.action(a);
    let names = |cs: &mut dyn Iterator<Item = crate::ir::CondId>| {
        cs.map(|c| p.cond(c).name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let pre = names(&mut act.pre.iter().map(|(c, _)| *c));
    let post = names(&mut act.post.iter().copied());
    format!(
        "pre: {}; post: {}; skill: {}{}",
        if pre.is_empty() { "-" } else { &pre },
        post,
        p.world.skill_name(act.skill),
        if p.learned(a).is_some() {
            "; learned"
        } else {
            ""
        }
    )
}

/// A node's ID in the XML: a grounding of a parameterised condition or action is its item's
/// node type, the nouns its ports.
fn node_id<'p>(name: &'p str, grounding: &'p Option<Grounding>) -> &'p str {
    match grounding {
        Some(g) => &g.head,
        None => name,
    }
}

/// A parameterised node type's ports: one input port per parameter, a noun.
fn input_ports(g: &Grounding) -> String {
    let mut s = String::new();
    for (param, _) in &g.args {
        let _ = writeln!(
            s,
            "      <input_port name=\"{param}\" type=\"std::string\">the noun `{param}` stands for</input_port>"
        );
    }
    s
}

/// Attribute names BT.CPP keeps for itself on every node (`name`, `ID`, and `_` for its own:
/// `_uid`, `_skipIf`, …), and the ports a bound learned node carries.
fn reserved_port(name: &str) -> bool {
    matches!(name, "ID" | "name" | "model" | "observation" | "command") || name.starts_with('_')
}

/// Every condition and action of the tree has a name BT.CPP accepts, and no name stands for two
/// things (a condition and an action, a built-in node, or one of the tree IDs written here).
fn check_names(bt: &Bt, p: &Program) -> Result<(), String> {
    let mut seen: HashMap<String, &'static str> = HashMap::new();
    for n in bt.preorder() {
        let (name, kind, grounding) = match bt.node(n) {
            Node::Condition(c) => {
                let c = p.cond(c);
                (node_id(&c.name, &c.grounding), "condition", &c.grounding)
            }
            Node::Action(a) => {
                let a = p.action(a);
                (node_id(&a.name, &a.grounding), "action", &a.grounding)
            }
            _ => continue,
        };
        for (param, _) in grounding.iter().flat_map(|g| &g.args) {
            if reserved_port(param) {
                return Err(format!(
                    "{kind} `{name}` has a parameter `{param}`, an attribute BehaviorTree.CPP (or a bound learned node) keeps for itself; rename the parameter to export"
                ));
            }
        }
        if let Some(why) = invalid_name(name) {
            return Err(format!(
                "{kind} `{name}` cannot be a BehaviorTree.CPP node: {why}"
            ));
        }
        if RESERVED_TAGS.contains(&name) {
            return Err(format!(
                "{kind} `{name}` has a name BehaviorTree.CPP's XML parser reads as its own tag (`<{name} ID=…>`), so it would refuse the node; rename it to export"
            ));
        }
        if BUILTIN.contains(&name) {
            return Err(format!(
                "{kind} `{name}` has the name of a node BehaviorTree.CPP has built in; rename it to export"
            ));
        }
        if name == MAIN_TREE
            || name
                .strip_prefix("Shared")
                .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
        {
            return Err(format!(
                "{kind} `{name}` has the name of a tree the export writes (`{MAIN_TREE}`, `SharedN`); rename it to export"
            ));
        }
        match seen.insert(name.to_string(), kind) {
            Some(other) if other != kind => {
                return Err(format!(
                    "`{name}` is both a condition and an action: BehaviorTree.CPP has one node per name; rename one to export"
                ))
            }
            _ => {}
        }
    }
    Ok(())
}

/// The ports of an inner node as BT.CPP's own nodes declare them: a Parallel fails once its
/// `success` is out of reach, so its failure count is one more than the children it may lose.
fn ports_of(node: Node, children: usize) -> String {
    use crate::ir::{Decorator, TICK_MS};
    match node {
        Node::Parallel { success } => format!(
            " success_count=\"{success}\" failure_count=\"{}\"",
            children as u32 - success + 1
        ),
        Node::Decorator(Decorator::Timeout(t)) => {
            format!(" msec=\"{}\"", u64::from(t) * u64::from(TICK_MS))
        }
        _ => match node.kind().and_then(|(k, n)| Some((k.info().number?, n))) {
            Some((number, n)) => format!(" {}=\"{n}\"", number.btcpp_port),
            None => String::new(),
        },
    }
}
