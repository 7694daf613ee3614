//! A configuration evaluated once per training run (each restart's policies, trained from a seed
//! of its own) on the same episodes, and each figure summarised over the runs: how far the
//! training seed moves a result, beside how sure each run's own figures are.

use super::policies::{load_policies, Run};
use super::tally::{t975, Row};
use super::{episode::tally_many, Configs, EvalOptions};
use crate::compiled::Compiled;
use crate::runtime::{Learned, Mission};
use crate::world::{load_scenario, FigureKind, Scenario, World};
use serde::Serialize;
use std::fmt::Write as _;

/// The figures of a row that are summarised over runs: each one's JSON name and value.
type Figure = (&'static str, fn(&Row) -> Option<f64>);
const FIGURES: [Figure; 5] = [
    ("violation_episodes_pct", |r| Some(r.violation_episodes_pct)),
    ("violation_steps_mean", |r| Some(r.violation_steps_mean)),
    ("completion_steps_mean", |r| r.completion_steps_mean),
    ("success_pct", |r| Some(r.success_pct)),
    ("death_pct", |r| Some(r.death_pct)),
];

/// One figure over a configuration's runs.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Spread {
    pub figure: &'static str,
    /// The runs that have the figure (a run with no successful episode has no completion time).
    pub runs: usize,
    pub mean: f64,
    /// The 95% Student's t interval of the mean over those runs, cut at 0 (and at 100 for a
    /// percentage); `None` with fewer than two.
    pub ci95: Option<[f64; 2]>,
    pub min: f64,
    pub max: f64,
}

/// A configuration's runs: each run's row (`CONFIG.rN`), then each figure over them.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ConfigRuns {
    pub config: String,
    pub runs: Vec<Row>,
    pub over_runs: Vec<Spread>,
    /// The world's own figures over the runs, in its vocabulary's order (none for most worlds).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub figures_over_runs: Vec<Spread>,
}

#[derive(Serialize)]
pub struct OverRuns {
    pub scenario: serde_json::Value,
    /// As [`super::report::Report`]'s.
    pub scenario_source: String,
    pub decisions: crate::options::Pick,
    pub episodes: usize,
    pub seed: u64,
    pub configs: Vec<ConfigRuns>,
    #[serde(skip)]
    pub outcome_heading: &'static str,
}

/// Evaluates every training run of each learned configuration `o` selects (every restart the
/// learn block trains, `restarts` of 2 or more, or the runs `o` names) on the same episodes.
pub fn evaluate_over_runs<W: World>(c: &Compiled, o: &EvalOptions) -> Result<OverRuns, String>
where
    W::Scenario: Sync,
{
    let (p, bt) = (&c.program, &c.bt);
    let specs = crate::spec::specs(p, bt).specs;
    let mut names: Vec<&str> = Vec::new();
    for s in &specs {
        if !names.contains(&s.config.as_str()) {
            names.push(&s.config);
        }
    }
    let wanted: Vec<&str> = match &o.configs {
        Configs::All => names.clone(),
        Configs::Scripted => {
            return Err(
                "the scripted configuration trains nothing, so it has no runs: name a learned configuration, or all".into(),
            )
        }
        Configs::One(c) => vec![c.as_str()],
    };
    if wanted.is_empty() {
        return Err("this tree learns nothing, so it has no training runs".into());
    }
    let scenario = load_scenario::<W>(p.world, &o.places.scenario_file)?;
    let mission = Mission::<W>::new(p, bt, scenario)?;
    let max_steps = o.max_steps.unwrap_or(mission.scenario.max_steps());
    let mut configs = Vec::new();
    for config in wanted {
        let restarts: Vec<u32> = specs
            .iter()
            .filter(|s| s.config == config)
            .map(|s| s.restarts)
            .collect();
        let runs = match (o.runs, restarts.first()) {
            // An unknown configuration: the policy loader says so, with the tree's names.
            (_, None) => 0,
            (Some(k), Some(_)) => k,
            (None, Some(&k)) if restarts.iter().all(|&r| r == k) => k,
            (None, Some(_)) => {
                return Err(format!(
                    "the learned actions of `{config}` train different numbers of runs (restarts): set one `restarts` for the configuration, or name how many runs to take with `--restarts K`"
                ))
            }
        };
        let one = Configs::One(config.to_string());
        if runs == 0 {
            load_policies::<W>(p, bt, &o.places, &one, Run::Kept, &[])?;
        }
        if runs < 2 {
            return Err(format!(
                "`{config}` trains one run per action (`restarts = {runs}`): there is no spread over runs to show; train with `restarts` of 2 or more"
            ));
        }
        let mut rows = Vec::new();
        for r in 0..runs {
            let selected = load_policies::<W>(
                p,
                bt,
                &o.places,
                &one,
                Run::Restart { run: r, of: runs },
                &[],
            )?;
            let set = selected
                .policies
                .into_iter()
                .next()
                .flatten()
                .expect("a learned configuration has a policy set");
            let tally = tally_many(
                &mission,
                config,
                o.episodes,
                o.seed,
                max_steps,
                &mut None,
                |seed| Learned::new(set.iter().map(Option::as_ref).collect(), o.pick, seed),
            )?;
            rows.push(tally.row(&format!("{config}.r{r}"), mission.world.figures));
        }
        configs.push(ConfigRuns {
            config: config.to_string(),
            over_runs: spreads(&rows),
            figures_over_runs: figure_spreads(&rows),
            runs: rows,
        });
    }
    Ok(OverRuns {
        scenario: o.scenario().report_value(),
        scenario_source: o.scenario_source(),
        decisions: o.decisions(),
        episodes: o.episodes,
        seed: o.seed,
        configs,
        outcome_heading: p.world.outcome_heading,
    })
}

