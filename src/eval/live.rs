//! `btc run --groot2`: the episodes of a run shown live to a Groot2 client as BehaviorTree.CPP's
//! `Groot2Publisher` would show the exported tree ticking them.
//!
//! BT.CPP's monitor sees node statuses as BT.CPP leaves them after a tick, which is more than
//! what the tick returned: a node a Reactive parent halts, or whose parent completed and reset
//! it, is IDLE with the status it had before (`10 + status`, `IDLE_FROM_*`), and keeps that until
//! it is ticked again. [`Mirror`] keeps those bytes from btc's own tick of each node.

use super::btlog::tick_statuses;
use super::episode::{nth_episode, Watch};
use crate::compiled::Compiled;
use crate::ir::CondId;
use crate::monitor::Live;
use crate::runtime::policy::Policy;
use crate::runtime::{Decision, Pick, Run};
use crate::tick::{FlatTree, NodeKind, Status, Ticker};
use crate::world::World;
use serde_json::{json, Map, Value};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// What a child's status does to the node above it in BT.CPP, by the parent's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    /// ReactiveSequence, ReactiveFallback: while running, every child but the running one is
    /// halted.
    Reactive,
    /// Sequence, Fallback (with memory), Parallel: completed children keep their status while the
    /// node runs.
    Keeps,
    /// Decorators and SubTree: a child that completes is reset.
    Decorator,
    Leaf,
}

/// One node as BT.CPP instantiates the exported XML.
#[derive(Clone, Debug)]
struct Node {
    parent: Option<usize>,
    class: Class,
    /// Its node of the unfolded tree (a SubTree's: its subtree's root).
    at: usize,
}

/// The exported tree as BT.CPP builds it: every `<SubTree>` a node of its own above a copy of
/// its tree, uids 1, 2, … in creation order, the status buffer grouped by subtree instance.
#[derive(Clone, Debug)]
pub struct Layout {
    nodes: Vec<Node>,
    /// The uid of each status record, in the buffer's order.
    records: Vec<u16>,
    /// The FULLTREE reply: each instance as `<BehaviorTree ID _fullpath>`, every node with its
    /// `name` and `_uid`, then btc's `TreeNodesModel`.
    pub xml: String,
    pub uuid: [u8; 16],
}

impl Layout {
    pub fn new(c: &Compiled, tree: &FlatTree) -> Result<Layout, String> {
        let exported = crate::emit::btcpp(&c.bt, &c.program)?;
        let doc = roxmltree::Document::parse(&exported)
            .map_err(|e| format!("the exported tree does not parse: {e}"))?;
        let root = doc.root_element();
        let trees: Vec<roxmltree::Node> = root
            .children()
            .filter(|n| n.has_tag_name("BehaviorTree"))
            .collect();
        let tree_named = |id: &str| {
            trees
                .iter()
                .find(|t| t.attribute("ID") == Some(id))
                .copied()
        };
        let main = tree_named(crate::emit::MAIN_TREE).ok_or("the export has no main tree")?;
        let unfolded = tree
            .unfolded(crate::emit::MAX_UNFOLDED as usize)
            .ok_or_else(|| {
                format!(
                    "the tree unfolds into more than {} nodes, more than the Groot2 protocol can number",
                    crate::emit::MAX_UNFOLDED
                )
            })?;
        let mut b = Builder {
            nodes: Vec::new(),
            instances: Vec::new(),
            next_at: 0,
            unfolded: &unfolded,
            tree,
        };
        // (element, parent node, instance, depth in that instance's XML)
        b.instance(main, None, String::new(), &tree_named)?;
        if b.nodes.len() > u16::MAX as usize {
            return Err(format!(
                "the tree as BT.CPP builds it has more than {} nodes, more than the Groot2 protocol can number",
                u16::MAX
            ));
        }
        let mut xml =
            String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<root BTCPP_format=\"4\">\n");
        let mut records = Vec::new();
        for inst in &b.instances {
            xml.push_str(&inst.xml);
            records.extend(inst.uids.iter().copied());
        }
        if let Some(model) = root.children().find(|n| n.has_tag_name("TreeNodesModel")) {
            xml.push_str("  ");
            xml.push_str(&exported[model.range()]);
            xml.push('\n');
        }
        xml.push_str("</root>\n");
        let digest = <sha2::Sha256 as sha2::Digest>::digest(xml.as_bytes());
        let mut uuid = [0u8; 16];
        uuid.copy_from_slice(&digest[..16]);
        // A version-4 layout, as BT.CPP's CreateRandomUUID sets it.
        uuid[6] = (uuid[6] & 0x4F) | 0x40;
        uuid[8] = (uuid[8] & 0xBF) | 0x80;
        Ok(Layout {
            nodes: b.nodes,
            records,
            xml,
            uuid,
        })
    }

    /// The status buffer of a tree not ticked yet: every node IDLE.
    pub fn idle_buffer(&self) -> Vec<u8> {
        let mut out = Vec::new();
        self.buffer(&vec![IDLE; self.nodes.len()], &mut out);
        out
    }

    /// The status buffer of `codes` (one per node, by uid - 1).
    fn buffer(&self, codes: &[u8], out: &mut Vec<u8>) {
        out.clear();
        for &uid in &self.records {
            out.extend_from_slice(&uid.to_le_bytes());
            out.push(codes[uid as usize - 1]);
        }
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

struct Instance {
    xml: String,
    uids: Vec<u16>,
}

struct Builder<'a> {
    nodes: Vec<Node>,
    instances: Vec<Instance>,
    /// The unfolded node the next element stands for.
    next_at: usize,
    unfolded: &'a [(u32, Option<usize>)],
    tree: &'a FlatTree,
}

