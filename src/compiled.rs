//! A compiled tree: the file it came from (its scenarios and policies are found beside it, see
//! [`crate::project`]), its checked program and its backward-chained graph. Running, replaying and
//! training take one of these.

use crate::chain::Bt;
use crate::ir::Program;
use std::path::PathBuf;

pub struct Compiled {
    pub path: PathBuf,
    pub program: Program,
    pub bt: Bt,
}
