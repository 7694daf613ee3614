//! Embedded worlds. A world declares its vocabulary (for the checker) and simulates (for the
//! interpreter). Nothing here knows the `.bts` syntax.

pub mod minecraft;
pub mod vocab;

pub use vocab::{Param, SensorSpec, SkillRef, SkillSpec, Slot, Ty, Vocabulary};

/// Every world btc embeds, by the name a `world` line uses.
pub fn by_name(name: &str) -> Option<&'static Vocabulary> {
    [&minecraft::VOCABULARY]
        .into_iter()
        .find(|v| v.name == name)
}

pub fn names() -> Vec<&'static str> {
    vec![minecraft::VOCABULARY.name]
}
