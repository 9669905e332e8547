//! Devices: the per-thread error code, the error callback and the memory
//! monitor. The configuration string is kept but has no effect: librsa
//! builds and traverses on the caller's threads.

use std::cell::Cell;
use std::ffi::c_void;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use thread_local::ThreadLocal;

use crate::base::abi::*;
use crate::base::boundary::{c_message, Res, Tagged, DEAD, DEVICE_TAG};

#[repr(C)]
pub struct Device {
    magic: AtomicU64,
    errors: ThreadLocal<Cell<RTCError>>,
    callback: Mutex<(RTCErrorFunction, usize)>,
    memory: Mutex<(RTCMemoryMonitorFunction, usize)>,
    pub config: String,
    /// The real library's device, for what goes to Embree
    /// ([`crate::base::fallback`]); made at the first need.
    real: Mutex<Option<crate::base::fallback::Handle>>,
}

impl Tagged for Device {
    const TAG: u64 = DEVICE_TAG;
    const WHAT: &'static str = "device";
    fn tag(&self) -> &AtomicU64 {
        &self.magic
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        self.magic.store(DEAD, Ordering::Relaxed);
        if let Some(h) = self.real.get_mut().ok().and_then(|r| r.take()) {
            crate::base::fallback::release(h, |r| r.rtcReleaseDevice);
        }
    }
}

impl Device {
    pub fn new(config: String) -> Device {
        Device {
            magic: AtomicU64::new(DEVICE_TAG),
            errors: ThreadLocal::new(),
            callback: Mutex::new((None, 0)),
            memory: Mutex::new((None, 0)),
            config,
            real: Mutex::new(None),
        }
    }

    /// Store the error for this thread (the first one stays until read)
    /// and return the error callback's call, if one is set, for the
    /// caller to make ([`ErrorCall::call`]) outside every Rust frame that
    /// cannot be unwound through: applications throw C++ exceptions from
    /// it (Open3D does), and they must reach the application's `catch`.
    pub fn error(&self, code: RTCError, msg: &str) -> Option<ErrorCall> {
        let cell = self.errors.get_or_default();
        if cell.get() == RTC_ERROR_NONE {
            cell.set(code);
        }
        let (cb, user) = *self.callback.lock().unwrap_or_else(|e| e.into_inner());
        cb.map(|f| ErrorCall {
            f,
            user,
            code,
            text: c_message(msg),
        })
    }

    /// `rtcGetDeviceError`: this thread's code, cleared.
    pub fn take_error(&self) -> RTCError {
        self.errors.get_or_default().replace(RTC_ERROR_NONE)
    }

    pub fn set_error_function(&self, f: RTCErrorFunction, user: *mut c_void) {
        *self.callback.lock().unwrap_or_else(|e| e.into_inner()) = (f, user as usize);
    }

    pub fn set_memory_monitor(&self, f: RTCMemoryMonitorFunction, user: usize) {
        *self.memory.lock().unwrap_or_else(|e| e.into_inner()) = (f, user);
        let real = *self.real.lock().unwrap_or_else(|e| e.into_inner());
        if let (Some(h), Ok(r)) = (real, crate::base::fallback::real()) {
            // SAFETY: the real device of this one; the application's
            // monitor with its pointer.
            unsafe { (r.rtcSetDeviceMemoryMonitorFunction)(h.0, f, user as *mut c_void) };
        }
    }

    /// The real library's device for `device`, made at the first call.
    pub fn real(device: &Arc<Device>) -> Res<crate::base::fallback::Handle> {
        let mut real = device.real.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(h) = *real {
            return Ok(h);
        }
        let monitor = *device.memory.lock().unwrap_or_else(|e| e.into_inner());
        let h = crate::base::fallback::new_device(device, monitor)?;
        *real = Some(h);
        Ok(h)
    }

    /// Tell the memory monitor about `bytes` allocated (negative: freed),
    /// after the fact (`post` true). Its answer cannot cancel a build that
    /// is done, so it is ignored; a C++ exception it throws is returned,
    /// for the call under way to report ([`crate::base::guarded`]).
    pub fn memory_changed(&self, bytes: isize) -> Option<(RTCError, String)> {
        let (f, user) = *self.memory.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = f {
            // SAFETY: the application registered `f` with `user` for this
            // device.
            if !crate::base::guarded::call(|| {
                let _ = unsafe { f(user as *mut c_void, bytes, true) };
            }) {
                return crate::base::guarded::take();
            }
        }
        None
    }
}

/// A call of an application's error callback, prepared by
/// [`Device::error`].
pub struct ErrorCall {
    f: unsafe extern "C-unwind" fn(*mut c_void, RTCError, *const std::ffi::c_char),
    user: usize,
    code: RTCError,
    text: std::ffi::CString,
}

impl ErrorCall {
    /// Call the callback. It may unwind (a C++ exception thrown to the
    /// application): every export is `extern "C-unwind"` and this is called
    /// outside the panic boundary, with no lock held.
    pub fn call(self) {
        // SAFETY: the application registered `f` with `user` for this
        // device; Embree's contract is a NUL-terminated message valid
        // during the call.
        unsafe { (self.f)(self.user as *mut c_void, self.code, self.text.as_ptr()) };
    }
}
