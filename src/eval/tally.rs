//! The paper's metrics over episodes: exact integer moments, so episodes stream in chunks, and
//! one `Row` of Tables 5 and 6 per configuration.

use super::episode::Episode;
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
    pub completion_steps_sd: Option<f64>,
    pub success_pct: f64,
    pub death_pct: f64,
}

impl Row {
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

/// What a table row is computed from: counts and moments over episodes, added one at a time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    episodes: u64,
    violated: u64,
    succeeded: u64,
    died: u64,
    violation_steps: Moments,
    completion: Moments,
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
    }

    /// The row: violations over all episodes, completion time over successful ones.
    pub fn row(&self, config: &str) -> Row {
        let n = self.episodes.max(1) as f64;
        let pct = |k: u64| r3(100.0 * k as f64 / n);
        let (vm, vsd) = self.violation_steps.mean_sd().unwrap_or((0.0, 0.0));
        let completion = self.completion.mean_sd();
        Row {
            config: config.to_string(),
            violation_episodes_pct: pct(self.violated),
            violation_steps_mean: r3(vm),
            violation_steps_sd: r3(vsd),
            completion_steps_mean: completion.map(|c| r3(c.0)),
            completion_steps_sd: completion.map(|c| r3(c.1)),
            success_pct: pct(self.succeeded),
            death_pct: pct(self.died),
        }
    }
}

/// Rounds to 3 decimals so that printed figures do not depend on summation noise.
fn r3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Summarises episodes. Violations are over all episodes; completion time over successful ones.
pub fn summarise(config: &str, eps: &[Episode]) -> Row {
    let mut t = Tally::default();
    eps.iter().for_each(|e| t.add(e));
    t.row(config)
}
