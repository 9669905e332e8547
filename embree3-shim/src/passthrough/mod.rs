//! Passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//! `libembree3.so.3` ([`crate::base::real`]), with librsa's modes
//! (record, replay as the ideal RSA, verify; K; the report), so that
//! multiple run profiling measures Embree itself.
//!
//! - this file: the run of the process (made at the first call in
//!   passthrough mode), the masks opened for the call
//!   (`RSA_EMBREE_MASKS=ignore`), and what `rtcIntersect1` and
//!   `rtcOccluded1` can jump to straight ([`direct`]);
//! - [`run`]: the run and its modes; [`tracked`]: the calls whose effect
//!   the modes must know; [`tables`]: what the run keeps of the
//!   application's geometry, and each committed scene's triangles;
//!   [`queries`]: the query paths of the modes; [`answer`]: a recorded
//!   answer and the query's key; [`report`]: the report at exit;
//! - [`counted1`]: the counting one-ray queries in assembly (x86-64
//!   Linux).
//!
//! It uses the base only: the exports dispatch to it.

pub mod answer;
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
pub mod counted1;
pub mod queries;
pub mod report;
pub mod run;
pub mod tables;
pub mod tracked;

use std::sync::OnceLock;

use crate::base::abi::{RTCRay, RTCRayHit};
use crate::base::kind::Real1;
use crate::base::real::{real, Real, LIBRARY};

pub use run::Pass;

/// `Some` in passthrough mode.
static PASS: OnceLock<Option<Pass>> = OnceLock::new();

#[cold]
#[inline(never)]
fn init() -> &'static Option<Pass> {
    PASS.get_or_init(|| {
        if !crate::base::mode::passthrough() {
            return None;
        }
        let real = match real() {
            Ok(r) => r,
            Err(e) => {
                eprintln!(
                    "rsa_embree3: RSA_ACCEL=embree forwards every call to {LIBRARY}, which \
                     could not be loaded: {e}"
                );
                std::process::exit(2);
            }
        };
        match Pass::new(real) {
            Ok(p) => {
                crate::base::exit::on_exit(finish);
                Some(p)
            }
            Err(e) => {
                eprintln!("rsa_embree3: RSA_ACCEL=embree: {e}");
                std::process::exit(2);
            }
        }
    })
}

/// The functions that `rtcIntersect1` and `rtcOccluded1` can jump to
/// straight in the run `p`, if other than the general ones (`general`,
/// to which the counting ones go for what they do not count themselves):
/// - Embree's own, in normal mode without a report, the caller's masks
///   as they are ([`Pass::forwards_plain`]);
/// - the counting ones of [`counted1`] (x86-64 Linux), in normal mode
///   with a report, masks as they are ([`Pass::counts_plain`]): the call
///   forwarded, counted and sometimes timed.
pub fn direct(
    p: &Pass,
    general: (Real1<RTCRayHit>, Real1<RTCRay>),
) -> Option<(Real1<RTCRayHit>, Real1<RTCRay>)> {
    let (intersect, occluded) = (p.real.rtcIntersect1, p.real.rtcOccluded1);
    if p.forwards_plain() {
        return Some((intersect, occluded));
    }
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    if p.counts_plain() {
        return counted1::enable((intersect, occluded), general);
    }
    let _ = general;
    None
}

/// Forwards one ray query to the real library (`forward`, on `m` rays at
/// `rays`, `byte_stride` bytes apart; an `RTCRayHit` starts with its
/// `RTCRay`). With `RSA_EMBREE_MASKS=ignore` every ray goes with mask
/// 0xFFFFFFFF and gets the caller's mask back after the call, so that
/// passthrough is "the real Embree when masks are not in the way", the
/// reference for swap mode with masks ignored (Debian's Open3D sends mask
/// 0, which this Embree build, masks compiled in, never hits). Otherwise
/// it is just the call: one flag read once per process.
///
/// # Safety
/// `rays` is NULL or points to `m` writable rays `byte_stride` apart, for
/// the duration of the call, as the query's contract says.
#[inline]
pub unsafe fn masks_open<R>(
    rays: *mut RTCRay,
    m: usize,
    byte_stride: usize,
    forward: impl FnOnce() -> R,
) -> R {
    if crate::base::mode::masks_apply() || rays.is_null() || m == 0 {
        return forward();
    }
    // SAFETY: the contract, passed on.
    unsafe { with_masks_open(rays, m, byte_stride, forward) }
}

