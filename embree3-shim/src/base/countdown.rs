//! Which query calls the in-library clock times, and how the timed ones
//! stand for the rest: the same countdown in passthrough and in swap mode
//! (`crate::swap::inside`), so that the clock costs the application alike
//! under Embree and under librsa's accels.
//!
//! Each thread counts down, per query kind, the calls left before its
//! next timed one; the gaps are drawn at random, so that the timed calls
//! follow no pattern of the program's (a fixed stride would time only,
//! say, the primary rays of a program that alternates primary and shadow
//! rays). A timed call stands for the calls of its gap: the calls since
//! the kind's previous timed call and itself, so that the sum over timed
//! calls of their time times the calls they stand for estimates the time
//! inside all calls, whatever the gaps were ([`Countdown::restart`]).
//! That lets the mean gap grow through a run ([`rate`]): dense at first,
//! so that a short run has enough timed calls, sparse later, so that a
//! long run pays for few reads of the clock.
//!
//! The countdown also counts for the assembly of `crate::passthrough::counted1`: a
//! call it forwards is one step of the countdown and, when it hit, one
//! in the low bits of the same word, a single add to the thread's static
//! TLS; the calls and hits are taken out of the word at each timed call
//! and at the report.
//!
//! A query made inside another of the thread's, by a user geometry's or
//! a filter function's callback, is nested: its time is inside the
//! other's. So while a query is in progress the thread's [`BUSY`] word is
//! set, which sends every query nested in it the Rust path, where it is
//! counted apart from the countdowns and never timed: the timed calls
//! stand for the queries the program made itself, and only for those.
//! (A flag, tested, set and cleared by two stores: counting the queries
//! in progress in both countdown words instead costs four more adds to
//! memory a call, which shows in the throughput; docs/measurements.md,
//! "Measurements behind choices in the code".)

use std::cell::Cell;

use rsa::stats::clock;

use super::counts::{add, Counts};
use super::kind::Kind;

/// One query call in this many is timed by the in-library clock once a
/// thread's gaps have grown to it ([`rate`]: from one in 16,
/// doubling every 512 timed calls; `RSA_CLOCK_SAMPLE`, a power of two,
/// sets another rate). Embree answers a camera ray in some tens of
/// nanoseconds, and timing every call (two reads of the time-stamp
/// counter and the Rust path) halves its throughput under `viewer
/// --benchmark`, timing one in 128 costs about a per cent
/// (docs/measurements.md, "Measurements behind choices in the code"). With the ramp a run of 10^4 calls still has over 600
/// timed ones, one of 10^6 over 3,500 (`viewer --benchmark 4 40` at 512 x
/// 512: 11.5 million queries, some 13,000 timed).
pub const CLOCK_SAMPLE: u32 = 1024;

/// A timed call that took longer than this a query (50 us, over a
/// thousand times what Embree takes for a camera ray here) is taken to
/// have been interrupted, by the scheduler or the host, and stands for
/// nothing: weighted by the hundreds of calls it stands for, one
/// preemption of a few milliseconds inside a timed call put `t_inside`
/// of a run of 35 ms at 0.43 s (four threads on two cores,
/// `tests/c/threads.c`). The calls it would have stood for are estimated
/// from the others'. The report gives their count
/// (`t_inside_interrupted_calls`).
pub const INTERRUPTED_NS: u64 = 50_000;

/// The index of the closest-hit and the any-hit countdown words, and of
/// the word that says a query of the thread's is in progress (0 or 1).
pub const CLOSEST: usize = 0;
pub const ANY: usize = 1;
pub const BUSY: usize = 2;
pub const WORDS: usize = 3;

/// A countdown word, as an `i64`: `left * CALL + hits`, where `left` is
/// the calls left before the next timed one (1 or less: time the next
/// one) and `hits` the hits of the assembly's calls since the last timed
/// call (the assembly adds `-CALL`, a 32-bit immediate, and its hit as
/// the carry).
pub const CALL: u64 = 1 << 17;

/// The largest rate (`RSA_CLOCK_SAMPLE`): a gap, under twice the rate,
/// must count its hits below [`CALL`].
pub const MAX_RATE: u32 = 1 << 14;

/// The parts of a countdown word: calls left, hits.
fn parts(word: &Cell<u64>) -> (i64, u64) {
    let w = word.get();
    ((w as i64) >> 17, w & (CALL - 1))
}

/// Whether a query of the thread's is in progress, from its [`BUSY`]
/// word.
pub fn busy(flag: &Cell<u64>) -> bool {
    flag.get() != 0
}

/// Marks a query of the thread's in progress, or over.
pub fn set_busy(flag: &Cell<u64>, on: bool) {
    flag.set(u64::from(on));
}

