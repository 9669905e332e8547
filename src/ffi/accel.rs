//! `rsa_accel`: building an RSA over a scene and shooting rays at it.

use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::sync::{Arc, OnceLock};

use crate::error::{Error, Result};
use crate::geometry::{Hit, Ray};
use crate::run::Accel;
use glam::Vec3;

use super::boundary::{entry, set_last_error};
use super::handle::{self, Opaque, ACCEL_TAG};
use super::registry;
use super::types::{rsa_accel, rsa_hit, rsa_ray, rsa_scene, rsa_status};

/// What an `rsa_accel` handle owns.
pub(crate) struct LiveAccel {
    pub(crate) accel: Arc<Accel>,
    /// Its key in the exit-time registry (0: not registered).
    registry_key: u64,
}

impl Opaque for rsa_accel {
    type Inner = LiveAccel;
    const MAGIC: u64 = ACCEL_TAG;
    const NAME: &'static str = "rsa_accel";
}

/// The accel behind a live handle.
///
/// # Safety
/// `accel` is NULL or an accel handle not freed during the borrow.
#[inline(always)]
pub(crate) unsafe fn accel_ref<'a>(accel: *const rsa_accel) -> Result<&'a Accel> {
    // SAFETY: forwarded to the caller.
    Ok(&unsafe { handle::borrow(accel, "accel") }?.accel)
}

/// Build an accelerator over `scene`. `accel` is a name with options, as
/// "grid:resolution=2.0;report=out.json"; NULL or "" means the environment
/// variable RSA_ACCEL, else the default. On success `*out` is the new accel
/// (free it with `rsa_free`), on failure NULL. The scene may be freed
/// afterwards.
///
/// # Safety
/// `scene` is NULL or a scene handle; `accel` is NULL or a NUL-terminated
/// string; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_build(
    scene: *const rsa_scene,
    accel: *const c_char,
    out: *mut *mut rsa_accel,
) -> rsa_status {
    entry!("rsa_build", {
        if out.is_null() {
            return Err(Error::null("out is NULL"));
        }
        // SAFETY: non-NULL, and the caller guarantees it is writable.
        unsafe { out.write(std::ptr::null_mut()) };
        // SAFETY: the caller passes NULL or a scene handle.
        let scene = unsafe { handle::borrow(scene, "scene") }?;
        let spec = if accel.is_null() {
            None
        } else {
            // SAFETY: non-NULL, and the caller guarantees a NUL-terminated
            // string.
            let s = unsafe { CStr::from_ptr(accel) };
            Some(
                s.to_str()
                    .map_err(|_| Error::invalid(format!("accel {s:?} is not UTF-8")))?,
            )
        };
        let built = Arc::new(Accel::build(scene, spec)?);
        let registry_key = registry::register(built.clone());
        let raw = handle::into_raw::<rsa_accel>(LiveAccel {
            accel: built,
            registry_key,
        });
        // SAFETY: checked non-NULL and writable above.
        unsafe { out.write(raw) };
        Ok(rsa_status::RSA_OK)
    })
}

/// The closest hit of `ray`: true and `*hit` filled on a hit; false and
/// `hit->id == RSA_NO_HIT` on a miss or an invalid query (which also sets
/// the last error).
///
/// # Safety
/// `accel` is NULL or an accel handle; `ray` is NULL or readable; `hit` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_shoot(
    accel: *mut rsa_accel,
    ray: *const rsa_ray,
    hit: *mut rsa_hit,
) -> bool {
    entry!("rsa_shoot", {
        // SAFETY: the caller passes NULL or a writable hit.
        unsafe { handle::write_opt(hit, rsa_hit::miss()) };
        // SAFETY: the caller passes NULL or an accel handle.
        let accel = unsafe { accel_ref(accel) }?;
        // SAFETY: the caller passes NULL or a readable ray.
        let ray = unsafe { read_ray(accel, ray) }?;
        if hit.is_null() {
            return Err(null_arg(accel, "hit is NULL"));
        }
        let found = accel.closest(&ray)?;
        if let Some(h) = found {
            // SAFETY: checked non-NULL; the caller guarantees it is writable.
            unsafe { hit.write(h.into()) };
        }
        Ok(found.is_some())
    })
}

/// Whether anything is hit along `ray` (any hit); false for an invalid
/// query, which also sets the last error.
///
/// # Safety
/// `accel` is NULL or an accel handle; `ray` is NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn rsa_occluded(accel: *mut rsa_accel, ray: *const rsa_ray) -> bool {
    entry!("rsa_occluded", {
        // SAFETY: the caller passes NULL or an accel handle.
        let accel = unsafe { accel_ref(accel) }?;
        // SAFETY: the caller passes NULL or a readable ray.
        let ray = unsafe { read_ray(accel, ray) }?;
        accel.occluded(&ray)
    })
}

