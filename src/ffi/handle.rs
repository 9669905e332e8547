//! Opaque handles: each C handle type is tied to the Rust value it owns by
//! [`Opaque`], and every pointer from C goes through the checked casts
//! here. A handle is a box whose first word is a magic tag, checked on
//! every call and overwritten on free, so that a freed or wrong-type handle
//! is an error instead of memory corruption, as far as that can be told.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// A C handle type (`rsa_scene`, ...) and the Rust value behind it.
pub(crate) trait Opaque {
    /// What the handle owns (a boxed value, freed by the handle's `_free`).
    type Inner;
    /// The tag at the start of a live handle of this type.
    const MAGIC: u64;
    /// The C name, for messages.
    const NAME: &'static str;
}

/// The tag left in a freed handle.
const FREED: u64 = u64::from_be_bytes(*b"rsaFREED");

/// The tags of the handle types (for `Opaque::MAGIC`).
pub(crate) const SCENE_TAG: u64 = u64::from_be_bytes(*b"rsaSCENE");
pub(crate) const ACCEL_TAG: u64 = u64::from_be_bytes(*b"rsaACCEL");
pub(crate) const PROBE_TAG: u64 = u64::from_be_bytes(*b"rsaPROBE");

/// Every tag with its type, to name the type of a wrong handle.
const KNOWN: [(u64, &str); 3] = [
    (SCENE_TAG, "rsa_scene"),
    (ACCEL_TAG, "rsa_accel"),
    (PROBE_TAG, "rsa_probe"),
];

/// The allocation behind a handle: the tag first (`repr(C)`), so that it is
/// at the same place whatever the handle's type. The tag is atomic so that
/// a check racing with a free is not itself a data race.
#[repr(C)]
struct Tagged<T> {
    magic: AtomicU64,
    value: T,
}

/// A new handle owning `value`; free it with [`take`].
pub(crate) fn into_raw<H: Opaque>(value: H::Inner) -> *mut H {
    Box::into_raw(Box::new(Tagged {
        magic: AtomicU64::new(H::MAGIC),
        value,
    }))
    .cast::<H>()
}

/// The allocation behind `ptr`, after checking that it is not NULL, is
/// aligned and carries `H`'s live tag. The check of a live handle
/// inlines into every call, being part of the fixed cost of `rsa_shoot`
/// (docs/measurements.md, "The fixed cost of a call, cut"); the message
/// of a bad one is built out of line ([`not_live`]).
///
/// # Safety
/// `ptr` is NULL or points to at least 8 readable bytes (any handle this
/// module made, live or freed, as long as the memory is still mapped: the
/// ABI cannot do better with a pointer from far away).
#[inline(always)]
unsafe fn tagged<'a, H: Opaque>(ptr: *const H, arg: &str) -> Result<&'a Tagged<H::Inner>> {
    if ptr.is_null() {
        return Err(null_handle(arg));
    }
    let misaligned = !(ptr as usize).is_multiple_of(std::mem::align_of::<Tagged<H::Inner>>());
    let magic = if misaligned {
        None
    } else {
        // SAFETY: `ptr` is non-NULL and aligned for `Tagged`, whose first
        // field is an `AtomicU64` (`repr(C)`); the caller guarantees the 8
        // bytes are readable.
        Some(unsafe { &*ptr.cast::<AtomicU64>() }.load(Ordering::Acquire))
    };
    if magic == Some(H::MAGIC) {
        // SAFETY: the live tag of `H` is written only by `into_raw::<H>`,
        // into a `Tagged<H::Inner>` that is live until `take` overwrites it.
        return Ok(unsafe { &*ptr.cast::<Tagged<H::Inner>>() });
    }
    Err(not_live::<H>(ptr.cast(), magic, arg))
}

#[cold]
#[inline(never)]
fn null_handle(arg: &str) -> Error {
    Error::null(format!("{arg} is NULL"))
}

/// Why the handle `ptr`, whose tag is `magic` (`None`: misaligned), is
/// not a live `H`.
#[cold]
#[inline(never)]
fn not_live<H: Opaque>(ptr: *const u8, magic: Option<u64>, arg: &str) -> Error {
    let why = match magic {
        None => "misaligned pointer".to_string(),
        Some(FREED) => "already freed".to_string(),
        Some(m) => match KNOWN.iter().find(|(k, _)| *k == m) {
            Some((_, other)) => format!("it is an {other}"),
            None => "freed, or not a handle".to_string(),
        },
    };
    Error::invalid(format!("{arg} ({ptr:p}) is not a live {} ({why})", H::NAME))
}

