//! Checkpoints: everything a run needs to go on exactly as if it had never stopped (the model,
//! Adam's moments, the learner's state), in the checksummed layout of `runtime::blob`.

use super::{LearnerState, REWARD_WINDOW};
use crate::files::{self, Kind};
use crate::rl::ppo::Model;
use crate::runtime::policy::PolicyMeta;
use std::path::{Path, PathBuf};

pub fn checkpoint_path(dir: &Path, stem: &str) -> PathBuf {
    dir.join(format!("{stem}.checkpoint.btp"))
}

/// The checkpoint format: see [`crate::runtime::blob`]; the floats are the model's weights, then
/// Adam's first and second moments.
const CHECKPOINT_MAGIC: &str = "btc-checkpoint 2";

/// A checkpoint's header: the policy's metadata, Adam's step count, the length of each of the
/// three vectors that follow, and the learner's state.
#[derive(serde::Serialize, serde::Deserialize)]
struct CheckpointHeader {
    meta: PolicyMeta,
    adam_steps: u64,
    params: usize,
    learner: LearnerState,
}

/// Writes a checkpoint atomically: the model's weights with Adam's state, so that a resumed run
/// goes on with the optimiser where it was (a fresh Adam's first steps move every weight by about
/// the learning rate, whatever its gradient), and the learner's state, so that it goes on exactly
/// as the uninterrupted run.
pub(super) fn save_checkpoint(
    path: &Path,
    meta: PolicyMeta,
    model: &Model,
    learner: LearnerState,
) -> Result<(), String> {
    let header = CheckpointHeader {
        meta,
        adam_steps: model.steps,
        params: model.theta.len(),
        learner,
    };
    let bytes = crate::runtime::blob::write(
        CHECKPOINT_MAGIC,
        &header,
        model.theta.iter().chain(&model.m).chain(&model.v),
    );
    crate::files::atomic_write(path, &bytes)
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

/// A checkpoint read back: the policy's metadata, the model and the learner's state.
#[derive(Debug)]
pub struct Checkpoint {
    pub meta: PolicyMeta,
    pub model: Model,
    pub learner: LearnerState,
}

/// Reads a checkpoint written by `save_checkpoint`.
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint, String> {
    let bytes = files::read(path, Kind::Checkpoint)?;
    checkpoint_from_bytes(path, &bytes)
}

/// A checkpoint from the bytes of the file at `path` (named in errors).
pub(super) fn checkpoint_from_bytes(path: &Path, bytes: &[u8]) -> Result<Checkpoint, String> {
    let bad = |what: String| format!("`{}`: {what}", path.display());
    let (header, floats): (CheckpointHeader, Vec<f32>) = crate::runtime::blob::read(
        bytes,
        CHECKPOINT_MAGIC,
        "written by another btc; `--fresh` starts the run over",
    )
    .map_err(bad)?;
    let n = header.params;
    if Some(floats.len()) != n.checked_mul(3) {
        return Err(bad(format!(
            "holds {} numbers of state, its header says 3 x {n}",
            floats.len()
        )));
    }
    let st = &header.learner;
    if st.recent.len() > REWARD_WINDOW || st.recent.len() as u64 > st.episodes {
        return Err(bad(format!(
            "its window of recent episodes holds {} of {} episodes (at most {REWARD_WINDOW}); `--fresh` starts the run over",
            st.recent.len(),
            st.episodes
        )));
    }
    if !st.recent_unshaped.is_empty() && st.recent_unshaped.len() != st.recent.len() {
        return Err(bad(format!(
            "its window of recent episodes holds {} rewards and {} unshaped ones; `--fresh` starts the run over",
            st.recent.len(),
            st.recent_unshaped.len()
        )));
    }
    if st.rollouts > st.done {
        return Err(bad(format!(
            "{} rollouts in {} steps cannot be; `--fresh` starts the run over",
            st.rollouts, st.done
        )));
    }
    let model = Model {
        theta: floats[..n].to_vec(),
        m: floats[n..2 * n].to_vec(),
        v: floats[2 * n..].to_vec(),
        steps: header.adam_steps,
    };
    Ok(Checkpoint {
        meta: header.meta,
        model,
        learner: header.learner,
    })
}
