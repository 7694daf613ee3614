//! The `.bts` surface syntax: the AST and the parser that builds it from the pest grammar.
//! The parser never fails: it returns the items it could read and a diagnostic per syntax error.

pub mod ast;
mod parse;

pub use parse::{parse, MAX_NESTING};

/// The grammar's keywords (`keyword` in `grammar/bts.pest`): no name may be one of them, so no
/// world may call its sensors, skills or itself so (a test parses each as a name).
pub const KEYWORDS: &[&str] = &[
    "world",
    "use",
    "condition",
    "action",
    "goal",
    "learn",
    "true",
    "false",
];
