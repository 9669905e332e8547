//! The live accels that have a report file, so that their report is
//! written once more at process exit (API.md, `RSA_REPORT`).
//!
//! Whoever removes an accel from the registry writes its final report: the
//! accel's `rsa_free`, or the exit handler for those still alive. The
//! registry holds an `Arc`, so an accel freed while the exit handler runs
//! stays alive until its report is written.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, Once};

use crate::accel::Accel;

static LIVE: Mutex<BTreeMap<u64, Arc<Accel>>> = Mutex::new(BTreeMap::new());
static NEXT: AtomicU64 = AtomicU64::new(1);
static AT_EXIT: Once = Once::new();

fn live() -> MutexGuard<'static, BTreeMap<u64, Arc<Accel>>> {
    // The map stays consistent whatever panicked while holding the lock.
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Register an accel whose report must be written at exit; returns its key
/// for [`unregister`], or 0 when it has no report file (nothing to do).
pub(crate) fn register(accel: &Arc<Accel>) -> u64 {
    if accel.report_path().is_none() {
        return 0;
    }
    AT_EXIT.call_once(|| {
        // SAFETY: `write_live_reports` is an `extern "C" fn()` that never
        // unwinds. In a shared library glibc's `atexit` registers it with
        // the library's DSO handle, so it also runs (and is dropped) at
        // `dlclose`.
        let _ = unsafe { libc::atexit(write_live_reports) };
    });
    let key = NEXT.fetch_add(1, Ordering::Relaxed);
    live().insert(key, accel.clone());
    key
}

/// Remove an accel; `Some` when the caller is the one to write its final
/// report (the exit handler did not take it first).
pub(crate) fn unregister(key: u64) -> Option<Arc<Accel>> {
    if key == 0 {
        return None;
    }
    live().remove(&key)
}

/// At exit: the final report of every accel still alive.
extern "C" fn write_live_reports() {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let drained = std::mem::take(&mut *live());
        for accel in drained.values() {
            // Nobody is left to hear about a failure.
            let _ = accel.write_report();
        }
    }));
}
