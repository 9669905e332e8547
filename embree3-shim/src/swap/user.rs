//! User geometries (`RTC_GEOMETRY_TYPE_USER`) as librsa user primitives:
//! the bounds are the application's bounds callback's, read at the
//! scene's commit; librsa's intersection test of a primitive is the
//! application's intersect callback (closest-hit queries) or occluded
//! callback (any-hit queries), called with N = 1 on a copy of the query's
//! ray, its segment librsa's at the time of the test. As in Embree, the
//! intersect callback reports a hit by writing the ray's `tfar` and the
//! hit (here: by setting the hit's geomID), the occluded callback by
//! setting `tfar` to -inf, and the filter functions of a user geometry run
//! only when the callback calls `rtcFilterIntersection` /
//! `rtcFilterOcclusion`, which find the geometry's filter and the
//! context's in the thread's current query ([`Current`]).
//!
//! The callbacks see a copy of the query's `RTCRay` (and `RTCHit`), not
//! the application's struct: fields an application appends to its rays
//! are not there.

use std::cell::Cell;
use std::ffi::c_void;

use rsa::geometry::user::UserGeometry;
use rsa::geometry::{Aabb, Hit, Ray, Vec3};

use crate::base::abi::*;

/// One user geometry's primitives with valid bounds, and its callbacks.
pub struct EmbreeUser {
    pub geom_id: u32,
    /// Embree's primID of each librsa index.
    pub prims: Vec<u32>,
    pub boxes: Vec<Aabb>,
    /// The geometry's user data (`geometryUserPtr`).
    pub user: usize,
    pub intersect: Option<UserFn>,
    pub occluded: Option<UserFn>,
    pub intersect_filter: RTCFilterFunctionN,
    pub occluded_filter: RTCFilterFunctionN,
}

/// The query a thread is answering, for the user callbacks it calls.
#[derive(Clone, Copy)]
pub struct Current {
    pub ctx: *mut RTCIntersectContext,
    /// The query's ray as the application gave it.
    pub ray: RTCRay,
    /// Any-hit (`rtcOccluded*`) rather than closest-hit.
    pub any: bool,
    /// The context's filter, when the scene has
    /// `RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION`.
    pub context_filter: RTCFilterFunctionN,
}

/// The filters a callback's `rtcFilterIntersection` /
/// `rtcFilterOcclusion` runs: the geometry's, then the context's.
#[derive(Clone, Copy)]
struct Filters {
    geometry: RTCFilterFunctionN,
    context: RTCFilterFunctionN,
}

/// The nearest hit a thread's intersect callbacks reported during its
/// current query: its distance, geometry and primitive, and the hit record
/// the callback wrote, which is the query's answer when it is librsa's
/// closest hit (a callback may write any geomID, primID and instID, as an
/// instance's does).
#[derive(Clone, Copy)]
pub struct Reported {
    pub t: f32,
    pub geom: u32,
    pub prim: u32,
    pub hit: RTCHit,
}

/// A primitive's callback's answer in the current query: (geom, prim)
/// and its hit (closest: distance, u, v, normal; any: blocked at `t`).
type Tested = ((u32, u32), Option<Hit>);

thread_local! {
    /// The primitives tested in the thread's queries, the current one's
    /// from [`BASE`] on: a primitive that librsa reaches again in the same
    /// query (one referenced from several leaves, or a query continued
    /// past a rejected hit) gets its first answer, so that its callback
    /// runs once per query, as under Embree (a callback may be a query
    /// itself, as an instance's is).
    static TESTED: std::cell::RefCell<Vec<Tested>> = const { std::cell::RefCell::new(Vec::new()) };
    static BASE: Cell<Option<usize>> = const { Cell::new(None) };
    static CURRENT: Cell<Option<Current>> = const { Cell::new(None) };
    static FILTERS: Cell<Option<Filters>> = const { Cell::new(None) };
    static NEAREST: Cell<Option<Reported>> = const { Cell::new(None) };
}

/// Restores a thread-local cell when dropped (also on unwinding), so that
/// a query made inside a callback leaves the outer one's state as it was.
struct Restore<T: Copy + 'static>(&'static std::thread::LocalKey<Cell<Option<T>>>, Option<T>);

impl<T: Copy + 'static> Drop for Restore<T> {
    fn drop(&mut self) {
        let old = self.1;
        let _ = self.0.try_with(|c| c.set(old));
    }
}

fn set<T: Copy + 'static>(
    key: &'static std::thread::LocalKey<Cell<Option<T>>>,
    v: T,
) -> Restore<T> {
    Restore(key, key.with(|c| c.replace(Some(v))))
}

/// Run `f`, one query of a scene with user geometries, as the thread's
/// current query; with the nearest hit its intersect callbacks reported.
pub fn with_query<R>(cur: Current, f: impl FnOnce() -> R) -> (R, Option<Reported>) {
    let _restore = set(&CURRENT, cur);
    let _nearest = Restore(&NEAREST, NEAREST.with(|c| c.take()));
    let base = TESTED.with(|t| t.borrow().len());
    let _base = set(&BASE, base);
    let _tested = Truncate(base);
    let r = f();
    (r, NEAREST.with(|c| c.get()))
}

/// Run `f`, a query of a scene forwarded to Embree ([`crate::base::fallback`]),
/// with this thread's native user-geometry callback hidden, so that a
/// `rtcFilterIntersection` of the forwarded scene's callbacks is not
/// taken for the native one's.
pub fn outside<R>(f: impl FnOnce() -> R) -> R {
    let _filters = Restore(&FILTERS, FILTERS.with(|c| c.take()));
    f()
}

