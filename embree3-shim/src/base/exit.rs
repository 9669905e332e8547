//! The process's exit, where each mode finishes its run: swap mode the
//! reports and traces of the accels still alive, passthrough its report
//! and trace, either the answer log ([`super::answers`]). Each registers
//! what it finishes ([`on_exit`]); one `atexit` handler runs them, in the
//! order registered, each inside the panic boundary (a panic at exit
//! cannot unwind into libc).

use std::sync::{Mutex, Once};

static HOOKS: Mutex<Vec<fn()>> = Mutex::new(Vec::new());
static AT_EXIT: Once = Once::new();

/// Run `hook` at exit (once for each time it is registered).
pub fn on_exit(hook: fn()) {
    AT_EXIT.call_once(|| {
        // SAFETY: `at_exit` is an `extern "C" fn()` that never unwinds.
        let _ = unsafe { libc::atexit(at_exit) };
    });
    HOOKS.lock().unwrap_or_else(|e| e.into_inner()).push(hook);
}

extern "C" fn at_exit() {
    let hooks = std::mem::take(&mut *HOOKS.lock().unwrap_or_else(|e| e.into_inner()));
    for hook in hooks {
        if let Err(p) = rsa::ffi::boundary::catch(hook) {
            let _ = rsa::ffi::boundary::catch(|| eprintln!("rsa_embree3: at exit: {p}"));
        }
    }
}
