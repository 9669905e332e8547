//! API.md "An application's own RSA: probes": `rsa_probe`, the C skin of
//! [`crate::run::Probe`]. A renderer keeps its own accelerator and
//! reports its operations through these calls; the modes, trace files,
//! reports and the profiling driver are those of `rsa_accel`.
//!
//! A query: `rsa_probe_begin` (closest hit) or `rsa_probe_begin_any` (any
//! hit); then the application's own traversal, with `rsa_probe_step` for
//! every node it visits and `rsa_probe_test` for every intersection test
//! (each performed `rsa_probe_k` times) or, when `rsa_probe_replaying`,
//! one test of the object `rsa_probe_replay_next` names; then
//! `rsa_probe_answer` (or `rsa_probe_answer_at`, with the distance, so that
//! verify can tell ties). Additions to API.md: `rsa_probe_begin_any`,
//! `rsa_probe_answer_at`, `rsa_probe_objects`, `rsa_probe_counting`,
//! `rsa_probe_tp_begin`, `rsa_probe_tp_end`, `rsa_probe_report_json`.

use std::ffi::CStr;
use std::os::raw::{c_char, c_int};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::geometry::{Ray, NO_HIT};
use crate::run::Probe;
use crate::stats::{NodeKind, QueryKind, Sigma};

use super::boundary::{entry, FailValue};
use super::handle::{self, Opaque, PROBE_TAG};
use super::registry;
use super::types::{
    rsa_output, rsa_probe, rsa_ray, rsa_status, RSA_NODE_ELEMENTARY, RSA_NODE_EMPTY,
    RSA_NODE_GENERIC,
};

/// What an `rsa_probe` handle owns.
pub(crate) struct LiveProbe {
    probe: Arc<Probe>,
    /// Its key in the exit-time registry (0: not registered).
    registry_key: u64,
}

impl Opaque for rsa_probe {
    type Inner = LiveProbe;
    const MAGIC: u64 = PROBE_TAG;
    const NAME: &'static str = "rsa_probe";
}

/// An object id whose failure value is `RSA_NO_HIT` (0 is an object).
struct ObjectId(u32);

impl FailValue for ObjectId {
    fn fail(_: rsa_status) -> Self {
        ObjectId(NO_HIT)
    }
}

/// A repetition factor whose failure value is 1 (0 would skip the test).
struct Repeats(u32);

impl FailValue for Repeats {
    fn fail(_: rsa_status) -> Self {
        Repeats(1)
    }
}

/// # Safety
/// `probe` is NULL or a probe handle not freed during the borrow.
unsafe fn probe_ref<'a>(probe: *const rsa_probe) -> Result<&'a Probe> {
    // SAFETY: forwarded to the caller.
    Ok(&unsafe { handle::borrow::<rsa_probe>(probe, "probe") }?.probe)
}

/// A new probe for the application's own RSA named `name` (NULL or "":
/// "probe"), with optional run options after a `;` as in an accel string
/// (`"mygrid;mode=record;trace=FILE"`), else from the environment
/// (`RSA_MODE`, `RSA_TRACE`, `RSA_K`, `RSA_COUNT`, `RSA_REPLAY`,
/// `RSA_REPORT`). In replay and verify mode the trace is read here, before
/// anything is timed. NULL on failure (see `rsa_last_error`).
///
/// # Safety
/// `name` is NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_new(name: *const c_char) -> *mut rsa_probe {
    entry!("rsa_probe_new", {
        let name = if name.is_null() {
            None
        } else {
            // SAFETY: non-NULL, and the caller guarantees a NUL-terminated
            // string.
            let s = unsafe { CStr::from_ptr(name) };
            Some(
                s.to_str()
                    .map_err(|_| Error::invalid(format!("name {s:?} is not UTF-8")))?,
            )
        };
        let probe = Arc::new(Probe::new(name, &|k| std::env::var(k).ok())?);
        let registry_key = registry::register(probe.clone());
        Ok(handle::into_raw::<rsa_probe>(LiveProbe {
            probe,
            registry_key,
        }))
    })
}

/// Free a probe (NULL is a no-op): its JSON report is written to
/// `RSA_REPORT` (or `report=`) and, in record mode, its trace closed under
/// its final name.
///
/// # Safety
/// `probe` is NULL or a probe handle, in use by no other call.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_free(probe: *mut rsa_probe) {
    entry!("rsa_probe_free", {
        // SAFETY: the caller passes NULL or a probe handle it no longer uses.
        let Some(live) = unsafe { handle::take(probe, "probe") }? else {
            return Ok(());
        };
        registry::finish(live.registry_key)
    })
}

