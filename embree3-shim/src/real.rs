//! Passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//! `libembree3.so.3`, opened with `dlopen` (the preloaded shim's symbols
//! do not hide the real ones from `dlsym` on that library's handle). The
//! ray queries are counted per thread (one shared atomic would cost
//! ~11 % of Embree's throughput) and the run is timed from the first call
//! to exit; the counts go to `RSA_REPORT` at exit.

use std::cell::Cell;
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use crossbeam_utils::CachePadded;

pub use crate::exports::Real;

pub const LIBRARY: &str = "libembree3.so.3";

struct Run {
    real: Option<Real>,
    start: Instant,
}

static RUN: OnceLock<Run> = OnceLock::new();

/// The accelerator name of `RSA_ACCEL` (before any `:` or `;`).
pub fn accel_name() -> String {
    let v = std::env::var("RSA_ACCEL").unwrap_or_default();
    v.split([':', ';']).next().unwrap_or("").trim().to_string()
}

fn run() -> &'static Run {
    RUN.get_or_init(|| {
        let real = if accel_name() == "embree" {
            match Real::load(LIBRARY) {
                Ok(r) => Some(r),
                Err(e) => {
                    eprintln!(
                        "rsa_embree3: RSA_ACCEL=embree forwards every call to {LIBRARY}, which \
                         could not be loaded: {e}"
                    );
                    std::process::exit(2);
                }
            }
        } else {
            None
        };
        if real.is_some() {
            crate::report::at_exit_once();
        }
        Run {
            real,
            start: Instant::now(),
        }
    })
}

/// The real library when in passthrough mode.
#[inline]
pub fn get() -> Option<&'static Real> {
    run().real.as_ref()
}

#[derive(Default)]
pub struct Counts {
    pub closest: Cell<u64>,
    pub closest_hits: Cell<u64>,
    pub any: Cell<u64>,
    pub any_hits: Cell<u64>,
}

// SAFETY: each thread's `Counts` is written only by that thread (through
// `counts`); other threads read them only at exit, when the counting
// threads have finished their queries.
unsafe impl Sync for Counts {}

/// Every thread's counts, for the report at exit. Each is leaked (a few
/// cache lines per thread the program ever made), so that it outlives its
/// thread, and padded to cache lines of its own.
static ALL: Mutex<Vec<&'static CachePadded<Counts>>> = Mutex::new(Vec::new());

thread_local! {
    /// This thread's counts: a plain thread-local reference, one TLS read
    /// a query. Under `viewer --threads 1 --benchmark` passthrough kept
    /// about 0.91 of Embree's throughput with the `thread_local` crate's
    /// lookup and 0.95 with this (medians of 6 and 8 interleaved runs). It
    /// has no destructor, so it stays readable while the thread's other
    /// thread-locals are destroyed.
    static MINE: &'static CachePadded<Counts> = {
        let c: &'static CachePadded<Counts> = Box::leak(Box::default());
        ALL.lock().unwrap_or_else(|e| e.into_inner()).push(c);
        c
    };
}

#[inline]
pub fn counts() -> &'static Counts {
    MINE.with(|c| -> &'static Counts { c })
}

#[inline]
pub fn add(c: &Cell<u64>, n: u64) {
    c.set(c.get() + n);
}

/// The passthrough run's report, when `RSA_REPORT` is set.
pub fn write_report() {
    let Some(run) = RUN.get() else { return };
    if run.real.is_none() {
        return;
    }
    let Ok(path) = std::env::var("RSA_REPORT") else {
        return;
    };
    let t_r = run.start.elapsed().as_secs_f64();
    let (mut c, mut ch, mut a, mut ah) = (0, 0, 0, 0);
    for t in ALL.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        c += t.closest.get();
        ch += t.closest_hits.get();
        a += t.any.get();
        ah += t.any_hits.get();
    }
    let json = serde_json::json!({
        "accel": "embree (passthrough to libembree3.so.3)",
        "mode": "normal",
        "queries": {
            "closest": { "queries": c, "hits": ch },
            "any": { "queries": a, "hits": ah },
            "all": { "queries": c + a, "hits": ch + ah },
        },
        "n_ts": null,
        "n_it": null,
        "n_ts_note": "Embree does not expose its traversal steps: N_TS is unknown",
        "t_r": t_r,
        "valid": true,
    });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default();
    if let Err(e) = std::fs::write(&path, text + "\n") {
        eprintln!("rsa_embree3: writing the report {path}: {e}");
    }
}
