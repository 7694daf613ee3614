//! The checker: resolves names, types expressions and validates learn blocks, turning the ASTs of
//! the loaded files into an [`ir::Program`]. Each pass collects all of its errors.

use crate::diag::{did_you_mean, Diag, Diags};
use crate::ir::{self, ActionId, CondId, Program};
use crate::load::Loaded;
use crate::source::Span;
use crate::syntax::ast::{self, Item};
use crate::world::{Ty, Vocabulary};
use std::collections::HashMap;

mod expr;
mod ground;
mod items;
mod learn;
mod settings;
mod trees;
pub use trees::MAX_NODE_NUMBER;

/// Checks the loaded files. `None` when errors leave no program to build (diagnostics say why).
/// `worlds` are the vocabularies of the worlds a `world` line may name.
pub fn check(
    loaded: &Loaded,
    worlds: &[&'static Vocabulary],
    diags: &mut Diags,
) -> Option<Program> {
    let root_ast = &loaded.files.iter().find(|(id, _)| *id == loaded.root)?.1;
    let vocab = world_of(loaded, worlds, diags)?;
    let imports_failed = loaded.imports_failed;
    let grounded = ground::ground(loaded, vocab, diags);
    let mut cx = Cx {
        vocab,
        imports_failed,
        loaded,
        grounded: &grounded,
        failed_heads: std::collections::HashSet::new(),
        diags,
        conds: HashMap::new(),
        actions: HashMap::new(),
    };
    let conditions = cx.conditions();
    let actions = cx.actions();
    let first_goal = root_ast.items.iter().find_map(|i| match i {
        Item::Goal(gs) => gs.first().map(|g| g.span),
        _ => None,
    });
    let trees = match (&conditions, &actions) {
        (Some(_), Some(_)) => cx.trees(first_goal),
        _ => None,
    };
    let main = trees.as_ref().and_then(|t| t.1);
    let goals = cx.goals(root_ast, main);
    let learned = cx.learn(root_ast);
    cx.misplaced();
    let (conditions, actions) = (conditions?, actions?);
    let (trees, main) = trees?;
    Some(Program {
        world: vocab,
        conditions,
        actions,
        goals: goals?,
        learned: learned?,
        trees,
        main,
    })
}

/// The world the root declares; every imported file must declare the same one.
fn world_of(
    loaded: &Loaded,
    worlds: &[&'static Vocabulary],
    diags: &mut Diags,
) -> Option<&'static Vocabulary> {
    let names: Vec<&str> = worlds.iter().map(|w| w.name).collect();
    let mut root_world = None;
    for (id, ast) in &loaded.files {
        let decls: Vec<&ast::Ident> = ast
            .items
            .iter()
            .filter_map(|i| match i {
                Item::World(w) => Some(&w.name),
                _ => None,
            })
            .collect();
        match decls.as_slice() {
            // A BT.CPP file holds trees only, read in the world of the file that uses it.
            [] if ast.format == ast::SourceFormat::BtcppXml => {}
            [] if !ast.items.is_empty() => diags.push(
                Diag::error("E0012", Span::new(*id, 0, 0), "missing `world` declaration")
                    .label("this file does not say which world it targets")
                    .hint(format!(
                        "add `world NAME` at the top, NAME one of: {}",
                        names.join(", ")
                    )),
            ),
            [] => {}
            [first, rest @ ..] => {
                for w in rest {
                    diags.push(
                        Diag::error("E0030", w.span, "duplicate `world` declaration")
                            .label("declared again here")
                            .secondary(first.span, "first declared here")
                            .hint("a file targets one world: remove this line"),
                    );
                }
                if *id == loaded.root {
                    root_world = Some(*first);
                }
            }
        }
    }
    let root_is_xml = loaded
        .files
        .iter()
        .any(|(id, a)| *id == loaded.root && a.format == ast::SourceFormat::BtcppXml);
    if root_is_xml {
        diags.push(
            Diag::error("E0097", Span::new(loaded.root, 0, 0), "a BehaviorTree.CPP file names no world and no action table")
                .label("its leaves are names the table must define")
                .hint("`use \"tree.xml\"` in a .bts file that declares the world and imports the table, or `btc import tree.xml --table TABLE.bts -o tree.bts`"),
        );
        return None;
    }
    let root = root_world?;
    let Some(vocab) = worlds.iter().copied().find(|w| w.name == root.name) else {
        let mut d = Diag::error("E0010", root.span, format!("unknown world `{}`", root.name))
            .label("no registered world has this name");
        d = match did_you_mean(&root.name, names.iter().copied()) {
            Some(m) => d.hint(format!("did you mean `{m}`?")),
            None => d.hint(format!(
                "the registered worlds are: {}; a world written in Python is read from its file (`world NAME in \"FILE.py\"`), or registered by importing its module (which calls `btc.register_world`) before compiling (docs/python.md), one in Rust as docs/your-own-world.md says",
                names.join(", ")
            )),
        };
        diags.push(d);
        return None;
    };
    let mut ok = true;
    for (id, ast) in &loaded.files {
        for item in &ast.items {
            if let Item::World(ast::WorldDecl { name: w, .. }) = item {
                if *id != loaded.root && w.name != root.name {
                    ok = false;
                    diags.push(
                        Diag::error(
                            "E0011",
                            w.span,
                            format!("world `{}` does not match the importing tree's", w.name),
                        )
                        .label(format!("this file targets `{}`", w.name))
                        .secondary(root.span, format!("the tree targets `{}`", root.name))
                        .hint("an action table can only be used by trees of the same world"),
                    );
                }
            }
        }
    }
    ok.then_some(vocab)
}

struct Cx<'a> {
    vocab: &'static Vocabulary,
    /// An import could not be read (E0020, E0021): names it would have declared are not reported.
    imports_failed: bool,
    loaded: &'a Loaded,
    /// The condition and action declarations, parameterised ones made ground.
    grounded: &'a ground::Grounded<'a>,
    /// Parameterised items whose representative failed its check: their groundings are left
    /// out, and uses of them say nothing more.
    failed_heads: std::collections::HashSet<&'a str>,
    diags: &'a mut Diags,
    conds: HashMap<&'a str, (CondId, Span)>,
    actions: HashMap<&'a str, (ActionId, Span)>,
}

