//! The fallback of swap mode: a scene that uses what swap mode does not
//! implement (curves, points, grids, subdivision surfaces, instances,
//! motion blur) goes whole to Debian's Embree, so that a program runs as
//! it runs under Embree, its other scenes still answered by librsa.
//!
//! - A geometry of a type swap mode lacks is made in the real library
//!   when the program makes it, and every call on it goes there
//!   ([`Forwarded`]); so does a triangle, quad or user geometry from the
//!   moment it is given more than one time step.
//! - At `rtcCommitScene`, a scene with such a geometry is mirrored into a
//!   real scene: the forwarded geometries as they are, the others built
//!   in the real library from their state, with their buffers shared, not
//!   copied ([`Mirror`]). Its queries go to the real scene with the
//!   application's context, so filters, callbacks and instancing behave
//!   as Embree's. A scene that an instance instances is mirrored too.
//! - The real library reports errors to a relay ([`call`]) that hands
//!   them to the shim's device, so the application's callback is called
//!   the shim's way, outside every Rust frame that cannot unwind.
//! - Each reason is told once per process on stderr; the reports list the
//!   forwarded scenes with their queries ([`listed`]).
//!
//! `RSA_EMBREE_FORWARD=off` turns the fallback off: what swap mode lacks
//! is then an error, as it would be without Embree installed.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::ffi::{c_char, c_void, CStr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use crate::abi::*;
use crate::boundary::{Fail, Res};
use crate::device::Device;
use crate::exports::Real;

/// A handle of the real library's. Embree's objects are reference
/// counted and may be used from any thread (its API is thread-safe but
/// for the documented per-object rules, which the application keeps as it
/// would with Embree), so the address may move between threads.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Handle(pub *mut c_void);

// SAFETY: see the type's comment: the address names an object of the real
// library, whose functions may be called with it from any thread.
unsafe impl Send for Handle {}
// SAFETY: as above.
unsafe impl Sync for Handle {}

static REAL: OnceLock<Result<Real, String>> = OnceLock::new();

/// Whether the fallback is on (`RSA_EMBREE_FORWARD` is not `off`).
pub fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var("RSA_EMBREE_FORWARD").as_deref() != Ok("off"))
}

/// The real library, loaded at the first need.
pub fn real() -> Result<&'static Real, String> {
    if !enabled() {
        return Err("the fallback to Embree is off (RSA_EMBREE_FORWARD=off)".into());
    }
    REAL.get_or_init(|| Real::load(crate::real::LIBRARY))
        .as_ref()
        .map_err(|e| format!("the fallback to Embree could not load it: {e}"))
}

