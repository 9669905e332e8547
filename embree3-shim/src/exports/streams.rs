//! The streams: `rtcIntersect1M` / `rtcOccluded1M` (single rays at a
//! byte stride), `1Mp` (pointers to single rays), `NM` (SOA packets at a
//! stride) and `Np` (arrays of fields), and the lane-by-lane paths of each
//! mode that the packets share ([`pass_lanes`], [`swap_lanes`]).
#![allow(clippy::missing_safety_doc)]
#![allow(non_snake_case)]

use std::ffi::c_void;

use crate::base::abi::*;
use crate::base::answers;
use crate::base::boundary::{run, Fail};
use crate::base::counts::{add, counts};
use crate::base::kind::{Any, Closest};
use crate::base::lanes::{self, Lanes};
use crate::base::real::Real;
use crate::passthrough::Pass;

use super::{callback_exception, forward_query, null_check, scn, Query};

/// The `i`th pointer of `p` (NULL when `p` is).
///
/// # Safety
/// `p` is NULL or holds more than `i` pointers.
unsafe fn nth<R>(p: *mut *mut R, i: u32) -> *mut R {
    if p.is_null() {
        std::ptr::null_mut()
    } else {
        // SAFETY: the caller's contract.
        unsafe { *p.add(i as usize) }
    }
}

