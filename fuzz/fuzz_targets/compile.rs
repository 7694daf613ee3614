//! `.bts` source from arbitrary bytes through the whole compiler (load, parse, check, chain, ACCs,
//! specs, the printers): diagnostics or output, never a panic. `cargo +nightly fuzz run compile
//! fuzz/corpus/compile` (seeded from `tests/data`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    // Imports are resolved relative to a folder with no `.bts` files in it.
    let c = btc::compile_bytes(
        Path::new("/nonexistent/fuzz.bts"),
        "fuzz.bts".into(),
        data.to_vec(),
    );
    let _ = c.render_diags(false);
    if let Some((p, bt)) = &c.output {
        let _ = btc::acc::occurrences(bt, p);
        let _ = btc::spec::specs(p, bt);
        let _ = btc::emit::dot(bt, p, None);
        let _ = btc::emit::text_tree(bt, p);
    }
});
