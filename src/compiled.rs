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

impl Compiled {
    /// `Err` naming `what` (a command or an output) for a tree written by hand: a bundle's
    /// BT.CPP actions do not check their postconditions, which actions placed by hand need.
    pub fn chained_only(&self, what: &str) -> Result<(), String> {
        match self.program.main {
            Some(m) => Err(format!(
                "{what} is not yet available for trees written by hand (`tree {}` is this file's root); it needs a goal-chained tree (docs/semantics.md, \"What is not there yet\")",
                self.program.trees[m].name
            )),
            None => Ok(()),
        }
    }
}
