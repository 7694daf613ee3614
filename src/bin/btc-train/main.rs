//! `btc-train`: the `btc` command line with training linked in, which `btc train` runs. Apart from
//! `btc` so that compiling, checking and running never map libtorch (about 0.45 s a start).

#[path = "../../cli.rs"]
mod cli;
mod train;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Before libtorch's first call: MKL, inside libtorch, reads this once, and otherwise runs matrix
    // products on every core in each thread that trains a lane. Its split of the work (and so the
    // rounding) would then depend on how many policies share a lane, and lanes would fight for cores.
    // `tch::set_num_threads(1)` in the lane's thread does not reach it.
    std::env::set_var("MKL_NUM_THREADS", "1");
    cli::run(train::train)
}
