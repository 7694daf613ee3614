//! Scenario files of both embedded worlds from arbitrary bytes: reading one either fails with a
//! `ScenarioError` or gives a scenario whose arena builds and whose episodes step, without a panic,
//! a hang or unbounded memory. `cargo +nightly fuzz run scenario fuzz/corpus/scenario`.
#![no_main]

use btc::world::{minecraft, warehouse, Scenario, World};
use libfuzzer_sys::fuzz_target;
use std::sync::Arc;

fn exercise<W: World>(text: &str) {
    let Ok(s) = W::Scenario::from_ron(text) else {
        return;
    };
    let layout = Arc::new(W::layout(&s));
    let mut w = W::reset(&s, &layout, 1);
    for i in 0..64 {
        if w.outcome().is_some() {
            break;
        }
        w.step(W::primitive(i % W::vocabulary().primitive_actions.len()));
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    exercise::<minecraft::Minecraft>(text);
    exercise::<warehouse::Warehouse>(text);
});
