//! Swap mode's in-library clock (`t_inside`), at the shim's entry points.
//!
//! A query call is timed from the export's entry to its exit, as in
//! passthrough mode (`crate::passthrough`): what the shim does for the call
//! (finding the scene, converting the ray to librsa's and the hit back to
//! Embree's, calling filter functions, the continuations after a rejected
//! hit, the per-call bookkeeping) is the library's time, not the
//! application's, under librsa's accels as under Embree. The calls timed
//! are drawn by the same countdown ([`crate::base::countdown::time`]), at the
//! same rate (`RSA_CLOCK_SAMPLE`, else [`countdown::CLOCK_SAMPLE`]),
//! so that the clock's reads, which fall in the application's time, cost
//! the same in both modes and `T_app` of one program is one.
//!
//! A timed call's time, times the calls it stands for, goes to the clock
//! of the accel that answered it ([`rsa::run::Accel::inside_clock`]),
//! which answers untimed ([`rsa::run::Accel::closest_untimed`]); the
//! accel's report scales the sum to all its queries. A call that took
//! over [`countdown::INTERRUPTED_NS`] a query was interrupted and
//! stands for nothing, as in passthrough.

use std::cell::Cell;
use std::sync::OnceLock;

use rsa::run::Accel;
use rsa::stats::clock;

use crate::base::countdown;
use crate::base::counts::{add, counts};
use crate::base::kind::Kind;
use crate::swap::scene::Built;

/// The run's rate and the ticks beyond which a call, per query, was
/// interrupted.
struct Rate {
    max: u32,
    interrupted_ticks: u64,
}

fn rate() -> &'static Rate {
    static RATE: OnceLock<Rate> = OnceLock::new();
    RATE.get_or_init(|| Rate {
        max: countdown::rate_from_env(countdown::CLOCK_SAMPLE),
        interrupted_ticks: clock::ticks_in_ns(countdown::INTERRUPTED_NS),
    })
}

/// One in how many query calls swap mode times, once a thread's gaps
/// have grown to it.
pub fn sample_rate() -> u32 {
    rate().max
}

/// The accel that answered a call, noted by the call's body: a borrow of
/// the scene's build, which no commit replaces while a query of the scene
/// runs (Embree's contract for `rtcCommitScene`), so that noting it costs
/// the timed call no reference count.
pub struct Noted<'a> {
    accel: Cell<Option<&'a Accel>>,
}

impl<'a> Noted<'a> {
    /// The call is answered by `b`'s accel.
    #[inline(always)]
    pub fn note(&self, b: &'a Built) {
        self.accel.set(b.accel.as_deref());
    }
}

/// Run `f`, a swap-mode query call of kind `K` answering `queries()`
/// queries, timed when drawn; `f` notes the accel that answers it.
#[inline(always)]
pub fn timed<'a, K: Kind>(queries: impl FnOnce() -> u64, f: impl FnOnce(&Noted<'a>)) {
    let c = counts();
    let noted = Noted {
        accel: Cell::new(None),
    };
    let timed = countdown::time::<K>(c, rate().max, || f(&noted));
    let (Some((stands, ticks)), Some(accel)) = (timed, noted.accel.get()) else {
        return;
    };
    let queries = queries();
    add(&c.timed_calls, 1);
    add(&c.sampled, queries);
    if ticks > rate().interrupted_ticks.saturating_mul(queries.max(1)) {
        add(&c.stood_interrupted, stands);
        add(&c.interrupted, 1);
        return;
    }
    // The reads come off the sum at the report, one pair per call stood
    // for, as for the calls the accel times itself.
    accel
        .inside_clock()
        .add_weighted(ticks.saturating_mul(stands), stands, stands * queries);
}

/// The swap-mode facts of the clock for a report: the rate, the timed
/// calls taken as interrupted and the nested calls (of the process).
pub fn facts() -> serde_json::Map<String, serde_json::Value> {
    let s = crate::base::counts::totals();
    let mut m = serde_json::Map::new();
    m.insert("clock_sample".into(), sample_rate().into());
    m.insert("clock_at".into(), "the shim's entry points".into());
    m.insert("t_inside_timed_queries".into(), s.sampled.into());
    m.insert("t_inside_interrupted_calls".into(), s.interrupted.into());
    m.insert("t_inside_nested_calls".into(), s.nested.into());
    m
}