impl Builder<'_> {
    /// Instantiates `tree_el` (a `<BehaviorTree>`) below `parent`, as BT.CPP's
    /// `recursivelyCreateSubtree` does: the instance is listed before the subtrees it holds.
    fn instance<'x>(
        &mut self,
        tree_el: roxmltree::Node<'x, 'x>,
        parent: Option<usize>,
        path: String,
        trees: &dyn Fn(&str) -> Option<roxmltree::Node<'x, 'x>>,
    ) -> Result<(), String> {
        let id = tree_el.attribute("ID").unwrap_or_default();
        let k = self.instances.len();
        self.instances.push(Instance {
            xml: format!(
                "  <BehaviorTree ID=\"{}\" _fullpath=\"{}\">\n",
                escape(id),
                escape(&path)
            ),
            uids: Vec::new(),
        });
        let body = tree_el
            .children()
            .find(roxmltree::Node::is_element)
            .ok_or("an exported tree without a root node")?;
        self.element(body, parent, k, 2, &path, trees)?;
        self.instances[k].xml.push_str("  </BehaviorTree>\n");
        Ok(())
    }

    fn element<'x>(
        &mut self,
        el: roxmltree::Node<'x, 'x>,
        parent: Option<usize>,
        k: usize,
        depth: usize,
        path: &str,
        trees: &dyn Fn(&str) -> Option<roxmltree::Node<'x, 'x>>,
    ) -> Result<(), String> {
        let me = self.nodes.len();
        let uid = me + 1;
        let tag = el.tag_name().name();
        let pad = "  ".repeat(depth);
        let subtree = tag == "SubTree";
        let at = self.next_at;
        let Some(&(flat, _)) = self.unfolded.get(at) else {
            return Err("the exported tree has more nodes than btc's".into());
        };
        let class = if subtree {
            Class::Decorator
        } else {
            self.next_at += 1;
            match self.tree.kind_at(flat) {
                NodeKind::Sequence | NodeKind::Fallback => Class::Reactive,
                NodeKind::MemorySequence | NodeKind::MemoryFallback | NodeKind::Parallel { .. } => {
                    Class::Keeps
                }
                NodeKind::Decorator(_) => Class::Decorator,
                NodeKind::Condition(_) | NodeKind::Action(_) => Class::Leaf,
            }
        };
        self.nodes.push(Node { parent, class, at });
        self.instances[k].uids.push(uid as u16);
        let mut attrs = String::new();
        let sub_path;
        if subtree {
            let id = el.attribute("ID").unwrap_or_default();
            sub_path = if path.is_empty() {
                format!("{id}::{uid}")
            } else {
                format!("{path}/{id}::{uid}")
            };
            attrs.push_str(&format!(
                " ID=\"{}\" _fullpath=\"{}\" _uid=\"{uid}\"",
                escape(id),
                escape(&sub_path)
            ));
        } else {
            sub_path = String::new();
            attrs.push_str(&format!(" name=\"{}\" _uid=\"{uid}\"", escape(tag)));
        }
        for a in el.attributes().filter(|a| a.name() != "ID") {
            attrs.push_str(&format!(" {}=\"{}\"", a.name(), escape(a.value())));
        }
        let kids: Vec<_> = el.children().filter(roxmltree::Node::is_element).collect();
        if kids.is_empty() {
            self.instances[k]
                .xml
                .push_str(&format!("{pad}<{tag}{attrs}/>\n"));
        } else {
            self.instances[k]
                .xml
                .push_str(&format!("{pad}<{tag}{attrs}>\n"));
            for kid in kids {
                self.element(kid, Some(me), k, depth + 1, path, trees)?;
            }
            self.instances[k].xml.push_str(&format!("{pad}</{tag}>\n"));
        }
        if subtree {
            let id = el.attribute("ID").unwrap_or_default();
            let t = trees(id).ok_or_else(|| format!("the export has no tree `{id}`"))?;
            self.instance(t, Some(me), sub_path, trees)?;
        }
        Ok(())
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const IDLE: u8 = 0;

fn code(s: Status) -> u8 {
    match s {
        Status::Running => 1,
        Status::Success => 2,
        Status::Failure => 3,
    }
}

/// BT.CPP's status byte of a node set IDLE from `c` (`IDLE_FROM_*`); an idle node stays as it is.
fn idle_from(c: u8) -> u8 {
    match c {
        1..=3 => 10 + c,
        c => c,
    }
}

/// Each node's status byte as BT.CPP's publisher holds it, tick after tick.
#[derive(Clone, Debug)]
pub struct Mirror {
    codes: Vec<u8>,
    halted: Vec<bool>,
}

impl Mirror {
    pub fn new(layout: &Layout) -> Mirror {
        Mirror {
            codes: vec![IDLE; layout.len()],
            halted: vec![false; layout.len()],
        }
    }

    /// A fresh tree: every node IDLE.
    pub fn reset(&mut self) {
        self.codes.fill(IDLE);
    }

    /// One tick, `reached` the status each unfolded node returned in it (`None`: not ticked).
    pub fn tick(&mut self, layout: &Layout, reached: &[Option<Status>]) {
        let completed = |s: Option<Status>| matches!(s, Some(Status::Success | Status::Failure));
        for (g, n) in layout.nodes.iter().enumerate() {
            let ticked = reached[n.at];
            let local = ticked.map_or(self.codes[g], code);
            let halt = match n.parent {
                // The tree resets a root that completed.
                None => completed(ticked),
                Some(p) => {
                    let parent = &layout.nodes[p];
                    let theirs = reached[parent.at];
                    self.halted[p]
                        || completed(theirs)
                        || (parent.class == Class::Reactive
                            && theirs == Some(Status::Running)
                            && ticked != Some(Status::Running))
                        || (parent.class == Class::Decorator && completed(ticked))
                }
            };
            self.halted[g] = halt && n.parent.is_some();
            self.codes[g] = if halt { idle_from(local) } else { local };
        }
    }
}

/// Keeps a [`Mirror`] along an episode's ticks.
pub(super) struct Follow<'a> {
    pub layout: &'a Layout,
    pub sizes: &'a [u64],
    pub mirror: Mirror,
    /// Ticks trees with memory again (their statuses depend on the ticks before).
    pub again: Ticker,
    values: Vec<Option<bool>>,
}

