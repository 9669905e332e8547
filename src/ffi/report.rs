//! API.md "The report": the minimum testing output as `rsa_output` and as
//! JSON, and the testing procedure's bracket.

use std::os::raw::c_char;

use crate::error::{Error, Result};
use crate::report::Output;

use super::accel::accel_ref;
use super::boundary::entry;
use super::handle;
use super::types::{rsa_accel, rsa_output, rsa_status};

const fn align_up(x: usize, a: usize) -> usize {
    x.div_ceil(a) * a
}

/// Whether `fields` (offset, size, alignment in `rsa_output`, in the
/// list's order) follow each other from `start` to `end` with no gap but
/// alignment padding: no field of the struct is left out of the list, and
/// none is out of its order.
const fn contiguous(fields: &[(usize, usize, usize)], start: usize, end: usize) -> bool {
    let mut at = start;
    let mut i = 0;
    while i < fields.len() {
        let (offset, size, align) = fields[i];
        if offset != align_up(at, align) {
            return false;
        }
        at = offset + size;
        i += 1;
    }
    align_up(at, std::mem::align_of::<rsa_output>()) == end
}

/// From the list of the minimum testing output
/// ([`crate::report::schema`]): the copy of [`Output`] into `rsa_output`
/// and the assertions of the struct's layout, so that the C struct, the
/// Rust one and the JSON keys cannot part without failing to build.
macro_rules! c_output {
    (
        params { $( $pk:ident: $pc:ty => $pt:ty, $($pinfo:expr),*; )* }
        diagnostics { $( $dk:ident: $dc:ty, $($dinfo:expr),*; )* }
        output { $($out:tt)* }
    ) => {
        /// The fields of the list from `o` into `c` (`size` and `accel`
        /// are the caller's).
        fn copy_to_c(o: &Output, c: &mut rsa_output) {
            $( c.$pk = o.$pk; )*
            $( c.$dk = o.$dk; )*
        }

        // The list covers `rsa_output` from the field after `accel` to its
        // end, in its order, and each field has the list's type (the copy
        // above assigns `Output`'s field, of the list's type, to it).
        const _: () = assert!(contiguous(
            &[
                $( (
                    std::mem::offset_of!(rsa_output, $pk),
                    std::mem::size_of::<$pc>(),
                    std::mem::align_of::<$pc>(),
                ), )*
                $( (
                    std::mem::offset_of!(rsa_output, $dk),
                    std::mem::size_of::<$dc>(),
                    std::mem::align_of::<$dc>(),
                ), )*
            ],
            std::mem::offset_of!(rsa_output, accel) + std::mem::size_of::<[c_char; 64]>(),
            std::mem::size_of::<rsa_output>(),
        ));
    };
}

crate::report::schema::with_minimum_output!(c_output);

/// Fill `c` with `o`, and `size` as the caller set it; the fields after
/// `accel` are the list of [`crate::report::schema`].
fn fill(c: &mut rsa_output, o: &Output, size: u32) {
    c.size = size;
    let mut end = o.accel.len().min(c.accel.len() - 1);
    while !o.accel.is_char_boundary(end) {
        end -= 1;
    }
    for (dst, &src) in c.accel.iter_mut().zip(&o.accel.as_bytes()[..end]) {
        *dst = src as c_char;
    }
    copy_to_c(o, c);
}

/// The caller's `out->size`, `None` for a NULL `out`; a size of 0 is an
/// error (the caller forgot to set it).
///
/// # Safety
/// `out` is NULL or points to at least the 4 bytes of `size`.
pub(crate) unsafe fn caller_size(out: *const rsa_output) -> Result<Option<u32>> {
    if out.is_null() {
        return Ok(None);
    }
    // SAFETY: non-NULL; `size` is the first field, which even the smallest
    // struct a caller may have has. Read unaligned, since only 4-byte
    // alignment can be assumed of an older struct.
    let size = unsafe { out.cast::<u32>().read_unaligned() };
    if size == 0 {
        return Err(Error::invalid(format!(
            "out->size is 0 (set it to sizeof(rsa_output), {})",
            std::mem::size_of::<rsa_output>()
        )));
    }
    Ok(Some(size))
}