/// `*ray`, or the error of a NULL ray (counted as an invalid query).
/// Inlined into the single calls, whose fixed cost it is part of; the
/// error is made out of line ([`null_arg`]).
///
/// # Safety
/// `ray` is NULL or readable.
#[inline(always)]
unsafe fn read_ray(accel: &Accel, ray: *const rsa_ray) -> Result<Ray> {
    if ray.is_null() {
        return Err(null_arg(accel, "ray is NULL"));
    }
    // SAFETY: non-NULL, and the caller guarantees it is readable.
    Ok(unsafe { ray.read() }.into())
}

/// The error of a NULL ray or hit of a single call, counted as an invalid
/// query.
#[cold]
#[inline(never)]
fn null_arg(accel: &Accel, message: &'static str) -> Error {
    accel.count_invalid(1);
    Error::null(message)
}

/// The closest hits of `n` rays into `hits[0 .. n]`. Every ray is
/// answered; an invalid one is a miss, and the call then returns
/// RSA_ERR_INVALID_ARGUMENT naming the first.
///
/// # Safety
/// `accel` is NULL or an accel handle; `rays` holds `n` readable rays and
/// `hits` `n` writable hits (either may be NULL when `n` is 0).
#[no_mangle]
pub unsafe extern "C" fn rsa_shoot_n(
    accel: *mut rsa_accel,
    rays: *const rsa_ray,
    hits: *mut rsa_hit,
    n: usize,
) -> rsa_status {
    entry!("rsa_shoot_n", {
        // SAFETY: the caller's promises, passed on.
        unsafe {
            batch(
                accel,
                rays,
                hits,
                n,
                "hits",
                rsa_hit::miss(),
                Hit::none(),
                Accel::closest_batch,
                rsa_hit::from,
            )
        }
    })
}

/// Whether each of `n` rays is occluded, into `occluded[0 .. n]`. Every
/// ray is answered; an invalid one is false, and the call then returns
/// RSA_ERR_INVALID_ARGUMENT naming the first. As `rsa_shoot_n` is for
/// closest hits (an addition to API.md).
///
/// # Safety
/// `accel` is NULL or an accel handle; `rays` holds `n` readable rays and
/// `occluded` `n` writable `bool`s (either may be NULL when `n` is 0).
#[no_mangle]
pub unsafe extern "C" fn rsa_occluded_n(
    accel: *mut rsa_accel,
    rays: *const rsa_ray,
    occluded: *mut bool,
    n: usize,
) -> rsa_status {
    entry!("rsa_occluded_n", {
        // SAFETY: the caller's promises, passed on.
        unsafe {
            batch(
                accel,
                rays,
                occluded,
                n,
                "occluded",
                false,
                false,
                Accel::occluded_batch,
                |b| b,
            )
        }
    })
}

/// An accel's batch of one kind: the first invalid ray and its error.
type BatchOf<T> = fn(&Accel, &[Ray], &mut [T]) -> Option<(usize, Error)>;

/// The body of [`rsa_shoot_n`] and [`rsa_occluded_n`]: the arrays checked
/// whole, then answered a part at a time through buffers on the stack by
/// `answer` (the accel's batch of that kind), each answer written out as
/// `out_of` makes it. The rays of a part are copied out before its
/// answers are borrowed for writing, so that the two arrays are never
/// borrowed at once, and no batch allocates. The clock is read once for
/// all `n`.
///
/// # Safety
/// `accel` is NULL or an accel handle; `rays` holds `n` readable rays and
/// `out` `n` writable answers (either may be NULL when `n` is 0).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn batch<T: Copy, O: Copy>(
    accel: *mut rsa_accel,
    rays: *const rsa_ray,
    out: *mut O,
    n: usize,
    out_name: &'static str,
    out_none: O,
    none: T,
    answer: BatchOf<T>,
    out_of: impl Fn(T) -> O,
) -> Result<rsa_status> {
    // SAFETY: the caller passes NULL or an accel handle.
    let accel = unsafe { accel_ref(accel) }?;
    // Checked whole first (NULL, alignment, size), nothing borrowed yet.
    // SAFETY: the caller guarantees `n` readable rays or NULL.
    let rays_ok = unsafe { handle::slice(rays, n, "rays", "n") }.map(|_| ());
    // SAFETY: the caller guarantees `n` writable answers or NULL.
    let out_ok = unsafe { handle::slice_mut(out, n, out_name, "n") }.map(|o| {
        if rays_ok.is_err() {
            o.fill(out_none);
        }
    });
    if let Err(e) = rays_ok.and(out_ok) {
        // No query can be answered: all `n` are invalid (unless `n` is
        // too large to be an array at all).
        if e.status == crate::error::Status::ErrNull {
            accel.count_invalid(n as u64);
        }
        return Err(e);
    }
    let clock = accel.inside_clock();
    let start = clock.start();
    let mut ray_buf = [Ray::new(Vec3::ZERO, Vec3::Z, 0.0, 0.0); BATCH_PART];
    let mut answer_buf = [none; BATCH_PART];
    let mut first_bad = None;
    for at in (0..n).step_by(BATCH_PART) {
        let m = BATCH_PART.min(n - at);
        // SAFETY: `rays[0 .. n]` is readable and aligned (checked), and
        // `at + m <= n`; the slice ends with this statement.
        let part = unsafe { std::slice::from_raw_parts(rays.add(at), m) };
        for (to, from) in ray_buf.iter_mut().zip(part) {
            *to = Ray::from(*from);
        }
        if let Some((i, e)) = answer(accel, &ray_buf[..m], &mut answer_buf[..m]) {
            first_bad.get_or_insert((at + i, e));
        }
        // SAFETY: `out[0 .. n]` is writable and aligned (checked), and
        // `at + m <= n`; no slice of the rays lives now.
        let written = unsafe { std::slice::from_raw_parts_mut(out.add(at), m) };
        for (to, from) in written.iter_mut().zip(&answer_buf[..m]) {
            *to = out_of(*from);
        }
    }
    clock.stop(start, n as u64);
    match first_bad {
        None => Ok(rsa_status::RSA_OK),
        Some((i, e)) => Err(e.context(&format!("ray {i} of {n}"))),
    }
}

