//! SIGINT / SIGTERM turned into a stop request that long commands honour at the next time step
//! (closing their files, the summary marked `"completed": false`); a second signal ends the
//! process at once, as the default action would.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    if STOP.swap(true, Ordering::SeqCst) {
        // SAFETY: signal and raise are async-signal-safe
        unsafe {
            libc::signal(sig, libc::SIG_DFL);
            libc::raise(sig);
        }
    }
    SIGNAL.store(sig, Ordering::SeqCst);
}

/// Installs the handlers (only commands that poll `flag` call this: elsewhere Ctrl-C must
/// keep ending the process at once).
pub fn install() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only touches atomics and async-signal-safe calls
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}

/// Set once a stop was requested.
pub fn flag() -> &'static AtomicBool {
    &STOP
}

/// The signal that asked to stop, by number (None: none yet).
pub fn number() -> Option<i32> {
    Some(SIGNAL.load(Ordering::SeqCst)).filter(|&s| s != 0)
}

/// The signal that asked to stop, by name.
pub fn received() -> Option<&'static str> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        libc::SIGINT => Some("SIGINT"),
        libc::SIGTERM => Some("SIGTERM"),
        _ => Some("a signal"),
    }
}