/// The mean gap between timed calls at a thread's start.
pub const FIRST_RATE: u32 = 16;

/// Timed calls of a thread after which the mean gap doubles, up to the
/// run's rate.
pub const RAMP: u64 = 512;

/// The mean gap between timed calls after a thread's `timed` timed calls,
/// in a run whose rate is `max` (a power of two; 1: every call).
pub fn rate(timed: u64, max: u32) -> u32 {
    let doublings = (timed / RAMP).min(31) as u32;
    (u64::from(FIRST_RATE.min(max)) << doublings).min(u64::from(max)) as u32
}

/// The gap to the next timed call, uniform in `1 ..= 2 rate - 1` (mean
/// `rate`), from the thread's xorshift state `x` (never 0).
pub fn gap(x: u32, rate: u32) -> u32 {
    let span = 2 * u64::from(rate) - 1;
    (1 + u64::from(x) % span) as u32
}

/// One query kind's countdown on one thread: its word (in the thread's
/// static TLS where `crate::passthrough::counted1` reaches it,
/// [`super::counts::Counts::word`]) and the rest, here.
#[derive(Default)]
pub struct Countdown {
    /// The calls left as the last timed call set them.
    pub drawn: Cell<u32>,
    /// The calls since the last timed call that were not the assembly's
    /// (counted where they were made).
    pub others: Cell<u32>,
    /// The assembly's calls and hits up to the last timed call.
    pub calls: Cell<u64>,
    pub hits: Cell<u64>,
}

impl Countdown {
    /// Counts down one call that is not the assembly's and not nested, if
    /// it is not to be timed: `false` when it is.
    #[inline(always)]
    pub fn untimed_other(&self, word: &Cell<u64>) -> bool {
        if parts(word).0 > 1 {
            word.set(word.get().wrapping_sub(CALL));
            self.others.set(self.others.get().wrapping_add(1));
            true
        } else {
            false
        }
    }

    /// The calls since the last timed call, and the assembly's hits among
    /// them.
    fn since(&self, word: &Cell<u64>) -> (u64, u64) {
        let (left, hits) = parts(word);
        let calls = (i64::from(self.drawn.get()) - left).max(0) as u64;
        (calls, hits)
    }

    /// A timed call (not nested), with the next one `gap` calls on: the
    /// calls it stands for (those since the last timed call, and itself).
    pub fn restart(&self, word: &Cell<u64>, gap: u32) -> u64 {
        debug_assert!(u64::from(gap) < CALL);
        let (calls, hits) = self.since(word);
        let others = u64::from(self.others.get());
        self.calls
            .set(self.calls.get() + calls.saturating_sub(others));
        self.hits.set(self.hits.get() + hits);
        self.others.set(0);
        self.drawn.set(gap);
        word.set(u64::from(gap) * CALL);
        calls + 1
    }

    /// The assembly's calls and hits so far.
    pub fn assembly(&self, word: &Cell<u64>) -> (u64, u64) {
        let (calls, hits) = self.since(word);
        let others = u64::from(self.others.get());
        (
            self.calls.get() + calls.saturating_sub(others),
            self.hits.get() + hits,
        )
    }

    /// The calls since the last timed one, which no timed call stands for
    /// yet.
    pub fn tail(&self, word: &Cell<u64>) -> u64 {
        self.since(word).0
    }
}

/// Clears the thread's [`BUSY`] word when a call it marked ends, by
/// unwinding too (a C++ exception thrown by an error callback).
struct Busy<'a>(&'a Cell<u64>);

impl Drop for Busy<'_> {
    fn drop(&mut self) {
        set_busy(self.0, false);
    }
}

/// The calls until the thread's next timed one of a kind, in a run whose
/// rate is `max` ([`rate`]).
#[cold]
pub fn draw_gap(c: &Counts, max: u32) -> u32 {
    let mut x = c.draw.get();
    if x == 0 {
        x = 0x9E37_79B9;
    }
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    c.draw.set(x);
    gap(x, rate(c.timed_calls.get(), max))
}

/// Run `f`, a query call of kind `K` at one of the shim's entry points,
/// timed when its countdown says so, in a run whose rate is `max`: the
/// same in passthrough and in swap mode, so that the clock's reads cost
/// the application alike under Embree and under librsa's accels. `f` is
/// told whether it is timed. `Some((stands, ticks))` for a timed call:
/// the calls it stands for ([`Countdown::restart`]) and the counter ticks
/// it took, the clock's reads included. An untimed call costs a
/// countdown.
///
/// A call nested in another of the thread's (a query made by a user
/// geometry's or a filter function's callback) is inside that one's
/// time: it is never timed, nor counted down, only counted as nested.
#[inline(always)]
pub fn time<K: Kind>(c: &Counts, max: u32, f: impl FnOnce()) -> Option<(u64, u64)> {
    let flag = c.word(BUSY);
    if busy(flag) {
        add(&c.nested, 1);
        f();
        return None;
    }
    let deeper = || {
        set_busy(flag, true);
        let _busy = Busy(flag);
        f();
    };
    let (word, countdown) = K::countdown(c);
    if countdown.untimed_other(word) {
        deeper();
        return None;
    }
    let stands = countdown.restart(word, draw_gap(c, max));
    let t0 = clock::now();
    deeper();
    let ticks = clock::ticks_since(t0);
    Some((stands, ticks))
}

