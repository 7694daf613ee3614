//! An analysis as text and as Markdown, and the `learn` block it proposes.

use super::counts::{Analysis, ConfigAnalysis, Endings, Figures, ViolationFigures};
use crate::ir::{ActionId, Program};
use crate::options::ScenarioRef;
use std::fmt::Write;

/// The paper's four configurations (Table 4), as a learn block writes them.
const PAPER_CONFIGS: &str = "    config standard    { m_acc = 0 }
    config neg_reward  { m_acc = -10 }
    config end_episode { m_acc = 0      end_on_acc = true }
    config nr_ee       { m_acc = -1000  end_on_acc = true }
";

/// A `learn` block that trains `a` in the analysed scenario under the paper's four
/// configurations and its rewards (`m_p`, `m_t`), ready to paste into a tree that learns nothing
/// yet (one that has a learn block takes its `action` line).
pub(super) fn learn_block(p: &Program, a: ActionId, scenario: &ScenarioRef) -> String {
    let name = &p.action(a).name;
    let scenario = match scenario {
        ScenarioRef::Numbered(n) => n.to_string(),
        // A learn block names a file relative to the tree's folder; the path in full holds anywhere.
        ScenarioRef::File(f) => format!(
            "{:?}",
            std::fs::canonicalize(f)
                .unwrap_or_else(|_| f.clone())
                .display()
                .to_string()
        ),
    };
    format!(
        "learn {{\n    action {name} {{ scenario = {scenario} }}\n\n    m_p = 1000\n    m_t = -0.1\n    // Rewards of +-1000 make PPO's value loss huge; one factor on every reward keeps the best\n    // policy as it is (docs/learning.md). A first run of 1M steps; the default is 2M.\n    ppo {{ reward_scale = 0.001 }}\n    timesteps = 1000000\n\n{PAPER_CONFIGS}}}\n"
    )
}

fn endings(e: &Endings, outcome: &str) -> String {
    format!(
        "{} success, {} {outcome}, {} step limit",
        e.success, e.outcome, e.step_limit
    )
}

fn post(f: &Figures) -> String {
    if f.reached_post == 0 {
        "0".into()
    } else {
        format!(
            "{} ({:.1})",
            f.reached_post,
            f.ticks_to_post as f64 / f.reached_post as f64
        )
    }
}

/// The analysis as text: per configuration, the actions, the ACC violations with their repairs,
/// the undo loops and what to learn.
pub fn analysis_text(a: &Analysis) -> String {
    let mut s = format!(
        "scenario {}: {} episodes, seed {}\n",
        scenario_name(&a.scenario),
        a.episodes,
        a.seed
    );
    for c in &a.configs {
        config_text(&mut s, a, c);
    }
    s
}