/// Sigma of the application's data structure: generic nodes, elementary
/// nodes (empty ones included), empty elementary nodes, object references.
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_sigma(
    probe: *mut rsa_probe,
    n_g: u64,
    n_e: u64,
    n_ee: u64,
    n_er: u64,
) {
    entry!("rsa_probe_sigma", {
        if n_ee > n_e {
            return Err(Error::invalid(format!(
                "n_ee {n_ee} exceeds n_e {n_e} (empty elementary nodes are elementary nodes)"
            )));
        }
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.set_sigma(Sigma {
            n_g,
            n_e,
            n_ee,
            n_er,
        });
        Ok(())
    })
}

/// N_OBJ: the objects the application's RSA holds (an addition to API.md).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_objects(probe: *mut rsa_probe, n_obj: u64) {
    entry!("rsa_probe_objects", {
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.set_objects(n_obj);
        Ok(())
    })
}

/// T_B as the application measured it, in seconds. Without a
/// `rsa_probe_tp_begin` bracket, T_R is measured from this call.
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_build_time(probe: *mut rsa_probe, seconds: f64) {
    entry!("rsa_probe_build_time", {
        if !(seconds >= 0.0 && seconds.is_finite()) {
            return Err(Error::invalid(format!(
                "seconds {seconds} is not a finite time >= 0"
            )));
        }
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.set_build_time(seconds);
        Ok(())
    })
}

/// # Safety
/// `probe` is NULL or a probe handle; `ray` is NULL or readable.
unsafe fn begin(probe: *mut rsa_probe, ray: *const rsa_ray, kind: QueryKind) -> Result<()> {
    // SAFETY: the caller passes NULL or a probe handle.
    let p = unsafe { probe_ref(probe) }?;
    if ray.is_null() {
        return Err(Error::null("ray is NULL"));
    }
    // SAFETY: non-NULL, and the caller guarantees it is readable.
    let ray: Ray = unsafe { ray.read() }.into();
    p.begin(&ray, kind)
}

/// Start a closest-hit query with `ray`. An invalid ray is counted as an
/// invalid query (no query is then under way); in replay mode a ray that
/// does not match the trace stops the replay ("... diverged at query N").
///
/// # Safety
/// `probe` is NULL or a probe handle; `ray` is NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_begin(probe: *mut rsa_probe, ray: *const rsa_ray) {
    // SAFETY: forwarded to the caller.
    entry!("rsa_probe_begin", {
        unsafe { begin(probe, ray, QueryKind::Closest) }
    })
}

/// Start an any-hit (occlusion) query with `ray` (an addition to API.md);
/// its answer is an object that blocks the ray, or `RSA_NO_HIT`.
///
/// # Safety
/// `probe` is NULL or a probe handle; `ray` is NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_begin_any(probe: *mut rsa_probe, ray: *const rsa_ray) {
    // SAFETY: forwarded to the caller.
    entry!("rsa_probe_begin_any", {
        unsafe { begin(probe, ray, QueryKind::Any) }
    })
}

/// One traversal step into a node: `RSA_NODE_GENERIC`,
/// `RSA_NODE_ELEMENTARY` or `RSA_NODE_EMPTY`.
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_step(probe: *mut rsa_probe, node_kind: c_int) {
    entry!("rsa_probe_step", {
        let kind = match node_kind {
            RSA_NODE_GENERIC => NodeKind::Generic,
            RSA_NODE_ELEMENTARY => NodeKind::Elementary,
            RSA_NODE_EMPTY => NodeKind::Empty,
            k => {
                return Err(Error::invalid(format!(
                    "node_kind {k} is not RSA_NODE_GENERIC (0), RSA_NODE_ELEMENTARY (1) or RSA_NODE_EMPTY (2)"
                )))
            }
        };
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.step(kind);
        Ok(())
    })
}

/// One intersection test done, successful or not (counted once, however
/// many times `rsa_probe_k` had it performed).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_test(probe: *mut rsa_probe, success: bool) {
    entry!("rsa_probe_test", {
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.test(success);
        Ok(())
    })
}

/// How many times to perform each intersection test (K; 1 for a NULL
/// probe, never 0).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_k(probe: *const rsa_probe) -> u32 {
    let k: Repeats = entry!("rsa_probe_k", {
        // SAFETY: the caller passes NULL or a probe handle.
        Ok(Repeats(unsafe { probe_ref(probe) }?.k()))
    });
    k.0
}