/// What a name defines, for E0030.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Defined {
    Condition,
    Action,
    Config,
    LearnedAction,
    Setting,
    Tree,
}

impl Defined {
    fn noun(self) -> &'static str {
        match self {
            Defined::Condition => "condition",
            Defined::Action => "action",
            Defined::Config => "config",
            Defined::LearnedAction => "learned action",
            Defined::Setting => "setting",
            Defined::Tree => "tree",
        }
    }
}

/// E0030: `name` defined again, `first` where it was first.
fn duplicate(what: Defined, name: &ast::Ident, first: Span) -> Diag {
    duplicate_at(what, &name.name, name.span, first)
}

fn duplicate_at(what: Defined, name: &str, at: Span, first: Span) -> Diag {
    let noun = what.noun();
    let hint = match what {
        Defined::Condition | Defined::Action | Defined::Tree => {
            format!("rename one of them: {noun} names are unique across a tree and its imports")
        }
        Defined::Setting => "remove one of them: a setting is given once per block".to_string(),
        Defined::Config | Defined::LearnedAction => {
            format!("rename or remove one of them: {noun} names are unique within a `learn` block")
        }
    };
    Diag::error("E0030", at, format!("duplicate {noun} `{name}`"))
        .label("defined again here")
        .secondary(first, "first defined here")
        .hint(hint)
}

fn not_a_truth_value(c: &ast::ConditionDecl) -> Diag {
    Diag::error(
        "E0050",
        c.expr.span(),
        format!("condition `{}` is a number, not a truth value", c.name.name),
    )
    .label("this expression is a number")
    .secondary(c.name.span, "a condition must be true or false")
    .hint("compare it, e.g. `dist(fire) > 2`")
}

fn items(loaded: &Loaded) -> impl Iterator<Item = &Item> {
    loaded.files.iter().flat_map(|(_, a)| a.items.iter())
}

impl<'a> Cx<'a> {
    fn duplicate(&mut self, what: Defined, name: &ast::Ident, first: Span) {
        self.diags.push(duplicate(what, name, first));
    }

    fn conditions(&mut self) -> Option<Vec<ir::Condition>> {
        let mut out = Vec::new();
        let mut ok = true;
        let grounded = self.grounded;
        for d in &grounded.conditions {
            let c: &'a ast::ConditionDecl = &d.decl;
            let grounding = match &d.role {
                ground::Role::Written => None,
                ground::Role::Representative => {
                    let checked = self.expr(&c.expr);
                    if let Some((_, Ty::Num)) = checked {
                        self.diags.push(not_a_truth_value(c));
                    }
                    if !matches!(checked, Some((_, Ty::Bool))) {
                        // Its error stands for all of its groundings'.
                        self.failed_heads.insert(&c.name.name);
                        ok = false;
                    }
                    continue;
                }
                ground::Role::Grounding(g) => {
                    if self.failed_heads.contains(g.head.as_str()) {
                        continue;
                    }
                    Some(g.clone())
                }
            };
            if let Some(&(_, first)) = self.conds.get(c.name.name.as_str()) {
                self.duplicate(Defined::Condition, &c.name, first);
                ok = false;
                continue;
            }
            let id = CondId(self.conds.len() as u32);
            self.conds.insert(&c.name.name, (id, c.name.span));
            let written =
                self.loaded.sources.get(c.written.file).text[c.written.range()].trim_end();
            let source = match &grounding {
                Some(g) => ground::substitute_text(written, &g.args),
                None => written.to_string(),
            };
            match self.expr(&c.expr) {
                Some((expr, Ty::Bool)) => out.push(ir::Condition {
                    name: c.name.name.clone(),
                    expr,
                    source,
                    span: c.name.span,
                    grounding,
                }),
                Some((_, Ty::Num)) => {
                    ok = false;
                    self.diags.push(not_a_truth_value(c));
                }
                None => ok = false,
            }
        }
        ok.then_some(out)
    }
}