/// `o` into `*out`, no more than `size` bytes of it (an older, smaller
/// struct gets its own fields only).
///
/// # Safety
/// `out` points to `size` writable bytes.
pub(crate) unsafe fn copy_out(out: *mut rsa_output, o: &Output, size: u32) {
    // Zeroed in place and never moved, so that its padding bytes are
    // initialised too when copied out as bytes.
    let mut local = std::mem::MaybeUninit::<rsa_output>::zeroed();
    // SAFETY: all-zero bytes are a valid `rsa_output` (integers, floats and
    // chars only).
    fill(unsafe { local.assume_init_mut() }, o, size);
    let n = (size as usize).min(std::mem::size_of::<rsa_output>());
    // SAFETY: `local` has `size_of::<rsa_output>() >= n` initialised bytes;
    // the caller guarantees `size >= n` writable bytes at `out`, which
    // cannot overlap this local.
    unsafe { std::ptr::copy_nonoverlapping(local.as_ptr().cast::<u8>(), out.cast::<u8>(), n) };
}

/// `json` with its NUL into `buf` when it fits in `capacity` bytes, its
/// length to `*written`; otherwise nothing in `buf`, the size needed to
/// `*written` and an error.
///
/// # Safety
/// `buf` is NULL or holds `capacity` writable bytes; `written` is NULL or
/// writable.
pub(crate) unsafe fn json_out(
    json: &str,
    buf: *mut c_char,
    capacity: usize,
    written: *mut usize,
) -> Result<rsa_status> {
    let needed = json.len() + 1;
    if needed > capacity {
        // SAFETY: the caller passes NULL or a writable `size_t`.
        unsafe { handle::write_opt(written, needed) };
        return Err(Error::invalid(format!(
            "capacity {capacity} is too small: the report needs {needed} bytes, NUL included"
        )));
    }
    // SAFETY: the caller guarantees `capacity` writable bytes or NULL.
    let out = unsafe { handle::slice_mut(buf.cast::<u8>(), capacity, "buf", "capacity") }?;
    out[..json.len()].copy_from_slice(json.as_bytes());
    out[json.len()] = 0;
    // SAFETY: the caller passes NULL or a writable `size_t`.
    unsafe { handle::write_opt(written, json.len()) };
    Ok(rsa_status::RSA_OK)
}

/// The figures so far into `*out` (when not NULL), writing no more than
/// `out->size` bytes (a size of 0 is RSA_ERR_INVALID_ARGUMENT); and the
/// JSON report to RSA_REPORT (or `report=`) when set.
///
/// # Safety
/// `accel` is NULL or an accel handle; `out` is NULL or points to
/// `out->size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn rsa_report(accel: *mut rsa_accel, out: *mut rsa_output) -> rsa_status {
    entry!("rsa_report", {
        // SAFETY: the caller passes NULL or an accel handle.
        let accel = unsafe { accel_ref(accel) }?;
        // SAFETY: the caller passes NULL or a writable `rsa_output` of
        // `out->size` bytes.
        let size = unsafe { caller_size(out) }?;
        accel.write_report()?;
        if let Some(size) = size {
            // SAFETY: as above.
            unsafe { copy_out(out, &accel.output(), size) };
        }
        Ok(rsa_status::RSA_OK)
    })
}

/// The report as a NUL-terminated JSON object in `buf`, with `*written`
/// (when not NULL) its length without the NUL. When it does not fit in
/// `capacity` bytes nothing is written to `buf`, `*written` is the size
/// needed (NUL included) and the status is RSA_ERR_INVALID_ARGUMENT.
/// Outside an `rsa_tp_begin` / `rsa_tp_end` bracket T_R runs to now, so
/// the length may grow between two calls: grow the buffer and call again.
///
/// # Safety
/// `accel` is NULL or an accel handle; `buf` is NULL or holds `capacity`
/// writable bytes; `written` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_report_json(
    accel: *mut rsa_accel,
    buf: *mut c_char,
    capacity: usize,
    written: *mut usize,
) -> rsa_status {
    entry!("rsa_report_json", {
        // SAFETY: the caller passes NULL or an accel handle.
        let accel = unsafe { accel_ref(accel) }?;
        // SAFETY: the caller passes NULL or `capacity` writable bytes, and
        // NULL or a writable `size_t`.
        unsafe { json_out(&accel.report_json(), buf, capacity, written) }
    })
}

/// Start of the testing procedure: T_R is measured from here (optional).
///
/// # Safety
/// `accel` is NULL or an accel handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_tp_begin(accel: *mut rsa_accel) {
    entry!("rsa_tp_begin", {
        // SAFETY: the caller passes NULL or an accel handle.
        unsafe { accel_ref(accel) }?.tp_begin();
        Ok(())
    })
}

/// End of the testing procedure: T_R is measured up to here (optional).
///
/// # Safety
/// `accel` is NULL or an accel handle.
#[no_mangle]
pub unsafe extern "C" fn rsa_tp_end(accel: *mut rsa_accel) {
    entry!("rsa_tp_end", {
        // SAFETY: the caller passes NULL or an accel handle.
        unsafe { accel_ref(accel) }?.tp_end();
        Ok(())
    })
}
