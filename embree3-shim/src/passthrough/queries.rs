//! The query paths of a passthrough run's modes: forwarded (counted and
//! sometimes timed), recorded, replayed as the ideal RSA, verified.

use std::cell::Cell;
use std::sync::atomic::Ordering;

use rsa::ffi::boundary::catch;
use rsa::geometry::NO_HIT;
use rsa::ideal::shim::Replayer;

use rsa::geometry::Ray;
use rsa::stats::{Counting, Ctx, NoCount, QueryKind};

use crate::base::abi::*;
use crate::base::countdown;
use crate::base::counts::{add, counts, Counts};
use crate::base::kind::Closest;

use super::answer::{query_key, Answer, PassKind};
use super::masks_open;
use super::run::{lock, PMode, Pass, Shim};
use super::tables::Table;

/// Count one forwarded query `r` of kind `K` and its hit.
///
/// # Safety
/// `r` is NULL or a valid query struct.
#[inline(always)]
pub(crate) unsafe fn counted1<K: PassKind>(c: &Counts, r: *mut K::Ray) {
    let (queries, hit) = K::counters(c);
    add(queries, 1);
    add(&c.forwarded, 1);
    // SAFETY: the caller's contract.
    let h = !r.is_null() && unsafe { K::answered(r) };
    add(hit, h as u64);
}

