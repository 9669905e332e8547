//! API.md "Version and errors": the library version and the last error.

use std::os::raw::c_char;

use super::boundary::{entry, last_error_ptr};

const fn parse(s: &str) -> u32 {
    let b = s.as_bytes();
    let mut i = 0;
    let mut n = 0u32;
    while i < b.len() {
        assert!(b[i].is_ascii_digit(), "version parts are decimal");
        n = n * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    n
}

/// The crate version as `(major << 16) | (minor << 8) | patch`.
const VERSION: u32 = (parse(env!("CARGO_PKG_VERSION_MAJOR")) << 16)
    | (parse(env!("CARGO_PKG_VERSION_MINOR")) << 8)
    | parse(env!("CARGO_PKG_VERSION_PATCH"));

/// The library version: `(major << 16) | (minor << 8) | patch`.
#[no_mangle]
pub extern "C" fn rsa_version() -> u32 {
    entry!("rsa_version", { Ok(VERSION) })
}

/// The message of the last failed call on this thread, valid until the next
/// failing call on this thread; never NULL, "" when none.
#[no_mangle]
pub extern "C" fn rsa_last_error() -> *const c_char {
    entry!("rsa_last_error", { Ok(last_error_ptr()) })
}
