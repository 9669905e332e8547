//! `rtcIntersect1` and `rtcOccluded1`: on x86-64 Linux each export is
//! one jump through a slot ([`INTERSECT1`], [`OCCLUDED1`]), to the general
//! path here at first and in swap mode, and to what the passthrough run
//! gives ([`crate::passthrough::direct`]) once it has started.
#![allow(clippy::missing_safety_doc)]
#![allow(non_snake_case)]

use std::ffi::c_void;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::Once;

use crate::base::abi::*;
use crate::base::answers;
use crate::base::boundary::run;
use crate::base::kind::{Any, Closest, Real1};
use crate::passthrough::Pass;

use super::{callback_exception, forward_query, null_check, scn, Query};

/// The functions the exports `rtcIntersect1` and `rtcOccluded1` jump to
/// (on x86-64 Linux the export is that one jump):
/// - at first, and in swap mode and the modes that need more than a call,
///   the general way ([`intersect1_general`]: [`pass`], [`Pass::query1`]);
/// - Embree's own, in passthrough in normal mode without a report, the
///   caller's masks as they are ([`Pass::forwards_plain`]). Through
///   [`pass`] (the `OnceLock`, the mode's flags) the compiler saved six
///   registers in a prologue that the other paths share, five times the
///   instructions a pointer in the export costs (docs/measurements.md, "Measurements behind choices in the code").
/// - The counting ones of `crate::passthrough::counted1` (x86-64 Linux),
///   in normal mode with a report, masks as they are
///   ([`Pass::counts_plain`]): the call forwarded, counted and sometimes
///   timed. Each instruction there shows in `viewer`'s throughput
///   (docs/measurements.md, "Measurements behind choices in the code").
pub static INTERSECT1: AtomicPtr<()> = AtomicPtr::new(intersect1_general as *mut ());
pub static OCCLUDED1: AtomicPtr<()> = AtomicPtr::new(occluded1_general as *mut ());

/// The function in `slot`. The slot of `RTCRayHit` holds an
/// `rtcIntersect1`, that of `RTCRay` an `rtcOccluded1`, as the exports
/// pair them.
#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
#[inline(always)]
fn stored<R>(slot: &AtomicPtr<()>) -> Real1<R> {
    let p = slot.load(Ordering::Acquire);
    // SAFETY: a function of this type, as initialised or stored by
    // `pass`: the real library's (open to the end of the process) or this
    // library's.
    unsafe { std::mem::transmute::<*mut (), Real1<R>>(p) }
}

/// The passthrough run, when in passthrough mode; at its first sight the
/// slots get the functions it gives, so that the calls after go there
/// straight (until then they come here, which answers them the same).
#[inline(always)]
fn pass() -> Option<&'static Pass> {
    static DIRECT: Once = Once::new();
    let p = crate::passthrough::pass()?;
    if !DIRECT.is_completed() {
        set_slots(p, &DIRECT);
    }
    Some(p)
}

#[cold]
#[inline(never)]
fn set_slots(p: &'static Pass, direct: &Once) {
    direct.call_once(|| {
        let general = (
            intersect1_general as Real1<RTCRayHit>,
            occluded1_general as Real1<RTCRay>,
        );
        if let Some((intersect, occluded)) = crate::passthrough::direct(p, general) {
            INTERSECT1.store(intersect as *mut (), Ordering::Release);
            OCCLUDED1.store(occluded as *mut (), Ordering::Release);
        }
    });
}

/// `rtcIntersect1`: a jump to [`INTERSECT1`].
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
#[no_mangle]
#[unsafe(naked)]
pub unsafe extern "C-unwind" fn rtcIntersect1(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *mut RTCRayHit,
) {
    // The callee has this function's arguments and return address, as
    // if called in its place.
    std::arch::naked_asm!("jmp qword ptr [rip + {slot}]", slot = sym INTERSECT1)
}

