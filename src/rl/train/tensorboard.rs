//! A run's training log as TensorBoard event files (`btc train --tensorboard DIR`): the same
//! scalars as its CSV log, one TensorBoard run per training run (`DIR/ACTION.CONFIG[.rN]/`).
//!
//! A file is written whole and atomically when the CSV log is, every 10 rollouts and at the end,
//! and holds the rows of its chunk of 10 (`events.out.tfevents.NNNNNNNNNN.btc`, NNNNNNNNNN the
//! chunk's first rollout), so that a TensorBoard watching the folder reads each file once it is
//! there, complete, and goes on to the next (it never rereads a file it has read to its end).
//! Each value is the CSV's, as the CSV writes it, so that the files are a function of the log:
//! the same bytes on any machine and after a resume. For that, an event's `wall_time` is the
//! rollout's number, not the clock (TensorBoard's "relative" axis then counts rollouts); its step
//! is the environment steps trained.
//!
//! The format is TensorFlow's: TFRecord framing (length, masked CRC-32C of the length, the
//! record, masked CRC-32C of the record) around `Event` protocol buffers, each `Summary` holding
//! `simple_value` scalars, the first event of a file its `file_version`.

use super::log::Columns;
use std::path::{Path, PathBuf};

/// Rows per event file.
pub const CHUNK: usize = 10;

/// The tag of each CSV column, in SB3's groups where SB3 logs the same figure under a name
/// (`rollout/ep_rew_mean`); the `timesteps` column is each event's step.
const TAGS: &[(&str, &str)] = &[
    ("rollout", "time/iterations"),
    ("episodes", "time/episodes"),
    ("ep_rew_mean", "rollout/ep_rew_mean"),
    ("ep_len_mean", "rollout/ep_len_mean"),
    ("policy_loss", "train/policy_gradient_loss"),
    ("value_loss", "train/value_loss"),
    ("entropy", "train/entropy"),
    ("approx_kl", "train/approx_kl"),
    ("clip_fraction", "train/clip_fraction"),
    ("ep_rew_unshaped_mean", "rollout/ep_rew_unshaped_mean"),
    ("eval_success_rate", "eval/success_rate"),
    ("eval_acc_violation_rate", "eval/acc_violation_rate"),
    ("eval_ep_len_mean", "eval/mean_ep_length"),
];

/// The folder of a run's event files under `--tensorboard DIR`.
pub fn run_dir(dir: &Path, stem: &str) -> PathBuf {
    dir.join(stem)
}

/// The event file of the chunk whose first rollout (counting from 1) is `first`.
pub fn chunk_path(run_dir: &Path, first: usize) -> PathBuf {
    run_dir.join(format!("events.out.tfevents.{first:010}.btc"))
}

/// Writes the event files of the log `csv_lines` (each row as the CSV holds it, in order) in
/// place of those in `run_dir`: what a run starting or resuming holds.
pub fn write_all(run_dir: &Path, columns: Columns, csv_lines: &[String]) -> Result<(), String> {
    clear(run_dir)?;
    for k in 0..csv_lines.len().div_ceil(CHUNK) {
        write_chunk(run_dir, columns, csv_lines, k)?;
    }
    Ok(())
}

/// Writes the event file of the log's last chunk (a run writes its log every [`CHUNK`] rows and
/// at its end, so that each chunk is written when it is complete).
pub fn write_last(run_dir: &Path, columns: Columns, csv_lines: &[String]) -> Result<(), String> {
    match csv_lines.len() {
        0 => Ok(()),
        n => write_chunk(run_dir, columns, csv_lines, (n - 1) / CHUNK),
    }
}

