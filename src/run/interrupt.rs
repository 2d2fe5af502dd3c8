//! SIGINT and SIGTERM (Slurm's time limit, preemption, Ctrl-C) as a flag: the pool stops taking jobs
//! and the running ones stop at their next step, uncommitted, so nothing half-written is left.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Routes SIGINT and SIGTERM to the flag for the rest of the process.
pub fn install() -> std::io::Result<()> {
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, &INTERRUPTED)?;
    }
    Ok(())
}

/// The flag the signals set.
pub fn flag() -> &'static AtomicBool {
    &INTERRUPTED
}

pub fn requested() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}