/// `forward` with the masks of the `m` rays all ones, the caller's given
/// back after it.
///
/// # Safety
/// `rays` points to `m` writable rays `byte_stride` apart.
unsafe fn with_masks_open<R>(
    rays: *mut RTCRay,
    m: usize,
    byte_stride: usize,
    forward: impl FnOnce() -> R,
) -> R {
    let mask = |i: usize| (rays as *mut u8).wrapping_add(i * byte_stride) as *mut RTCRay;
    // SAFETY: ray `i` < m of the contract; unaligned since the stride is
    // the caller's (no reference made).
    let get = |i: usize| unsafe { std::ptr::addr_of!((*mask(i)).mask).read_unaligned() };
    // SAFETY: as above, and the rays are writable.
    let set =
        |i: usize, v: u32| unsafe { std::ptr::addr_of_mut!((*mask(i)).mask).write_unaligned(v) };
    if m == 1 {
        let saved = get(0);
        set(0, u32::MAX);
        let r = forward();
        set(0, saved);
        return r;
    }
    let saved: Vec<u32> = (0..m)
        .map(|i| {
            let v = get(i);
            set(i, u32::MAX);
            v
        })
        .collect();
    let r = forward();
    for (i, v) in saved.into_iter().enumerate() {
        set(i, v);
    }
    r
}

/// The passthrough run, when in passthrough mode.
#[inline(always)]
pub fn pass() -> Option<&'static Pass> {
    match PASS.get() {
        Some(p) => p.as_ref(),
        None => init().as_ref(),
    }
}

/// The real library when in passthrough mode.
#[inline(always)]
pub fn get() -> Option<&'static Real> {
    pass().map(|p| p.real)
}

/// The passthrough run's report and trace, at exit.
fn finish() {
    if let Some(Some(p)) = PASS.get() {
        p.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::abi::RTCRayHit;

    #[test]
    fn masks_are_all_ones_during_the_call_and_the_callers_after_it() {
        for m in [1usize, 5] {
            let mut hits: Vec<RTCRayHit> = (0..m)
                .map(|i| {
                    let mut h = RTCRayHit::default();
                    h.ray.mask = i as u32;
                    h.ray.tfar = 10.0;
                    h
                })
                .collect();
            let p = hits.as_mut_ptr();
            let stride = std::mem::size_of::<RTCRayHit>();
            let forward = || {
                (0..m)
                    .map(|i| {
                        // SAFETY: ray `i` of `hits`, not otherwise borrowed
                        // during the call; the "library" writes tfar.
                        let h = unsafe { &mut *p.add(i) };
                        h.ray.tfar = i as f32;
                        h.ray.mask
                    })
                    .collect::<Vec<_>>()
            };
            // SAFETY: `m` RTCRayHits at their own stride, used only here.
            let seen = unsafe { with_masks_open(p.cast(), m, stride, forward) };
            assert_eq!(seen, vec![u32::MAX; m]);
            for (i, h) in hits.iter().enumerate() {
                assert_eq!(h.ray.mask, i as u32, "mask given back");
                assert_eq!(h.ray.tfar, i as f32, "what the call wrote stays");
            }
        }
    }

    #[test]
    fn any_stride_reaches_each_ray() {
        // 48-byte RTCRays 80 bytes apart, in an unaligned buffer: every
        // mask found, and every byte as it was after the call.
        let mut buf = vec![0xabu8; 80 * 3];
        for i in 0..3 {
            buf[80 * i + 36..80 * i + 40].copy_from_slice(&(7 + i as u32).to_le_bytes());
        }
        let before = buf.clone();
        let p = buf.as_mut_ptr();
        let forward = || {
            (0..3)
                .map(|i| {
                    // SAFETY: inside the buffer.
                    let w = unsafe { std::slice::from_raw_parts(p.add(80 * i + 36), 4) };
                    u32::from_le_bytes([w[0], w[1], w[2], w[3]])
                })
                .collect::<Vec<_>>()
        };
        // SAFETY: three rays' worth of bytes at stride 80 (no alignment is
        // assumed by the unaligned accesses).
        let seen = unsafe { with_masks_open(p.cast(), 3, 80, forward) };
        assert_eq!(seen, vec![u32::MAX; 3]);
        assert_eq!(buf, before);
    }
}
