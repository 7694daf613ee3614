//! `learn` blocks: the learned actions, their configurations and each configuration's settings
//! (through the settings table), into [`ir::Learned`].

use super::{settings, Cx, Defined};
use crate::diag::{did_you_mean, Diag};
use crate::ir::{Learned, RlConfig};
use crate::source::Span;
use crate::syntax::ast::{self, Item};
use std::collections::HashMap;

impl<'a> Cx<'a> {
    pub(super) fn learn(&mut self, root: &ast::Ast) -> Option<Vec<Learned>> {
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
