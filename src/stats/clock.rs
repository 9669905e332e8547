//! The in-library clock: the time spent inside the library answering
//! queries (`t_inside`), so that `T_app = T_R - t_inside` can be set beside
//! the estimate of eq. 10.
//!
//! The clock is a raw time-stamp counter read through `quanta` (`rdtsc` on
//! x86-64 with an invariant TSC; the monotonic clock of the OS elsewhere),
//! twice a call: at its entry and at its exit (a batch, `rsa_shoot_n`,
//! once for all its rays). No system call: `clock_gettime` around every
//! ray halved the throughput of a fast RSA, a TSC read costs some 20
//! cycles (docs/measurements.md, "Measurements behind choices in the
//! code"). The cost of the two reads
//! ([`overhead_ns`], their median back-to-back delta, measured once when
//! the clock is calibrated) is taken off each call, so the reads fall
//! outside the time inside: `T_app = T_R - t_inside` holds them, as the
//! estimate of eq. 10 does (the ideal run reads the clock too). It is
//! taken off the sum, not call by call: a call of the ideal RSA lasts
//! about as long as the reads, and cutting each call's time at zero made
//! `t_inside` grow less than linearly with the work (docs/measurements.md
//! has the figures), which the differences of multiple run profiling
//! cannot bear. The sum is also kept in counter
//! ticks and scaled once, so that no call's rounding to a nanosecond adds
//! up.
//!
//! `RSA_CLOCK_SAMPLE=R` (a power of two) times only one call in R, drawn
//! by a per-thread xorshift step independent of the queries, and scales
//! the sampled time by the queries answered over the queries sampled: it
//! saves the reads of the other calls, at the price of a sampling error
//! that is large when the cost of a query varies a lot (a grid whose
//! worst rays test hundreds of objects): a few percent of `t_inside`,
//! which is a large share of a small T_app. The default is every call.

use std::cell::Cell;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering::Relaxed};
use std::sync::OnceLock;

use crossbeam_utils::CachePadded;
use thread_local::ThreadLocal;

/// One call in `RATE` is timed by default: every call
/// (`RSA_CLOCK_SAMPLE`, a power of two, sets another rate for a process).
pub const RATE: u32 = 1;

/// `rate - 1` of the process.
static MASK: AtomicU32 = AtomicU32::new(RATE - 1);
/// The first calls of each thread are all timed, so that a short run has
/// a `t_inside` too.
///
/// (`rate` is a power of two so that the draw is a mask, not a division.)
pub const WARM: u32 = 64;

struct Calibrated {
    clock: quanta::Clock,
    /// Counter ticks between two back-to-back reads (the median of many).
    overhead_ticks: u64,
}

static CLOCK: OnceLock<Calibrated> = OnceLock::new();

fn calibrated() -> &'static Calibrated {
    CLOCK.get_or_init(|| {
        let clock = quanta::Clock::new();
        let mut d: Vec<u64> = (0..2001)
            .map(|_| {
                let a = clock.raw();
                let b = clock.raw();
                b.saturating_sub(a)
            })
            .collect();
        d.sort_unstable();
        let rate = std::env::var("RSA_CLOCK_SAMPLE")
            .ok()
            .and_then(|v| v.trim().parse::<u32>().ok())
            .filter(|r| r.is_power_of_two())
            .unwrap_or(RATE);
        MASK.store(rate - 1, Relaxed);
        Calibrated {
            overhead_ticks: d[d.len() / 2],
            clock,
        }
    })
}

/// The process's clock, calibrated on first use (a fraction of a second,
/// once per process: called at every build, before anything is timed).
#[inline]
pub fn clock() -> &'static quanta::Clock {
    &calibrated().clock
}

/// What timing a call costs in itself (two reads), in nanoseconds.
pub fn overhead_ns() -> u64 {
    let c = calibrated();
    c.clock.delta_as_nanos(0, c.overhead_ticks)
}

/// One call in how many is timed in this process.
pub fn sample_rate() -> u32 {
    calibrated();
    MASK.load(Relaxed) + 1
}

/// The raw counter now.
#[inline(always)]
pub fn now() -> u64 {
    clock().raw()
}

/// Counter ticks from `start` (a value of [`now`]) to now; 0 if the
/// counter went back (it may across cores).
#[inline(always)]
pub fn ticks_since(start: u64) -> u64 {
    clock().raw().saturating_sub(start)
}

/// About how many counter ticks `ns` nanoseconds are.
pub fn ticks_in_ns(ns: u64) -> u64 {
    const PROBE: u64 = 1 << 30;
    let per_probe = calibrated().clock.delta_as_nanos(0, PROBE).max(1);
    (u128::from(ns) * u128::from(PROBE) / u128::from(per_probe)).min(u128::from(u64::MAX)) as u64
}

/// Nanoseconds inside `calls` timed calls that took `ticks` counter
/// ticks in all, the reads of every call taken off the sum (never below
/// zero: only reads slower than their calibrated median can make it so).
pub fn net_ns(ticks: u64, calls: u64) -> u64 {
    let c = calibrated();
    let net = ticks.saturating_sub(calls.saturating_mul(c.overhead_ticks));
    c.clock.delta_as_nanos(0, net)
}

thread_local! {
    /// Calls seen by this thread (up to `WARM`), and the xorshift state.
    static DRAW: Cell<(u32, u32)> = const { Cell::new((0, 0x9E37_79B9)) };
}

/// Whether to time this call.
#[inline(always)]
fn draw() -> bool {
    let mask = MASK.load(Relaxed);
    if mask == 0 {
        return true;
    }
    DRAW.with(|c| {
        let (n, mut x) = c.get();
        if n < WARM {
            c.set((n + 1, x));
            return true;
        }
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        c.set((n, x));
        x & mask == 0
    })
}

