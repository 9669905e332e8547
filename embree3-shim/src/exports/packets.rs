//! The packets `rtcIntersect4/8/16` and `rtcOccluded4/8/16`: each active
//! lane answered as by `rtcIntersect1` / `rtcOccluded1`, through the
//! lane-by-lane paths of [`super::streams`].
#![allow(clippy::missing_safety_doc)]

use std::ffi::c_void;

use crate::base::abi::*;
use crate::base::boundary::run;
use crate::base::kind::{Any, Closest};
use crate::base::lanes::Lanes;

use super::streams::{active_lanes, pass_lanes, swap_lanes};
use super::{callback_exception, forward_query, null_check, scn};

/// The packets of `K` lanes with their `valid` mask: each active lane
/// answered as by rtcIntersect1 / rtcOccluded1 ([`crate::base::lanes`]).
macro_rules! packets {
    ($( $name:ident, $ty:ty, $k:literal, $kind:ty; )*) => {$(
        #[no_mangle]
        pub unsafe extern "C-unwind" fn $name(
            valid: *const i32,
            scene: RTCScene,
            context: *mut RTCIntersectContext,
            ray: *mut $ty,
        ) {
            let packet = Lanes::Soa { base: ray.cast(), n: $k };
            // SAFETY: a `valid` mask of K lanes by the contract.
            let lanes = unsafe { active_lanes(valid, packet, $k) };
            if let Some(p) = crate::passthrough::pass() {
                // SAFETY: a packet of K lanes by the contract; the real
                // function with the caller's arguments.
                unsafe {
                    pass_lanes::<$kind>(p, scene, context, lanes, |r| {
                        (r.$name)(valid, scene, context, ray)
                    })
                };
                return;
            }
            let counted = lanes.clone();
            crate::swap::inside::timed::<$kind>(|| counted.count() as u64, |noted| run(stringify!($name), move || {
                // SAFETY: the contract.
                let s = unsafe { scn(scene) }?;
                null_check(valid.cast(), "valid", s)?;
                null_check(ray as *const c_void, "ray", s)?;
                let built = s.built()?;
                if let Some(f) = &built.forwarded {
                    let n = lanes.clone().count() as u64;
                    // SAFETY: the real scene; the caller's other arguments.
                    return forward_query(s, f, n, |re, rs| unsafe { (re.$name)(valid, rs, context, ray) });
                }
                noted.note(built);
                // SAFETY: a packet of K lanes by the contract.
                unsafe { swap_lanes::<$kind>(built, context, lanes) };
                callback_exception(s)
            }))
        }
    )*};
}

packets! {
    rtcIntersect4, RTCRayHit4, 4, Closest;
    rtcIntersect8, RTCRayHit8, 8, Closest;
    rtcIntersect16, RTCRayHit16, 16, Closest;
    rtcOccluded4, RTCRay4, 4, Any;
    rtcOccluded8, RTCRay8, 8, Any;
    rtcOccluded16, RTCRay16, 16, Any;
}
