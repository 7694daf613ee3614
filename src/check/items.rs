//! Actions (their conditions, skill calls and arguments) and goals, and the items that belong only
//! in the tree file.

use super::{ground, Cx, Defined};
use crate::diag::{did_you_mean, Diag, Severity};
use crate::ir::{self, ActionId, CondId};
use crate::source::Span;
use crate::syntax::ast::{self, Item};
use crate::world::SkillRef;
use std::collections::HashMap;

impl<'a> Cx<'a> {
    pub(super) fn actions(&mut self) -> Option<Vec<ir::Action>> {
        let mut out = Vec::new();
        let mut ok = true;
        let grounded = self.grounded;
        for d in &grounded.actions {
            let a: &'a ast::ActionDecl = &d.decl;
            let grounding = match &d.role {
                ground::Role::Written => None,
                ground::Role::Representative => {
                    // Checked for what does not depend on its nouns; its conditions' names were
                    // checked with the parameters.
                    self.listed_twice(a);
                    if self.written_parts(a).is_none() {
                        self.failed_heads.insert(&a.name.name);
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
            if grounding.is_none() {
                self.listed_twice(a);
            }
            let skill = self.written_parts(a);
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
                grounding,
            });
        }
        ok.then_some(out)
    }

    /// W0031 for each precondition listed again.
    fn listed_twice(&mut self, a: &ast::ActionDecl) {
        // First listing of each name: a map, so that long lists cost linear time.
        let mut listed: HashMap<&str, &ast::Atom> = HashMap::new();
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
    }

    /// An action's postconditions present and its one skill, checked: the skill, or `None`
    /// (reported).
    fn written_parts(&mut self, a: &ast::ActionDecl) -> Option<SkillRef> {
        let mut ok = true;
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
                    Diag::error(
                        "E0061",
                        a.name.span,
                        format!("action `{}` has no `run:` skill", a.name.name),
                    )
                    .label("nothing controls this action")
                    .hint(
                        "add e.g. `run: approach(cow)`; a learned action's skill is its fallback",
                    ),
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
        skill.filter(|_| ok)
    }

    pub(super) fn skill(&mut self, call: &ast::Call) -> Option<SkillRef> {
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

    /// The root file's goals; with a `main` tree (its index), a tree that learns needs none.
    pub(super) fn goals(
        &mut self,
        root: &ast::Ast,
        main: Option<usize>,
    ) -> Option<Vec<(CondId, Span)>> {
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
                            self.diags
                                .push_with(Severity::Warning, "W0031", g.span, || {
                                    Diag::warning(
                                        "W0031",
                                        g.span,
                                        format!("goal `{}` is listed twice", g.name),
                                    )
                                    .label("listed again here")
                                    .secondary(first, "first listed here")
                                    .hint("goals are checked in order; the repetition adds nothing")
                                });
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
        if goals.is_empty() && ok && learns && main.is_none() {
            let at = Span::new(self.loaded.root, 0, 0);
            self.diags.push(
                Diag::error("E0083", at, "no goals")
                    .label("this tree has nothing to achieve")
                    .hint("add `goal CONDITION, ...` in priority order, or write the tree as `tree main { … }` (an action table meant for import is compiled through a tree that uses it)"),
            );
            ok = false;
        }
        ok.then_some(goals)
    }

    /// Goals and learn blocks belong to the tree being compiled, not to imported action tables.
    pub(super) fn misplaced(&mut self) {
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
}