/// Each of [`FIGURES`] over `rows`.
pub fn spreads(rows: &[Row]) -> Vec<Spread> {
    FIGURES
        .iter()
        .map(|&(figure, value)| {
            let xs: Vec<f64> = rows.iter().filter_map(value).collect();
            spread(figure, &xs)
        })
        .collect()
}

/// Each of the world's figures over `rows`: a share stays within 0..100, a mean is not bounded.
pub fn figure_spreads(rows: &[Row]) -> Vec<Spread> {
    let Some(first) = rows.first() else {
        return Vec::new();
    };
    (first.figures.iter().enumerate())
        .map(|(i, f)| {
            let xs: Vec<f64> = rows
                .iter()
                .filter_map(|r| r.figures.get(i).map(|f| f.value))
                .collect();
            let bounds = match f.kind {
                FigureKind::Share => (0.0, 100.0),
                FigureKind::Mean => (f64::NEG_INFINITY, f64::INFINITY),
            };
            spread_within(f.name, &xs, bounds)
        })
        .collect()
}

fn spread(figure: &'static str, xs: &[f64]) -> Spread {
    // Every figure is a count of steps (never below 0) or a percentage (never above 100 either).
    let top = if figure.ends_with("_pct") {
        100.0
    } else {
        f64::INFINITY
    };
    spread_within(figure, xs, (0.0, top))
}