/// The run's rate ([`rate`]'s `max`): `RSA_CLOCK_SAMPLE`, a power of two
/// up to [`MAX_RATE`], else `default`.
pub fn rate_from_env(default: u32) -> u32 {
    std::env::var("RSA_CLOCK_SAMPLE")
        .ok()
        .and_then(|v| v.trim().parse::<u32>().ok())
        .filter(|r| r.is_power_of_two() && *r <= MAX_RATE)
        .unwrap_or(default)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The assembly's closest-hit call, whole: `false` when it takes the
    /// Rust path.
    fn assembly_call(words: &[Cell<u64>; WORDS], hit: bool) -> bool {
        if !assembly_begins(words) {
            return false;
        }
        assembly_ends(words, hit);
        true
    }

    fn assembly_begins(words: &[Cell<u64>; WORDS]) -> bool {
        if (words[CLOSEST].get() as i64) < 2 * CALL as i64 || busy(&words[BUSY]) {
            return false;
        }
        set_busy(&words[BUSY], true);
        true
    }

    fn assembly_ends(words: &[Cell<u64>; WORDS], hit: bool) {
        let w = &words[CLOSEST];
        w.set(w.get().wrapping_add(u64::from(hit).wrapping_sub(CALL)));
        set_busy(&words[BUSY], false);
    }

    #[test]
    fn every_call_is_counted_once_and_stood_for_once() {
        let c = Countdown::default();
        let words = [Cell::new(0), Cell::new(0), Cell::new(0)];
        let w = &words[CLOSEST];
        let (mut x, mut stood, mut timed, mut asm, mut asm_hits, mut others) =
            (0x9E37_79B9u32, 0u64, 0u64, 0u64, 0u64, 0u64);
        let n = 100_000u64;
        for i in 0..n {
            let hit = i % 3 == 0;
            // Every seventh call goes the Rust way, as a stream would.
            if i % 7 != 0 && assembly_call(&words, hit) {
                asm += 1;
                asm_hits += hit as u64;
            } else if i % 7 == 0 && c.untimed_other(w) {
                others += 1;
            } else {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                stood += c.restart(w, gap(x, rate(timed, 1024)));
                timed += 1;
            }
        }
        assert_eq!(c.assembly(w), (asm, asm_hits));
        assert_eq!(stood + c.tail(w), n);
        assert_eq!(asm + others + timed, n);
        // The ramp: denser at first than the run's rate.
        assert!(timed > n / 1024 && timed < n / 16, "{timed}");
    }

    #[test]
    fn a_query_in_progress_sends_the_ones_inside_it_the_rust_way_and_keeps_its_count() {
        let c = Countdown::default();
        let words = [Cell::new(0), Cell::new(0), Cell::new(0)];
        let w = &words[CLOSEST];
        c.restart(w, 1000);
        assert!(assembly_begins(&words));
        // Inside it, a nested query, however many calls are left: not the
        // assembly's.
        assert!(busy(&words[BUSY]));
        assert!(!assembly_begins(&words));
        assembly_ends(&words, true);
        assert!(!busy(&words[BUSY]));
        assert_eq!(parts(w), (999, 1));
        assert_eq!(c.assembly(w), (1, 1));
        assert_eq!(c.tail(w), 1);
        // At 1 left the next is timed.
        c.restart(w, 2);
        assert!(assembly_call(&words, false));
        assert!(!assembly_call(&words, false) && !c.untimed_other(w));
        assert_eq!(c.assembly(w), (2, 1));
    }

    #[test]
    fn the_rate_ramps_to_the_runs_and_no_further() {
        assert_eq!(rate(0, 1024), 16);
        assert_eq!(rate(RAMP, 1024), 32);
        assert_eq!(rate(100 * RAMP, 1024), 1024);
        assert_eq!(rate(0, 1), 1);
        assert_eq!(rate(0, 4), 4);
        assert_eq!(rate(u64::MAX, MAX_RATE), MAX_RATE);
        assert!(u64::from(gap(u32::MAX, MAX_RATE)) < CALL);
        for r in [1, 2, 16, 1024] {
            assert!((0..1000).all(|x| (1..2 * r).contains(&gap(x, r))));
        }
    }
}
