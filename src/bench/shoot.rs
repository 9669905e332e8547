//! Shooting a ray list: through a built [`Accel`] (what every RSA, Embree
//! included, answers through, and what a C client calls), or straight
//! through Debian's Embree with no wrapper at all, to show what the
//! wrapper costs. The timed loop is the list and the queries, nothing else.

use std::sync::atomic::Ordering::{Acquire, Relaxed, Release};
use std::sync::atomic::{AtomicU64, AtomicUsize};
use std::time::Instant;

use crate::accel::embree::Embree;
use crate::geometry::{Hit, Ray};
use crate::run::Accel;

use super::check::Answer;
use super::rays::Query;
use super::timing::timed;

/// Something that answers queries.
pub enum Target {
    Accel(Box<Accel>),
    /// Embree's own `rtcIntersect1` / `rtcOccluded1` on the same scene,
    /// without the [`Accel`] around it (no counters, no per-query context,
    /// no normal or `u, v` fix-up for polygons); with `as_is`, every ray of
    /// the list goes to Embree as it is, as a C program calls it (the
    /// binding's checks of Embree's range made once for the list, before
    /// any timing, not at every call).
    Direct {
        embree: Embree,
        as_is: bool,
    },
}

impl Target {
    /// Switch an accel between its counting and its fast instantiation;
    /// whether it can (Embree called directly counts nothing).
    pub fn set_counting(&mut self, on: bool) -> bool {
        match self {
            Target::Accel(a) => a.set_counting(on),
            Target::Direct { .. } => false,
        }
    }

    pub fn accel(&self) -> Option<&Accel> {
        match self {
            Target::Accel(a) => Some(a),
            Target::Direct { .. } => None,
        }
    }

    /// Shoot every query of `list`; returns how many hit.
    pub fn shoot(&self, list: &[Query]) -> u64 {
        match self {
            Target::Accel(a) => run(
                list,
                |r| a.closest(r).ok().flatten(),
                |r| a.occluded(r).unwrap_or(false),
            ),
            Target::Direct { embree, as_is } => {
                let s = embree.embree_scene();
                if *as_is {
                    run(list, |r| s.closest_as_is(r), |r| s.occluded_as_is(r))
                } else {
                    run(list, |r| s.closest(r), |r| s.occluded(r))
                }
            }
        }
    }

    /// The list shot from one thread and from two at once, chunk by chunk:
    /// each chunk of [`THREAD_CHUNK`] queries is shot by this thread alone,
    /// then by this thread and a helper at once, or the other way round
    /// every other chunk, so that both sides see the machine within
    /// milliseconds of each other, as in [`Target::shoot_counting_paired`].
    ///
    /// Two threads take the chunk's queries from one queue, [`THREAD_BATCH`]
    /// at a time, as a renderer's threads take tiles. A fixed split (the
    /// even queries to one thread, the odd to the other) made the pair as
    /// slow as its slower thread, and one thread was steadily slower: the
    /// helper, whichever half it shot, by 10-30 % on rings7, whose
    /// structure is about one core's L2. The lone thread had just shot the
    /// chunk (or was about to), so its cache held the chunk's nodes and the
    /// helper's did not. That measured the bench's own hand-over, not the
    /// RSA: with the queue, the warmer thread takes more batches and the
    /// two finish within one batch of each other.
    ///
    /// The helper sleeps (parked) while this thread shoots alone, so that
    /// the lone thread has the machine to itself as a one-threaded program
    /// would, and is woken and spinning before a two-thread chunk's clock
    /// starts, so that its wake-up is not timed. Wall-clock seconds; the
    /// hits of each side.
    pub fn shoot_threads_paired(&self, list: &[Query]) -> PairedThreads {
        let chunks = list.len().div_ceil(THREAD_CHUNK);
        let chunk = |c: usize| {
            &list[(c * THREAD_CHUNK).min(list.len())..((c + 1) * THREAD_CHUNK).min(list.len())]
        };
        // The helper's state: `wake` is the chunk (+ 1) it is to get ready
        // for, `ready` the chunk it spins for, `go` the chunk to shoot,
        // `done` the last one shot; `wake` = `STOP` ends it. `next` is the
        // first query of the chunk not yet taken.
        const STOP: usize = usize::MAX;
        let (wake, ready, go, done, next) = (
            AtomicUsize::new(0),
            AtomicUsize::new(0),
            AtomicUsize::new(0),
            AtomicUsize::new(0),
            AtomicUsize::new(0),
        );
        let take = |queries: &[Query]| -> u64 {
            let mut hits = 0;
            loop {
                let i = next.fetch_add(THREAD_BATCH, Relaxed);
                if i >= queries.len() {
                    return hits;
                }
                hits += self.shoot(&queries[i..(i + THREAD_BATCH).min(queries.len())]);
            }
        };
        let helper_hits = AtomicU64::new(0);
        let mut p = PairedThreads::default();
        std::thread::scope(|s| {
            let helper = s.spawn(|| loop {
                let w = wake.load(Acquire);
                if w == STOP {
                    return;
                }
                if w == done.load(Relaxed) {
                    std::thread::park();
                    continue;
                }
                ready.store(w, Release);
                wait_for(&go, w);
                helper_hits.fetch_add(take(chunk(w - 1)), Relaxed);
                done.store(w, Release);
            });
            for c in 0..chunks {
                let one_first = c % 2 == 0;
                for two in [!one_first, one_first] {
                    if two {
                        wake.store(c + 1, Release);
                        helper.thread().unpark();
                        wait_for(&ready, c + 1);
                        // Published to the helper by the store of `go`.
                        next.store(0, Relaxed);
                        let start = Instant::now();
                        go.store(c + 1, Release);
                        let hits = take(chunk(c));
                        wait_for(&done, c + 1);
                        p.two.0 += start.elapsed().as_secs_f64();
                        p.two.1 += hits;
                    } else {
                        let (t, hits) = super::timing::seconds(|| self.shoot(chunk(c)));
                        p.one.0 += t;
                        p.one.1 += hits;
                    }
                }
            }
            wake.store(STOP, Release);
            helper.thread().unpark();
        });
        p.two.1 += helper_hits.load(Relaxed);
        p
    }

