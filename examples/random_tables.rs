//! Writes random minecraft action tables (`btc::gen::random_table`) for conformance tests:
//! `cargo run --example random_tables -- DIR COUNT [SEED]` writes DIR/random_K.bts.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(dir), Some(count)) = (
        args.first(),
        args.get(1).and_then(|c| c.parse::<u64>().ok()),
    ) else {
        eprintln!("usage: random_tables DIR COUNT [SEED]");
        std::process::exit(2);
    };
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let dir = std::path::Path::new(dir);
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("error: cannot create `{}`: {e}", dir.display());
        std::process::exit(1);
    }
    for k in 0..count {
        let table = btc::gen::random_table(
            seed.wrapping_add(k),
            6 + (k % 7) as usize,
            5 + (k % 5) as usize,
        );
        let path = dir.join(format!("random_{k}.bts"));
        if let Err(e) = btc::atomic_write(&path, table.as_bytes()) {
            eprintln!("error: cannot write `{}`: {e}", path.display());
            std::process::exit(1);
        }
    }
}