fn write_chunk(
    run_dir: &Path,
    columns: Columns,
    csv_lines: &[String],
    k: usize,
) -> Result<(), String> {
    std::fs::create_dir_all(run_dir)
        .map_err(|e| format!("cannot create `{}`: {e}", run_dir.display()))?;
    let rows = &csv_lines[k * CHUNK..csv_lines.len().min((k + 1) * CHUNK)];
    let path = chunk_path(run_dir, k * CHUNK + 1);
    let bytes = chunk(columns, rows)?;
    crate::files::atomic_write(&path, &bytes)
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

/// The event files of the CSV log at `log`, in place of those in `run_dir` (as [`write_all`]).
pub fn write_from_log(run_dir: &Path, log: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(log)
        .map_err(|e| format!("cannot read `{}`: {e}", log.display()))?;
    let mut lines = text.lines();
    let columns = lines.next().and_then(Columns::of_header).ok_or_else(|| {
        format!(
            "`{}` does not begin with a training log's header",
            log.display()
        )
    })?;
    let rows: Vec<String> = lines.map(str::to_string).collect();
    write_all(run_dir, columns, &rows)
}

/// Removes the event files a run wrote into `run_dir` (and the folder, when that leaves it empty).
pub fn clear(run_dir: &Path) -> Result<(), String> {
    let Ok(entries) = std::fs::read_dir(run_dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("events.out.tfevents.") && name.ends_with(".btc") {
            std::fs::remove_file(e.path())
                .map_err(|err| format!("cannot remove `{}`: {err}", e.path().display()))?;
        }
    }
    let _ = std::fs::remove_dir(run_dir);
    Ok(())
}

/// One event file: the file version, then an event per row.
pub fn chunk(columns: Columns, csv_lines: &[String]) -> Result<Vec<u8>, String> {
    let header = columns.header();
    let names: Vec<&str> = header.split(',').collect();
    let mut out = Vec::new();
    let mut first = true;
    for line in csv_lines {
        let values: Vec<&str> = line.split(',').collect();
        if values.len() < names.len() {
            return Err(format!("a log row with too few columns: `{line}`"));
        }
        let number = |name: &str| -> Result<f64, String> {
            let i = names.iter().position(|n| *n == name).expect("a column");
            values[i]
                .parse::<f64>()
                .map_err(|_| format!("`{}` in the log is not a number", values[i]))
        };
        let step = number("timesteps")? as i64;
        let wall_time = number("rollout")?;
        if first {
            out.extend(record(&event(wall_time, 0, Body::FileVersion)));
            first = false;
        }
        let mut scalars = Vec::new();
        for name in &names {
            // A rollout not evaluated leaves the evaluation's cells empty: no scalar.
            let empty = values[names.iter().position(|n| n == name).expect("a column")].is_empty();
            if *name == "timesteps" || empty {
                continue;
            }
            let tag = TAGS
                .iter()
                .find(|(c, _)| c == name)
                .map(|(_, t)| *t)
                .ok_or_else(|| format!("the log's column `{name}` has no TensorBoard tag"))?;
            scalars.push((tag, number(name)? as f32));
        }
        out.extend(record(&event(wall_time, step, Body::Scalars(&scalars))));
    }
    Ok(out)
}

enum Body<'a> {
    FileVersion,
    Scalars(&'a [(&'a str, f32)]),
}

/// An `Event` message: wall_time (1, double), step (2, int64), then file_version (3) or
/// summary (5).
fn event(wall_time: f64, step: i64, body: Body) -> Vec<u8> {
    let mut e = vec![0x09];
    e.extend(wall_time.to_le_bytes());
    if step != 0 {
        e.push(0x10);
        varint(&mut e, step as u64);
    }
    match body {
        Body::FileVersion => bytes_field(&mut e, 3, b"brain.Event:2"),
        Body::Scalars(values) => {
            // Summary { repeated Value value = 1 }, Value { string tag = 1; float simple_value = 2 }.
            let mut summary = Vec::new();
            for (tag, v) in values {
                let mut value = Vec::new();
                bytes_field(&mut value, 1, tag.as_bytes());
                value.push(0x15);
                value.extend(v.to_le_bytes());
                bytes_field(&mut summary, 1, &value);
            }
            bytes_field(&mut e, 5, &summary);
        }
    }
    e
}

fn bytes_field(out: &mut Vec<u8>, field: u8, bytes: &[u8]) {
    out.push(field << 3 | 2);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// TFRecord framing.
fn record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut r = Vec::with_capacity(data.len() + 16);
    r.extend(len);
    r.extend(masked_crc(&len).to_le_bytes());
    r.extend_from_slice(data);
    r.extend(masked_crc(data).to_le_bytes());
    r
}

fn masked_crc(data: &[u8]) -> u32 {
    let c = crc32c(data);
    (c.rotate_right(15)).wrapping_add(0xa282_ead8)
}

/// CRC-32C (Castagnoli), bit by bit: event files are small.
fn crc32c(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0x82F6_3B78
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_is_castagnoli_s() {
        // The check value of CRC-32C, and RFC 3720's 32 zero bytes.
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(&[0u8; 32]), 0x8A91_36AA);
    }

    #[test]
    fn every_column_has_a_tag() {
        for (shaped, evaluated) in [(false, false), (true, false), (true, true)] {
            let columns = Columns { shaped, evaluated };
            for name in columns.header().split(',') {
                assert!(
                    name == "timesteps" || TAGS.iter().any(|(c, _)| *c == name),
                    "{name}"
                );
            }
        }
    }

    #[test]
    fn a_chunk_is_its_file_version_then_a_record_per_row() {
        let rows = vec![
            "1,2048,10,1.5000,20.00,0.010000,0.5000,1.00000,0.001000,0.10000".to_string(),
            "2,4096,21,2.5000,19.00,0.020000,0.4000,0.90000,0.002000,0.20000".to_string(),
        ];
        let bytes = chunk(Columns::PLAIN, &rows).unwrap();
        let mut at = 0;
        let mut n = 0;
        while at < bytes.len() {
            let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
            let crc = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap());
            assert_eq!(crc, masked_crc(&bytes[at..at + 8]));
            let data = &bytes[at + 12..at + 12 + len];
            let dcrc = u32::from_le_bytes(bytes[at + 12 + len..at + 16 + len].try_into().unwrap());
            assert_eq!(dcrc, masked_crc(data));
            at += 16 + len;
            n += 1;
        }
        assert_eq!(n, 3);
        assert!(chunk(Columns::PLAIN, &["1,2".to_string()]).is_err());
    }
}
