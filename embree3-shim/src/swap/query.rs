//! `rtcIntersect1` / `rtcOccluded1` (and their `1M` streams) answered by
//! librsa with Embree's semantics.
//!
//! The common case is one librsa query. When a ray mask or a filter
//! function may reject a hit, the hits are visited front to back: the
//! closest hit is found, and if its geometry's mask fails or a filter
//! rejects it, the query goes on from just beyond it (`tmin = t`). Every
//! such continuation is one more librsa query in the counts.

use rsa::geometry::Hit;

use crate::base::abi::*;
use crate::base::guarded;
use crate::base::kind::{Any, Closest, Kind};
use crate::base::mode::masks_apply;

use super::scene::{Built, Part};
use super::user::Reported;

/// Swap mode's part of a query kind ([`Kind`]): librsa's answer.
pub trait SwapKind: Kind {
    /// librsa's answer, as `rtcIntersect1` / `rtcOccluded1` give it.
    ///
    /// # Safety
    /// `r` is a valid query struct; `ctx` NULL or a valid context.
    unsafe fn query(b: &Built, ctx: *mut RTCIntersectContext, r: *mut Self::Ray);
}

impl SwapKind for Closest {
    unsafe fn query(b: &Built, ctx: *mut RTCIntersectContext, r: *mut RTCRayHit) {
        // SAFETY: the caller's contract.
        unsafe { intersect1(b, ctx, r) }
    }
}

impl SwapKind for Any {
    unsafe fn query(b: &Built, ctx: *mut RTCIntersectContext, r: *mut RTCRay) {
        // SAFETY: the caller's contract.
        unsafe { occluded1(b, ctx, r) }
    }
}

/// The hit record of librsa's hit `h`: for a user primitive, the one its
/// intersect callback wrote.
fn hit_record(b: &Built, h: &Hit, ctx: &RTCIntersectContext, user: Option<Reported>) -> RTCHit {
    let r = b.refs[h.id as usize];
    match user {
        Some(u)
            if r.part == Part::User
                && u.t.to_bits() == h.t.to_bits()
                && (u.geom, u.prim) == (r.geom, r.prim) =>
        {
            u.hit
        }
        _ => embree_hit(b, h, ctx),
    }
}

/// Embree's hit record for librsa's hit `h`.
fn embree_hit(b: &Built, h: &Hit, ctx: &RTCIntersectContext) -> RTCHit {
    let r = b.refs[h.id as usize];
    let (u, v, ng) = match r.part {
        Part::Triangle | Part::QuadFirst | Part::User => (h.u, h.v, h.normal),
        // Triangle (v2, v3, v1): Embree's quad coordinates run from v2 back.
        Part::QuadSecond => (1.0 - h.u, 1.0 - h.v, h.normal),
        // Triangle (v2, v1, v3): the same, with the barycentrics swapped
        // and the normal turned back to the quad's side, as Embree does.
        Part::QuadSecondReversed => (1.0 - h.v, 1.0 - h.u, -h.normal),
    };
    RTCHit {
        ng_x: ng.x,
        ng_y: ng.y,
        ng_z: ng.z,
        // No negative zeros (Embree gives +0 on an edge).
        u: u + 0.0,
        v: v + 0.0,
        prim_id: r.prim,
        geom_id: r.geom,
        inst_id: ctx.inst_id,
    }
}

const DEFAULT_CONTEXT: RTCIntersectContext = RTCIntersectContext {
    flags: 0,
    filter: None,
    inst_id: [RTC_INVALID_GEOMETRY_ID],
};

/// What the filter functions decide about one candidate hit; the ray's
/// `tfar` holds the hit distance while they run, as in Embree. `None`
/// when one threw a C++ exception ([`guarded`]): the query ends there.
///
/// # Safety
/// `ray` is the application's ray of the query, `ctx` its context.
unsafe fn accepted(
    filter: RTCFilterFunctionN,
    context_filter: RTCFilterFunctionN,
    user: usize,
    ctx: *mut RTCIntersectContext,
    ray: *mut RTCRay,
    hit: &mut RTCHit,
    t: f32,
) -> Option<bool> {
    let mut valid: i32 = -1;
    // SAFETY: the caller's contract.
    let old = unsafe { (*ray).tfar };
    unsafe { (*ray).tfar = t };
    let args = RTCFilterFunctionNArguments {
        valid: &mut valid,
        geometry_user_ptr: user as *mut std::ffi::c_void,
        context: ctx,
        ray: ray.cast(),
        hit: (hit as *mut RTCHit).cast(),
        n: 1,
    };
    for f in [filter, context_filter].into_iter().flatten() {
        if valid == 0 {
            break;
        }
        // SAFETY: the application set `f` for this geometry or context;
        // the arguments are valid for the call (N = 1).
        if !guarded::call(|| unsafe { f(&args) }) {
            // SAFETY: as above.
            unsafe { (*ray).tfar = old };
            return None;
        }
    }
    if valid == 0 {
        // SAFETY: as above.
        unsafe { (*ray).tfar = old };
    }
    Some(valid != 0)
}

