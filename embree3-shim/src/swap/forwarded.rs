//! Swap mode's side of the scenes that go to Embree ([`crate::base::fallback`]
//! makes them): their queries, which the real library answers with the
//! application's context, the note on stderr of why a scene went, and
//! their list for the reports.

use std::cell::Cell;
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

thread_local! {
    /// Queries of forwarded scenes in progress on this thread.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

/// Run `f`, a query of a forwarded scene: while it runs, the thread's
/// `rtcFilterIntersection` / `rtcFilterOcclusion` go to the real library
/// ([`in_query`]), and a native user geometry's current query is hidden
/// ([`super::user::outside`]).
pub fn query<R>(f: impl FnOnce() -> R) -> R {
    struct Leave;
    impl Drop for Leave {
        fn drop(&mut self) {
            let _ = DEPTH.try_with(|d| d.set(d.get().saturating_sub(1)));
        }
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    let _leave = Leave;
    super::user::outside(f)
}

/// Whether the innermost query of this thread is a forwarded scene's.
pub fn in_query() -> bool {
    DEPTH.try_with(|d| d.get() > 0).unwrap_or(false)
}

/// Tell on stderr that a scene goes to Embree: `first` once per process
/// for each `key` (what swap mode lacks); with `RSA_EMBREE_FORWARD=each`,
/// `each` at every such commit too, so that a program's runs can be
/// told apart (`scripts/embree_verify_families.sh`).
pub fn tell(key: &str, first: impl FnOnce() -> String, each: impl FnOnce() -> String) {
    static TOLD: Mutex<BTreeSet<String>> = Mutex::new(BTreeSet::new());
    static EACH: OnceLock<bool> = OnceLock::new();
    let mut told = TOLD.lock().unwrap_or_else(|e| e.into_inner());
    if told.insert(key.to_string()) {
        eprintln!("rsa_embree3: {}", first());
    }
    if *EACH.get_or_init(|| std::env::var("RSA_EMBREE_FORWARD").as_deref() == Ok("each")) {
        eprintln!("rsa_embree3: {}", each());
    }
}

/// One forwarded scene, as the reports list it.
pub struct Listed {
    pub scene: u64,
    pub why: String,
    pub queries: Arc<AtomicU64>,
}

static LISTED: Mutex<Vec<Listed>> = Mutex::new(Vec::new());

/// Note that scene `serial` went to Embree (once per scene); its query
/// counter.
pub fn list(serial: u64, why: &str) -> Arc<AtomicU64> {
    let mut l = LISTED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(e) = l.iter().find(|e| e.scene == serial) {
        return e.queries.clone();
    }
    let queries = Arc::new(AtomicU64::new(0));
    super::report::at_exit_once();
    l.push(Listed {
        scene: serial,
        why: why.to_string(),
        queries: queries.clone(),
    });
    queries
}

/// The forwarded scenes so far, as JSON: scene number (in the order the
/// program made its scenes, from 1), why, and the query count.
pub fn listed() -> Vec<serde_json::Value> {
    LISTED
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .map(|e| {
            serde_json::json!({
                "scene": e.scene,
                "why": e.why,
                "queries": e.queries.load(Ordering::Relaxed),
            })
        })
        .collect()
}
