//! An application's callbacks called as Embree calls them, with the C++
//! exceptions they throw caught ([`call`], through `src/callback.cpp`):
//! Embree's API functions catch an exception, report it to the device's
//! error callback (`RTC_ERROR_OUT_OF_MEMORY` for `std::bad_alloc`,
//! `RTC_ERROR_UNKNOWN` with its `what()` otherwise) and return, leaving
//! the query where it stood. The shim does the same: the exception ends
//! the query and is held for the export to report ([`take`]).

use std::cell::RefCell;
use std::ffi::c_void;

use crate::base::abi::*;

extern "C" {
    fn rsa_embree3_call_guarded(
        f: unsafe extern "C-unwind" fn(*mut c_void),
        data: *mut c_void,
        what: *mut u8,
        n: usize,
    ) -> i32;
}

thread_local! {
    /// The exception of a callback of this thread's call in progress.
    static PENDING: RefCell<Option<(RTCError, String)>> = const { RefCell::new(None) };
}

/// Run `f`, which calls an application's callback; false when that threw
/// a C++ exception, the exception then held for [`take`]. The exception
/// unwinds through the Rust frames of `f` and [`thunk`], all of them
/// `C-unwind`, to the trampoline's `catch`.
pub fn call(f: impl FnOnce()) -> bool {
    /// Runs the closure in `data` (an `Option<F>`, taken once).
    unsafe extern "C-unwind" fn thunk<F: FnOnce()>(data: *mut c_void) {
        // SAFETY: `data` is the `Option<F>` of `call`, alive during the
        // trampoline's call.
        let slot = unsafe { &mut *data.cast::<Option<F>>() };
        if let Some(f) = slot.take() {
            f();
        }
    }
    fn pass<F: FnOnce()>(_: &F) -> unsafe extern "C-unwind" fn(*mut c_void) {
        thunk::<F>
    }
    let t = pass(&f);
    let mut slot = Some(f);
    let mut what = [0u8; 256];
    // SAFETY: the trampoline calls `t` once with the slot, which outlives
    // the call, and writes at most `what.len()` bytes into `what`.
    let outcome = unsafe {
        rsa_embree3_call_guarded(
            t,
            (&mut slot as *mut Option<_>).cast(),
            what.as_mut_ptr(),
            what.len(),
        )
    };
    if outcome == 0 {
        return true;
    }
    let text = || {
        let end = what.iter().position(|&b| b == 0).unwrap_or(what.len());
        String::from_utf8_lossy(&what[..end]).into_owned()
    };
    let held = match outcome {
        1 => (RTC_ERROR_OUT_OF_MEMORY, "out of memory".to_string()),
        2 => (RTC_ERROR_UNKNOWN, text()),
        _ => (RTC_ERROR_UNKNOWN, "unknown exception caught".to_string()),
    };
    PENDING.with(|p| *p.borrow_mut() = Some(held));
    false
}

/// The exception a callback of this thread's last query threw, if any
/// (taken: the next query starts clean).
pub fn take() -> Option<(RTCError, String)> {
    PENDING.with(|p| p.borrow_mut().take())
}

/// Whether a callback of this thread's query threw.
pub fn pending() -> bool {
    PENDING.with(|p| p.borrow().is_some())
}
