//! The live accels and probes that have something to finish at exit: a
//! report file to write (API.md, `RSA_REPORT`) or a trace being recorded,
//! which is only renamed to its final name once closed. A program that
//! never frees its handles still leaves a whole trace and its report.
//!
//! Whoever removes an entry from the registry finishes it: the handle's
//! free function, or the exit handler for those still alive. The registry
//! holds an `Arc`, so a handle freed while the exit handler runs stays
//! alive until it is finished.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, Once};

use crate::error::Result;
use crate::run::spec::Mode;
use crate::run::Accel;
use crate::run::Probe;

/// What the registry knows how to finish.
pub(crate) trait Finish: Send + Sync {
    /// Whether there is anything to finish (a report path or a trace).
    fn needs_finish(&self) -> bool;
    /// Close the trace, then write the report; the first error wins, but
    /// the report is written even when the trace could not be closed (it
    /// then says the run is invalid).
    fn finish(&self) -> Result<()>;
}

impl Finish for Accel {
    fn needs_finish(&self) -> bool {
        self.report_path().is_some() || self.mode() == Mode::Record
    }
    fn finish(&self) -> Result<()> {
        let closed = self.close_trace();
        let written = self.write_report();
        closed.and(written)
    }
}

impl Finish for Probe {
    fn needs_finish(&self) -> bool {
        self.report_path().is_some() || self.mode() == Mode::Record
    }
    fn finish(&self) -> Result<()> {
        let closed = self.close_trace();
        let written = self.write_report();
        closed.and(written)
    }
}

type Live = BTreeMap<u64, Arc<dyn Finish>>;

static LIVE: Mutex<Live> = Mutex::new(BTreeMap::new());
static NEXT: AtomicU64 = AtomicU64::new(1);
static AT_EXIT: Once = Once::new();

fn live() -> MutexGuard<'static, Live> {
    // The map stays consistent whatever panicked while holding the lock.
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Register a handle to finish at exit; returns its key for
/// [`unregister`], or 0 when it has nothing to finish.
pub(crate) fn register(item: Arc<dyn Finish>) -> u64 {
    if !item.needs_finish() {
        return 0;
    }
    AT_EXIT.call_once(|| {
        // SAFETY: `finish_live` is an `extern "C" fn()` that never
        // unwinds. In a shared library glibc's `atexit` registers it with
        // the library's DSO handle, so it also runs (and is dropped) at
        // `dlclose`.
        let _ = unsafe { libc::atexit(finish_live) };
    });
    let key = NEXT.fetch_add(1, Ordering::Relaxed);
    live().insert(key, item);
    key
}

/// Remove a handle's entry and finish it, when the exit handler did not
/// take it first (it then finishes it itself).
pub(crate) fn finish(key: u64) -> Result<()> {
    if key == 0 {
        return Ok(());
    }
    let taken = live().remove(&key);
    match taken {
        Some(item) => item.finish(),
        None => Ok(()),
    }
}

/// At exit: finish every handle still alive.
extern "C" fn finish_live() {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let drained = std::mem::take(&mut *live());
        for item in drained.values() {
            // No caller is left to return a failure to: stderr is the one
            // place where a trace or report lost at exit is told.
            if let Err(e) = item.finish() {
                use std::io::Write;
                let _ = writeln!(std::io::stderr(), "librsa: at exit: {}", e.message);
            }
        }
    }));
}