/// The spread of `xs`, its interval cut to `bounds`.
fn spread_within(figure: &'static str, xs: &[f64], bounds: (f64, f64)) -> Spread {
    let n = xs.len();
    let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
    if n == 0 {
        return Spread {
            figure,
            runs: 0,
            mean: f64::NAN,
            ci95: None,
            min: f64::NAN,
            max: f64::NAN,
        };
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    let ci95 = (n >= 2).then(|| {
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let half = t975(n as u64 - 1) * (var / n as f64).sqrt();
        [
            r3((mean - half).max(bounds.0)),
            r3((mean + half).min(bounds.1)),
        ]
    });
    Spread {
        figure,
        runs: n,
        mean: r3(mean),
        ci95,
        min: r3(xs.iter().copied().fold(f64::INFINITY, f64::min)),
        max: r3(xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
    }
}

/// A run's mean time to completion as both tables show it (`-` where no episode completed).
fn completion(row: &Row) -> String {
    row.completion_steps_mean
        .map_or("-".to_string(), |m| format!("{m:.1}"))
}

/// The text table: each run's row, then the mean over runs, its 95% interval and the range.
pub fn over_runs_text(r: &OverRuns) -> String {
    let mut s = format!(
        "scenario {}: {} episodes, seed {}, trained actions {}, each configuration once per training run\n",
        super::report::scenario_words(&r.scenario, &r.scenario_source),
        r.episodes,
        r.seed,
        r.decisions.word()
    );
    let _ = writeln!(
        s,
        "{:<20} {:>13} {:>13} {:>13} {:>11} {:>10}",
        "run", "ACC viol. %", "viol. steps", "completion", "success", r.outcome_heading
    );
    for c in &r.configs {
        for row in &c.runs {
            let completion = completion(row);
            let _ = writeln!(
                s,
                "{:<20} {:>12.1}% {:>13.1} {completion:>13} {:>10.1}% {:>9.1}%",
                row.config,
                row.violation_episodes_pct,
                row.violation_steps_mean,
                row.success_pct,
                row.death_pct
            );
        }
        let cell = |f: &dyn Fn(&Spread) -> Option<String>, pct: &str| -> Vec<String> {
            c.over_runs
                .iter()
                .enumerate()
                .map(|(i, sp)| {
                    let unit = if FIGURES[i].0.ends_with("_pct") {
                        pct
                    } else {
                        ""
                    };
                    f(sp).map_or("-".to_string(), |v| format!("{v}{unit}"))
                })
                .collect()
        };
        let lines: [(String, Vec<String>); 3] = [
            (
                format!("{} mean of {}", c.config, c.runs.len()),
                cell(&|sp| (sp.runs > 0).then(|| format!("{:.1}", sp.mean)), "%"),
            ),
            (
                "  95% CI".to_string(),
                cell(&|sp| sp.ci95.map(|[lo, hi]| format!("{lo:.1}-{hi:.1}")), ""),
            ),
            (
                "  min-max".to_string(),
                cell(
                    &|sp| (sp.runs > 0).then(|| format!("{:.1}-{:.1}", sp.min, sp.max)),
                    "",
                ),
            ),
        ];
        for (name, v) in lines {
            let _ = writeln!(
                s,
                "{name:<20} {:>13} {:>13} {:>13} {:>11} {:>10}",
                v[0], v[1], v[2], v[3], v[4]
            );
        }
    }
    for c in r.configs.iter().filter(|c| !c.figures_over_runs.is_empty()) {
        let _ = writeln!(
            s,
            "\n{}: the world's figures over {} runs (mean of the runs', 95% CI, min-max)",
            c.config,
            c.runs.len()
        );
        for sp in &c.figures_over_runs {
            let _ = writeln!(s, "  {:<28} {}", sp.figure, spread_words(sp));
        }
    }
    s
}

/// A world figure's spread in words: `12.5 (10.1-14.9), 9.0-16.0`.
fn spread_words(sp: &Spread) -> String {
    if sp.runs == 0 {
        return "-".to_string();
    }
    let ci = sp
        .ci95
        .map_or(String::new(), |[lo, hi]| format!(" ({lo:.1}-{hi:.1})"));
    format!("{:.1}{ci}, {:.1}-{:.1}", sp.mean, sp.min, sp.max)
}

/// The Markdown table: a row per run, then per configuration its mean over runs with the 95%
/// interval, and the range.
pub fn over_runs_md(r: &OverRuns) -> String {
    let mut s = format!(
        "Scenario {}: {} episodes, seed {}; trained actions {}; each configuration once per training run\n\n",
        super::report::scenario_words(&r.scenario, &r.scenario_source),
        r.episodes,
        r.seed,
        r.decisions.word()
    );
    let mut heading = r.outcome_heading.to_string();
    if let Some(first) = heading.get_mut(..1) {
        first.make_ascii_uppercase();
    }
    let _ = writeln!(s, "| Run | ACC violations (% episodes) | ACC violation steps, mean | Time to completion, mean | Success % | {heading} % |");
    s.push_str("|---|---:|---:|---:|---:|---:|\n");
    for c in &r.configs {
        for row in &c.runs {
            let completion = completion(row);
            let _ = writeln!(
                s,
                "| {} | {:.1}% | {:.1} | {completion} | {:.1}% | {:.1}% |",
                row.config,
                row.violation_episodes_pct,
                row.violation_steps_mean,
                row.success_pct,
                row.death_pct
            );
        }
        let cells: Vec<String> = c
            .over_runs
            .iter()
            .enumerate()
            .map(|(i, sp)| {
                let unit = if FIGURES[i].0.ends_with("_pct") {
                    "%"
                } else {
                    ""
                };
                if sp.runs == 0 {
                    return "-".to_string();
                }
                let ci = sp
                    .ci95
                    .map_or(String::new(), |[lo, hi]| format!(" ({lo:.1}-{hi:.1})"));
                format!("**{:.1}{unit}**{ci}, {:.1}-{:.1}", sp.mean, sp.min, sp.max)
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} mean of {} (95% CI), min-max | {} |",
            c.config,
            c.runs.len(),
            cells.join(" | ")
        );
    }
    for c in r.configs.iter().filter(|c| !c.figures_over_runs.is_empty()) {
        let _ = writeln!(
            s,
            "\n| World's figure, `{}` over {} runs | mean (95% CI), min-max |\n|---|---:|",
            c.config,
            c.runs.len()
        );
        for sp in &c.figures_over_runs {
            let _ = writeln!(s, "| {} | {} |", sp.figure, spread_words(sp));
        }
    }
    s
}
