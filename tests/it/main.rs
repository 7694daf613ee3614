//! The one integration-test binary: compiler snapshots, CLI behaviour, and the world and interpreter.

mod analyze;
mod architecture;
mod cli;
mod compiler;
mod intervals;
mod learn;
mod monitor;
mod parameters;
mod robust;
mod sweep;
mod tick;
mod trees;
mod trust;
mod warehouse;
mod world;
mod worlds;

/// Sends `signal` (`-INT`, `-TERM`) to `child` and waits for it: it must end within `within`
/// seconds through btc's error path, exit status 130 and "interrupted". Returns its output.
#[cfg(unix)]
fn interrupt_and_wait(
    child: std::process::Child,
    signal: &str,
    within: u64,
) -> std::process::Output {
    let status = std::process::Command::new("kill")
        .arg(signal)
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(status.success());
    let sent = std::time::Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(
        sent.elapsed().as_secs() < within,
        "{signal}: took {:?}",
        sent.elapsed()
    );
    assert_eq!(out.status.code(), Some(130), "{signal}: {out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    out
}
