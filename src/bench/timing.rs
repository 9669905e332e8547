//! The clock, medians with their spread, and the interleaved order of the
//! rounds.
//!
//! A measurement is never one number: every quantity is sampled once per
//! round and reported as its median with the min and max beside it. The
//! things compared are timed in the same round, one after the other, in an
//! order rotated from round to round, so that a slow spell of the machine
//! (it is shared) falls on all of them alike rather than on one.

use std::time::Instant;

use serde::Serialize;

/// The median of samples, with their min and max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
    /// How many samples.
    pub n: usize,
}

impl Spread {
    /// The spread of the finite samples; `None` when there are none.
    pub fn of(samples: &[f64]) -> Option<Spread> {
        let mut v: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Spread {
            median: median_sorted(&v),
            min: v[0],
            max: v[v.len() - 1],
            n: v.len(),
        })
    }

    /// The spread of `f(x)` for an increasing `f` (the median, min and max
    /// map onto themselves).
    pub fn map(self, f: impl Fn(f64) -> f64) -> Spread {
        Spread {
            median: f(self.median),
            min: f(self.min),
            max: f(self.max),
            n: self.n,
        }
    }

    /// The spread of `f(x)` for a decreasing `f` (min and max swap), such
    /// as a rate from a time.
    pub fn map_decreasing(self, f: impl Fn(f64) -> f64) -> Spread {
        Spread {
            median: f(self.median),
            min: f(self.max),
            max: f(self.min),
            n: self.n,
        }
    }
}

fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The median of `samples` (NaN when there is no finite one).
pub fn median(samples: &[f64]) -> f64 {
    Spread::of(samples).map_or(f64::NAN, |s| s.median)
}

/// Seconds taken by `f`, and what it returned.
#[inline(never)]
pub fn seconds<R>(f: impl FnOnce() -> R) -> (f64, R) {
    let start = Instant::now();
    let r = std::hint::black_box(f());
    (start.elapsed().as_secs_f64(), r)
}

/// Wall-clock seconds and the calling thread's CPU seconds taken by `f`,
/// and what it returned.
#[inline(never)]
pub fn timed<R>(f: impl FnOnce() -> R) -> ((f64, f64), R) {
    let cpu = cpu_time::ThreadTime::now();
    let start = Instant::now();
    let r = std::hint::black_box(f());
    let wall = start.elapsed().as_secs_f64();
    ((wall, cpu.elapsed().as_secs_f64()), r)
}

/// The order in which `n` things are run in round `round`: 0..n rotated
/// left by `round`, so that each goes first in turn.
pub fn order(n: usize, round: usize) -> impl Iterator<Item = usize> {
    (0..n).map(move |k| (k + round) % n.max(1))
}

/// Call `f(item, round)` for every item in every round, interleaved: round
/// by round, the items in [`order`].
pub fn interleave(rounds: usize, n: usize, mut f: impl FnMut(usize, usize)) {
    for r in 0..rounds {
        for i in order(n, r) {
            f(i, r);
        }
    }
}

/// Per-round ratios `a[r] / b[r]` of two series sampled in the same rounds.
pub fn ratios(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x / y).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_spread() {
        let s = Spread::of(&[3.0, 1.0, 2.0, f64::NAN, 10.0]).unwrap();
        assert_eq!((s.median, s.min, s.max, s.n), (2.5, 1.0, 10.0, 4));
        assert!(Spread::of(&[]).is_none());
        let r = s.map_decreasing(|t| 1.0 / t);
        assert_eq!((r.min, r.max), (0.1, 1.0));
    }

    #[test]
    fn every_item_leads_a_round() {
        let mut seen = Vec::new();
        interleave(3, 3, |i, r| seen.push((r, i)));
        let firsts: Vec<usize> = (0..3).map(|r| seen[r * 3].1).collect();
        assert_eq!(firsts, vec![0, 1, 2]);
        assert_eq!(seen.len(), 9);
    }
}