thread_local! {
    /// The first error the real library reported on this thread during
    /// the call in progress.
    static PENDING: RefCell<Option<(RTCError, String)>> = const { RefCell::new(None) };
    /// Queries of forwarded scenes in progress on this thread.
    static DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// The real devices' error function: the error is kept for [`call`].
unsafe extern "C-unwind" fn relay(_user: *mut c_void, code: RTCError, msg: *const c_char) {
    let text = if msg.is_null() {
        String::new()
    } else {
        // SAFETY: Embree passes a NUL-terminated message valid during the
        // call.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    };
    let _ = PENDING.try_with(|p| {
        let mut p = p.borrow_mut();
        if p.is_none() {
            *p = Some((code, text));
        }
    });
}

/// Run `f` on the real library for `device`; an error it reported
/// becomes this call's error, on the shim's device.
pub fn call<T>(device: &Arc<Device>, f: impl FnOnce(&'static Real) -> T) -> Res<T> {
    let r = real().map_err(|e| Fail::operation(e).on(device))?;
    let _ = PENDING.try_with(|p| p.borrow_mut().take());
    let v = f(r);
    match PENDING.try_with(|p| p.borrow_mut().take()).ok().flatten() {
        None => Ok(v),
        Some((code, msg)) => Err(Fail::new(code, format!("(Embree) {msg}")).on(device)),
    }
}

/// Run `f`, a query of a forwarded scene: while it runs, the thread's
/// `rtcFilterIntersection` / `rtcFilterOcclusion` go to the real library
/// ([`in_query`]), and a native user geometry's current query is hidden
/// ([`crate::user::outside`]).
pub fn query<R>(f: impl FnOnce() -> R) -> R {
    struct Leave;
    impl Drop for Leave {
        fn drop(&mut self) {
            let _ = DEPTH.try_with(|d| d.set(d.get().saturating_sub(1)));
        }
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    let _leave = Leave;
    crate::user::outside(f)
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

/// A real device for a shim device: its configuration, the relay for its
/// errors, the application's memory monitor.
pub fn new_device(device: &Arc<Device>, monitor: (RTCMemoryMonitorFunction, usize)) -> Res<Handle> {
    let config = std::ffi::CString::new(device.config.replace('\0', "")).unwrap_or_default();
    let d = call(device, |r| {
        // SAFETY: a NUL-terminated configuration string.
        unsafe { (r.rtcNewDevice)(config.as_ptr()) }
    })?;
    if d.is_null() {
        return Err(Fail::operation("Embree could not make a device").on(device));
    }
    call(device, |r| {
        // SAFETY: `d` is the real device just made; `relay` has the
        // prototype of RTCErrorFunction and never unwinds.
        unsafe { (r.rtcSetDeviceErrorFunction)(d, Some(relay), std::ptr::null_mut()) };
        if monitor.0.is_some() {
            // SAFETY: the application's monitor with its pointer, as it
            // registered them for this device.
            unsafe {
                (r.rtcSetDeviceMemoryMonitorFunction)(d, monitor.0, monitor.1 as *mut c_void)
            };
        }
    })?;
    Ok(Handle(d))
}

/// Release a real object (geometry, scene, device, buffer) by `f`.
pub fn release(
    h: Handle,
    f: impl FnOnce(&'static Real) -> unsafe extern "C-unwind" fn(*mut c_void),
) {
    if h.0.is_null() {
        return;
    }
    if let Ok(r) = real() {
        // SAFETY: the reference this library holds on the object.
        unsafe { f(r)(h.0) };
    }
}

/// A geometry whose calls go to the real library.
pub struct Forwarded {
    pub handle: Handle,
    /// Why, for the warning and the report.
    pub why: String,
    /// What the real geometry uses of the shim's: buffer objects whose
    /// memory it shares, and the scene it instances.
    keep: Mutex<Keep>,
}

#[derive(Default)]
struct Keep {
    buffers: Vec<Arc<crate::buffer::BufferObject>>,
    instanced: Option<Arc<crate::scene::Scene>>,
}

impl Forwarded {
    pub fn new(handle: Handle, why: String) -> Forwarded {
        Forwarded {
            handle,
            why,
            keep: Mutex::new(Keep::default()),
        }
    }

    /// Keep a buffer object alive as long as the real geometry.
    pub fn keep_buffer(&self, b: Arc<crate::buffer::BufferObject>) {
        self.keep
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .buffers
            .push(b);
    }

    /// The scene this instance instances.
    pub fn set_instanced(&self, s: Option<Arc<crate::scene::Scene>>) {
        self.keep
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .instanced = s;
    }

    pub fn instanced(&self) -> Option<Arc<crate::scene::Scene>> {
        self.keep
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .instanced
            .clone()
    }
}

impl Drop for Forwarded {
    fn drop(&mut self) {
        release(self.handle, |r| r.rtcReleaseGeometry);
    }
}

/// A real copy of a geometry swap mode implements, as of one version of
/// its state, for a forwarded scene.
pub struct Mirror {
    pub version: u64,
    pub handle: Handle,
}

impl Drop for Mirror {
    fn drop(&mut self) {
        release(self.handle, |r| r.rtcReleaseGeometry);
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
    crate::report::at_exit_once();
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
