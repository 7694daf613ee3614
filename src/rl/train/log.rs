//! A run's training log: one CSV row per rollout, and the check that a finished run's log is
//! the one its checkpoint was written with.

use super::evaluate::{EvalFigures, Merit};
use super::LearnerState;
use crate::files::{self, Kind};
use crate::ir::Keep;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogRow {
    pub rollout: u64,
    pub timesteps: u64,
    pub episodes: u64,
    pub ep_rew_mean: f64,
    pub ep_len_mean: f64,
    pub policy_loss: f64,
    pub value_loss: f64,
    pub entropy: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
    pub steps_per_s: f64,
    /// With shaping: the mean episode reward without it (`ep_rew_mean` is the shaped one).
    pub ep_rew_unshaped_mean: Option<f64>,
    /// The evaluation that followed the rollout, if one did.
    pub eval: Option<EvalFigures>,
}

/// The log's columns: everything in a row but its wall-clock speed, so that a run's log is the same
/// bytes however fast the machine (and an interrupted run's, resumed, the uninterrupted run's).
pub const CSV_HEADER: &str =
    "rollout,timesteps,episodes,ep_rew_mean,ep_len_mean,policy_loss,value_loss,entropy,approx_kl,clip_fraction";

/// A shaped run's columns: the same, then the mean reward without shaping.
pub const CSV_HEADER_SHAPED: &str =
    "rollout,timesteps,episodes,ep_rew_mean,ep_len_mean,policy_loss,value_loss,entropy,approx_kl,clip_fraction,ep_rew_unshaped_mean";

/// An evaluated run's last columns, empty in the rows of rollouts not evaluated.
const EVAL_COLUMNS: &str = "eval_success_rate,eval_acc_violation_rate,eval_ep_len_mean";

/// Which columns a log has: a shaped run's have the unshaped return, an evaluated run's the
/// evaluations' figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Columns {
    pub shaped: bool,
    pub evaluated: bool,
}

impl Columns {
    pub const PLAIN: Columns = Columns {
        shaped: false,
        evaluated: false,
    };

    pub fn of_header(line: &str) -> Option<Columns> {
        let (rest, evaluated) = match line.strip_suffix(EVAL_COLUMNS) {
            Some(r) => (r.strip_suffix(',')?, true),
            None => (line, false),
        };
        let shaped = match rest {
            CSV_HEADER => false,
            CSV_HEADER_SHAPED => true,
            _ => return None,
        };
        Some(Columns { shaped, evaluated })
    }

    pub fn header(self) -> String {
        let mut h = String::from(if self.shaped {
            CSV_HEADER_SHAPED
        } else {
            CSV_HEADER
        });
        if self.evaluated {
            h.push(',');
            h.push_str(EVAL_COLUMNS);
        }
        h
    }

    /// The number of figures a row has.
    fn len(self) -> usize {
        10 + self.shaped as usize + 3 * self.evaluated as usize
    }
}

impl LogRow {
    /// The row as the log of `columns` writes it.
    pub(super) fn csv(&self, columns: Columns) -> String {
        let unshaped = self
            .ep_rew_unshaped_mean
            .filter(|_| columns.shaped)
            .map_or(String::new(), |u| format!(",{u:.4}"));
        let eval = match (columns.evaluated, &self.eval) {
            (false, _) => String::new(),
            (true, None) => ",,,".to_string(),
            (true, Some(e)) => format!(
                ",{:.4},{:.4},{:.2}",
                e.success_rate, e.acc_violation_rate, e.ep_len_mean
            ),
        };
        format!(
            "{},{},{},{:.4},{:.2},{:.6},{:.4},{:.5},{:.6},{:.5}{unshaped}{eval}",
            self.rollout,
            self.timesteps,
            self.episodes,
            self.ep_rew_mean,
            self.ep_len_mean,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction,
        )
    }

