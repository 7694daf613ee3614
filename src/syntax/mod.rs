//! The `.bts` surface syntax: the AST and the parser that builds it from the pest grammar.
//! The parser never fails: it returns the items it could read and a diagnostic per syntax error.

pub mod ast;
mod parse;

pub use parse::{parse, MAX_NESTING};

pub use crate::names::KEYWORDS;
