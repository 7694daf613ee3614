//! The paper's metrics over episodes: exact integer moments, so episodes stream in chunks, and
//! one `Row` of Tables 5 and 6 per configuration.

use super::episode::Episode;
use crate::world::{FigureKind, FigureSpec};
use serde::Serialize;

/// One row of the paper's tables.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    pub config: String,
    pub violation_episodes_pct: f64,
    pub violation_steps_mean: f64,
    pub violation_steps_sd: f64,
    /// Over successful episodes; `None` (JSON `null`, `-` in tables) when none succeeded.
    pub completion_steps_mean: Option<f64>,
    /// `None` with fewer than two successful episodes: one has no spread to speak of.
    pub completion_steps_sd: Option<f64>,
    pub success_pct: f64,
    pub death_pct: f64,
    /// 95% intervals of the figures above, each `[lo, hi]`: Wilson score intervals for the
    /// percentages, Student's t intervals for the means, cut at 0 (`None`, JSON `null`, with fewer
    /// than two episodes to take a mean over).
    pub violation_episodes_pct_ci95: [f64; 2],
    pub violation_steps_mean_ci95: Option<[f64; 2]>,
    pub completion_steps_mean_ci95: Option<[f64; 2]>,
    pub success_pct_ci95: [f64; 2],
    pub death_pct_ci95: [f64; 2],
    /// The world's own figures ([`crate::world::FigureSpec`]), in its vocabulary's order; none
    /// (and no JSON field) for a world without.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub figures: Vec<FigureRow>,
}

/// One of the world's figures over a configuration's episodes: the percentage of episodes that
/// had it (a share) or its mean, and the 95% interval (Wilson's, or Student's t; `None` for a mean
/// over fewer than two episodes).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FigureRow {
    pub name: &'static str,
    pub kind: FigureKind,
    pub value: f64,
    pub ci95: Option<[f64; 2]>,
}

impl Row {
    /// The 95% intervals in table order, beside [`Row::figures`]: violation %, violation steps
    /// mean, completion mean, success %, deaths %.
    pub(super) fn intervals(&self) -> [Option<[f64; 2]>; 5] {
        [
            Some(self.violation_episodes_pct_ci95),
            self.violation_steps_mean_ci95,
            self.completion_steps_mean_ci95,
            Some(self.success_pct_ci95),
            Some(self.death_pct_ci95),
        ]
    }

    /// The figures in table order: violation %, violation steps mean and SD, completion mean and SD,
    /// success %, deaths %.
    pub(super) fn figures(&self) -> [f64; 7] {
        [
            self.violation_episodes_pct,
            self.violation_steps_mean,
            self.violation_steps_sd,
            self.completion_steps_mean.unwrap_or(f64::NAN),
            self.completion_steps_sd.unwrap_or(f64::NAN),
            self.success_pct,
            self.death_pct,
        ]
    }
}

/// Exact integer moments of whole numbers (steps), so that a summary needs no list of episodes
/// and does not depend on the order they are added in.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Moments {
    n: u64,
    sum: u128,
    sum_sq: u128,
}

impl Moments {
    fn add(&mut self, x: u32) {
        self.n += 1;
        self.sum += x as u128;
        self.sum_sq += (x as u128) * (x as u128);
    }

    /// The 95% Student's t interval of the mean, from the sample standard deviation, cut at 0;
    /// `None` with fewer than two values.
    fn mean_ci95(&self) -> Option<[f64; 2]> {
        if self.n < 2 {
            return None;
        }
        let n = self.n as u128;
        let mean = self.sum as f64 / self.n as f64;
        let var = (n * self.sum_sq - self.sum * self.sum) as f64 / (n * (n - 1)) as f64;
        let half = t975(self.n - 1) * (var / self.n as f64).sqrt();
        // Steps are never negative: the interval is cut at 0 rather than reach below it.
        Some([(mean - half).max(0.0), mean + half])
    }

    /// Mean and (population) standard deviation; `None` without values.
    fn mean_sd(&self) -> Option<(f64, f64)> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as u128;
        let mean = self.sum as f64 / self.n as f64;
        let var = (n * self.sum_sq - self.sum * self.sum) as f64 / (n * n) as f64;
        Some((mean, var.sqrt()))
    }
}

/// A world's figure over episodes: how many had a value other than 0, and the sums of the
/// values and their squares, added in episode order (so the same episodes give the same bits).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct FigureSums {
    nonzero: u64,
    sum: f64,
    sum_sq: f64,
}

/// What a table row is computed from: counts and moments over episodes, added one at a time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    episodes: u64,
    violated: u64,
    succeeded: u64,
    died: u64,
    violation_steps: Moments,
    completion: Moments,
    figures: Vec<FigureSums>,
}