    /// A row of a log with `columns`; plain logs of earlier versions had an 11th column, the
    /// steps per second.
    pub(super) fn parse(line: &str, columns: Columns) -> Option<LogRow> {
        let cells: Vec<&str> = line.split(',').collect();
        let legacy_speed = columns == Columns::PLAIN && cells.len() == 11;
        if cells.len() != columns.len() && !legacy_speed {
            return None;
        }
        let (figures, eval) = cells.split_at(if columns.evaluated {
            cells.len() - 3
        } else {
            cells.len()
        });
        let f: Vec<f64> = figures
            .iter()
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        let eval = match eval {
            [] | ["", "", ""] => None,
            [s, v, l] => Some(EvalFigures {
                success_rate: s.parse().ok()?,
                acc_violation_rate: v.parse().ok()?,
                ep_len_mean: l.parse().ok()?,
            }),
            _ => return None,
        };
        Some(LogRow {
            rollout: f[0] as u64,
            timesteps: f[1] as u64,
            episodes: f[2] as u64,
            ep_rew_mean: f[3],
            ep_len_mean: f[4],
            policy_loss: f[5],
            value_loss: f[6],
            entropy: f[7],
            approx_kl: f[8],
            clip_fraction: f[9],
            steps_per_s: if legacy_speed { f[10] } else { 0.0 },
            ep_rew_unshaped_mean: columns.shaped.then(|| f[10]),
            eval,
        })
    }

    /// Every figure of the row is a number (not NaN or infinite).
    pub(super) fn finite(&self) -> bool {
        [
            self.ep_rew_mean,
            self.ep_len_mean,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.clip_fraction,
            self.ep_rew_unshaped_mean.unwrap_or(0.0),
        ]
        .iter()
        .all(|x| x.is_finite())
    }
}

pub fn read_log(path: &Path) -> Vec<LogRow> {
    files::read(path, Kind::Log)
        .ok()
        .and_then(|b| String::from_utf8(b).ok())
        .map(|t| {
            let mut lines = t.lines();
            let columns = lines.next().and_then(Columns::of_header);
            columns.map_or(Vec::new(), |c| {
                lines.filter_map(|l| LogRow::parse(l, c)).collect()
            })
        })
        .unwrap_or_default()
}

pub fn log_path(dir: &Path, stem: &str) -> PathBuf {
    dir.join(format!("{stem}.csv"))
}

/// A finished run's log against its checkpoint: the header, one row per rollout in order, each
/// line as the run writes it, the last at the checkpoint's steps and episodes, and the mean
/// reward of the row whose policy `keep` kept.
pub(super) fn check_log(
    path: &Path,
    text: &[u8],
    st: &LearnerState,
    keep: Keep,
) -> Result<(), String> {
    let bad = |what: String| {
        Err(format!(
            "`{}` is not the log its run's checkpoint was written with: {what}",
            path.display()
        ))
    };
    let Ok(text) = std::str::from_utf8(text) else {
        return bad("it is not text".into());
    };
    let mut lines = text.split_terminator('\n');
    let Some(columns) = lines.next().and_then(Columns::of_header) else {
        return bad("its first line is not the log's header".into());
    };
    let mut rows = 0u64;
    let mut last: Option<LogRow> = None;
    let mut best: Option<(Merit, f64)> = None;
    for (i, line) in lines.enumerate() {
        // Logs from before 2026-12-15 end their rows with the steps per second.
        let row = LogRow::parse(line, columns).filter(|r| {
            let csv = r.csv(columns);
            line == csv
                || line
                    .strip_prefix(&csv)
                    .is_some_and(|speed| speed.starts_with(','))
        });
        let Some(row) = row else {
            return bad(format!("line {} is not a row as btc writes them", i + 2));
        };
        if row.rollout != i as u64 + 1 {
            return bad(format!(
                "line {} is rollout {}, not {}",
                i + 2,
                row.rollout,
                i + 1
            ));
        }
        let merit = match keep {
            Keep::Reward => (row.episodes > 0).then_some(Merit::Reward(row.ep_rew_mean)),
            Keep::Eval => row.eval.map(Merit::Eval),
        };
        if let Some(m) = merit {
            if best.is_none_or(|(b, _)| m.better_than(&b)) {
                best = Some((m, row.ep_rew_mean));
            }
        }
        rows += 1;
        last = Some(row);
    }
    if rows != st.rollouts {
        return bad(format!(
            "{rows} rows, the checkpoint was written after {} rollouts",
            st.rollouts
        ));
    }
    if let Some(l) = &last {
        if l.timesteps != st.done {
            return bad(format!(
                "its last row is at {} steps, the checkpoint at {}",
                l.timesteps, st.done
            ));
        }
    }
    let shown = |b: Option<f64>| b.map(|b| format!("{b:.4}"));
    let best = best.map(|(_, reward)| reward);
    if shown(best) != shown(st.best) {
        return bad(format!(
            "the mean reward of its kept policy's row is {}, the checkpoint's {}",
            shown(best).unwrap_or_else(|| "none".into()),
            shown(st.best).unwrap_or_else(|| "none".into())
        ));
    }
    Ok(())
}
