//! `learn` blocks: the learned actions, their configurations and each configuration's settings
//! (through the settings table), into [`ir::Learned`].

use super::{settings, Cx, Defined};
use crate::diag::{did_you_mean, Diag};
use crate::ir::{Learned, RlConfig, Shaping};
use crate::source::Span;
use crate::syntax::ast::{self, Item};
use crate::world::Ty;
use std::collections::HashMap;

impl<'a> Cx<'a> {
    pub(super) fn learn(&mut self, root: &ast::Ast) -> Option<Vec<Learned>> {
        let blocks: Vec<&ast::LearnDecl> = root
            .items
            .iter()
            .filter_map(|i| match i {
                Item::Learn(l) => Some(&**l),
                _ => None,
            })
            .collect();
        let mut ok = true;
        let mut learned: Vec<Learned> = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for block in blocks {
            // Scenario files are named relative to the file the block is in, as `use` paths are.
            let folder = self.loaded.sources.get(block.span.file).path.parent();
            let folder = folder.unwrap_or(std::path::Path::new("")).to_path_buf();
            let mut base = RlConfig::defaults("default", self.vocab);
            let checked = settings::check(self.vocab, &folder, &block.settings, self.diags);
            ok &= checked.ok;
            settings::apply(&mut base, &checked.assigns);
            let (shaping, fine) = self.shaping(&block.settings);
            ok &= fine;
            if shaping.is_some() {
                base.shaping = shaping;
            }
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
                let checked = settings::check(self.vocab, &folder, &c.settings, self.diags);
                ok &= checked.ok;
                let (shaping, fine) = self.shaping(&c.settings);
                ok &= fine;
                configs.push((c, checked.assigns, shaping));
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
                    self.diags.push(super::duplicate_at(
                        Defined::LearnedAction,
                        &la.name.name,
                        la.name.span,
                        first,
                    ));
                    ok = false;
                    continue;
                }
                seen.insert(&la.name.name, la.name.span);
                let Some(&(id, _)) = self.actions.get(la.name.name.as_str()) else {
                    ok = false;
                    if self.imports_failed || !la.name.args.is_empty() {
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
                let checked = settings::check(self.vocab, &folder, &la.settings, self.diags);
                ok &= checked.ok;
                settings::apply(&mut per_action, &checked.assigns);
                let (shaping, fine) = self.shaping(&la.settings);
                ok &= fine;
                if shaping.is_some() {
                    per_action.shaping = shaping;
                }
                let mut out = Vec::new();
                if configs.is_empty() {
                    out.push(per_action);
                } else {
                    for (c, assigns, shaping) in &configs {
                        let mut cfg = per_action.clone();
                        cfg.name = c.name.name.clone();
                        settings::apply(&mut cfg, assigns);
                        if shaping.is_some() {
                            cfg.shaping = shaping.clone();
                        }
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
                    span: la.name.span,
                    configs: out,
                });
            }
        }
        ok.then_some(learned)
    }

    /// A scope's `shaping = EXPR`, checked as a condition's expression is and required to be a
    /// number; given twice in one scope is E0030. The second value is whether it checked.
    fn shaping(&mut self, s: &ast::Settings) -> (Option<Shaping>, bool) {
        let mut ok = true;
        if let [first, again, ..] = s.shaping.as_slice() {
            let key = ast::Ident {
                name: "shaping".into(),
                span: again.span,
            };
            self.duplicate(Defined::Setting, &key, first.span);
            ok = false;
        }
        let Some(sh) = s.shaping.first() else {
            return (None, ok);
        };
        let source = self.loaded.sources.get(sh.written.file).text[sh.written.range()]
            .trim_end()
            .to_string();
        match self.expr(&sh.expr) {
            Some((expr, Ty::Num)) => (Some(Shaping { expr, source }), ok),
            Some((_, Ty::Bool)) => {
                self.diags.push(
                    Diag::error(
                        "E0050",
                        sh.written,
                        "`shaping` is a truth value, not a number",
                    )
                    .label("this expression is true or false")
                    .secondary(sh.span, "a potential must be a number")
                    .hint("write a number over the sensors, e.g. `shaping = -dist(cow)`"),
                );
                (None, false)
            }
            None => (None, false),
        }
    }
}