impl<'a> Follow<'a> {
    pub fn new(layout: &'a Layout, sizes: &'a [u64]) -> Follow<'a> {
        Follow {
            layout,
            sizes,
            mirror: Mirror::new(layout),
            again: Ticker::new(),
            values: Vec::new(),
        }
    }
}

impl<W: World> Watch<W> for Follow<'_> {
    fn decided(&mut self, run: &Run<W>, t: u32, d: &Decision<W::Control>) {
        let m = run.mission;
        if t == 0 {
            self.mirror.reset();
            self.again = Ticker::new();
        }
        self.values.clear();
        self.values
            .extend((0..m.conditions.len() as u32).map(|c| run.evaluated(CondId(c))));
        let statuses = tick_statuses(
            &m.tree,
            self.sizes,
            &mut self.again,
            &self.values,
            d.chosen.map(|(a, _)| a),
            run.succeeded(),
        );
        self.mirror.tick(self.layout, &statuses);
    }
}

/// The episode being served: which it is, and what runs it again (a client that connects
/// mid-episode is shown the statuses of every tick before, which the run keeps only while
/// watched: an unwatched run does no more than ask whether anyone is connected).
pub(super) struct Episode<'a> {
    pub config: &'a str,
    pub index: usize,
    pub policies: Option<&'a [Option<Policy>]>,
    pub pick: Pick,
    pub seed: u64,
}

