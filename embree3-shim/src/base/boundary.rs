//! The panic boundary every exported function runs inside, the errors it
//! reports (to the device's error callback and `rtcGetDeviceError`, the
//! way Embree does), and the checked casts of handles from C. The
//! catching of a panic is librsa's ([`rsa::ffi::boundary::catch`], which
//! librsa's own C ABI runs inside too); what is caught is reported here
//! Embree's way.
//!
//! Each handle is an `Arc` whose pointee starts with a magic tag, checked
//! on every call and overwritten when the object is dropped: a wrong or
//! freed handle gives `RTC_ERROR_INVALID_ARGUMENT` naming the function
//! instead of memory corruption (as long as its memory was not reused).

use std::cell::Cell;
use std::ffi::{c_void, CString};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use rsa::ffi::boundary::catch;

use crate::base::abi::*;
use crate::base::device::{Device, ErrorCall};

/// An error of one call: its Embree code, the message, and the device it
/// belongs to (none when the handle itself was bad).
pub struct Fail {
    pub device: Option<Arc<Device>>,
    pub code: RTCError,
    pub msg: String,
}

impl Fail {
    pub fn new(code: RTCError, msg: impl Into<String>) -> Fail {
        Fail {
            device: None,
            code,
            msg: msg.into(),
        }
    }

    pub fn invalid(msg: impl Into<String>) -> Fail {
        Fail::new(RTC_ERROR_INVALID_ARGUMENT, msg)
    }

    pub fn operation(msg: impl Into<String>) -> Fail {
        Fail::new(RTC_ERROR_INVALID_OPERATION, msg)
    }

    /// The same error, reported to `device`.
    pub fn on(mut self, device: &Arc<Device>) -> Fail {
        self.device.get_or_insert_with(|| device.clone());
        self
    }
}

pub type Res<T> = Result<T, Fail>;

thread_local! {
    /// The error of calls that had no valid device (`rtcGetDeviceError(NULL)`).
    static THREAD_ERROR: Cell<RTCError> = const { Cell::new(RTC_ERROR_NONE) };
}

/// Store `code` as the thread's error without a device, unless one is
/// already stored (Embree keeps the first until it is read).
pub fn set_thread_error(code: RTCError) {
    let _ = THREAD_ERROR.try_with(|c| {
        if c.get() == RTC_ERROR_NONE {
            c.set(code)
        }
    });
}

/// Read and clear the thread's error without a device.
pub fn take_thread_error() -> RTCError {
    THREAD_ERROR
        .try_with(|c| c.replace(RTC_ERROR_NONE))
        .unwrap_or(RTC_ERROR_NONE)
}

/// Report an error: to the device (its per-thread code and its callback)
/// or, without one, to the thread; without a callback also on stderr,
/// so that the message is never lost.
pub fn report(device: Option<&Device>, code: RTCError, msg: &str) {
    if let Some(call) = record(device, code, msg) {
        call.call();
    }
}

/// The Rust side of [`report`]: store the code, and return the callback's
/// call (or write the message on stderr when there is no callback).
fn record(device: Option<&Device>, code: RTCError, msg: &str) -> Option<ErrorCall> {
    let call = match device {
        Some(d) => d.error(code, msg),
        None => {
            set_thread_error(code);
            None
        }
    };
    if call.is_none() {
        eprintln!("rsa_embree3: {} ({})", msg, error_name(code));
    }
    call
}

/// [`report`] with its Rust side inside the panic boundary and the callback
/// outside it: a C++ exception the callback throws unwinds through the
/// `extern "C-unwind"` export to the application, as it does through
/// Embree (catching it in Rust would abort the process).
fn report_guarded(device: Option<&Device>, code: RTCError, msg: &str) {
    if let Ok(Some(call)) = catch(|| record(device, code, msg)) {
        call.call();
    }
}

/// A message without NUL bytes, for C.
pub fn c_message(msg: &str) -> CString {
    CString::new(msg.replace('\0', "\\0")).unwrap_or_default()
}

/// What an exported function returns when it fails.
pub trait FailValue {
    fn fail() -> Self;
}

impl FailValue for () {
    fn fail() {}
}

impl FailValue for u32 {
    /// `RTC_INVALID_GEOMETRY_ID`, the failure of the functions returning
    /// an id (the half-edge functions share it).
    fn fail() -> Self {
        RTC_INVALID_GEOMETRY_ID
    }
}

impl FailValue for bool {
    fn fail() -> Self {
        false
    }
}

impl FailValue for isize {
    fn fail() -> Self {
        0
    }
}

impl FailValue for *mut c_void {
    fn fail() -> Self {
        std::ptr::null_mut()
    }
}