/// A shared borrow of the value behind a live handle.
///
/// # Safety
/// As [`tagged`]; the value must not be freed or mutated while borrowed
/// (the ABI's rule: no `_free` or scene edit concurrent with other calls on
/// the same handle).
#[inline(always)]
pub(crate) unsafe fn borrow<'a, H: Opaque>(ptr: *const H, arg: &str) -> Result<&'a H::Inner> {
    // SAFETY: forwarded to the caller.
    Ok(&unsafe { tagged(ptr, arg) }?.value)
}

/// An exclusive borrow of the value behind a live handle.
///
/// # Safety
/// As [`borrow`], and no other borrow of the same handle may exist (the
/// ABI's rule: scene building is not concurrent on one scene).
pub(crate) unsafe fn borrow_mut<'a, H: Opaque>(ptr: *mut H, arg: &str) -> Result<&'a mut H::Inner> {
    // SAFETY: the caller guarantees `ptr` is a handle or NULL.
    unsafe { tagged(ptr, arg) }?;
    // SAFETY: checked live just above; the caller guarantees exclusivity,
    // and a live handle came from `Box::into_raw`, so it may be written.
    Ok(&mut unsafe { &mut *ptr.cast::<Tagged<H::Inner>>() }.value)
}

/// Free a handle: `Ok(None)` for NULL (a no-op), else the value it owned,
/// after overwriting its tag. Of two racing frees only one succeeds.
///
/// # Safety
/// As [`tagged`]; no borrow of the handle may outlive this call.
pub(crate) unsafe fn take<H: Opaque>(ptr: *mut H, arg: &str) -> Result<Option<H::Inner>> {
    if ptr.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded to the caller.
    let t = unsafe { tagged(ptr, arg) }?;
    if t.magic
        .compare_exchange(H::MAGIC, FREED, Ordering::AcqRel, Ordering::Acquire)
        .is_err()
    {
        return Err(Error::invalid(format!(
            "{arg} ({ptr:p}) is not a live {} (already freed)",
            H::NAME
        )));
    }
    // SAFETY: the tag was live, so the allocation came from `into_raw::<H>`
    // (`Box<Tagged<H::Inner>>`), and the exchange above makes this the only
    // call that reclaims it.
    let boxed = unsafe { Box::from_raw(ptr.cast::<Tagged<H::Inner>>()) };
    Ok(Some(boxed.value))
}

/// `*ptr = value` when `ptr` is not NULL (optional out-parameters).
///
/// # Safety
/// `ptr` is NULL or valid for writing a `T`.
#[inline(always)]
pub(crate) unsafe fn write_opt<T>(ptr: *mut T, value: T) {
    if !ptr.is_null() {
        // SAFETY: non-NULL, and the caller guarantees it is writable.
        unsafe { ptr.write(value) };
    }
}

/// The C array `ptr[0 .. len]` as a slice; NULL is allowed when `len` is 0.
///
/// # Safety
/// `ptr` is NULL or valid for reading `len` values of `T`, unchanged while
/// the slice lives.
pub(crate) unsafe fn slice<'a, T>(
    ptr: *const T,
    len: usize,
    arg: &str,
    len_arg: &str,
) -> Result<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Error::null(format!("{arg} is NULL ({len_arg} {len})")));
    }
    check_array::<T>(ptr as usize, len, arg, len_arg)?;
    // SAFETY: non-NULL, aligned, at most isize::MAX bytes (checked), and
    // the caller guarantees `len` readable values.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// The C array `ptr[0 .. len]` as a mutable slice; NULL is allowed when
/// `len` is 0.
///
/// # Safety
/// `ptr` is NULL or valid for writing `len` values of `T`, not aliased while
/// the slice lives.
pub(crate) unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    len: usize,
    arg: &str,
    len_arg: &str,
) -> Result<&'a mut [T]> {
    if len == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(Error::null(format!("{arg} is NULL ({len_arg} {len})")));
    }
    check_array::<T>(ptr as usize, len, arg, len_arg)?;
    // SAFETY: non-NULL, aligned, at most isize::MAX bytes (checked), and
    // the caller guarantees `len` writable values, not aliased.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

fn check_array<T>(addr: usize, len: usize, arg: &str, len_arg: &str) -> Result<()> {
    if !addr.is_multiple_of(std::mem::align_of::<T>()) {
        return Err(Error::invalid(format!(
            "{arg} ({addr:#x}) is not aligned to {} bytes",
            std::mem::align_of::<T>()
        )));
    }
    let fits = len
        .checked_mul(std::mem::size_of::<T>())
        .is_some_and(|bytes| bytes <= isize::MAX as usize);
    if !fits {
        return Err(Error::invalid(format!("{len_arg} {len} is too large")));
    }
    Ok(())
}