/// Whether the probe counts (`RSA_COUNT`, on by default): when it does
/// not (the timed runs of the profiling driver), `rsa_probe_step` and
/// `rsa_probe_test` count nothing, and the application may skip them (an
/// addition to API.md).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_counting(probe: *const rsa_probe) -> bool {
    entry!("rsa_probe_counting", {
        // SAFETY: the caller passes NULL or a probe handle.
        Ok(unsafe { probe_ref(probe) }?.counting())
    })
}

/// Whether the probe replays a trace: the application then tests only the
/// object `rsa_probe_replay_next` names, and traverses nothing.
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_replaying(probe: *const rsa_probe) -> bool {
    entry!("rsa_probe_replaying", {
        // SAFETY: the caller passes NULL or a probe handle.
        Ok(unsafe { probe_ref(probe) }?.replaying())
    })
}

/// The recorded answer of the query under way, or `RSA_NO_HIT` (also when
/// the replay has stopped, or no query is under way).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_replay_next(probe: *mut rsa_probe) -> u32 {
    let id: ObjectId = entry!("rsa_probe_replay_next", {
        // SAFETY: the caller passes NULL or a probe handle.
        Ok(ObjectId(unsafe { probe_ref(probe) }?.replay_next()))
    });
    id.0
}

/// End the query under way with its answer: the object hit (for an any-hit
/// query, one that blocks the ray), or `RSA_NO_HIT`. Recorded in record
/// mode, compared in verify mode.
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_answer(probe: *mut rsa_probe, id: u32) {
    entry!("rsa_probe_answer", {
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.answer(id, f32::NAN)
    })
}

/// As `rsa_probe_answer`, with the distance `t` of the hit, so that verify
/// counts a different object at the same distance as a tie (an addition to
/// API.md).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_answer_at(probe: *mut rsa_probe, id: u32, t: f32) {
    entry!("rsa_probe_answer_at", {
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.answer(id, t)
    })
}

/// Start of the testing procedure: T_R is measured from here (optional).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_tp_begin(probe: *mut rsa_probe) {
    entry!("rsa_probe_tp_begin", {
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.tp_begin();
        Ok(())
    })
}

/// End of the testing procedure: T_R is measured up to here (optional).
///
/// # Safety
/// `probe` is NULL or a probe handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_tp_end(probe: *mut rsa_probe) {
    entry!("rsa_probe_tp_end", {
        // SAFETY: the caller passes NULL or a probe handle.
        unsafe { probe_ref(probe) }?.tp_end();
        Ok(())
    })
}

/// The figures so far into `*out` (when not NULL), writing no more than
/// `out->size` bytes (a size of 0 is RSA_ERR_INVALID_ARGUMENT); and the
/// JSON report to RSA_REPORT (or `report=`) when set. As `rsa_report`.
///
/// # Safety
/// `probe` is NULL or a probe handle; `out` is NULL or points to
/// `out->size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_report(
    probe: *mut rsa_probe,
    out: *mut rsa_output,
) -> rsa_status {
    entry!("rsa_probe_report", {
        // SAFETY: the caller passes NULL or a probe handle.
        let p = unsafe { probe_ref(probe) }?;
        // SAFETY: the caller passes NULL or a writable `rsa_output` of
        // `out->size` bytes.
        let size = unsafe { super::report::caller_size(out) }?;
        p.write_report()?;
        if let Some(size) = size {
            // SAFETY: as above.
            unsafe { super::report::copy_out(out, &p.output(), size) };
        }
        Ok(rsa_status::RSA_OK)
    })
}

/// The probe's report as a NUL-terminated JSON object in `buf`, as
/// `rsa_report_json` (an addition to API.md).
///
/// # Safety
/// `probe` is NULL or a probe handle; `buf` is NULL or holds `capacity`
/// writable bytes; `written` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_probe_report_json(
    probe: *mut rsa_probe,
    buf: *mut c_char,
    capacity: usize,
    written: *mut usize,
) -> rsa_status {
    entry!("rsa_probe_report_json", {
        // SAFETY: the caller passes NULL or a probe handle.
        let json = unsafe { probe_ref(probe) }?.report_json();
        // SAFETY: the caller passes NULL or `capacity` writable bytes, and
        // NULL or a writable `size_t`.
        unsafe { super::report::json_out(&json, buf, capacity, written) }
    })
}
