//! The analysis as one self-contained HTML file (`btc analyze --format html`) and the replay of
//! chosen episodes in it (`btc run --html` writes the replay alone): the page's script and style
//! are in the file, its data one JSON block; nothing is fetched.

use super::counts::{Analysis, Keys};
use crate::eval::{Episode, Watch};
use crate::ir::Program;
use crate::runtime::{Decision, Mission, Run};
use crate::tick::{FlatTree, NodeKind, Status};
use crate::world::{Shape, World};
use serde::Serialize;

/// A node of the tree as the report draws it: the unfolded tree (each use of a shared subtree
/// apart, as Groot2 draws it), or the shared tree where that would be too large.
#[derive(Debug, Serialize)]
pub struct TreeNode {
    pub parent: Option<usize>,
    /// `sequence`, `fallback`, `condition` or `action`.
    pub kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub learned: bool,
}

pub(crate) fn tree_nodes(p: &Program, tree: &FlatTree, keys: &Keys) -> Vec<TreeNode> {
    let node = |n: u32, parent: Option<usize>| {
        let (kind, name, learned) = match tree.kind_at(n) {
            inner @ (NodeKind::Sequence
            | NodeKind::Fallback
            | NodeKind::MemorySequence
            | NodeKind::MemoryFallback
            | NodeKind::Parallel { .. }
            | NodeKind::Decorator(_)) => (
                inner.spelling().expect("an inner node").keyword,
                None,
                false,
            ),
            NodeKind::Condition(c) => ("condition", Some(p.cond(c).name.clone()), false),
            NodeKind::Action(a) => (
                "action",
                Some(p.action(a).name.clone()),
                p.learned(a).is_some(),
            ),
        };
        TreeNode {
            parent,
            kind,
            name,
            learned,
        }
    };
    match &keys.unfolded {
        Some(u) => u.iter().map(|&(n, parent)| node(n, parent)).collect(),
        None => {
            // The shared tree: a node's parent is the first that holds it.
            let mut parent = vec![None; tree.len()];
            for n in 0..tree.len() as u32 {
                for k in tree.children_of(n) {
                    if parent[k as usize].is_none() && k != 0 {
                        parent[k as usize] = Some(n as usize);
                    }
                }
            }
            (0..tree.len() as u32)
                .map(|n| node(n, parent[n as usize]))
                .collect()
        }
    }
}

/// One episode as the page replays it.
#[derive(Debug, Serialize)]
pub struct Replay {
    pub config: String,
    pub episode: usize,
    /// `success`, `outcome` or `step limit`.
    pub ended: &'static str,
    pub steps: u32,
    /// The ticks past the first [`Recorder`] keeps, left out.
    pub ticks_left_out: u64,
    pub backdrop: Vec<Shape>,
    pub ticks: Vec<ReplayTick>,
}

#[derive(Debug, Serialize)]
pub struct ReplayTick {
    pub t: u32,
    pub action: Option<String>,
    /// Each tree node's status this tick, one letter a node: `R` running, `S` success, `F`
    /// failure, `.` not reached.
    pub status: String,
    /// Open ACC violations: the ACC and the action that broke it.
    pub open: Vec<(String, String)>,
    pub shapes: Vec<Shape>,
}

/// The most node statuses one replay keeps (ticks times nodes): about this many bytes of page.
const MAX_REPLAY_CELLS: usize = 4_000_000;

/// Records an episode for the page.
pub(crate) struct Recorder<'m, W: World> {
    mission: &'m Mission<W>,
    keys: &'m Keys,
    /// Ticks the tree again along the episode, for a tree with memory.
    again: crate::tick::Ticker,
    nodes: usize,
    backdrop: Vec<Shape>,
    ticks: Vec<ReplayTick>,
    left_out: u64,
}

impl<'m, W: World> Recorder<'m, W> {
    pub(crate) fn new(mission: &'m Mission<W>, keys: &'m Keys) -> Self {
        Recorder {
            mission,
            keys,
            again: crate::tick::Ticker::new(),
            nodes: keys.len(&mission.tree),
            backdrop: Vec::new(),
            ticks: Vec::new(),
            left_out: 0,
        }
    }

    pub(crate) fn finish(self, config: &str, episode: usize, ep: &Episode) -> Replay {
        Replay {
            config: config.to_string(),
            episode,
            ended: match (ep.success, ep.died) {
                (true, _) => "success",
                (false, true) => "outcome",
                (false, false) => "step limit",
            },
            steps: ep.steps,
            ticks_left_out: self.left_out,
            backdrop: self.backdrop,
            ticks: self.ticks,
        }
    }
}

impl<W: World> Watch<W> for Recorder<'_, W> {
    fn decided(&mut self, run: &Run<W>, t: u32, d: &Decision<W::Control>) {
        if t == 0 {
            run.world.backdrop(&mut self.backdrop);
        }
        if (self.ticks.len() + 1) * self.nodes.max(1) > MAX_REPLAY_CELLS {
            self.left_out += 1;
            return;
        }
        let m = self.mission;
        let ran = d.chosen.map(|(a, _)| a);
        let mut status = vec![b'.'; self.nodes];
        self.keys.replay(&mut self.again, run, ran, |node, _, st| {
            if let Some(s) = status.get_mut(node) {
                *s = match st {
                    Status::Running => b'R',
                    Status::Success => b'S',
                    Status::Failure => b'F',
                };
            }
        });
        let mut shapes = Vec::new();
        run.world.shapes(&mut shapes);
        self.ticks.push(ReplayTick {
            t,
            action: ran.map(|a| m.action_name(a).to_string()),
            status: String::from_utf8(status).expect("status letters are ASCII"),
            open: run
                .open_violations()
                .iter()
                .map(|&(c, a)| {
                    (
                        m.condition_names[c.0 as usize].clone(),
                        m.action_name(a).to_string(),
                    )
                })
                .collect(),
            shapes,
        });
    }
}

/// The page's data: the analysis (absent for `btc run --html`) and the replays.
#[derive(Serialize)]
struct PageData<'a> {
    title: String,
    world: &'a str,
    tree: &'a [TreeNode],
    analysis: Option<&'a Analysis>,
    replays: &'a [Replay],
}

const PAGE: &str = include_str!("page.html");

/// The HTML report: the analysis's tree and tables, and the replays.
pub fn report(a: &Analysis, replays: &[Replay]) -> String {
    page(&PageData {
        title: format!("btc analyze: {} scenario {}", a.world, a.scenario),
        world: &a.world,
        tree: &a.tree,
        analysis: Some(a),
        replays,
    })
}

/// The replay alone (`btc run --html`).
pub fn replay_page(world: &str, scenario: &str, tree: &[TreeNode], replays: &[Replay]) -> String {
    page(&PageData {
        title: format!("btc run: {world} scenario {scenario}"),
        world,
        tree,
        analysis: None,
        replays,
    })
}

fn page(d: &PageData) -> String {
    let json = serde_json::to_string(d).expect("the page's data serialises");
    // Inside <script>, `</` could end the element: JSON lets `\/` stand for `/`.
    let json = json.replace("</", "<\\/");
    let title = d
        .title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    // Split once, so that nothing in the title or the data is taken for a placeholder.
    let (head, rest) = PAGE.split_once("{{TITLE}}").expect("the page has a title");
    let (mid, tail) = rest.split_once("{{DATA}}").expect("the page has its data");
    format!("{head}{title}{mid}{json}{tail}")
}
