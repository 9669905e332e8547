//! Shooting a ray list: through a built [`Accel`] (what every RSA, Embree
//! included, answers through, and what a C client calls), or straight
//! through Debian's Embree with no wrapper at all, to show what the
//! wrapper costs. The timed loop is the list and the queries, nothing else.

use crate::accel::embree::Embree;
use crate::accel::Accel;
use crate::geometry::{Hit, Ray};

use super::check::Answer;
use super::rays::Query;
use super::timing::timed;

/// Something that answers queries.
pub enum Target {
    Accel(Box<Accel>),
    /// Embree's own `rtcIntersect1` / `rtcOccluded1` on the same scene,
    /// without the [`Accel`] around it (no counters, no per-query context,
    /// no normal or `u, v` fix-up for polygons).
    Direct(Embree),
}

impl Target {
    /// Switch an accel between its counting and its fast instantiation;
    /// whether it can (Embree called directly counts nothing).
    pub fn set_counting(&mut self, on: bool) -> bool {
        match self {
            Target::Accel(a) => a.set_counting(on),
            Target::Direct(_) => false,
        }
    }

    pub fn accel(&self) -> Option<&Accel> {
        match self {
            Target::Accel(a) => Some(a),
            Target::Direct(_) => None,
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
            Target::Direct(e) => {
                let s = e.embree_scene();
                run(list, |r| s.closest(r), |r| s.occluded(r))
            }
        }
    }

    /// Shoot the parts of a list from one thread each, all at once; returns
    /// how many hit.
    pub fn shoot_parallel(&self, parts: &[Vec<Query>]) -> u64 {
        std::thread::scope(|s| {
            let handles: Vec<_> = parts
                .iter()
                .map(|part| s.spawn(move || self.shoot(part)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("a shooting thread panicked"))
                .sum()
        })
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
                Target::Direct(e) => e.embree_scene().closest(r),
            }
        };
        let occluded = |r: &Ray| match self {
            Target::Accel(a) => a.occluded(r).unwrap_or(false),
            Target::Direct(e) => e.embree_scene().occluded(r),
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
