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
//! - Swap mode tells each reason once per process on stderr, and its
//!   reports list the forwarded scenes with their queries.
//!
//! `RSA_EMBREE_FORWARD=off` turns the fallback off: what swap mode lacks
//! is then an error, as it would be without Embree installed.

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr};
use std::sync::{Arc, Mutex, OnceLock};

use super::real::Real;
use crate::base::abi::*;
use crate::base::boundary::{Fail, Res};
use crate::base::device::Device;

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
    super::real::real().map_err(|e| format!("the fallback to Embree could not load it: {e}"))
}

thread_local! {
    /// The first error the real library reported on this thread during
    /// the call in progress.
    static PENDING: RefCell<Option<(RTCError, String)>> = const { RefCell::new(None) };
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

/// A scene that an instance geometry of the real library instances: swap
/// mode's scene, mirrored into a real scene. The fallback holds it by this
/// trait, so that the geometries, here, do not name swap mode's scenes.
pub trait Instanced: Send + Sync {
    /// The real scene, made or brought up to date with the scene's state.
    fn sync_instanced(&self) -> Res<Handle>;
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
    buffers: Vec<Arc<crate::base::buffer::BufferObject>>,
    instanced: Option<Arc<dyn Instanced>>,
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
    pub fn keep_buffer(&self, b: Arc<crate::base::buffer::BufferObject>) {
        self.keep
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .buffers
            .push(b);
    }

    /// The scene this instance instances.
    pub fn set_instanced(&self, s: Option<Arc<dyn Instanced>>) {
        self.keep
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .instanced = s;
    }

    pub fn instanced(&self) -> Option<Arc<dyn Instanced>> {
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
