//! SIGINT and SIGTERM as a flag the loop reads on every tick: an atomic load, no lock, no
//! system call. The handler only stores the flag (async-signal-safe) and is installed without
//! `SA_RESTART`, so a signal that arrives while the loop waits for the plant also interrupts
//! that wait.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_termination(_: libc::c_int) {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Installs the handler for SIGINT and SIGTERM (replacing iceoryx2's own, which would only be
/// seen by its waits). Idempotent.
pub fn install() -> std::io::Result<()> {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction with a handler that only stores an atomic flag, an empty
        // mask and no flags is a valid argument; the previous action is not needed.
        let rc = unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_termination as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(sig, &action, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Whether SIGINT or SIGTERM arrived since [`install`].
pub fn termination_requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_signal_sets_the_flag() {
        super::install().unwrap();
        assert!(!super::termination_requested());
        // SAFETY: raising a signal whose handler was just installed
        unsafe { libc::raise(libc::SIGTERM) };
        assert!(super::termination_requested());
    }
}
