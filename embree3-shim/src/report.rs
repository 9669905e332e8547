//! The accels of committed scenes that have something to finish: a report
//! to write (`RSA_REPORT`) or a trace being recorded. A build's entry is
//! finished when the build goes (rebuild or release of its scene), or at
//! exit for the builds still alive, as librsa does for its own handles.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, Once};

use rsa::accel::spec::Mode;
use rsa::accel::Accel;

static LIVE: Mutex<BTreeMap<u64, Arc<Accel>>> = Mutex::new(BTreeMap::new());
static NEXT: AtomicU64 = AtomicU64::new(1);
static AT_EXIT: Once = Once::new();

fn finish_one(a: &Accel) {
    let closed = a.close_trace();
    let written = a.write_report();
    if let Err(e) = closed.and(written) {
        eprintln!("rsa_embree3: finishing the run of a scene: {}", e.message);
    }
}

/// Keep `a` to finish later; 0 when it has nothing to finish.
pub fn register(a: Arc<Accel>) -> u64 {
    if a.report_path().is_none() && a.mode() != Mode::Record {
        return 0;
    }
    AT_EXIT.call_once(|| {
        // SAFETY: `at_exit` is an `extern "C" fn()` that never unwinds.
        let _ = unsafe { libc::atexit(at_exit) };
    });
    let key = NEXT.fetch_add(1, Ordering::Relaxed);
    LIVE.lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, a);
    key
}

/// Finish the entry `key` unless the exit handler took it.
pub fn finish(key: u64) {
    if key == 0 {
        return;
    }
    let taken = LIVE.lock().unwrap_or_else(|e| e.into_inner()).remove(&key);
    if let Some(a) = taken {
        finish_one(&a);
    }
}

extern "C" fn at_exit() {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let drained = std::mem::take(&mut *LIVE.lock().unwrap_or_else(|e| e.into_inner()));
        for a in drained.values() {
            finish_one(a);
        }
        crate::real::finish();
    }));
}

/// Make sure the exit handler runs (passthrough mode registers no accel).
pub fn at_exit_once() {
    AT_EXIT.call_once(|| {
        // SAFETY: as in `register`.
        let _ = unsafe { libc::atexit(at_exit) };
    });
}