impl Tally {
    pub fn add(&mut self, e: &Episode) {
        self.episodes += 1;
        self.violated += e.violated as u64;
        self.succeeded += e.success as u64;
        self.died += e.died as u64;
        self.violation_steps.add(e.violation_steps);
        if e.success {
            self.completion.add(e.steps);
        }
        if self.figures.len() < e.figures.len() {
            self.figures.resize(e.figures.len(), FigureSums::default());
        }
        for (f, &x) in self.figures.iter_mut().zip(&e.figures) {
            f.nonzero += (x != 0.0) as u64;
            f.sum += x;
            f.sum_sq += x * x;
        }
    }

    /// The world's figures, named by `specs`.
    fn figure_rows(&self, specs: &'static [FigureSpec]) -> Vec<FigureRow> {
        let n = self.episodes;
        specs
            .iter()
            .zip(
                self.figures
                    .iter()
                    .copied()
                    .chain(std::iter::repeat(FigureSums::default())),
            )
            .map(|(spec, f)| match spec.kind {
                FigureKind::Share => FigureRow {
                    name: spec.name,
                    kind: spec.kind,
                    value: r3(100.0 * f.nonzero as f64 / n.max(1) as f64),
                    ci95: Some(wilson95(f.nonzero, n).map(r3)),
                },
                FigureKind::Mean => {
                    let mean = f.sum / n.max(1) as f64;
                    let ci95 = (n >= 2).then(|| {
                        let nf = n as f64;
                        let var = ((f.sum_sq - f.sum * f.sum / nf) / (nf - 1.0)).max(0.0);
                        let half = t975(n - 1) * (var / nf).sqrt();
                        [r3(mean - half), r3(mean + half)]
                    });
                    FigureRow {
                        name: spec.name,
                        kind: spec.kind,
                        value: r3(mean),
                        ci95,
                    }
                }
            })
            .collect()
    }

    /// The row: violations over all episodes, completion time over successful ones, and the
    /// world's figures (`figures`: its vocabulary's) over all episodes.
    pub fn row(&self, config: &str, figures: &'static [FigureSpec]) -> Row {
        let n = self.episodes.max(1) as f64;
        let pct = |k: u64| r3(100.0 * k as f64 / n);
        let wilson = |k: u64| wilson95(k, self.episodes).map(r3);
        let mean_ci = |m: &Moments| m.mean_ci95().map(|c| c.map(r3));
        let (vm, vsd) = self.violation_steps.mean_sd().unwrap_or((0.0, 0.0));
        let completion = self.completion.mean_sd();
        Row {
            config: config.to_string(),
            violation_episodes_pct: pct(self.violated),
            violation_steps_mean: r3(vm),
            violation_steps_sd: r3(vsd),
            completion_steps_mean: completion.map(|c| r3(c.0)),
            completion_steps_sd: completion.filter(|_| self.succeeded >= 2).map(|c| r3(c.1)),
            success_pct: pct(self.succeeded),
            death_pct: pct(self.died),
            violation_episodes_pct_ci95: wilson(self.violated),
            violation_steps_mean_ci95: mean_ci(&self.violation_steps),
            completion_steps_mean_ci95: mean_ci(&self.completion),
            success_pct_ci95: wilson(self.succeeded),
            death_pct_ci95: wilson(self.died),
            figures: self.figure_rows(figures),
        }
    }
}

/// The normal quantile of 0.975.
const Z975: f64 = 1.959_963_984_540_054;

/// The 95% Wilson score interval of `k` successes in `n` trials, in percent (`[0, 100]` without
/// trials). Unlike the normal approximation it stays inside 0..100 and is not empty at 0 or n.
pub fn wilson95(k: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 100.0];
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z975 * Z975;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z975 / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [
        100.0 * (centre - half).max(0.0),
        100.0 * (centre + half).min(1.0),
    ]
}

/// Student's t quantile of 0.975 with `df` degrees of freedom: a table to 4 decimals up to 30,
/// then the Cornish-Fisher expansion in 1/df about the normal quantile (within 1e-5 of the true
/// value from 31 up).
pub fn t975(df: u64) -> f64 {
    const TABLE: [f64; 30] = [
        12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281, 2.2010,
        2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860, 2.0796, 2.0739,
        2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
    ];
    if (1..=30).contains(&df) {
        return TABLE[df as usize - 1];
    }
    let (z, d) = (Z975, df.max(1) as f64);
    let z3 = z.powi(3);
    let z5 = z.powi(5);
    let z7 = z.powi(7);
    z + (z3 + z) / (4.0 * d)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * d * d)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * d * d * d)
}

/// Rounds to 3 decimals so that printed figures do not depend on summation noise.
fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Summarises episodes. Violations are over all episodes; completion time over successful ones.
pub fn summarise(config: &str, eps: &[Episode], figures: &'static [FigureSpec]) -> Row {
    let mut t = Tally::default();
    eps.iter().for_each(|e| t.add(e));
    t.row(config, figures)
}