/// The `i`th of the query structs `byte_stride` bytes apart from `r`.
fn strided<R>(r: *mut R, i: u32, byte_stride: usize) -> *mut R {
    (r as *mut u8).wrapping_add(i as usize * byte_stride) as *mut R
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcIntersect1M(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *mut RTCRayHit,
    m: u32,
    byte_stride: usize,
) {
    // SAFETY: the caller's arguments, by the contract.
    unsafe {
        answers::logged_stream::<Closest>(
            m,
            |i| strided(rayhit, i, byte_stride),
            || stream_1m::<Closest>("rtcIntersect1M", scene, context, rayhit, m, byte_stride),
        )
    }
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcOccluded1M(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *mut RTCRay,
    m: u32,
    byte_stride: usize,
) {
    // SAFETY: the caller's arguments, by the contract.
    unsafe {
        answers::logged_stream::<Any>(
            m,
            |i| strided(ray, i, byte_stride),
            || stream_1m::<Any>("rtcOccluded1M", scene, context, ray, m, byte_stride),
        )
    }
}

/// The 1M streams: `m` single rays `byte_stride` bytes apart.
#[inline(always)]
unsafe fn stream_1m<K: Query>(
    name: &'static str,
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rays: *mut K::Ray,
    m: u32,
    byte_stride: usize,
) {
    let at = |i: u32| (rays as *mut u8).wrapping_add(i as usize * byte_stride) as *mut K::Ray;
    if let Some(p) = crate::passthrough::pass() {
        // SAFETY: the caller's arguments, whose contract is Embree's.
        unsafe { p.query1m::<K>(scene, context, rays, m, byte_stride) };
        return;
    }
    crate::swap::inside::timed::<K>(
        || m as u64,
        |noted| {
            run(name, move || {
                // SAFETY: the contract.
                let s = unsafe { scn(scene) }?;
                if m > 0 {
                    null_check(rays as *const c_void, K::ARG, s)?;
                }
                let size = std::mem::size_of::<K::Ray>();
                if byte_stride < size && m > 1 {
                    return Err(
                        Fail::invalid(format!("byte stride {byte_stride} < {size}")).on(&s.device)
                    );
                }
                let built = s.built()?;
                if let Some(f) = &built.forwarded {
                    // SAFETY: the real scene; the caller's context and rays.
                    return forward_query(s, f, m as u64, |re, rs| unsafe {
                        (K::real1m(re))(rs, context, rays, m, byte_stride)
                    });
                }
                noted.note(built);
                for i in 0..m {
                    // SAFETY: `m` query structs at `byte_stride` by the contract.
                    unsafe { K::query(built, context, at(i)) };
                    callback_exception(s)?;
                }
                Ok(())
            })
        },
    )
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcIntersect1Mp(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *mut *mut RTCRayHit,
    m: u32,
) {
    // SAFETY: the caller's arguments, by the contract (`m` pointers).
    unsafe {
        answers::logged_stream::<Closest>(
            m,
            |i| nth(rayhit, i),
            || stream_1mp::<Closest>("rtcIntersect1Mp", scene, context, rayhit, m),
        )
    }
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcOccluded1Mp(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *mut *mut RTCRay,
    m: u32,
) {
    // SAFETY: the caller's arguments, by the contract (`m` pointers).
    unsafe {
        answers::logged_stream::<Any>(
            m,
            |i| nth(ray, i),
            || stream_1mp::<Any>("rtcOccluded1Mp", scene, context, ray, m),
        )
    }
}

/// The 1Mp streams: `m` pointers to single rays.
#[inline(always)]
unsafe fn stream_1mp<K: Query>(
    name: &'static str,
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rays: *mut *mut K::Ray,
    m: u32,
) {
    // SAFETY: `m` pointers by the contract (checked non-NULL where used).
    let at = |i: u32| unsafe { *rays.add(i as usize) };
    if let Some(p) = crate::passthrough::pass() {
        if !p.forwards_whole() {
            for i in 0..m {
                // SAFETY: each pointer is a valid query struct by the
                // contract.
                unsafe { p.query1::<K>(scene, context, at(i)) };
            }
            return;
        }
        // SAFETY: the real function with the caller's arguments.
        p.forwarded_whole::<K>(
            || m as u64,
            || unsafe { (K::real1mp(p.real))(scene, context, rays, m) },
        );
        if !p.counting() {
            return;
        }
        let (queries, hit) = K::counters(counts());
        add(queries, m as u64);
        let mut hits = 0;
        for i in 0..m {
            // SAFETY: each pointer is a valid query struct by the contract.
            hits += unsafe { K::answered(at(i)) } as u64;
        }
        add(hit, hits);
        return;
    }
    crate::swap::inside::timed::<K>(
        || m as u64,
        |noted| {
            run(name, move || {
                // SAFETY: the contract.
                let s = unsafe { scn(scene) }?;
                if m > 0 {
                    null_check(rays as *const c_void, K::ARG, s)?;
                }
                let built = s.built()?;
                if let Some(f) = &built.forwarded {
                    // SAFETY: the real scene; the caller's context and rays.
                    return forward_query(s, f, m as u64, |re, rs| unsafe {
                        (K::real1mp(re))(rs, context, rays, m)
                    });
                }
                noted.note(built);
                for i in 0..m {
                    null_check(at(i) as *const c_void, format_args!("{}[i]", K::ARG), s)?;
                    // SAFETY: a valid query struct by the contract.
                    unsafe { K::query(built, context, at(i)) };
                    callback_exception(s)?;
                }
                Ok(())
            })
        },
    )
}

/// Passthrough for the packets and the NM and Np streams, whose lanes
/// are `lanes`: lane by lane through the one-ray path, or `forward` (the
/// program's own call) with the lanes' queries and hits counted.
///
/// # Safety
/// Every lane of `lanes` holds the fields of `K` by the call's contract;
/// `forward` is the real function with the caller's arguments.
pub(super) unsafe fn pass_lanes<K: Query>(
    p: &Pass,
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    lanes: impl Iterator<Item = (Lanes, usize)> + Clone,
    forward: impl FnOnce(&Real),
) {
    if !p.forwards_whole() {
        for (l, i) in lanes {
            // SAFETY: the caller's contract; the lane's copy is a valid
            // query struct.
            unsafe { K::lane_with(l, i, |r| p.query1::<K>(scene, context, r)) }
        }
        return;
    }
    p.forwarded_whole::<K>(|| lanes.clone().count() as u64, || forward(p.real));
    if !p.counting() {
        return;
    }
    let (mut n, mut hits) = (0, 0);
    for (l, i) in lanes {
        n += 1;
        // SAFETY: the caller's contract.
        hits += unsafe { K::lane_answered(l, i) } as u64;
    }
    let (queries, hit) = K::counters(counts());
    add(queries, n);
    add(hit, hits);
}

/// Swap mode: each of `lanes` answered by librsa as by rtcIntersect1 /
/// rtcOccluded1 ([`lanes`]).
///
/// # Safety
/// As [`pass_lanes`]; `context` is NULL or a valid context.
pub(super) unsafe fn swap_lanes<K: Query>(
    built: &crate::swap::scene::Built,
    context: *mut RTCIntersectContext,
    lanes: impl Iterator<Item = (Lanes, usize)>,
) {
    for (l, i) in lanes {
        // SAFETY: the caller's contract; a query struct of our own and the
        // caller's context for the query.
        unsafe { K::lane_with(l, i, |r| K::query(built, context, r)) }
        if crate::base::guarded::pending() {
            // A callback threw: the call ends, as in Embree; its export
            // reports it.
            return;
        }
    }
}

/// The active lanes of a packet of `k` lanes (those with -1 in `valid`).
///
/// # Safety
/// `valid` points to `k` ints while the iterator is used.
pub(super) unsafe fn active_lanes(
    valid: *const i32,
    lanes: Lanes,
    k: usize,
) -> impl Iterator<Item = (Lanes, usize)> + Clone {
    (0..k)
        // SAFETY: the caller's contract.
        .filter(move |&i| unsafe { lanes::active(valid, i) })
        .map(move |i| (lanes, i))
}

/// `rtcIntersectNM` / `rtcOccludedNM`: `m` SOA packets of `n` lanes at
/// `byte_stride`, every lane a ray (inactive when tnear > tfar); for
/// `n` = 1 these are the `1M` streams.
unsafe fn stream_nm<K: Query>(
    name: &'static str,
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    base: *mut c_void,
    n: u32,
    m: u32,
    byte_stride: usize,
) {
    let (n_, m_) = (n as usize, m as usize);
    let lanes = (0..m_).flat_map(move |j| {
        let packet = Lanes::Soa {
            base: (base as *mut u8).wrapping_add(j * byte_stride),
            n: n_,
        };
        (0..n_).map(move |i| (packet, i))
    });
    if let Some(p) = crate::passthrough::pass() {
        // SAFETY: `m` packets of `n` lanes by the contract; the real
        // function with the caller's arguments.
        unsafe {
            pass_lanes::<K>(p, scene, context, lanes, |r| {
                (K::real_nm(r))(scene, context, base, n, m, byte_stride)
            })
        };
        return;
    }
    crate::swap::inside::timed::<K>(
        || n as u64 * m as u64,
        |noted| {
            run(name, move || {
                // SAFETY: the contract.
                let s = unsafe { scn(scene) }?;
                if n == 0 {
                    return Err(Fail::invalid("packet size N is 0").on(&s.device));
                }
                if m == 0 {
                    return Ok(());
                }
                null_check(base, "ray", s)?;
                let size = K::WORDS * 4 * n_;
                if m > 1 && byte_stride < size {
                    return Err(Fail::invalid(format!(
                        "byte stride {byte_stride} < {size} (a packet of {n} lanes)"
                    ))
                    .on(&s.device));
                }
                let built = s.built()?;
                if let Some(f) = &built.forwarded {
                    // SAFETY: the real scene; the caller's other arguments.
                    return forward_query(s, f, (n_ * m_) as u64, |re, rs| unsafe {
                        (K::real_nm(re))(rs, context, base, n, m, byte_stride)
                    });
                }
                noted.note(built);
                // SAFETY: `m` packets of `n` lanes by the contract.
                unsafe { swap_lanes::<K>(built, context, lanes) };
                callback_exception(s)
            })
        },
    )
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcIntersectNM(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *mut c_void,
    n: u32,
    m: u32,
    byte_stride: usize,
) {
    // SAFETY: the caller's arguments, by the contract.
    unsafe { stream_nm::<Closest>("rtcIntersectNM", scene, context, rayhit, n, m, byte_stride) }
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcOccludedNM(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *mut c_void,
    n: u32,
    m: u32,
    byte_stride: usize,
) {
    // SAFETY: the caller's arguments, by the contract.
    unsafe { stream_nm::<Any>("rtcOccludedNM", scene, context, ray, n, m, byte_stride) }
}

/// `rtcIntersectNp` / `rtcOccludedNp`: `n` rays whose fields are arrays
/// (inactive when tnear > tfar).
unsafe fn stream_np<K: Query>(
    name: &'static str,
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    fields: *const c_void,
    n: u32,
    forward: impl FnOnce(&Real, RTCScene),
) {
    let np = Lanes::Np {
        fields: fields as *const *mut u32,
    };
    let lanes = (0..n as usize).map(move |i| (np, i));
    if let Some(p) = crate::passthrough::pass() {
        // SAFETY: `n` rays by the contract; `forward` is the real function
        // with the caller's arguments.
        unsafe { pass_lanes::<K>(p, scene, context, lanes, |r| forward(r, scene)) };
        return;
    }
    crate::swap::inside::timed::<K>(
        || n as u64,
        |noted| {
            run(name, move || {
                // SAFETY: the contract.
                let s = unsafe { scn(scene) }?;
                null_check(fields, "ray", s)?;
                // SAFETY: an RTCRayHitNp (RTCRayNp) by the contract.
                if let Some(f) = unsafe { np.missing(K::HIT) } {
                    return Err(Fail::invalid(format!("the {f} array is NULL")).on(&s.device));
                }
                let built = s.built()?;
                if let Some(f) = &built.forwarded {
                    return forward_query(s, f, n as u64, forward);
                }
                noted.note(built);
                // SAFETY: `n` rays by the contract.
                unsafe { swap_lanes::<K>(built, context, lanes) };
                callback_exception(s)
            })
        },
    )
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcIntersectNp(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *const RTCRayHitNp,
    n: u32,
) {
    // SAFETY: the caller's arguments, by the contract; the real function
    // with them.
    unsafe {
        stream_np::<Closest>(
            "rtcIntersectNp",
            scene,
            context,
            rayhit.cast(),
            n,
            |r, sc| (r.rtcIntersectNp)(sc, context, rayhit, n),
        )
    }
}

#[no_mangle]
pub unsafe extern "C-unwind" fn rtcOccludedNp(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *const RTCRayNp,
    n: u32,
) {
    // SAFETY: the caller's arguments, by the contract; the real function
    // with them.
    unsafe {
        stream_np::<Any>("rtcOccludedNp", scene, context, ray.cast(), n, |r, sc| {
            (r.rtcOccludedNp)(sc, context, ray, n)
        })
    }
}