/// `rtcOccluded1`: a jump to [`OCCLUDED1`].
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
#[no_mangle]
#[unsafe(naked)]
pub unsafe extern "C-unwind" fn rtcOccluded1(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *mut RTCRay,
) {
    std::arch::naked_asm!("jmp qword ptr [rip + {slot}]", slot = sym OCCLUDED1)
}

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
#[no_mangle]
pub unsafe extern "C-unwind" fn rtcIntersect1(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *mut RTCRayHit,
) {
    // SAFETY: [`INTERSECT1`]'s function with the caller's arguments,
    // whose contract is Embree's.
    unsafe { stored::<RTCRayHit>(&INTERSECT1)(scene, context, rayhit) }
}

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
#[no_mangle]
pub unsafe extern "C-unwind" fn rtcOccluded1(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *mut RTCRay,
) {
    // SAFETY: as above.
    unsafe { stored::<RTCRay>(&OCCLUDED1)(scene, context, ray) }
}

/// `rtcIntersect1` the general way: until passthrough mode stores a
/// function of its own in [`INTERSECT1`], and in swap mode.
///
/// # Safety
/// Embree's contract for `rtcIntersect1`.
pub unsafe extern "C-unwind" fn intersect1_general(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    rayhit: *mut RTCRayHit,
) {
    // SAFETY: the caller's arguments.
    unsafe { query1::<Closest>(scene, context, rayhit, "rtcIntersect1") }
}

/// `rtcOccluded1` the general way, as [`intersect1_general`].
///
/// # Safety
/// Embree's contract for `rtcOccluded1`.
pub unsafe extern "C-unwind" fn occluded1_general(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    ray: *mut RTCRay,
) {
    // SAFETY: the caller's arguments.
    unsafe { query1::<Any>(scene, context, ray, "rtcOccluded1") }
}

/// `rtcIntersect1` / `rtcOccluded1` the general way.
///
/// # Safety
/// Embree's contract for the query.
#[inline(never)]
pub(crate) unsafe fn query1<K: Query>(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    r: *mut K::Ray,
    name: &'static str,
) {
    if answers::enabled() {
        // SAFETY: the caller's arguments; the log reads the query struct
        // before and after the call.
        return unsafe {
            answers::logged::<K>(r, || query1_unlogged::<K>(scene, context, r, name))
        };
    }
    // SAFETY: the caller's arguments.
    unsafe { query1_unlogged::<K>(scene, context, r, name) }
}

/// [`query1`] without the answer log.
///
/// # Safety
/// Embree's contract for the query.
#[inline(always)]
unsafe fn query1_unlogged<K: Query>(
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    r: *mut K::Ray,
    name: &'static str,
) {
    if let Some(p) = pass() {
        // SAFETY: the caller's arguments, whose contract is Embree's.
        return unsafe { p.query1::<K>(scene, context, r) };
    }
    // SAFETY: the caller's arguments.
    unsafe { swap1::<K>(name, scene, context, r) }
}

/// Swap mode's `rtcIntersect1` / `rtcOccluded1`.
#[inline(never)]
unsafe fn swap1<K: Query>(
    name: &'static str,
    scene: RTCScene,
    context: *mut RTCIntersectContext,
    r: *mut K::Ray,
) {
    crate::swap::inside::timed::<K>(
        || 1,
        |noted| {
            run(name, move || {
                // SAFETY: the contract.
                let s = unsafe { scn(scene) }?;
                null_check(r as *const c_void, K::ARG, s)?;
                let built = s.built()?;
                if let Some(f) = &built.forwarded {
                    // SAFETY: the real scene; the caller's context and ray.
                    return forward_query(s, f, 1, |re, rs| unsafe {
                        (K::real1(re))(rs, context, r)
                    });
                }
                noted.note(built);
                // SAFETY: a valid query struct and context by the contract.
                unsafe { K::query(built, context, r) };
                callback_exception(s)
            })
        },
    )
}
