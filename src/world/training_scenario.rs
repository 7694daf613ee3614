//! A scenario as a learn block names it (`scenario = 2`, `scenario = "band.ron"`): below the
//! checker, which makes them, and the options and places that look them up.

use serde::Serialize;

/// A scenario a learn block trains in: a number, found by the project's conventions
/// (`project::scenario_path`), or a file, named relative to the tree file that names it.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TrainingScenario {
    Numbered(u32),
    File {
        /// As the learn block writes it: what specs and reports show, the same from any folder.
        written: String,
        /// Where it is: the tree file's folder joined with `written`.
        path: std::path::PathBuf,
    },
}

/// A number as a number, a file as it is written.
impl Serialize for TrainingScenario {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            TrainingScenario::Numbered(n) => s.serialize_u32(*n),
            TrainingScenario::File { written, .. } => s.serialize_str(written),
        }
    }
}

impl std::fmt::Display for TrainingScenario {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            TrainingScenario::Numbered(n) => write!(f, "{n}"),
            TrainingScenario::File { written, .. } => write!(f, "\"{written}\""),
        }
    }
}