    /// The list shot once with counting on and once with it off, chunk by
    /// chunk: each chunk of [`PAIR_CHUNK`] queries is timed on both sides
    /// a moment apart (alternately on first and off first, so the side
    /// that finds the chunk's nodes in the cache is each side half of the
    /// time). A slow spell of the shared machine, which lasts seconds,
    /// then falls on both sides alike; timing the whole list once per side
    /// let it fall on one, and the ratio of two such runs varied by more
    /// than the few percent it measures. Returns the thread's CPU seconds
    /// on and off, and the hits of each; `None` when the target cannot
    /// count.
    pub fn shoot_counting_paired(&mut self, list: &[Query]) -> Option<Paired> {
        if !self.set_counting(false) {
            return None;
        }
        let mut p = Paired::default();
        for (c, chunk) in list.chunks(PAIR_CHUNK).enumerate() {
            let on_first = c % 2 == 1;
            for on in [on_first, !on_first] {
                self.set_counting(on);
                let ((_, cpu), hits) = timed(|| self.shoot(chunk));
                let side = if on { &mut p.on } else { &mut p.off };
                side.0 += cpu;
                side.1 += hits;
            }
        }
        self.set_counting(false);
        Some(p)
    }

    /// Every answer, in order, for checking.
    pub fn answers(&self, list: &[Query]) -> Vec<Answer> {
        let closest = |r: &Ray| -> Option<Hit> {
            match self {
                Target::Accel(a) => a.closest(r).ok().flatten(),
                Target::Direct {
                    embree,
                    as_is: true,
                } => embree.embree_scene().closest_as_is(r),
                Target::Direct { embree, .. } => embree.embree_scene().closest(r),
            }
        };
        let occluded = |r: &Ray| match self {
            Target::Accel(a) => a.occluded(r).unwrap_or(false),
            Target::Direct {
                embree,
                as_is: true,
            } => embree.embree_scene().occluded_as_is(r),
            Target::Direct { embree, .. } => embree.embree_scene().occluded(r),
        };
        list.iter()
            .map(|q| {
                if q.any {
                    Answer::Any(occluded(&q.ray))
                } else {
                    Answer::Closest(closest(&q.ray).map(|h| (h.id, h.t)))
                }
            })
            .collect()
    }
}

/// Queries per chunk of [`Target::shoot_counting_paired`]: a fraction of a
/// millisecond, against the seconds a slow spell of the machine lasts,
/// and some thousand times the cost of the two clock reads around it.
pub const PAIR_CHUNK: usize = 2048;

/// Wait until `a` holds `v`: spin a little (the other thread is about to
/// store it, a few microseconds), then yield, so that on a machine whose
/// other core is taken the waiting thread gives its core to the one it
/// waits for instead of spinning through its time slice.
fn wait_for(a: &AtomicUsize, v: usize) {
    let mut spins = 0u32;
    while a.load(Acquire) != v {
        if spins < 4096 {
            spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

/// Queries per chunk of [`Target::shoot_threads_paired`]: a few
/// milliseconds from one thread, long beside the thread hand-over around a
/// two-thread chunk (some microseconds).
pub const THREAD_CHUNK: usize = 16384;

/// Queries two threads take from the queue at a time: some tens of
/// microseconds of work, so that the two finish within that of each other
/// (a percent of a two-thread chunk), and the queue's one shared counter
/// is touched every few microseconds per thread at most.
pub const THREAD_BATCH: usize = 64;

/// Wall-clock seconds and hits of one list from one thread and from two.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairedThreads {
    pub one: (f64, u64),
    pub two: (f64, u64),
}

/// CPU seconds and hits of one list, with counting on and off.
#[derive(Debug, Clone, Copy, Default)]
pub struct Paired {
    pub on: (f64, u64),
    pub off: (f64, u64),
}

/// The timed loop, monomorphised per target.
#[inline(never)]
fn run(
    list: &[Query],
    closest: impl Fn(&Ray) -> Option<Hit>,
    occluded: impl Fn(&Ray) -> bool,
) -> u64 {
    let mut hits = 0u64;
    for q in list {
        let hit = if q.any {
            occluded(&q.ray)
        } else {
            closest(&q.ray).is_some()
        };
        hits += hit as u64;
    }
    std::hint::black_box(hits)
}
