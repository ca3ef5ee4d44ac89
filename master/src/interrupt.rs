//! A request to stop (Ctrl-C, SIGTERM), set by the program's signal handler and read by the
//! episode engine every 256 steps, with its cancel flag: the episodes in progress stop at that
//! communication point with whole rows, the ones not started are not started, and the run
//! writes what was done (with `interrupted`) before it reports the interruption.
//!
//! [`request`] only stores to an atomic, so a signal handler may call it.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running episode to stop (async-signal-safe).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Whether a stop was asked for.
#[must_use]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// The exit status of an interrupted command (128 + SIGINT, the shell's convention).
pub const EXIT_STATUS: u8 = 130;