/// Drops the current query's tested primitives when it ends.
struct Truncate(usize);

impl Drop for Truncate {
    fn drop(&mut self) {
        let n = self.0;
        let _ = TESTED.try_with(|t| t.borrow_mut().truncate(n));
    }
}

/// The answer already given for `key` in the current query, if any.
fn tested(key: (u32, u32)) -> Option<Option<Hit>> {
    let base = BASE.with(|b| b.get())?;
    TESTED.with(|t| {
        t.borrow()
            .get(base..)?
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, h)| *h)
    })
}

/// A distance strictly inside (tmin, tmax), for an occlusion (whose
/// callback tells no distance).
fn inside(ray: &Ray) -> Option<f32> {
    let (a, b) = (ray.tmin, ray.tmax);
    let t = if b.is_finite() {
        a + (b - a) * 0.5
    } else {
        a.max(0.0) + 1.0
    };
    (t > a && t < b).then_some(t)
}

impl UserGeometry for EmbreeUser {
    fn count(&self) -> u32 {
        self.prims.len() as u32
    }

    fn bounds(&self, index: u32) -> Aabb {
        self.boxes[index as usize]
    }

    fn intersect(&self, index: u32, ray: &Ray) -> Option<Hit> {
        let key = (self.geom_id, self.prims[index as usize]);
        if let Some(h) = tested(key) {
            return h.filter(|h| h.t > ray.tmin && h.t < ray.tmax);
        }
        let h = self.test(index, ray);
        TESTED.with(|t| t.borrow_mut().push((key, h)));
        h
    }
}

impl EmbreeUser {
    /// The callback's answer for primitive `index` on `ray`'s segment.
    fn test(&self, index: u32, ray: &Ray) -> Option<Hit> {
        let cur = CURRENT.try_with(|c| c.get()).ok().flatten()?;
        let mut r = cur.ray;
        r.tnear = ray.tmin;
        r.tfar = ray.tmax;
        let mut valid: i32 = -1;
        let mut rh = RTCRayHit {
            ray: r,
            hit: RTCHit {
                ng_x: 0.0,
                ng_y: 0.0,
                ng_z: 0.0,
                u: 0.0,
                v: 0.0,
                prim_id: RTC_INVALID_GEOMETRY_ID,
                geom_id: RTC_INVALID_GEOMETRY_ID,
                inst_id: [RTC_INVALID_GEOMETRY_ID; RTC_MAX_INSTANCE_LEVEL_COUNT],
            },
        };
        let (f, filter) = if cur.any {
            (self.occluded?, self.occluded_filter)
        } else {
            (self.intersect?, self.intersect_filter)
        };
        let args = RTCIntersectFunctionNArguments {
            valid: &mut valid,
            geometry_user_ptr: self.user as *mut c_void,
            prim_id: self.prims[index as usize],
            context: cur.ctx,
            rayhit: (&mut rh as *mut RTCRayHit).cast(),
            n: 1,
            geom_id: self.geom_id,
        };
        {
            let _filters = set(
                &FILTERS,
                Filters {
                    geometry: filter,
                    context: cur.context_filter,
                },
            );
            // SAFETY: the application set `f` for this geometry; the
            // arguments are valid for the call (N = 1, a ray of our own).
            unsafe { f(&args) };
        }
        if cur.any {
            (rh.ray.tfar == f32::NEG_INFINITY)
                .then(|| inside(ray))
                .flatten()
                .map(|t| Hit {
                    t,
                    id: 0,
                    u: 0.0,
                    v: 0.0,
                    normal: Vec3::ZERO,
                })
        } else {
            if rh.hit.geom_id == RTC_INVALID_GEOMETRY_ID {
                return None;
            }
            let t = rh.ray.tfar;
            if t > ray.tmin && t < ray.tmax {
                NEAREST.with(|c| {
                    if c.get().is_none_or(|n| t < n.t) {
                        c.set(Some(Reported {
                            t,
                            geom: self.geom_id,
                            prim: args.prim_id,
                            hit: rh.hit,
                        }))
                    }
                });
            }
            Some(Hit {
                t,
                id: 0,
                u: rh.hit.u,
                v: rh.hit.v,
                normal: Vec3::new(rh.hit.ng_x, rh.hit.ng_y, rh.hit.ng_z),
            })
        }
    }
}

/// `rtcFilterIntersection` / `rtcFilterOcclusion` inside a user
/// geometry's callback: the geometry's filter, then (while a lane is
/// still valid) the context's, on the callback's arguments. False outside
/// a callback.
///
/// # Safety
/// `fargs` is a valid `RTCFilterFunctionNArguments` with `N` valid lanes.
pub unsafe fn filter(fargs: *const RTCFilterFunctionNArguments) -> bool {
    let Some(f) = FILTERS.try_with(|c| c.get()).ok().flatten() else {
        return false;
    };
    // SAFETY: the caller's contract.
    let a = unsafe { &*fargs };
    let any_valid = || {
        // SAFETY: `valid` holds N ints by the caller's contract.
        (0..a.n as usize).any(|i| unsafe { *a.valid.add(i) } != 0)
    };
    for g in [f.geometry, f.context].into_iter().flatten() {
        if !any_valid() {
            break;
        }
        // SAFETY: the application's filter, with the arguments its
        // callback made for it.
        unsafe { g(fargs) };
    }
    true
}
