//! The checker: resolves names, types expressions and validates learn blocks, turning the ASTs of
//! the loaded files into an [`ir::Program`]. Each pass collects all of its errors.

use crate::diag::{did_you_mean, Diag};
use crate::ir::{self, ActionId, CondId, Learned, Program, RlConfig};
use crate::load::Loaded;
use crate::source::Span;
use crate::syntax::ast::{self, Item};
use crate::world::{Param, SkillRef, Ty, Vocabulary};
use std::collections::HashMap;

mod settings;

/// Checks the loaded files. `None` when errors leave no program to build (diagnostics say why).
/// `worlds` are the vocabularies of the worlds a `world` line may name.
pub fn check(
    loaded: &Loaded,
    worlds: &[&'static Vocabulary],
    diags: &mut Vec<Diag>,
) -> Option<Program> {
    let root_ast = &loaded.files.iter().find(|(id, _)| *id == loaded.root)?.1;
    let vocab = world_of(loaded, worlds, diags)?;
    let imports_failed = loaded.imports_failed;
    let mut cx = Cx {
        vocab,
        imports_failed,
        loaded,
        diags,
        conds: HashMap::new(),
        actions: HashMap::new(),
    };
    let conditions = cx.conditions();
    let actions = cx.actions();
    let goals = cx.goals(root_ast);
    let learned = cx.learn(root_ast);
    cx.misplaced();
    let (conditions, actions) = (conditions?, actions?);
    Some(Program {
        world: vocab,
        conditions,
        actions,
        goals: goals?,
        learned: learned?,
    })
}

/// The world the root declares; every imported file must declare the same one.
fn world_of(
    loaded: &Loaded,
    worlds: &[&'static Vocabulary],
    diags: &mut Vec<Diag>,
) -> Option<&'static Vocabulary> {
    let names: Vec<&str> = worlds.iter().map(|w| w.name).collect();
    let mut root_world = None;
    for (id, ast) in &loaded.files {
        let decls: Vec<&ast::Ident> = ast
            .items
            .iter()
            .filter_map(|i| match i {
                Item::World(w) => Some(w),
                _ => None,
            })
            .collect();
        match decls.as_slice() {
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
    let root = root_world?;
    let Some(vocab) = worlds.iter().copied().find(|w| w.name == root.name) else {
        let mut d = Diag::error("E0010", root.span, format!("unknown world `{}`", root.name))
            .label("no registered world has this name");
        d = match did_you_mean(&root.name, names.iter().copied()) {
            Some(m) => d.hint(format!("did you mean `{m}`?")),
            None => d.hint(format!(
                "the registered worlds are: {}; a world written in Python is registered by importing its module (which calls `btc.register_world`) before compiling (python/README.md), one in Rust as docs/your-own-world.md says",
                names.join(", ")
            )),
        };
        diags.push(d);
        return None;
    };
    let mut ok = true;
    for (id, ast) in &loaded.files {
        for item in &ast.items {
            if let Item::World(w) = item {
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
    diags: &'a mut Vec<Diag>,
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
}

impl Defined {
    fn noun(self) -> &'static str {
        match self {
            Defined::Condition => "condition",
            Defined::Action => "action",
            Defined::Config => "config",
            Defined::LearnedAction => "learned action",
            Defined::Setting => "setting",
        }
    }
}

/// E0030: `name` defined again, `first` where it was first.
fn duplicate(what: Defined, name: &ast::Ident, first: Span) -> Diag {
    let noun = what.noun();
    let hint = match what {
        Defined::Condition | Defined::Action => {
            format!("rename one of them: {noun} names are unique across a tree and its imports")
        }
        Defined::Setting => "remove one of them: a setting is given once per block".to_string(),
        Defined::Config | Defined::LearnedAction => {
            format!("rename or remove one of them: {noun} names are unique within a `learn` block")
        }
    };
    Diag::error(
        "E0030",
        name.span,
        format!("duplicate {noun} `{}`", name.name),
    )
    .label("defined again here")
    .secondary(first, "first defined here")
    .hint(hint)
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
        for item in items(self.loaded) {
            let Item::Condition(c) = item else { continue };
            if let Some(&(_, first)) = self.conds.get(c.name.name.as_str()) {
                self.duplicate(Defined::Condition, &c.name, first);
                ok = false;
                continue;
            }
            let id = CondId(self.conds.len() as u32);
            self.conds.insert(&c.name.name, (id, c.name.span));
            let span = c.expr.span();
            let source = self.loaded.sources.get(c.written.file).text[c.written.range()]
                .trim_end()
                .to_string();
            match self.expr(&c.expr) {
                Some((expr, Ty::Bool)) => out.push(ir::Condition {
                    name: c.name.name.clone(),
                    expr,
                    source,
                    span: c.name.span,
                }),
                Some((_, Ty::Num)) => {
                    ok = false;
                    self.diags.push(
                        Diag::error(
                            "E0050",
                            span,
                            format!("condition `{}` is a number, not a truth value", c.name.name),
                        )
                        .label("this expression is a number")
                        .secondary(c.name.span, "a condition must be true or false")
                        .hint("compare it, e.g. `dist(fire) > 2`"),
                    );
                }
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn expr(&mut self, e: &ast::Expr) -> Option<(ir::Expr, Ty)> {
        use ir::Expr as I;
        match e {
            ast::Expr::Number(v, _) => Some((I::Const(*v), Ty::Num)),
            ast::Expr::Bool(v, _) => Some((I::Const(if *v { 1.0 } else { 0.0 }), Ty::Bool)),
            ast::Expr::Sensor { name, args, span } => self.sensor(name, args.as_deref(), *span),
            ast::Expr::Unary { ops, operand } => {
                let (mut x, mut ty) = self.expr(operand)?;
                for (op, span) in ops.iter().rev() {
                    let (want, wrap): (Ty, fn(Box<I>) -> I) = match op {
                        ast::UnOp::Not => (Ty::Bool, I::Not),
                        ast::UnOp::Neg => (Ty::Num, I::Neg),
                    };
                    if ty != want {
                        let sym = if want == Ty::Bool { "!" } else { "-" };
                        self.type_error(
                            operand.span(),
                            ty,
                            want,
                            *span,
                            &format!("`{sym}` needs a {want}"),
                        );
                        return None;
                    }
                    x = wrap(Box::new(x));
                    ty = want;
                }
                Some((x, ty))
            }
            ast::Expr::Sum { first, rest } => {
                let mut acc = self.num_operand(first, "`+` and `-`");
                for (op, e) in rest {
                    let r = self.num_operand(e, "`+` and `-`");
                    acc = match (acc, r) {
                        (Some(l), Some(r)) => Some(match op {
                            ast::SumOp::Add => I::Add(Box::new(l), Box::new(r)),
                            ast::SumOp::Sub => I::Sub(Box::new(l), Box::new(r)),
                        }),
                        _ => None,
                    };
                }
                Some((acc?, Ty::Num))
            }
            ast::Expr::Cmp {
                lhs,
                op,
                op_span,
                rhs,
            } => {
                let l = self.expr(lhs);
                let r = self.expr(rhs);
                let ((l, lt), (r, rt)) = (l?, r?);
                let op = match op {
                    ast::CmpOp::Lt => ir::Cmp::Lt,
                    ast::CmpOp::Le => ir::Cmp::Le,
                    ast::CmpOp::Gt => ir::Cmp::Gt,
                    ast::CmpOp::Ge => ir::Cmp::Ge,
                    ast::CmpOp::Eq => ir::Cmp::Eq,
                    ast::CmpOp::Ne => ir::Cmp::Ne,
                };
                let ordering = !matches!(op, ir::Cmp::Eq | ir::Cmp::Ne);
                if ordering {
                    for (t, side) in [(lt, lhs), (rt, rhs)] {
                        if t != Ty::Num {
                            self.type_error(
                                side.span(),
                                t,
                                Ty::Num,
                                *op_span,
                                "ordering compares numbers",
                            );
                            return None;
                        }
                    }
                } else if lt != rt {
                    self.type_error(
                        rhs.span(),
                        rt,
                        lt,
                        lhs.span(),
                        "both sides of `==` and `!=` must have one type",
                    );
                    return None;
                }
                Some((I::Cmp(op, Box::new(l), Box::new(r)), Ty::Bool))
            }
            ast::Expr::And(es) | ast::Expr::Or(es) => {
                let what = if matches!(e, ast::Expr::And(_)) {
                    "`&&`"
                } else {
                    "`||`"
                };
                let parts: Vec<Option<I>> = es.iter().map(|x| self.bool_operand(x, what)).collect();
                let parts: Option<Vec<I>> = parts.into_iter().collect();
                let parts = parts?;
                Some((
                    if matches!(e, ast::Expr::And(_)) {
                        I::And(parts)
                    } else {
                        I::Or(parts)
                    },
                    Ty::Bool,
                ))
            }
        }
    }

    fn num_operand(&mut self, e: &ast::Expr, what: &str) -> Option<ir::Expr> {
        let (x, t) = self.expr(e)?;
        if t != Ty::Num {
            self.type_error(
                e.span(),
                t,
                Ty::Num,
                e.span(),
                &format!("{what} work on numbers"),
            );
            return None;
        }
        Some(x)
    }

    fn bool_operand(&mut self, e: &ast::Expr, what: &str) -> Option<ir::Expr> {
        let (x, t) = self.expr(e)?;
        if t != Ty::Bool {
            self.type_error(
                e.span(),
                t,
                Ty::Bool,
                e.span(),
                &format!("{what} joins truth values"),
            );
            return None;
        }
        Some(x)
    }

    fn type_error(&mut self, at: Span, found: Ty, want: Ty, because: Span, why: &str) {
        let hint = match want {
            Ty::Bool => "compare the number, e.g. `hunger < 10`",
            Ty::Num => "a truth value cannot be ordered or added; use `!`, `&&`, `||` or `==`",
        };
        let mut d = Diag::error(
            "E0050",
            at,
            format!("type error: expected a {want}, found a {found}"),
        )
        .label(format!("this is a {found}"))
        .hint(hint);
        if because != at {
            d = d.secondary(because, why.to_string());
        }
        self.diags.push(d);
    }

    fn sensor(
        &mut self,
        name: &ast::Ident,
        args: Option<&[ast::Ident]>,
        span: Span,
    ) -> Option<(ir::Expr, Ty)> {
        let v = self.vocab;
        let Some((idx, spec)) = v.sensor(&name.name) else {
            let mut d = Diag::error(
                "E0042",
                name.span,
                format!("unknown sensor `{}`", name.name),
            )
            .label(format!("world `{}` has no such sensor", v.name));
            if let Some(&(_, def)) = self.conds.get(name.name.as_str()) {
                d = d
                    .secondary(def, "this is a condition, not a sensor")
                    .hint("conditions are built from sensors; repeat its expression here");
            } else if let Some(m) = did_you_mean(&name.name, v.sensors.iter().map(|s| s.name)) {
                d = d.hint(format!("did you mean `{m}`?"));
            } else {
                let all: Vec<&str> = v.sensors.iter().map(|s| s.name).collect();
                d = d.hint(format!("the sensors are: {}", all.join(", ")));
            }
            self.diags.push(d);
            return None;
        };
        let arg = self.argument(spec.name, spec.param, args, span, "sensor")?;
        Some((ir::Expr::Read(v.slot(idx, arg)), spec.ty))
    }

    /// Resolves the parenthesised argument of a sensor or skill to an index into its parameter list.
    fn argument(
        &mut self,
        what: &str,
        param: Param,
        args: Option<&[ast::Ident]>,
        span: Span,
        kind: &str,
    ) -> Option<usize> {
        let v = self.vocab;
        let choices = v.params(param);
        let usage = match param {
            Param::None if kind == "sensor" => format!("`{what}`"),
            Param::None => format!("`{what}()`"),
            _ => format!("`{what}(X)` with X one of {}", choices.join(", ")),
        };
        let args_ok = match (param, args) {
            (Param::None, None) => kind == "sensor",
            (Param::None, Some(a)) => a.is_empty() && kind == "skill",
            (_, Some([_])) => true,
            _ => false,
        };
        if !args_ok {
            self.diags.push(
                Diag::error("E0044", span, format!("wrong arguments to {kind} `{what}`"))
                    .label("not how this is called")
                    .hint(format!("write {usage}")),
            );
            return None;
        }
        let Some([arg]) = args else { return Some(0) };
        if param == Param::None {
            return Some(0);
        }
        match choices.iter().position(|c| *c == arg.name) {
            Some(i) => Some(i),
            None => {
                let what_kind = v.param_kind(param);
                let article = if what_kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
                    "an"
                } else {
                    "a"
                };
                let mut d = Diag::error(
                    "E0044",
                    arg.span,
                    format!("unknown {what_kind} `{}`", arg.name),
                )
                .label(format!("`{what}` takes {article} {what_kind}"));
                d = match did_you_mean(&arg.name, choices.iter().copied()) {
                    Some(m) => d.hint(format!("did you mean `{m}`?")),
                    None => d.hint(format!("write {usage}")),
                };
                self.diags.push(d);
                None
            }
        }
    }

    fn cond_ref(&mut self, name: &ast::Ident) -> Option<CondId> {
        if let Some(&(id, _)) = self.conds.get(name.name.as_str()) {
            return Some(id);
        }
        if self.imports_failed {
            // Most likely declared in the file that could not be imported: that error says so.
            return None;
        }
        let mut d = Diag::error(
            "E0040",
            name.span,
            format!("unknown condition `{}`", name.name),
        )
        .label("no condition has this name");
        let names: Vec<&str> = self.conds.keys().copied().collect();
        d = match did_you_mean(&name.name, names) {
            Some(m) => {
                let def = self.conds[m].1;
                d.secondary(def, format!("`{m}` is defined here"))
                    .hint(format!("did you mean `{m}`?"))
            }
            None => d.hint(format!("declare it: `condition {} = ...`", name.name)),
        };
        self.diags.push(d);
        None
    }

    fn actions(&mut self) -> Option<Vec<ir::Action>> {
        let mut out = Vec::new();
        let mut ok = true;
        for item in items(self.loaded) {
            let Item::Action(a) = item else { continue };
            if let Some(&(_, first)) = self.actions.get(a.name.name.as_str()) {
                self.duplicate(Defined::Action, &a.name, first);
                ok = false;
                continue;
            }
            self.actions.insert(
                &a.name.name,
                (ActionId(self.actions.len() as u32), a.name.span),
            );
            let pre: Vec<Option<(CondId, Span)>> = a
                .pre
                .iter()
                .map(|p| self.cond_ref(p).map(|c| (c, p.span)))
                .collect();
            let post: Vec<Option<CondId>> = a.post.iter().map(|p| self.cond_ref(p)).collect();
            // First listing of each name: a map, so that long lists cost linear time.
            let mut listed: HashMap<&str, &ast::Ident> = HashMap::new();
            for p in &a.pre {
                let first = *listed.entry(p.name.as_str()).or_insert(p);
                if !std::ptr::eq(first, p) {
                    let q = first;
                    self.diags.push(
                        Diag::warning(
                            "W0031",
                            p.span,
                            format!("precondition `{}` is listed twice", p.name),
                        )
                        .label("listed again here")
                        .secondary(q.span, "first listed here")
                        .hint("remove the repetition"),
                    );
                }
            }
            if a.post.is_empty() {
                ok = false;
                self.diags.push(
                    Diag::error("E0060", a.name.span, format!("action `{}` has no postcondition", a.name.name))
                        .label("this action achieves nothing")
                        .hint("add `post: CONDITION`: backward chaining only uses an action for what it achieves"),
                );
            }
            let skill = match a.run.as_slice() {
                [] => {
                    self.diags.push(
                        Diag::error("E0061", a.name.span, format!("action `{}` has no `run:` skill", a.name.name))
                            .label("nothing controls this action")
                            .hint("add e.g. `run: approach(cow)`; a learned action's skill is its fallback"),
                    );
                    None
                }
                [call, rest @ ..] => {
                    for extra in rest {
                        self.diags.push(
                            Diag::error("E0030", extra.span, "an action has one `run:` skill")
                                .label("second skill here")
                                .secondary(call.span, "first skill here")
                                .hint("remove one of them"),
                        );
                    }
                    if !rest.is_empty() {
                        ok = false;
                    }
                    self.skill(call)
                }
            };
            let (Some(pre), Some(post), Some(skill)) = (
                pre.into_iter().collect::<Option<Vec<_>>>(),
                post.into_iter().collect::<Option<Vec<_>>>(),
                skill,
            ) else {
                ok = false;
                continue;
            };
            out.push(ir::Action {
                name: a.name.name.clone(),
                pre,
                post,
                skill,
                span: a.name.span,
            });
        }
        ok.then_some(out)
    }

    fn skill(&mut self, call: &ast::Call) -> Option<SkillRef> {
        let v = self.vocab;
        let Some((idx, spec)) = v.skill(&call.name.name) else {
            let mut d = Diag::error(
                "E0043",
                call.name.span,
                format!("unknown skill `{}`", call.name.name),
            )
            .label(format!("world `{}` has no such skill", v.name));
            d = match did_you_mean(&call.name.name, v.skills.iter().map(|s| s.name)) {
                Some(m) => d.hint(format!("did you mean `{m}`?")),
                None => {
                    let all: Vec<&str> = v.skills.iter().map(|s| s.name).collect();
                    d.hint(format!("the skills are: {}", all.join(", ")))
                }
            };
            self.diags.push(d);
            return None;
        };
        let arg = self.argument(spec.name, spec.param, Some(&call.args), call.span, "skill")?;
        Some(SkillRef {
            skill: idx as u16,
            arg: arg as u16,
        })
    }

    fn goals(&mut self, root: &ast::Ast) -> Option<Vec<(CondId, Span)>> {
        let mut goals = Vec::new();
        // Where each goal was first listed: a map, so that long goal lists cost linear time.
        let mut first_listed: HashMap<CondId, Span> = HashMap::new();
        let mut ok = true;
        for item in &root.items {
            let Item::Goal(gs) = item else { continue };
            for g in gs {
                match self.cond_ref(g) {
                    Some(c) => {
                        if let Some(&first) = first_listed.get(&c) {
                            self.diags.push(
                                Diag::warning(
                                    "W0031",
                                    g.span,
                                    format!("goal `{}` is listed twice", g.name),
                                )
                                .label("listed again here")
                                .secondary(first, "first listed here")
                                .hint("goals are checked in order; the repetition adds nothing"),
                            );
                        } else {
                            first_listed.insert(c, g.span);
                            goals.push((c, g.span));
                        }
                    }
                    None => ok = false,
                }
            }
        }
        // A file with neither goals nor `learn` blocks is an action table: it checks alone. A tree
        // that learns needs goals to chain the learned actions into.
        let learns = root.items.iter().any(|i| matches!(i, Item::Learn(_)));
        if goals.is_empty() && ok && learns {
            let at = Span::new(self.loaded.root, 0, 0);
            self.diags.push(
                Diag::error("E0083", at, "no goals")
                    .label("this tree has nothing to achieve")
                    .hint("add `goal CONDITION, ...` in priority order (an action table meant for import is compiled through a tree that uses it)"),
            );
            ok = false;
        }
        ok.then_some(goals)
    }

    /// Goals and learn blocks belong to the tree being compiled, not to imported action tables.
    fn misplaced(&mut self) {
        for (id, ast) in &self.loaded.files {
            if *id == self.loaded.root {
                continue;
            }
            for item in &ast.items {
                let span = match item {
                    Item::Goal(gs) => gs[0].span,
                    Item::Learn(l) => l.span,
                    _ => continue,
                };
                self.diags.push(
                    Diag::error(
                        "E0084",
                        span,
                        "goals and `learn` blocks belong in the tree file",
                    )
                    .label("found in an imported action table")
                    .hint("move this into the `.bts` file that imports this one"),
                );
            }
        }
    }

    fn learn(&mut self, root: &ast::Ast) -> Option<Vec<Learned>> {
        let blocks: Vec<&ast::LearnDecl> = root
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Learn(l) => Some(l),
                _ => None,
            })
            .collect();
        let mut ok = true;
        let mut learned: Vec<Learned> = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for block in blocks {
            let mut base = RlConfig::defaults("default", self.vocab);
            let checked = settings::check(self.vocab, &block.settings, self.diags);
            ok &= checked.ok;
            settings::apply(&mut base, &checked.assigns);
            let mut configs = Vec::new();
            let mut config_names: HashMap<&str, Span> = HashMap::new();
            for c in &block.configs {
                let name = c.name.name.as_str();
                if name == crate::options::ALL || name == crate::options::SCRIPTED {
                    self.diags.push(
                        Diag::error(
                            "E0088",
                            c.name.span,
                            format!("a configuration cannot be called `{name}`"),
                        )
                        .label("a name `--config` reserves")
                        .hint(format!(
                            "`--config {}` runs every configuration and `--config {}` every action on its scripted skill; choose another name",
                            crate::options::ALL,
                            crate::options::SCRIPTED
                        )),
                    );
                    ok = false;
                    continue;
                }
                if let Some(&first) = config_names.get(name) {
                    self.duplicate(Defined::Config, &c.name, first);
                    ok = false;
                    continue;
                }
                config_names.insert(&c.name.name, c.name.span);
                // Checked once, here, for every action the configuration applies to.
                let checked = settings::check(self.vocab, &c.settings, self.diags);
                ok &= checked.ok;
                configs.push((c, checked.assigns));
            }
            if block.actions.is_empty() {
                ok = false;
                self.diags.push(
                    Diag::error("E0085", block.span, "`learn` block selects no action")
                        .label("nothing to train")
                        .hint("add `action NAME` for each action to train"),
                );
            }
            for la in &block.actions {
                if let Some(&first) = seen.get(la.name.name.as_str()) {
                    self.duplicate(Defined::LearnedAction, &la.name, first);
                    ok = false;
                    continue;
                }
                seen.insert(&la.name.name, la.name.span);
                let Some(&(id, _)) = self.actions.get(la.name.name.as_str()) else {
                    ok = false;
                    if self.imports_failed {
                        continue;
                    }
                    let names: Vec<&str> = self.actions.keys().copied().collect();
                    let mut d = Diag::error(
                        "E0041",
                        la.name.span,
                        format!("unknown action `{}`", la.name.name),
                    )
                    .label("no action has this name");
                    d = match did_you_mean(&la.name.name, names) {
                        Some(m) => d
                            .secondary(self.actions[m].1, format!("`{m}` is defined here"))
                            .hint(format!("did you mean `{m}`?")),
                        None => d.hint(
                            "learn blocks select actions declared with `action NAME { ... }`",
                        ),
                    };
                    self.diags.push(d);
                    continue;
                };
                let mut per_action = base.clone();
                let checked = settings::check(self.vocab, &la.settings, self.diags);
                ok &= checked.ok;
                settings::apply(&mut per_action, &checked.assigns);
                let mut out = Vec::new();
                if configs.is_empty() {
                    out.push(per_action);
                } else {
                    for (c, assigns) in &configs {
                        let mut cfg = per_action.clone();
                        cfg.name = c.name.name.clone();
                        settings::apply(&mut cfg, assigns);
                        out.push(cfg);
                    }
                }
                // Checked on the effective settings, whatever order and scope set them.
                for cfg in &out {
                    let p = &cfg.ppo;
                    if p.batch_size > p.n_steps {
                        ok = false;
                        self.diags.push(
                            Diag::error(
                                "E0081",
                                la.name.span,
                                format!(
                                    "invalid PPO settings for `{}` in configuration `{}`",
                                    la.name.name, cfg.name
                                ),
                            )
                            .label(format!(
                                "batch_size {} exceeds n_steps {}",
                                p.batch_size, p.n_steps
                            ))
                            .hint("a minibatch is drawn from one rollout of n_steps: batch_size must be at most n_steps"),
                        );
                    }
                }
                learned.push(Learned {
                    action: id,
                    configs: out,
                });
            }
        }
        ok.then_some(learned)
    }
}
