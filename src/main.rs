//! The `btc` command line: a thin shell over the library. It compiles, checks and runs without
//! libtorch; `btc train` runs the `btc-train` helper, which links it.

mod cli;

use cli::{Stop, TrainArgs};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    cli::run(exec_train_helper)
}

/// `btc train` in `btc`: runs the `btc-train` helper installed beside it with this command line, in
/// this process (as git and cargo run their external subcommands), so that only training maps
/// libtorch. The helper finds libtorch through its rpath (the checkout's `libtorch/lib`, or
/// `libtorch/lib` beside it) or `$LIBTORCH/lib`, which is put first on its `LD_LIBRARY_PATH`.
fn exec_train_helper(_: TrainArgs, _: btc::diag::Paint) -> Result<ExitCode, Stop> {
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the running btc: {e}"))?;
    let helper = exe.with_file_name(format!("btc-train{}", std::env::consts::EXE_SUFFIX));
    if !helper.is_file() {
        return Err(Stop::Error(format!(
            "training needs the `btc-train` helper beside btc, at `{}`; it is built with the `torch` feature (the default: `cargo build --release`, or `cargo install --path .`, builds both)",
            helper.display()
        )));
    }
    let mut cmd = std::process::Command::new(&helper);
    cmd.args(std::env::args_os().skip(1));
    let from_env = std::env::var_os("LIBTORCH").map(|t| PathBuf::from(t).join("lib"));
    if let Some(lib) = &from_env {
        let mut dirs = vec![lib.clone()];
        if let Some(old) = std::env::var_os("LD_LIBRARY_PATH") {
            dirs.extend(std::env::split_paths(&old));
        }
        let joined = std::env::join_paths(dirs).map_err(|e| format!("`LIBTORCH`: {e}"))?;
        cmd.env("LD_LIBRARY_PATH", joined);
    }
    libtorch_found(&helper, from_env)?;
    run_in_place(cmd, &helper)
}

/// Says where libtorch was looked for, rather than leave the dynamic loader to fail, when none of the
/// helper's places has it: `$LIBTORCH/lib`, `LD_LIBRARY_PATH`, the rpath's two folders.
fn libtorch_found(helper: &Path, from_env: Option<PathBuf>) -> Result<(), String> {
    let mut places: Vec<PathBuf> = from_env.into_iter().collect();
    if let Some(p) = std::env::var_os("LD_LIBRARY_PATH") {
        places.extend(std::env::split_paths(&p));
    }
    if let Some(built) = option_env!("BTC_LIBTORCH_LIB") {
        places.push(PathBuf::from(built));
    }
    if let Some(dir) = helper.parent() {
        places.push(dir.join("libtorch").join("lib"));
    }
    let lib = format!(
        "{}torch_cpu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    if places.iter().any(|d| d.join(&lib).is_file()) {
        return Ok(());
    }
    Err(format!(
        "training needs libtorch, and `{lib}` is in none of: {}; set LIBTORCH to a libtorch folder (`bash scripts/fetch-libtorch.sh` makes one in the checkout)",
        places
            .iter()
            .map(|p| format!("`{}`", p.display()))
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

#[cfg(unix)]
fn run_in_place(mut cmd: std::process::Command, helper: &Path) -> Result<ExitCode, Stop> {
    use std::os::unix::process::CommandExt;
    let e = cmd.exec();
    Err(Stop::Error(format!(
        "cannot run `{}`: {e}",
        helper.display()
    )))
}

#[cfg(not(unix))]
fn run_in_place(mut cmd: std::process::Command, helper: &Path) -> Result<ExitCode, Stop> {
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run `{}`: {e}", helper.display()))?;
    Ok(ExitCode::from(
        status.code().unwrap_or(1).clamp(0, 255) as u8
    ))
}
