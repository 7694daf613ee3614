//! Wall-clock cost of a world's ticks on one thread: scripted episodes of a scenario, one after
//! another from seed 0 up, until `TICKS` ticks (default 20,000) have run; prints the ticks, the
//! episodes and the seconds. `scripts/bench-arenas.sh` runs it on the largest legal arenas.
//! `cargo run --release --example arena_ticks -- TREE SCENARIO [TICKS]`.

use btc::eval::run_episode;
use btc::runtime::{Mission, Scripted};
use btc::world::minecraft::Minecraft;
use btc::world::warehouse::Warehouse;
use btc::world::{Scenario, World};
use std::path::Path;
use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [tree, scenario, rest @ ..] = args.as_slice() else {
        return Err("usage: arena_ticks TREE SCENARIO [TICKS]".into());
    };
    let ticks: u64 = match rest.first() {
        Some(t) => t.parse().map_err(|_| "TICKS: a number")?,
        None => 20_000,
    };
    let c = btc::compile_file(Path::new(tree))?;
    if c.has_errors() {
        return Err(c.render_diags(btc::diag::Paint::Plain));
    }
    let (p, bt) = c.output.expect("no errors, so a program");
    match p.world.name {
        "minecraft" => time::<Minecraft>(&p, &bt, scenario, ticks),
        "warehouse" => time::<Warehouse>(&p, &bt, scenario, ticks),
        other => Err(format!(
            "arena_ticks runs the embedded worlds, not `{other}`"
        )),
    }
}

fn time<W: World>(
    p: &btc::ir::Program,
    bt: &btc::chain::Bt,
    scenario: &str,
    ticks: u64,
) -> Result<(), String> {
    let s = W::Scenario::load(Path::new(scenario)).map_err(|e| e.to_string())?;
    let m = Mission::<W>::new(p, bt, s)?;
    let start = Instant::now();
    let (mut done, mut episodes) = (0u64, 0u64);
    while done < ticks {
        let left = u32::try_from(ticks - done).unwrap_or(u32::MAX);
        let e = run_episode(&m, m.world(episodes), &mut Scripted, left - 1, &mut ());
        done += e.steps.max(1) as u64;
        episodes += 1;
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{scenario}: {done} ticks in {episodes} episodes, {secs:.2} s ({:.1} us a tick)",
        secs * 1e6 / done as f64
    );
    Ok(())
}