/// The watcher that serves each tick: statuses, the blackboard, then the pause the tick rate asks.
pub(super) struct Serve<'a> {
    pub live: &'a Live,
    pub follow: Follow<'a>,
    pub episode: Episode<'a>,
    /// Whether `follow` has seen every tick of this episode so far.
    pub synced: bool,
    pub buffer: Vec<u8>,
    /// When the next tick is due (paced runs).
    pub due: Option<Instant>,
    pub slots: &'a [String],
}

impl<W: World> Watch<W> for Serve<'_> {
    fn decided(&mut self, run: &Run<W>, t: u32, d: &Decision<W::Control>) {
        let m = run.mission;
        if t == 0 {
            self.synced = true;
        }
        if self.live.server.watched() {
            if !self.synced && t > 0 {
                // The ticks before this one again, from the episode's own seeds: the same ticks.
                let e = &self.episode;
                nth_episode(
                    m,
                    e.policies,
                    e.pick,
                    e.seed,
                    e.index,
                    t - 1,
                    &mut self.follow,
                );
            }
            self.synced = true;
            Watch::<W>::decided(&mut self.follow, run, t, d);
            self.follow
                .layout
                .buffer(&self.follow.mirror.codes, &mut self.buffer);
            let ran = d.chosen.map(|(a, _)| a);
            let sensors = run.world.sensors();
            let mut bb = Map::new();
            bb.insert("configuration".into(), json!(self.episode.config));
            bb.insert("episode".into(), json!(self.episode.index));
            bb.insert("tick".into(), json!(t));
            bb.insert(
                "running".into(),
                json!(ran.map(|a| m.action_name(a)).unwrap_or("")),
            );
            for (k, v) in self.slots.iter().zip(sensors) {
                bb.insert(k.clone(), json!(v));
            }
            for (n, e) in m.condition_names.iter().zip(&m.conditions) {
                bb.insert(n.clone(), json!(e.holds(sensors)));
            }
            let buffer = &self.buffer;
            self.live.server.publish(|s| {
                s.status.clone_from(buffer);
                s.blackboards = vec![(String::new(), Value::Object(bb))];
            });
        } else {
            self.synced = false;
        }
        if self.live.tick_rate > 0.0 {
            let period = Duration::from_secs_f64(1.0 / self.live.tick_rate);
            let now = Instant::now();
            let due = self
                .due
                .map_or(now + period, |d| d.max(now - period) + period);
            // In slices, so that Ctrl-C ends the pause at once (the episode then runs out
            // unpaced, and the run stops with its error).
            while !crate::interrupt::requested() {
                let left = due.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    break;
                }
                std::thread::sleep(left.min(Duration::from_millis(50)));
            }
            self.due = Some(due);
        }
    }
}

/// No episode holds the stage.
pub(super) const FREE: usize = usize::MAX;

/// Unpaced, the served configuration's episodes run in parallel as any other's, and the one shown
/// is whichever episode finds the stage free as it starts: it holds it to its end.
pub(super) struct Staged<'a> {
    pub serve: Serve<'a>,
    pub stage: &'a AtomicUsize,
    pub held: bool,
}

impl<W: World> Watch<W> for Staged<'_> {
    fn decided(&mut self, run: &Run<W>, t: u32, d: &Decision<W::Control>) {
        if t == 0 {
            let me = self.serve.episode.index;
            self.held = (self.stage)
                .compare_exchange(FREE, me, Ordering::AcqRel, Ordering::Acquire)
                .is_ok();
        }
        if self.held {
            Watch::<W>::decided(&mut self.serve, run, t, d);
        }
    }
}

impl Drop for Staged<'_> {
    fn drop(&mut self) {
        if self.held {
            self.stage.store(FREE, Ordering::Release);
        }
    }
}
