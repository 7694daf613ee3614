//! A process-wide request to stop: set by whoever catches the user's Ctrl-C (the Python package's
//! wait loop, the CLI's signal handler), read by long loops between episodes and every few
//! thousand ticks, which then end with an error instead of a result.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running evaluation in the process to stop.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Forgets a request once the runs it was meant for have ended.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// The error a stopped run ends with.
pub const MESSAGE: &str = "interrupted";

/// Turns the first SIGINT or SIGTERM into a [`request`], so that a run ends through its normal
/// error path (its temporary files removed, nothing half-written); a second one ends the process
/// at once, as if nothing were caught.
#[cfg(unix)]
pub fn catch_signals() {
    extern "C" fn on_signal(sig: libc::c_int) {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            // Both are async-signal-safe.
            unsafe {
                libc::signal(sig, libc::SIG_DFL);
                libc::raise(sig);
            }
        }
    }
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: the handler only touches an atomic and calls async-signal-safe functions.
        unsafe {
            libc::signal(sig, on_signal as *const () as libc::sighandler_t);
        }
    }
}

#[cfg(not(unix))]
pub fn catch_signals() {}