fn scenario_name(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

fn config_text(s: &mut String, a: &Analysis, c: &ConfigAnalysis) {
    let _ = writeln!(
        s,
        "\n== config {}: {} ticks; ended: {}",
        c.config,
        c.ticks,
        endings(&c.ended, &a.outcome)
    );
    let width = c
        .actions
        .iter()
        .map(|x| x.action.len())
        .max()
        .unwrap_or(6)
        .max(6)
        + 9;
    let _ = writeln!(
        s,
        "\n{:<width$} {:>11} {:>9} {:>18} {:>9} {:>10} {:>11}",
        "action",
        "activations",
        "ticks",
        "post (mean ticks)",
        "failures",
        "violations",
        "viol. ticks"
    );
    let row = |s: &mut String, name: &str, f: &Figures| {
        let _ = writeln!(
            s,
            "{name:<width$} {:>11} {:>9} {:>18} {:>9} {:>10} {:>11}",
            f.activations,
            f.ticks,
            post(f),
            f.failures,
            f.violations,
            f.violation_ticks
        );
    };
    for x in &c.actions {
        let learned = if x.learned { " *" } else { "" };
        row(s, &format!("{}{learned}", x.action), &x.figures);
        for o in &x.occurrences {
            row(s, &format!("  @ node {}", o.node), &o.figures);
        }
    }
    s.push_str("(* the tree learns it; @ node N: one occurrence, N numbering the nodes of `--format json`'s `tree`)\n");
    if c.violations.is_empty() {
        s.push_str("\nno ACC violations\n");
    } else {
        s.push_str("\nACC violations, by the action that began them\n");
        for v in &c.violations {
            let _ = writeln!(
                s,
                "  {} broke {}: {} times in {} episodes, {} ticks; repair (ticks): {}",
                v.action,
                v.acc,
                v.count,
                v.episodes,
                v.ticks,
                repair(v)
            );
        }
    }
    if c.loops.is_empty() {
        s.push_str("\nno undo loops\n");
    } else {
        s.push_str("\nundo loops (an action breaks an ACC, the same repair, the same again, >= 2 times in an episode)\n");
        for l in &c.loops {
            let _ = writeln!(
                s,
                "  {} breaks {}, {} repairs: {} episodes, {} cycles (at most {} in one); they ended: {}",
                l.action,
                l.acc,
                if l.repair.is_empty() { "nothing".into() } else { l.repair.join(" then ") },
                l.episodes,
                l.cycles,
                l.most_cycles,
                endings(&l.ended, &a.outcome)
            );
        }
    }
    if c.learn.is_empty() {
        s.push_str("\nwhat to learn: no action's violations or failures cost a tick\n");
        return;
    }
    s.push_str("\nwhat to learn, by the ticks its violations and failures cost\n");
    for (i, k) in c.learn.iter().enumerate() {
        let _ = writeln!(
            s,
            "{}. {}: {} ticks ({} violating, {} failing); ACCs: {}; post: {}{}",
            i + 1,
            k.action,
            k.cost,
            k.violation_ticks,
            k.failure_ticks,
            list(&k.accs),
            list(&k.post),
            if k.learned {
                "; the tree learns it already"
            } else {
                ""
            }
        );
    }
    match c.learn.iter().find(|k| !k.learned) {
        Some(top) => {
            let _ = write!(
                s,
                "\nto learn `{}`, add to the tree:\n\n{}",
                top.action, top.learn
            );
        }
        None => s.push_str("\nthe tree learns every action above already\n"),
    }
}

/// What ran while the violations lasted: `ACTION TICKS, …` (`(none)`: no action ran).
fn repair(v: &ViolationFigures) -> String {
    let parts: Vec<String> = v
        .repair
        .iter()
        .map(|r| format!("{} {}", r.action.as_deref().unwrap_or("(none)"), r.ticks))
        .collect();
    list(&parts)
}

fn list(xs: &[String]) -> String {
    if xs.is_empty() {
        "-".into()
    } else {
        xs.join(", ")
    }
}

/// The analysis as Markdown tables.
pub fn analysis_md(a: &Analysis) -> String {
    let mut s = format!(
        "Scenario {}: {} episodes, seed {}.\n",
        scenario_name(&a.scenario),
        a.episodes,
        a.seed
    );
    for c in &a.configs {
        let _ = writeln!(
            s,
            "\n### Config `{}`\n\n{} ticks; ended: {}.\n",
            c.config,
            c.ticks,
            endings(&c.ended, &a.outcome)
        );
        s.push_str("| action | activations | ticks | post reached (mean ticks) | failures | violations | violation ticks |\n|---|---:|---:|---:|---:|---:|---:|\n");
        for x in &c.actions {
            let f = &x.figures;
            let _ = writeln!(
                s,
                "| `{}`{} | {} | {} | {} | {} | {} | {} |",
                x.action,
                if x.learned { " (learned)" } else { "" },
                f.activations,
                f.ticks,
                post(f),
                f.failures,
                f.violations,
                f.violation_ticks
            );
        }
        if !c.violations.is_empty() {
            s.push_str("\n| action | ACC | episodes | count | ticks | repair (ticks) |\n|---|---|---:|---:|---:|---|\n");
            for v in &c.violations {
                let _ = writeln!(
                    s,
                    "| `{}` | `{}` | {} | {} | {} | {} |",
                    v.action,
                    v.acc,
                    v.episodes,
                    v.count,
                    v.ticks,
                    repair(v)
                );
            }
        }
        if !c.loops.is_empty() {
            s.push_str("\n| undo loop | ACC | repair | episodes | cycles (most) | ended |\n|---|---|---|---:|---:|---|\n");
            for l in &c.loops {
                let _ = writeln!(
                    s,
                    "| `{}` | `{}` | {} | {} | {} ({}) | {} |",
                    l.action,
                    l.acc,
                    l.repair.join(", "),
                    l.episodes,
                    l.cycles,
                    l.most_cycles,
                    endings(&l.ended, &a.outcome)
                );
            }
        }
        if !c.learn.is_empty() {
            s.push_str("\n| rank | action | cost (ticks) | violating | failing | ACCs | post |\n|---:|---|---:|---:|---:|---|---|\n");
            for (i, k) in c.learn.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "| {} | `{}` | {} | {} | {} | {} | {} |",
                    i + 1,
                    k.action,
                    k.cost,
                    k.violation_ticks,
                    k.failure_ticks,
                    list(&k.accs),
                    list(&k.post)
                );
            }
            if let Some(top) = c.learn.iter().find(|k| !k.learned) {
                let _ = write!(s, "\n```\n{}```\n", top.learn);
            }
        }
    }
    s
}
