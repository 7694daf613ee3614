//! The `.bts` surface syntax: the AST and the parser that builds it from the pest grammar.
//! The parser never fails: it returns the items it could read and a diagnostic per syntax error.

pub mod ast;
mod btcpp_xml;
mod parse;

pub use btcpp_xml::{parse_xml, MAX_XML_NODES};

/// How many milliseconds of BehaviorTree.CPP's `Timeout` one btc tick stands for: `timeout(T)`
/// exports as `msec = T * TICK_MS`, and an imported `msec` must be a whole number of ticks.
pub const TICK_MS: u32 = 100;

pub use parse::{parse, MAX_NESTING};

pub use crate::names::KEYWORDS;