/// Run the body of exported function `name`: an `Err` is reported and
/// becomes the failure value, and so does a panic (`RTC_ERROR_UNKNOWN`).
pub fn run<R: FailValue>(name: &'static str, body: impl FnOnce() -> Res<R>) -> R {
    // A panicking body's state is not observed again: its objects are
    // either untouched or behind poisoned-but-recovered mutexes.
    match catch(body) {
        Ok(Ok(v)) => v,
        Ok(Err(f)) => {
            report_guarded(f.device.as_deref(), f.code, &format!("{name}: {}", f.msg));
            R::fail()
        }
        Err(panic) => {
            report_guarded(None, RTC_ERROR_UNKNOWN, &format!("{name}: {panic}"));
            R::fail()
        }
    }
}

/// The objects behind handles: `#[repr(C)]` with the tag first.
pub trait Tagged: Sized {
    const TAG: u64;
    const WHAT: &'static str;
    fn tag(&self) -> &AtomicU64;
}

pub const DEAD: u64 = 0xdead_dead_dead_dead;
pub const DEVICE_TAG: u64 = 0x5253_4145_4445_5631; // "RSAEDEV1"
pub const SCENE_TAG: u64 = 0x5253_4145_5343_4e31; // "RSAESCN1"
pub const GEOMETRY_TAG: u64 = 0x5253_4145_4745_4f31; // "RSAEGEO1"
pub const BUFFER_TAG: u64 = 0x5253_4145_4255_4631; // "RSAEBUF1"
pub const BVH_TAG: u64 = 0x5253_4145_4256_4831; // "RSAEBVH1"

/// A new handle holding one reference.
pub fn into_raw<T>(obj: Arc<T>) -> *mut c_void {
    Arc::into_raw(obj) as *mut c_void
}

/// Check that `p` is a live handle of type `T`.
///
/// # Safety
/// `p` is NULL or was returned by this library (or is some other pointer
/// the C caller passed by mistake, which the tag check then catches as long
/// as 8 bytes are readable there).
pub unsafe fn check<T: Tagged>(p: *mut c_void) -> Res<*const T> {
    if p.is_null() {
        return Err(Fail::invalid(format!(
            "invalid {} argument (NULL)",
            T::WHAT
        )));
    }
    if !(p as usize).is_multiple_of(std::mem::align_of::<T>()) {
        return Err(Fail::invalid(format!(
            "invalid {} argument (misaligned)",
            T::WHAT
        )));
    }
    let obj = p as *const T;
    // SAFETY: the caller's contract: `p` points to readable memory of a
    // `T` this library made; its first field is the atomic tag.
    let tag = unsafe { &*obj }.tag().load(Ordering::Relaxed);
    if tag != T::TAG {
        let why = if tag == DEAD {
            "released"
        } else {
            "not one of this library's, or of another type"
        };
        return Err(Fail::invalid(format!(
            "invalid {} argument ({why})",
            T::WHAT
        )));
    }
    Ok(obj)
}

/// Borrow the object of a handle for the duration of the call.
///
/// # Safety
/// As [`check`]; the caller holds a reference for the whole call (Embree's
/// rule: no handle is released while another call uses it).
pub unsafe fn borrow<'a, T: Tagged>(p: *mut c_void) -> Res<&'a T> {
    // SAFETY: checked live; the caller keeps its reference during the call.
    unsafe { check::<T>(p).map(|o| &*o) }
}

/// A new counted reference to the object of a handle.
///
/// # Safety
/// As [`borrow`]; `p` came from [`into_raw`].
pub unsafe fn arc<T: Tagged>(p: *mut c_void) -> Res<Arc<T>> {
    // SAFETY: `p` is a live `Arc<T>` pointer (checked), so adding a
    // reference and taking it as an `Arc` is balanced.
    unsafe {
        let o = check::<T>(p)?;
        Arc::increment_strong_count(o);
        Ok(Arc::from_raw(o))
    }
}

/// `rtcRetain*`.
///
/// # Safety
/// As [`arc`].
pub unsafe fn retain<T: Tagged>(p: *mut c_void) -> Res<()> {
    // SAFETY: as `arc`; the new reference is the caller's.
    unsafe {
        let o = check::<T>(p)?;
        Arc::increment_strong_count(o);
    }
    Ok(())
}

/// `rtcRelease*`: drop one reference; the last frees the object.
///
/// # Safety
/// As [`arc`]; the caller gives up one reference it holds.
pub unsafe fn release<T: Tagged>(p: *mut c_void) -> Res<()> {
    // SAFETY: checked live, and the caller owns the reference dropped.
    unsafe {
        let o = check::<T>(p)?;
        Arc::decrement_strong_count(o);
    }
    Ok(())
}
