//! The accels of committed scenes that have something to finish: a report
//! to write (`RSA_REPORT`) or a trace being recorded. A build's entry is
//! finished when the build goes (rebuild or release of its scene), or at
//! exit for the builds still alive, as librsa does for its own handles.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, Once};

use rsa::run::spec::Mode;
use rsa::run::Accel;

static LIVE: Mutex<BTreeMap<u64, Arc<Accel>>> = Mutex::new(BTreeMap::new());
static NEXT: AtomicU64 = AtomicU64::new(1);
static AT_EXIT: Once = Once::new();

/// Make sure the exit handler runs: before the first accel is kept, or
/// when a scene goes to Embree ([`super::forwarded::list`]).
pub fn at_exit_once() {
    AT_EXIT.call_once(|| crate::base::exit::on_exit(at_exit));
}

fn finish_one(a: &Accel) {
    let closed = a.close_trace();
    let written = write_report(a);
    if let Err(e) = closed.and(written) {
        eprintln!("rsa_embree3: finishing the run of a scene: {}", e.message);
    }
}

/// Whether a report was written.
static WROTE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The accel's report, with the scenes of the process that went to
/// Embree so far ([`super::forwarded::listed`]) when there are any.
fn write_report(a: &Accel) -> rsa::error::Result<()> {
    let Some(path) = a.report_path() else {
        return Ok(());
    };
    WROTE.store(true, Ordering::Relaxed);
    let forwarded = super::forwarded::listed();
    let mut json: serde_json::Value =
        serde_json::from_str(&a.report_json()).unwrap_or_else(|_| serde_json::json!({}));
    if let Some(o) = json.as_object_mut() {
        // The clock is the shim's, at its entry points ([`crate::swap::inside`]).
        o.extend(crate::swap::inside::facts());
        if !forwarded.is_empty() {
            o.insert(
                "forwarded_scenes".into(),
                serde_json::Value::Array(forwarded),
            );
        }
    }
    let text = serde_json::to_string_pretty(&json).unwrap_or_default();
    rsa::report::write_whole(std::path::Path::new(path), text.as_bytes())
}

/// At exit, when scenes went to Embree and no scene of librsa's wrote
/// the report `RSA_REPORT` asks for: a report listing them alone.
fn report_forwarded_alone() {
    let forwarded = super::forwarded::listed();
    if forwarded.is_empty() || WROTE.load(Ordering::Relaxed) || crate::base::mode::passthrough() {
        return;
    }
    let Ok(path) = std::env::var("RSA_REPORT") else {
        return;
    };
    if path.is_empty() {
        return;
    }
    let json = serde_json::json!({ "forwarded_scenes": forwarded });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default();
    if let Err(e) = rsa::report::write_whole(std::path::Path::new(&path), text.as_bytes()) {
        eprintln!(
            "rsa_embree3: writing the report of the scenes that went to Embree: {}",
            e.message
        );
    }
}

/// Keep `a` to finish later; 0 when it has nothing to finish.
pub fn register(a: Arc<Accel>) -> u64 {
    if a.report_path().is_none() && a.mode() != Mode::Record {
        return 0;
    }
    at_exit_once();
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

/// At exit: the runs of the accels still alive, and the report of the
/// forwarded scenes when no accel wrote one.
fn at_exit() {
    let drained = std::mem::take(&mut *LIVE.lock().unwrap_or_else(|e| e.into_inner()));
    for a in drained.values() {
        finish_one(a);
    }
    report_forwarded_alone();
}
