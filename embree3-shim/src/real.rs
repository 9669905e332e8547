//! Passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//! `libembree3.so.3`, opened with `dlopen` (the preloaded shim's symbols
//! do not hide the real ones from `dlsym` on that library's handle).
//!
//! This module is the part every call pays for: whether the process is in
//! passthrough mode (decided once, at the first call) and the calling
//! thread's counters. The modes of a passthrough run (record, replay,
//! verify, the report) are in [`crate::pass`].
//!
//! The ray queries are counted per thread (one shared atomic would cost
//! ~11 % of Embree's throughput) through a `const`-initialised
//! thread-local pointer: a plain TLS load a query, with the allocation of
//! the thread's slot on a cold path the first time.

use std::cell::Cell;
use std::sync::{Mutex, OnceLock};

use crossbeam_utils::CachePadded;

pub use crate::exports::Real;
use crate::pass::Pass;

pub const LIBRARY: &str = "libembree3.so.3";

/// `Some` in passthrough mode.
static PASS: OnceLock<Option<Pass>> = OnceLock::new();

/// The accelerator name of `RSA_ACCEL` (before any `:` or `;`).
pub fn accel_name() -> String {
    let v = std::env::var("RSA_ACCEL").unwrap_or_default();
    v.split([':', ';']).next().unwrap_or("").trim().to_string()
}

#[cold]
#[inline(never)]
fn init() -> &'static Option<Pass> {
    PASS.get_or_init(|| {
        if accel_name() != "embree" {
            return None;
        }
        let real = match Real::load(LIBRARY) {
            Ok(r) => r,
            Err(e) => {
                eprintln!(
                    "rsa_embree3: RSA_ACCEL=embree forwards every call to {LIBRARY}, which \
                     could not be loaded: {e}"
                );
                std::process::exit(2);
            }
        };
        match Pass::new(real) {
            Ok(p) => {
                crate::report::at_exit_once();
                Some(p)
            }
            Err(e) => {
                eprintln!("rsa_embree3: RSA_ACCEL=embree: {e}");
                std::process::exit(2);
            }
        }
    })
}

/// The passthrough run, when in passthrough mode.
#[inline(always)]
pub fn pass() -> Option<&'static Pass> {
    match PASS.get() {
        Some(p) => p.as_ref(),
        None => init().as_ref(),
    }
}

/// The real library when in passthrough mode.
#[inline(always)]
pub fn get() -> Option<&'static Real> {
    pass().map(|p| &p.real)
}

/// One thread's counts. Only the owning thread writes them.
#[derive(Default)]
pub struct Counts {
    pub closest: Cell<u64>,
    pub closest_hits: Cell<u64>,
    pub any: Cell<u64>,
    pub any_hits: Cell<u64>,
    /// Query calls forwarded to Embree (none in replay).
    pub forwarded: Cell<u64>,
    /// Intersection tests of the ideal RSA (replay), counted when the run
    /// counts, by query kind.
    pub closest_succ: Cell<u64>,
    pub closest_fail: Cell<u64>,
    pub any_succ: Cell<u64>,
    pub any_fail: Cell<u64>,
    /// Nanoseconds inside the query calls, when timed.
    pub inside_ns: Cell<u64>,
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
    /// This thread's counts, null until its first query. `const` and
    /// without a destructor: no lazy-initialisation check on access, and
    /// readable while the thread's other thread-locals are destroyed.
    /// Under `viewer --threads 1 --benchmark` passthrough kept about 0.91
    /// of Embree's throughput with the `thread_local` crate's lookup, 0.95
    /// with a lazily initialised `thread_local!` reference.
    static MINE: Cell<*const Counts> = const { Cell::new(std::ptr::null()) };
}

#[cold]
#[inline(never)]
fn new_counts() -> &'static Counts {
    let c: &'static CachePadded<Counts> = Box::leak(Box::default());
    ALL.lock().unwrap_or_else(|e| e.into_inner()).push(c);
    let _ = MINE.try_with(|m| m.set(&**c as *const Counts));
    c
}

#[inline(always)]
pub fn counts() -> &'static Counts {
    let p = MINE.with(|m| m.get());
    if p.is_null() {
        new_counts()
    } else {
        // SAFETY: a non-null `MINE` points to a leaked `Counts`.
        unsafe { &*p }
    }
}

#[inline(always)]
pub fn add(c: &Cell<u64>, n: u64) {
    c.set(c.get() + n);
}

/// The sums over all threads, in the order of [`Counts`]' fields.
pub fn totals() -> [u64; 10] {
    let mut s = [0u64; 10];
    for t in ALL.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        let v = [
            &t.closest,
            &t.closest_hits,
            &t.any,
            &t.any_hits,
            &t.forwarded,
            &t.closest_succ,
            &t.closest_fail,
            &t.any_succ,
            &t.any_fail,
            &t.inside_ns,
        ];
        for (a, c) in s.iter_mut().zip(v) {
            *a += c.get();
        }
    }
    s
}

/// The passthrough run's report and trace, at exit.
pub fn finish() {
    if let Some(Some(p)) = PASS.get() {
        p.finish();
    }
}