/// Rays of a batch answered at a time from buffers on the stack
/// ([`rsa_shoot_n`]): 2 KiB of rays and 1.75 KiB of hits.
const BATCH_PART: usize = 64;

/// The bytes the accel's structure takes, in `*bytes`: nodes, leaves
/// (with the copies of the primitives they hold) and object references;
/// for `embree`, what Embree's commit allocated, by its memory monitor.
/// The scene's own primitives are not counted. Divided by
/// `rsa_scene_size` it is the bytes per primitive. RSA_ERR_UNAVAILABLE
/// when the RSA does not know its size (`*bytes` is then 0).
///
/// # Safety
/// `accel` is NULL or an accel handle; `bytes` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_accel_memory(
    accel: *const rsa_accel,
    bytes: *mut usize,
) -> rsa_status {
    entry!("rsa_accel_memory", {
        if bytes.is_null() {
            return Err(Error::null("bytes is NULL"));
        }
        // SAFETY: non-NULL, and the caller guarantees it is writable.
        unsafe { bytes.write(0) };
        // SAFETY: the caller passes NULL or an accel handle.
        let accel = unsafe { accel_ref(accel) }?;
        let n = accel.memory_bytes().ok_or_else(|| {
            Error::new(
                crate::error::Status::ErrUnavailable,
                "this RSA does not know the size of its structure",
            )
        })?;
        // SAFETY: as above.
        unsafe { bytes.write(n) };
        Ok(rsa_status::RSA_OK)
    })
}

/// Free an accel (NULL is a no-op), writing its report to RSA_REPORT (or
/// `report=`) when set.
///
/// # Safety
/// `accel` is NULL or an accel handle, in use by no other call.
#[no_mangle]
pub unsafe extern "C" fn rsa_free(accel: *mut rsa_accel) {
    entry!("rsa_free", {
        // SAFETY: the caller passes NULL or an accel handle it no longer uses.
        let Some(live) = unsafe { handle::take(accel, "accel") }? else {
            return Ok(());
        };
        registry::finish(live.registry_key)
    })
}

/// The names `rsa_build` knows: fills at most `capacity` entries of
/// `names` (static strings) and returns how many there are.
///
/// # Safety
/// `names` is NULL or holds `capacity` writable pointers.
#[no_mangle]
pub unsafe extern "C" fn rsa_accel_names(names: *mut *const c_char, capacity: usize) -> usize {
    entry!("rsa_accel_names", {
        static NAMES: OnceLock<Vec<CString>> = OnceLock::new();
        let all = NAMES.get_or_init(|| {
            crate::accel::names()
                .into_iter()
                .map(|n| CString::new(n).expect("accel names have no NUL"))
                .collect()
        });
        // SAFETY: the caller guarantees `capacity` writable pointers or NULL.
        match unsafe { handle::slice_mut(names, capacity, "names", "capacity") } {
            Ok(out) => {
                for (slot, name) in out.iter_mut().zip(all) {
                    *slot = name.as_ptr();
                }
            }
            // The count is still the answer; the error says why none were
            // filled.
            Err(e) => set_last_error("rsa_accel_names", &e.message),
        }
        Ok(all.len())
    })
}