/// Run `f`, a query of `ray` on `b`, as the thread's current query when
/// `b` has user geometries (whose callbacks need the query's context and
/// ray).
fn as_query<R>(
    b: &Built,
    ctx: *mut RTCIntersectContext,
    ray: &RTCRay,
    any: bool,
    context_filter: RTCFilterFunctionN,
    f: impl FnOnce() -> R,
) -> (R, Option<Reported>) {
    if !b.user {
        return (f(), None);
    }
    let cur = crate::swap::user::Current {
        ctx,
        ray: *ray,
        any,
        context_filter,
    };
    crate::swap::user::with_query(cur, f)
}

/// `rtcIntersect1` on a committed scene.
///
/// # Safety
/// `rayhit` is a valid `RTCRayHit`; `ctx` NULL or a valid context.
pub unsafe fn intersect1(b: &Built, ctx: *mut RTCIntersectContext, rayhit: *mut RTCRayHit) {
    // SAFETY: the caller's contract.
    let rh = unsafe { &mut *rayhit };
    let c = if ctx.is_null() {
        &DEFAULT_CONTEXT
    } else {
        // SAFETY: as above.
        unsafe { &*ctx }
    };
    let Some(accel) = &b.accel else { return };
    // Inactive rays (tnear > tfar, or NaN) are left alone.
    if !(rh.ray.tnear <= rh.ray.tfar) {
        return;
    }
    let mask = if masks_apply() { rh.ray.mask } else { u32::MAX };
    if mask & b.mask_or == 0 {
        return;
    }
    let context_filter = if b.context_filter { c.filter } else { None };
    let mut ray = ray_of(&rh.ray);
    let simple = mask & b.mask_and != 0 && !b.any_intersect_filter && context_filter.is_none();
    let query = rh.ray;
    loop {
        let (found, reported) = as_query(b, ctx, &query, false, context_filter, || {
            accel.closest_untimed(&ray)
        });
        let Ok(Some(h)) = found else {
            return;
        };
        let mut hit = hit_record(b, &h, c, reported);
        if !simple {
            let r = b.refs[h.id as usize];
            let g = b.geoms[r.geom as usize].expect("a hit geometry is in the snapshot");
            // A user geometry's callbacks run its filters themselves.
            let user = r.part == Part::User;
            let rejected = mask & g.mask == 0
                || (!user && (g.intersect_filter.is_some() || context_filter.is_some())
                    // SAFETY: the ray and context of this query.
                    && !match unsafe {
                        accepted(
                            g.intersect_filter,
                            context_filter,
                            g.user,
                            ctx,
                            &mut rh.ray,
                            &mut hit,
                            h.t,
                        )
                    } {
                        Some(ok) => ok,
                        None => return,
                    });
            if rejected {
                if !(h.t > ray.tmin) {
                    // No progress (an RSA answering outside its segment):
                    // a miss rather than a loop without end.
                    return;
                }
                ray.tmin = h.t;
                continue;
            }
        }
        rh.ray.tfar = h.t;
        rh.hit = hit;
        return;
    }
}

/// `rtcOccluded1` on a committed scene: `tfar` becomes -inf when blocked.
///
/// # Safety
/// `ray` is a valid `RTCRay`; `ctx` NULL or a valid context.
pub unsafe fn occluded1(b: &Built, ctx: *mut RTCIntersectContext, ray_p: *mut RTCRay) {
    // SAFETY: the caller's contract.
    let r = unsafe { &mut *ray_p };
    let c = if ctx.is_null() {
        &DEFAULT_CONTEXT
    } else {
        // SAFETY: as above.
        unsafe { &*ctx }
    };
    let Some(accel) = &b.accel else { return };
    if !(r.tnear <= r.tfar) {
        return;
    }
    let mask = if masks_apply() { r.mask } else { u32::MAX };
    if mask & b.mask_or == 0 {
        return;
    }
    let context_filter = if b.context_filter { c.filter } else { None };
    let mut ray = ray_of(r);
    let query = *r;
    if mask & b.mask_and != 0 && !b.any_occluded_filter && context_filter.is_none() {
        if let (Ok(true), _) = as_query(b, ctx, &query, true, context_filter, || {
            accel.occluded_untimed(&ray)
        }) {
            r.tfar = f32::NEG_INFINITY;
        }
        return;
    }
    // Any accepted hit blocks: visit them front to back.
    loop {
        let (found, _) = as_query(b, ctx, &query, true, context_filter, || {
            accel.closest_untimed(&ray)
        });
        let Ok(Some(h)) = found else {
            return;
        };
        let mut hit = embree_hit(b, &h, c);
        let pr = b.refs[h.id as usize];
        let g = b.geoms[pr.geom as usize].expect("a hit geometry is in the snapshot");
        // A user geometry's callbacks run its filters themselves.
        let user = pr.part == Part::User;
        let ok = mask & g.mask != 0
            && (user || g.occluded_filter.is_none() && context_filter.is_none()
                // SAFETY: the ray and context of this query.
                || match unsafe {
                    accepted(g.occluded_filter, context_filter, g.user, ctx, r, &mut hit, h.t)
                } {
                    Some(ok) => ok,
                    None => return,
                });
        if ok {
            r.tfar = f32::NEG_INFINITY;
            return;
        }
        if !(h.t > ray.tmin) {
            // As in `intersect1`: never a loop without end.
            return;
        }
        ray.tmin = h.t;
    }
}
