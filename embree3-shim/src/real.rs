//! Passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//! `libembree3.so.3`, opened with `dlopen` (the preloaded shim's symbols
//! do not hide the real ones from `dlsym` on that library's handle). The
//! ray queries are counted per thread (one shared atomic would cost
//! ~11 % of Embree's throughput) and the run is timed from the first call
//! to exit; the counts go to `RSA_REPORT` at exit.

use std::cell::Cell;
use std::sync::OnceLock;
use std::time::Instant;

use thread_local::ThreadLocal;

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
// `ThreadLocal::get_or_default`); other threads read them only at exit,
// when the counting threads have finished their queries.
unsafe impl Sync for Counts {}

static COUNTS: OnceLock<ThreadLocal<Counts>> = OnceLock::new();

#[inline]
pub fn counts() -> &'static Counts {
    COUNTS.get_or_init(ThreadLocal::new).get_or_default()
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
    if let Some(tl) = COUNTS.get() {
        for t in tl.iter() {
            c += t.closest.get();
            ch += t.closest_hits.get();
            a += t.any.get();
            ah += t.any_hits.get();
        }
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
