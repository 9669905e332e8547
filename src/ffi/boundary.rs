//! The panic boundary every exported function runs inside, and the
//! per-thread last error it records.
//!
//! The catching of a panic ([`catch`]) is the workspace's one: the Embree
//! shim's exports run inside it too, each skin reporting what it caught
//! its own way (here a status and the last error; in the shim Embree's
//! device error and callback).

use std::any::Any;
use std::cell::RefCell;
use std::ffi::CString;
use std::fmt;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::error::{Error, Result};

use super::types::rsa_status;

thread_local! {
    /// The message of the last failed call on this thread ("" when none).
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Record `message` as this thread's last error, prefixed with the name of
/// the function that failed.
pub(crate) fn set_last_error(function: &str, message: &str) {
    // A message cannot carry a NUL into C; paths and names might.
    let text = format!("{function}: {message}").replace('\0', "\\0");
    let text = CString::new(text).unwrap_or_default();
    // During thread teardown the slot may be gone: the message is lost then.
    let _ = LAST_ERROR.try_with(|slot| *slot.borrow_mut() = text);
}

/// This thread's last error, valid until the next failing call on this
/// thread.
pub(crate) fn last_error_ptr() -> *const c_char {
    LAST_ERROR
        .try_with(|slot| slot.borrow().as_ptr())
        .unwrap_or(c"".as_ptr())
}

/// What an exported function returns when it fails or panics.
pub(crate) trait FailValue {
    fn fail(status: rsa_status) -> Self;
}

impl FailValue for rsa_status {
    fn fail(status: rsa_status) -> Self {
        status
    }
}

impl FailValue for bool {
    fn fail(_: rsa_status) -> Self {
        false
    }
}

impl FailValue for () {
    fn fail(_: rsa_status) -> Self {}
}

impl FailValue for usize {
    fn fail(_: rsa_status) -> Self {
        0
    }
}

impl FailValue for u32 {
    fn fail(_: rsa_status) -> Self {
        0
    }
}

impl<T> FailValue for *mut T {
    fn fail(_: rsa_status) -> Self {
        std::ptr::null_mut()
    }
}

impl FailValue for *const c_char {
    fn fail(_: rsa_status) -> Self {
        c"".as_ptr()
    }
}

/// A panic caught by [`catch`], with its message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Panic(pub String);

impl Panic {
    fn of(payload: &(dyn Any + Send)) -> Panic {
        Panic(
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".to_string()),
        )
    }
}

/// How a caught panic is told to the caller of a C function.
impl fmt::Display for Panic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "internal error (panic: {}); please report it", self.0)
    }
}

/// Run `body`, catching a panic: no unwinding leaves a function called
/// from C. The body's state is discarded on a panic (or left behind
/// poisoned-but-recovered mutexes): nothing observes it broken, so the
/// closure is taken as unwind safe.
#[inline(always)]
pub fn catch<R>(body: impl FnOnce() -> R) -> std::result::Result<R, Panic> {
    catch_unwind(AssertUnwindSafe(body)).map_err(|p| Panic::of(&*p))
}

/// Run the body of the exported function `function`: an `Err` becomes the
/// last error and the function's failure value, a panic the same with
/// `RSA_ERR_INTERNAL`. Used only through [`entry!`]. Inlined into each
/// exported function, with the failure out of line, so that a call that
/// succeeds runs straight through, with no store and reload of the ray
/// and the answer between layers (part of `rsa_shoot`'s fixed cost:
/// docs/measurements.md, "The fixed cost of a call, cut").
#[inline(always)]
pub(crate) fn run<R: FailValue>(function: &str, body: impl FnOnce() -> Result<R>) -> R {
    match catch(body) {
        Ok(Ok(value)) => value,
        Ok(Err(e)) => fail(function, e),
        Err(panic) => fail(
            function,
            Error::new(crate::error::Status::ErrInternal, panic.to_string()),
        ),
    }
}

#[cold]
#[inline(never)]
fn fail<R: FailValue>(function: &str, e: Error) -> R {
    // Formatting the message must not unwind into C either.
    let status = rsa_status::from(e.status);
    let _ = catch(|| set_last_error(function, &e.message));
    R::fail(status)
}

/// The panic boundary: `entry!("rsa_name", { ...; Ok(value) })` runs the
/// block (whose `?` returns an [`Error`]) inside [`run`]. Every exported
/// function's body is one of these.
macro_rules! entry {
    ($function:literal, $body:block) => {
        $crate::ffi::boundary::run($function, move || -> $crate::error::Result<_> { $body })
    };
}
pub(crate) use entry;

#[cfg(test)]
mod tests {
    use super::*;

    fn last() -> String {
        // SAFETY: `last_error_ptr` is a NUL-terminated string that lives
        // until the next failure on this thread.
        unsafe { std::ffi::CStr::from_ptr(last_error_ptr()) }
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn a_panic_becomes_the_failure_value_and_a_message() {
        let s: rsa_status = run("rsa_example", || panic!("boom {}", 42));
        assert_eq!(s, rsa_status::RSA_ERR_INTERNAL);
        assert!(
            last().starts_with("rsa_example: internal error (panic: boom 42)"),
            "{}",
            last()
        );
        let b: bool = run("rsa_flag", || -> Result<bool> { panic!("static") });
        assert!(!b);
        assert!(last().contains("rsa_flag: internal error (panic: static)"));
        let p: *mut u8 = run("rsa_ptr", || -> Result<*mut u8> { panic!() });
        assert!(p.is_null());
    }

    #[test]
    fn an_error_becomes_its_status_and_message() {
        let s: rsa_status = run("rsa_example", || -> Result<rsa_status> {
            Err(Error::invalid("value 3\0 is wrong"))
        });
        assert_eq!(s, rsa_status::RSA_ERR_INVALID_ARGUMENT);
        assert_eq!(last(), "rsa_example: value 3\\0 is wrong");
        let ok: usize = run("rsa_example", || Ok(5));
        assert_eq!(ok, 5);
        assert_eq!(
            last(),
            "rsa_example: value 3\\0 is wrong",
            "success keeps the last error"
        );
    }
}
