//! SIGTERM and SIGUSR1 as a request to stop: [`install`] replaces their
//! default action (die on the spot) with a handler that only records the
//! signal; the training loops look at [`pending`] at their next safe point
//! (where a checkpoint can be written), save a checkpoint there and stop with
//! [`RunError::Interrupted`](super::RunError::Interrupted). The CLI then
//! exits with [`EXIT_INTERRUPTED`]; the same command continues the run.
//!
//! This is what a cluster's time limit needs: Slurm sends SIGUSR1 (asked
//! for with `--signal=B:USR1@<seconds>`) or SIGTERM (at the limit, or on
//! `scancel`) some time before it kills the job. SIGKILL cannot be caught:
//! it still loses the work since the last periodic checkpoint.

use std::sync::atomic::{AtomicI32, Ordering};

/// Exit status of `hirl train` and `hirl reproduce` after a SIGTERM or
/// SIGUSR1 stopped them with a checkpoint written (EX_TEMPFAIL of
/// sysexits.h: "try again later"); running the same command continues.
pub const EXIT_INTERRUPTED: u8 = 75;

/// The signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

extern "C" fn record(signal: libc::c_int) {
    // Only an atomic store: nothing else is async-signal-safe here.
    RECEIVED.store(signal, Ordering::SeqCst);
}

/// Handles SIGTERM and SIGUSR1 by recording them (see the module doc).
/// Call once, before training; returns the OS error if a handler could not
/// be installed.
pub fn install() -> std::io::Result<()> {
    for signal in [libc::SIGTERM, libc::SIGUSR1] {
        // SAFETY: `record` only stores into an atomic, which is
        // async-signal-safe; the sigaction struct is fully initialised
        // (zeroed, then the handler and an empty mask set).
        let ok = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = record as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut()) == 0
        };
        if !ok {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The signal that asked the process to stop, if one did.
pub fn pending() -> Option<Signal> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        libc::SIGUSR1 => Some(Signal::Usr1),
        _ => Some(Signal::Term),
    }
}

/// A signal that asks a run to stop at its next checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Term,
    Usr1,
}

impl std::fmt::Display for Signal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Signal::Term => "SIGTERM",
            Signal::Usr1 => "SIGUSR1",
        })
    }
}