#[derive(Default)]
struct Slot {
    /// Counter ticks of the timed calls, reads included.
    ticks: AtomicU64,
    calls: AtomicU64,
    queries: AtomicU64,
}

/// The sampled time inside one accel (or probe), per thread, merged when
/// reported.
#[derive(Default)]
pub struct InsideClock {
    /// Padded to cache lines of their own, as the counters' slots are.
    slots: ThreadLocal<CachePadded<Slot>>,
    /// No call is timed (`clock=off`): a program that only shoots rays
    /// need not pay the two reads of the counter that every call costs
    /// otherwise (docs/measurements.md, "The fixed cost of a call").
    off: bool,
}

/// The start of a timed call, or `None` for a call not drawn.
#[derive(Clone, Copy)]
pub struct Start(Option<u64>);

impl Start {
    /// A call not timed.
    pub fn none() -> Start {
        Start(None)
    }
}

impl InsideClock {
    pub fn new() -> Self {
        Self::default()
    }

    /// A clock that times no call: `t_inside` stays 0.
    pub fn off() -> Self {
        InsideClock {
            off: true,
            ..Self::default()
        }
    }

    /// Whether calls are timed at all.
    pub fn is_on(&self) -> bool {
        !self.off
    }

    /// Start timing a call, when it is drawn.
    #[inline(always)]
    pub fn start(&self) -> Start {
        if !self.off && draw() {
            Start(Some(now()))
        } else {
            Start(None)
        }
    }

    /// The call that `start` began has answered `queries` queries.
    #[inline(always)]
    pub fn stop(&self, start: Start, queries: u64) {
        if let Start(Some(t0)) = start {
            let ticks = ticks_since(t0);
            let s = self.slots.get_or_default();
            s.ticks.store(s.ticks.load(Relaxed) + ticks, Relaxed);
            s.calls.store(s.calls.load(Relaxed) + 1, Relaxed);
            s.queries.store(s.queries.load(Relaxed) + queries, Relaxed);
        }
    }

    /// Add the time of calls timed elsewhere: `ticks` counter ticks (the
    /// clock's reads included) of `calls` calls answering `queries`
    /// queries. A caller that times one call in many adds each timed call
    /// times the calls it stands for, so that [`InsideClock::seconds`]
    /// scales the same sums as for calls timed here. A clock that is off
    /// takes none: its `t_inside` stays 0 whoever timed the calls.
    pub fn add_weighted(&self, ticks: u64, calls: u64, queries: u64) {
        if self.off {
            return;
        }
        let s = self.slots.get_or_default();
        s.ticks
            .store(s.ticks.load(Relaxed).saturating_add(ticks), Relaxed);
        s.calls.store(s.calls.load(Relaxed) + calls, Relaxed);
        s.queries.store(s.queries.load(Relaxed) + queries, Relaxed);
    }

    /// Seconds inside, estimated for `total` queries answered in all.
    pub fn seconds(&self, total: u64) -> f64 {
        let (mut ticks, mut calls, mut q) = (0u64, 0u64, 0u64);
        for s in self.slots.iter() {
            ticks += s.ticks.load(Relaxed);
            calls += s.calls.load(Relaxed);
            q += s.queries.load(Relaxed);
        }
        if q == 0 {
            return 0.0;
        }
        net_ns(ticks, calls) as f64 * 1e-9 * total as f64 / q as f64
    }

    /// Threads whose calls were timed: `t_inside` is the sum of their
    /// times, so that with several threads it is thread-seconds, not a
    /// share of the wall-clock time.
    pub fn threads(&self) -> u32 {
        self.slots
            .iter()
            .filter(|s| s.calls.load(Relaxed) > 0)
            .count() as u32
    }

    /// Queries whose calls were timed.
    pub fn sampled(&self) -> u64 {
        self.slots.iter().map(|s| s.queries.load(Relaxed)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reads_come_off_the_sum_once_per_call() {
        let c = calibrated();
        let o = c.overhead_ticks;
        // Calls each shorter than their reads still add up: ten calls of
        // half an overhead beyond the reads and ten of one and a half
        // are twenty overheads of work, not the ten that cutting each
        // short call at zero gave.
        let ticks = 10 * (o + o / 2) + 10 * (o + o + o / 2);
        let work = net_ns(ticks, 20);
        assert_eq!(work, c.clock.delta_as_nanos(0, ticks - 20 * o));
        assert_eq!(net_ns(5 * o, 5), 0);
        assert_eq!(net_ns(o, 5), 0, "never below zero");
        assert!(net_ns(ticks + 1000, 20) >= work);
    }

    #[test]
    fn an_inside_clock_adds_the_time_of_its_calls() {
        let clock = InsideClock::new();
        let mut spent = 0u64;
        for _ in 0..100 {
            let s = clock.start();
            let t0 = now();
            while ticks_since(t0) < 2000 {
                std::hint::spin_loop();
            }
            spent += ticks_since(t0);
            clock.stop(s, 1);
        }
        let inside = clock.seconds(100) * 1e9;
        let at_least =
            calibrated().clock.delta_as_nanos(0, spent) as f64 - 100.0 * overhead_ns() as f64;
        assert!(inside >= 0.9 * at_least, "{inside} < {at_least}");
        assert!(clock.sampled() == 100 || sample_rate() > 1);
    }

    #[test]
    fn a_clock_that_is_off_takes_no_time_from_elsewhere() {
        let off = InsideClock::off();
        off.add_weighted(1 << 20, 1, 1);
        assert_eq!(off.seconds(1), 0.0);
        assert_eq!(off.threads(), 0);
        let on = InsideClock::new();
        on.add_weighted(1 << 20, 1, 1);
        assert!(on.seconds(1) > 0.0);
    }
}
