//! What a sweep tells as it goes ([`Progress`]) and what it trained ([`TrainReport`]).

use super::train::{LogRow, Summary};
use std::fmt::Write as _;
use std::path::PathBuf;

/// One training run of the sweep, as progress reports name it.
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// `ACTION/CONFIG`, or `ACTION/CONFIG.rN` for restart N.
    pub name: String,
    pub timesteps: u64,
    /// Steps its checkpoint in the folder has done already, where the run resumes from one.
    pub done: u64,
}

/// Told how the sweep goes; lanes report from their own threads.
pub trait Progress: Sync {
    /// The runs, before any starts, and the lanes they train in.
    fn plan(&self, runs: &[RunInfo], lanes: usize);
    /// Run `run` has done `done` steps; `row` is its last rollout's log row.
    fn rollout(&self, run: usize, done: u64, row: &LogRow);
    fn finished(&self, run: usize);
}

/// Reports nothing.
pub struct Quiet;

impl Progress for Quiet {
    fn plan(&self, _: &[RunInfo], _: usize) {}
    fn rollout(&self, _: usize, _: u64, _: &LogRow) {}
    fn finished(&self, _: usize) {}
}

/// What a sweep trained.
pub struct TrainReport {
    /// (action, configuration as run: `CONFIG`, `CONFIG.rN` or `CONFIG.rN (kept)`, summary), in run order.
    pub runs: Vec<(String, String, Summary)>,
    pub out: PathBuf,
}

impl TrainReport {
    /// Runs in which no episode finished, so that they wrote no policy, as `ACTION/CONFIG`.
    pub fn unfinished(&self) -> Vec<String> {
        self.runs
            .iter()
            .filter(|(_, _, s)| s.best_mean_reward.is_none())
            .map(|(a, c, _)| format!("{a}/{c}"))
            .collect()
    }
}

impl TrainReport {
    /// The summary table `btc train` prints (80 columns), with a line for each resumed run.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<15} {:<21} {:>9} {:>8} {:>11} {:>8}",
            "action", "config", "timesteps", "episodes", "best reward", "steps/s"
        );
        // A merge gathers jobs trained elsewhere: their speed was not measured here.
        let speed = |x: f64| {
            if x.is_finite() {
                format!("{x:.0}")
            } else {
                "-".to_string()
            }
        };
        for (a, c, r) in &self.runs {
            let best = r
                .best_mean_reward
                .map_or("-".to_string(), |b| format!("{b:.1}"));
            let _ = writeln!(
                s,
                "{a:<15} {c:<21} {:>9} {:>8} {best:>11} {:>8}",
                r.timesteps,
                r.episodes,
                speed(r.steps_per_s)
            );
        }
        let _ = writeln!(
            s,
            "{:<15} {:<21} {:>9} {:>8} {:>11} {:>8}",
            "all",
            "",
            self.runs
                .iter()
                .map(|(_, _, r)| r.timesteps - r.resumed_from)
                .sum::<u64>(),
            self.runs.iter().map(|(_, _, r)| r.episodes).sum::<u64>(),
            "",
            speed(self.runs.iter().map(|(_, _, r)| r.steps_per_s).sum::<f64>())
        );
        for (a, c, r) in &self.runs {
            if let Some(e) = r.best_eval {
                let _ = writeln!(
                    s,
                    "{a}/{c}: best evaluation {:.1}% success, {:.1}% with an ACC violation, {:.1} ticks",
                    100.0 * e.success_rate,
                    100.0 * e.acc_violation_rate,
                    e.ep_len_mean
                );
            }
        }
        for (a, c, r) in &self.runs {
            if r.resumed_from == r.timesteps {
                let _ = writeln!(s, "{a}/{c}: done already; --fresh starts over");
            } else if r.resumed_from > 0 {
                let _ = writeln!(s, "{a}/{c}: resumed at {} steps", r.resumed_from);
            }
        }
        let _ = writeln!(s, "policies, logs and plots in {}", self.out.display());
        s
    }
}
