//! The evaluation table, as text, Markdown or JSON.

use super::tally::{FigureRow, Row};
use crate::world::FigureKind;
use serde::Serialize;
use std::fmt::Write as _;

#[derive(Serialize)]
pub struct Report {
    /// The scenario's number, or its file name when given as a path.
    pub scenario: serde_json::Value,
    /// Where its text came from: the file, or `built-in` (the world's own scenario of that number).
    pub scenario_source: String,
    /// How the trained actions picked their primitives: `sampled` or `greedy`.
    pub decisions: crate::options::Pick,
    pub episodes: usize,
    pub seed: u64,
    pub rows: Vec<Row>,
    /// What the world calls episodes that ended in an outcome (the `death_pct` column).
    #[serde(skip)]
    pub outcome_heading: &'static str,
}

/// How a table names its scenario: the number with where it came from, or the file.
pub(crate) fn scenario_words(scenario: &serde_json::Value, source: &str) -> String {
    match scenario {
        serde_json::Value::String(_) => scenario.to_string(),
        n => format!("{n} ({source})"),
    }
}

pub fn report_text(r: &Report) -> String {
    let mut s = format!(
        "scenario {}: {} episodes, seed {}, trained actions {}\n",
        scenario_words(&r.scenario, &r.scenario_source),
        r.episodes,
        r.seed,
        r.decisions.word()
    );
    let _ = writeln!(
        s,
        "{:<12} {:>13} {:>22} {:>22} {:>11} {:>10}",
        "config",
        "ACC viol. %",
        "viol. steps (SD)",
        "completion (SD)",
        "success",
        r.outcome_heading
    );
    for row in &r.rows {
        let [vp, vm, vsd, cm, csd, ok, dead] = row.figures();
        let completion = if row.completion_steps_sd.is_some() {
            format!("{cm:>13.1} ({csd:>6.1})")
        } else if row.completion_steps_mean.is_some() {
            format!("{cm:>13.1} ({:>6})", "-")
        } else {
            format!("{:>13} {:>8}", "-", "")
        };
        let _ = writeln!(
            s,
            "{:<12} {vp:>12.1}% {vm:>13.1} ({vsd:>6.1}) {completion} {ok:>10.1}% {dead:>9.1}%",
            row.config
        );
        // The 95% intervals on a line of their own, each ending under its figure.
        let [cv, cvm, ccm, cok, cdead] = row.intervals().map(|c| match c {
            Some([lo, hi]) => format!("{lo:.1}-{hi:.1}"),
            None => "-".to_string(),
        });
        let _ = writeln!(
            s,
            "{:<12} {cv:>13} {cvm:>13}{:9} {ccm:>13}{:9} {cok:>11} {cdead:>10}",
            "  95% CI", "", ""
        );
    }
    s.push_str(&figures_text(&r.rows));
    s
}

/// A figure's value and interval as a cell: `95.0% (90.1-97.6)` for a share, `3.2 (2.9-3.5)` for
/// a mean.
fn figure_cell(f: &FigureRow) -> String {
    let unit = match f.kind {
        FigureKind::Share => "%",
        FigureKind::Mean => "",
    };
    match f.ci95 {
        Some([lo, hi]) => format!("{:.1}{unit} ({lo:.1}-{hi:.1})", f.value),
        None => format!("{:.1}{unit}", f.value),
    }
}

/// The world's figures (none for most worlds): a line per figure, a column per configuration.
pub(crate) fn figures_text(rows: &[Row]) -> String {
    let Some(first) = rows.first().filter(|r| !r.figures.is_empty()) else {
        return String::new();
    };
    let width = first
        .figures
        .iter()
        .map(|f| f.name.len())
        .max()
        .unwrap_or(0)
        .max(14)
        + 2;
    let mut s = format!("\n{:<width$}", "world's figures");
    for row in rows {
        let _ = write!(s, " {:>24}", row.config);
    }
    s.push('\n');
    for (i, f) in first.figures.iter().enumerate() {
        let _ = write!(s, "{:<width$}", f.name);
        for row in rows {
            let _ = write!(
                s,
                " {:>24}",
                row.figures.get(i).map(figure_cell).unwrap_or_default()
            );
        }
        s.push('\n');
    }
    s.push_str("(a share: % of episodes that had it, Wilson 95% interval; a mean: Student's t 95% interval)\n");
    s
}

/// [`figures_text`] as a Markdown table.
fn figures_md(rows: &[Row]) -> String {
    let Some(first) = rows.first().filter(|r| !r.figures.is_empty()) else {
        return String::new();
    };
    let mut s = String::from("\n| World's figure |");
    for row in rows {
        let _ = write!(s, " {} |", row.config);
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(rows.len()));
    s.push('\n');
    for (i, f) in first.figures.iter().enumerate() {
        let _ = write!(s, "| {} |", f.name);
        for row in rows {
            let _ = write!(
                s,
                " {} |",
                row.figures.get(i).map(figure_cell).unwrap_or_default()
            );
        }
        s.push('\n');
    }
    s
}

pub fn report_md(r: &Report) -> String {
    let mut s = format!(
        "Scenario {}: {} episodes, seed {}; trained actions {}\n\n",
        scenario_words(&r.scenario, &r.scenario_source),
        r.episodes,
        r.seed,
        r.decisions.word()
    );
    let mut heading = r.outcome_heading.to_string();
    if let Some(first) = heading.get_mut(..1) {
        first.make_ascii_uppercase();
    }
    s.push_str("Each figure with its 95% interval: Wilson for the percentages, Student's t for the means.\n\n");
    let _ = writeln!(s, "| Configuration | ACC violations (% episodes) | ACC violation steps, mean | SD | Time to completion, mean | SD | Success % | {heading} % |");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for row in &r.rows {
        let [vp, vm, vsd, cm, csd, ok, dead] = row.figures();
        let [cv, cvm, ccm, cok, cdead] = row.intervals().map(|c| match c {
            Some([lo, hi]) => format!(" ({lo:.1}-{hi:.1})"),
            None => String::new(),
        });
        let completion = if row.completion_steps_sd.is_some() {
            format!("{cm:.1}{ccm} | {csd:.1}")
        } else if row.completion_steps_mean.is_some() {
            format!("{cm:.1}{ccm} | -")
        } else {
            "- | -".to_string()
        };
        let _ = writeln!(
            s,
            "| {} | {vp:.1}%{cv} | {vm:.1}{cvm} | {vsd:.1} | {completion} | {ok:.1}%{cok} | {dead:.1}%{cdead} |",
            row.config
        );
    }
    s.push_str(&figures_md(&r.rows));
    s
}