impl Pass {
    /// `rtcIntersect1` / `rtcOccluded1`.
    ///
    /// # Safety
    /// The arguments of the query under Embree's contract.
    #[inline(always)]
    pub unsafe fn query1<K: PassKind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
    ) {
        if self.fast {
            // SAFETY: the real function with the caller's arguments.
            return unsafe { (K::real1(self.real))(scene, ctx, r) };
        }
        if self.timed_plain {
            // Nothing here can panic: no boundary needed.
            let c = counts();
            // SAFETY: the real function with the caller's arguments.
            self.timed::<K>(c, 1, || unsafe { (K::real1(self.real))(scene, ctx, r) });
            // SAFETY: as above.
            unsafe { counted1::<K>(c, r) };
            return;
        }
        // SAFETY: as above.
        unsafe { self.query1_modes::<K>(scene, ctx, r) }
    }

    /// Out of line: the normal path is then a tail call into Embree.
    ///
    /// # Safety
    /// As [`Pass::query1`].
    #[inline(never)]
    pub(super) unsafe fn query1_modes<K: PassKind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
    ) {
        if self.mode == PMode::Normal {
            // SAFETY: the real function with the caller's arguments, one
            // query struct (or NULL) by the contract.
            return unsafe { masks_open(K::ray(r), 1, 0, || (K::real1(self.real))(scene, ctx, r)) };
        }
        if self.mode == PMode::Timed {
            // Nothing here can panic: no boundary needed.
            let c = counts();
            // SAFETY: the real function with the caller's arguments, one
            // query struct (or NULL) by the contract.
            self.timed::<K>(c, 1, || unsafe {
                masks_open(K::ray(r), 1, 0, || (K::real1(self.real))(scene, ctx, r))
            });
            // SAFETY: as above.
            unsafe { counted1::<K>(c, r) };
            return;
        }
        // SAFETY: as above.
        self.guarded(|| unsafe { self.stream::<K>(scene, ctx, r, 1, None) });
    }

    /// `rtcIntersect1M` / `rtcOccluded1M`.
    ///
    /// # Safety
    /// The arguments of the stream under Embree's contract.
    pub unsafe fn query1m<K: PassKind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
        m: u32,
        stride: usize,
    ) {
        if self.mode == PMode::Normal {
            // SAFETY: the real function with the caller's arguments, `m`
            // query structs at `stride` by the contract.
            unsafe {
                masks_open(K::ray(r), m as usize, stride, || {
                    (K::real1m(self.real))(scene, ctx, r, m, stride)
                })
            };
            return;
        }
        // SAFETY: the caller's contract.
        self.guarded(|| unsafe { self.stream::<K>(scene, ctx, r, m, Some(stride)) });
    }

    /// Run `f` inside a panic boundary: a panic never crosses the C ABI,
    /// it makes the run invalid.
    #[cold]
    #[inline(never)]
    pub(super) fn guarded(&self, f: impl FnOnce()) {
        if let Err(p) = catch(f) {
            let _ = catch(|| {
                self.fail(format!(
                    "internal error in a query (panic: {}); please report it",
                    p.0
                ))
            });
        }
    }

    /// Run `f`, a call of kind `K` answering `queries` queries, timed by
    /// the in-library clock when drawn ([`crate::base::countdown`]: gaps drawn
    /// at random, their mean growing from 16 to `clock_mask + 1` calls),
    /// the same in every mode and in swap mode (`crate::swap::inside`), so
    /// that the clock costs the `T_R` and the `T_R_MIN` runs alike, under
    /// Embree and under librsa's accels, and cancels in `T_R - T_app`.
    /// An untimed call costs a countdown; a nested one is never timed
    /// ([`countdown::time`]).
    #[inline(always)]
    pub(super) fn timed<K: PassKind>(&self, c: &Counts, queries: u64, f: impl FnOnce()) {
        if let Some((stands, ticks)) = countdown::time::<K>(c, self.clock_mask + 1, f) {
            self.took(c, stands, queries, ticks);
        }
    }

    /// A timed call of `queries` queries, which stands for `stands` calls,
    /// took `ticks`.
    pub(super) fn took(&self, c: &Counts, stands: u64, queries: u64, ticks: u64) {
        add(&c.timed_calls, 1);
        add(&c.sampled, queries);
        if ticks > self.interrupted_ticks.saturating_mul(queries.max(1)) {
            add(&c.stood_interrupted, stands);
            add(&c.interrupted, 1);
            return;
        }
        // The reads come off the sum at the report, not off each call:
        // cut at zero call by call, a short call's time would not add up.
        c.inside_weighted.set(
            c.inside_weighted
                .get()
                .saturating_add(ticks.saturating_mul(stands)),
        );
        add(&c.stood, stands);
    }

    /// The rest of a one-ray call of kind `K` that [`crate::passthrough::counted1`]
    /// timed (`ticks`) once its countdown came to 1: the countdown drawn
    /// anew, the call counted with its answer in `r`, the thread's query
    /// over. The call is timed there, with nothing of this path before
    /// it: timed after this path, which has gone cold in the caches a
    /// thousand calls on, a call took longer than the others (`t_inside`
    /// of `viewer` 0.95-1.02 of `T_R` at one call in 1,024 timed, 0.70-0.80
    /// at one in 128; fenced reads of the clock made it worse).
    ///
    /// # Safety
    /// `r` is the query struct Embree just answered.
    pub(crate) unsafe fn assembly_timed<K: PassKind>(&self, r: *mut K::Ray, ticks: u64) {
        let c = counts();
        let (word, countdown) = K::countdown(c);
        let stands = countdown.restart(word, countdown::draw_gap(c, self.clock_mask + 1));
        self.took(c, stands, 1, ticks);
        // SAFETY: the caller's contract.
        unsafe { counted1::<K>(c, r) };
        countdown::set_busy(c.word(countdown::BUSY), false);
    }

    /// `f`, a packet or stream call of kind `K` forwarded whole, answering
    /// `queries()` queries, timed when drawn as a one-ray call is (and
    /// only a call when nothing is counted).
    pub(crate) fn forwarded_whole<K: PassKind>(
        &self,
        queries: impl FnOnce() -> u64,
        f: impl FnOnce(),
    ) {
        if self.counting() {
            self.timed::<K>(counts(), queries(), f)
        } else {
            f()
        }
    }

    /// `m` queries at `stride` (`m` = 1: `rtcIntersect1` / `rtcOccluded1`).
    ///
    /// # Safety
    /// As for `rtcIntersect1M` / `rtcOccluded1M`.
    pub(super) unsafe fn stream<K: PassKind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
        m: u32,
        stride: Option<usize>,
    ) {
        let step = stride.unwrap_or(0);
        let at = |i: u32| (r as *mut u8).wrapping_add(i as usize * step) as *mut K::Ray;
        let c = counts();
        self.timed::<K>(c, m as u64, || match self.mode {
            PMode::Replay => {
                for i in 0..m {
                    // SAFETY: `m` query structs at `stride` by the contract.
                    self.replay::<K>(scene, unsafe { &mut *at(i) });
                }
            }
            PMode::Record | PMode::Verify => {
                // The rays as asked, before Embree writes the answers.
                // SAFETY: as above.
                let rays: Vec<RTCRay> = (0..m).map(|i| unsafe { *K::ray(at(i)) }).collect();
                // SAFETY: the real function with the caller's arguments.
                unsafe { self.forward::<K>(scene, ctx, r, m, stride) };
                self.with_table(c, scene, |table| {
                    for (i, before) in rays.iter().enumerate() {
                        // SAFETY: as above; the caller's scene and context.
                        unsafe { K::record(self, table, scene, ctx, before, at(i as u32)) };
                    }
                });
            }
            _ => {
                // SAFETY: as above.
                unsafe { self.forward::<K>(scene, ctx, r, m, stride) };
            }
        });
        let (queries, hit) = K::counters(c);
        add(queries, m as u64);
        if self.mode != PMode::Replay {
            let mut hits = 0;
            for i in 0..m {
                // SAFETY: as above.
                hits += unsafe { K::answered(at(i)) } as u64;
            }
            add(hit, hits);
        }
    }

    /// # Safety
    /// As for `rtcIntersect1M` / `rtcOccluded1M`.
    pub(super) unsafe fn forward<K: PassKind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
        m: u32,
        stride: Option<usize>,
    ) {
        add(&counts().forwarded, 1);
        // SAFETY: the real functions with the caller's arguments: `m`
        // query structs at `stride` (one without).
        unsafe {
            masks_open(
                K::ray(r),
                m as usize,
                stride.unwrap_or(0),
                || match stride {
                    None => (K::real1(self.real))(scene, ctx, r),
                    Some(stride) => (K::real1m(self.real))(scene, ctx, r, m, stride),
                },
            )
        }
    }

    /// Record or verify Embree's answer `r` to the query `ray`.
    pub(crate) fn answered_closest(
        &self,
        table: Option<&Table>,
        ray: &Ray,
        mask: u32,
        r: &RTCRayHit,
    ) {
        let hit = r.hit.geom_id != RTC_INVALID_GEOMETRY_ID;
        let key = query_key(ray, QueryKind::Closest, mask, table);
        let id = match table {
            Some(t) if hit => t.id_of(&r.hit),
            _ => NO_HIT,
        };
        let t = if hit { r.ray.tfar } else { f32::NAN };
        match self.shim.get() {
            Some(Shim::Record(rec)) => {
                let a = Answer {
                    hit,
                    tfar: r.ray.tfar,
                    hit_record: r.hit,
                    scene: table.map_or(0, |t| t.ordinal),
                    mask,
                };
                rec.push_keyed(key, id, t, &a.encode());
            }
            Some(Shim::Verify(v)) => v.check_keyed(
                key,
                ray,
                QueryKind::Closest,
                if hit { id } else { NO_HIT },
                t,
            ),
            _ => {}
        }
    }

    /// The ideal RSA's answer to one query.
    pub(crate) fn replay<K: PassKind>(&self, scene: RTCScene, r: &mut K::Ray) {
        let c = counts();
        let Some(Shim::Replay(rep)) = self.shim.get() else {
            self.not_replayable();
            return;
        };
        if self.refused.load(Ordering::Relaxed) {
            return;
        }
        self.with_table(c, scene, |table| {
            let asked = K::ray_ref(r);
            let ray = ray_of(asked);
            let key = query_key(&ray, K::QUERY, asked.mask, table);
            let Ok(e) = rep.next_entry_keyed(key, &ray, K::QUERY) else {
                return;
            };
            let a = Answer::decode(rep.extra(e));
            let id = rep.id(e);
            let (succ, fail) = K::tests(c);
            if id != NO_HIT && !self.test(rep, table, id, &ray, succ, fail) {
                return;
            }
            if a.hit {
                K::take(r, &a);
                add(K::counters(c).1, 1);
            }
        })
    }

    /// One intersection test of object `id` of the scene's table, K times,
    /// counted once when the run counts. False when the replay stops.
    pub(super) fn test(
        &self,
        rep: &Replayer,
        table: Option<&Table>,
        id: u32,
        ray: &Ray,
        succ: &Cell<u64>,
        fail: &Cell<u64>,
    ) -> bool {
        let Some(table) = table else {
            rep.stop("a query on a scene that was never committed");
            return false;
        };
        if id as usize >= table.prims.len() {
            rep.stop(&format!(
                "the trace answers object {id} of a scene of {} triangles",
                table.prims.len()
            ));
            return false;
        }
        if self.run.count {
            let mut ctx = Ctx::<Counting>::new(&table.prims, self.run.k);
            let hit = ctx.test(id, ray).is_some();
            add(if hit { succ } else { fail }, 1);
        } else {
            let mut ctx = Ctx::<NoCount>::new(&table.prims, self.run.k);
            std::hint::black_box(ctx.test(id, ray));
        }
        true
    }

    #[cold]
    pub(super) fn not_replayable(&self) {
        // The run is already invalid (the trace could not be read, or the
        // scene was refused): the query is answered "miss" without Embree.
        if lock(&self.error).is_none() {
            self.fail("a query before any rtcCommitScene in replay mode".into());
        }
    }

    /// Record or verify Embree's answer to the any-hit query `before`. A
    /// blocked ray's recorded object is its closest blocker (one more
    /// Embree query, on a copy), so that the ideal RSA has a triangle to
    /// test.
    ///
    /// # Safety
    /// `scene` and `ctx` are the query's.
    pub(crate) unsafe fn answered_any(
        &self,
        table: Option<&Table>,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        before: &RTCRay,
        blocked: bool,
    ) {
        let ray = ray_of(before);
        let key = query_key(&ray, QueryKind::Any, before.mask, table);
        match self.shim.get() {
            Some(Shim::Record(rec)) => {
                let mut rh = RTCRayHit {
                    ray: *before,
                    hit: RTCHit {
                        geom_id: RTC_INVALID_GEOMETRY_ID,
                        inst_id: [RTC_INVALID_GEOMETRY_ID],
                        ..Default::default()
                    },
                };
                if blocked {
                    // SAFETY: the query's scene and context, a local ray.
                    unsafe { self.forward::<Closest>(scene, ctx, &mut rh, 1, None) };
                }
                let found = blocked && rh.hit.geom_id != RTC_INVALID_GEOMETRY_ID;
                let id = match table {
                    Some(t) if found => t.id_of(&rh.hit),
                    _ => NO_HIT,
                };
                let a = Answer {
                    hit: blocked,
                    tfar: if blocked {
                        f32::NEG_INFINITY
                    } else {
                        before.tfar
                    },
                    hit_record: rh.hit,
                    scene: table.map_or(0, |t| t.ordinal),
                    mask: before.mask,
                };
                let t = if found { rh.ray.tfar } else { f32::NAN };
                rec.push_keyed(key, id, t, &a.encode());
            }
            Some(Shim::Verify(v)) => v.check_keyed(
                key,
                &ray,
                QueryKind::Any,
                if blocked { 0 } else { NO_HIT },
                f32::NAN,
            ),
            _ => {}
        }
    }
}
