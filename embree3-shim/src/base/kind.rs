//! The two kinds of Embree ray query: closest hit (`rtcIntersect*`, on an
//! `RTCRayHit`) and any hit (`rtcOccluded*`, on an `RTCRay`). Every
//! export, stream and passthrough path is the same for both but for what
//! is listed here, so each is written once, generic over [`Kind`], and
//! monomorphised: the code of each kind is what it was when written out
//! twice, with no run-time branch on the kind.
//!
//! The parts that name one mode's types are that mode's traits over
//! this one: `crate::swap::query::SwapKind` (librsa's answer) and
//! `crate::passthrough::answer::PassKind` (a recorded answer).

use std::cell::Cell;
use std::ffi::c_void;

use rsa::stats::QueryKind;

use super::abi::*;
use super::counts::{Countdown, Counts};
use super::lanes::{self, Lanes};
use super::real::Real;

/// A forwarded one-ray query (`rtcIntersect1`, `rtcOccluded1`).
pub type Real1<R> = unsafe extern "C-unwind" fn(RTCScene, *mut RTCIntersectContext, *mut R);
/// A forwarded `1M` stream.
pub type Real1M<R> =
    unsafe extern "C-unwind" fn(RTCScene, *mut RTCIntersectContext, *mut R, u32, usize);
/// A forwarded `1Mp` stream.
pub type Real1Mp<R> =
    unsafe extern "C-unwind" fn(RTCScene, *mut RTCIntersectContext, *mut *mut R, u32);
/// A forwarded `NM` stream.
pub type RealNM =
    unsafe extern "C-unwind" fn(RTCScene, *mut RTCIntersectContext, *mut c_void, u32, u32, usize);

/// What tells a closest-hit query from an any-hit one.
pub trait Kind {
    /// The one-ray struct the query answers in place.
    type Ray;
    /// The name of the query's ray argument in the header, for errors.
    const ARG: &'static str;
    /// Whether the struct carries a hit after its ray.
    const HIT: bool;
    /// Its size in 4-byte words (a lane of an SOA packet holds as many).
    const WORDS: usize;

    /// The ray of a query (an `RTCRayHit` starts with its `RTCRay`).
    fn ray(r: *mut Self::Ray) -> *mut RTCRay {
        r.cast()
    }

    /// Whether the answered query hit (closest: its geomID is set) or
    /// was blocked (any: its tfar is -inf).
    ///
    /// # Safety
    /// `r` is a valid query struct.
    unsafe fn answered(r: *const Self::Ray) -> bool;

    /// The thread's counters of this kind: queries and hits.
    fn counters(c: &Counts) -> (&Cell<u64>, &Cell<u64>);

    /// The thread's countdown to its next timed call of this kind: its
    /// word and the rest.
    fn countdown(c: &Counts) -> (&Cell<u64>, &Countdown);

    /// Answer lane `i` by `answer`, a one-ray query of this kind, and copy
    /// the result back as Embree does ([`lanes`]).
    ///
    /// # Safety
    /// `lanes` holds lane `i` with the fields of this kind (the required
    /// ones present); `answer` gets a valid query struct of our own.
    unsafe fn lane_with(lanes: Lanes, i: usize, answer: impl FnOnce(&mut Self::Ray));

    /// Passthrough: whether lane `i` was hit (blocked).
    ///
    /// # Safety
    /// As [`Kind::lane_with`].
    unsafe fn lane_answered(lanes: Lanes, i: usize) -> bool;

    fn real1(r: &Real) -> Real1<Self::Ray>;
    fn real1m(r: &Real) -> Real1M<Self::Ray>;
    fn real1mp(r: &Real) -> Real1Mp<Self::Ray>;
    fn real_nm(r: &Real) -> RealNM;

    /// librsa's kind of the query, for the trace's keys.
    const QUERY: QueryKind;

    /// The query's ray.
    fn ray_ref(r: &Self::Ray) -> &RTCRay;

    /// The thread's counters of the ideal RSA's tests for this kind
    /// (replay): succeeded and failed.
    fn tests(c: &Counts) -> (&Cell<u64>, &Cell<u64>);
}

/// `rtcIntersect*`.
pub enum Closest {}

/// `rtcOccluded*`.
pub enum Any {}

/// The items of [`Kind`] whose code is the same for both kinds but for
/// the names it uses: the query struct, the thread's counters, the lane
/// copy and check of [`lanes`], the real functions. (A function cannot name fields and items; each impl below
/// gives its names once.)
macro_rules! named_items {
    (
        ray: $ray:ty,
        counters: $q:ident $h:ident,
        countdown: $cd:ident $word:ident,
        tests: $succ:ident $fail:ident,
        lane: $lane:path, $lane_answered:path,
        real: $one:ident $m:ident $mp:ident $nm:ident $(,)?
    ) => {
        fn counters(c: &Counts) -> (&Cell<u64>, &Cell<u64>) {
            (&c.$q, &c.$h)
        }

        fn countdown(c: &Counts) -> (&Cell<u64>, &Countdown) {
            (c.word(super::countdown::$word), &c.$cd)
        }

        fn tests(c: &Counts) -> (&Cell<u64>, &Cell<u64>) {
            (&c.$succ, &c.$fail)
        }

        unsafe fn lane_with(lanes: Lanes, i: usize, answer: impl FnOnce(&mut $ray)) {
            // SAFETY: the caller's contract.
            unsafe { $lane(lanes, i, answer) }
        }

        unsafe fn lane_answered(lanes: Lanes, i: usize) -> bool {
            // SAFETY: the caller's contract.
            unsafe { $lane_answered(lanes, i) }
        }

        fn real1(r: &Real) -> Real1<$ray> {
            r.$one
        }

        fn real1m(r: &Real) -> Real1M<$ray> {
            r.$m
        }

        fn real1mp(r: &Real) -> Real1Mp<$ray> {
            r.$mp
        }

        fn real_nm(r: &Real) -> RealNM {
            r.$nm
        }
    };
}

impl Kind for Closest {
    type Ray = RTCRayHit;
    const ARG: &'static str = "rayhit";
    const HIT: bool = true;
    const WORDS: usize = 20;
    const QUERY: QueryKind = QueryKind::Closest;

    named_items! {
        ray: RTCRayHit,
        counters: closest closest_hits,
        countdown: closest_clock CLOSEST,
        tests: closest_succ closest_fail,
        lane: lanes::intersect_lane_with, lanes::was_hit,
        real: rtcIntersect1 rtcIntersect1M rtcIntersect1Mp rtcIntersectNM,
    }

    unsafe fn answered(r: *const RTCRayHit) -> bool {
        // SAFETY: the caller's contract.
        unsafe { (*r).hit.geom_id != RTC_INVALID_GEOMETRY_ID }
    }

    fn ray_ref(r: &RTCRayHit) -> &RTCRay {
        &r.ray
    }
}

impl Kind for Any {
    type Ray = RTCRay;
    const ARG: &'static str = "ray";
    const HIT: bool = false;
    const WORDS: usize = 12;
    const QUERY: QueryKind = QueryKind::Any;

    named_items! {
        ray: RTCRay,
        counters: any any_hits,
        countdown: any_clock ANY,
        tests: any_succ any_fail,
        lane: lanes::occluded_lane_with, lanes::was_occluded,
        real: rtcOccluded1 rtcOccluded1M rtcOccluded1Mp rtcOccludedNM,
    }

    unsafe fn answered(r: *const RTCRay) -> bool {
        // SAFETY: the caller's contract.
        unsafe { (*r).tfar == f32::NEG_INFINITY }
    }

    fn ray_ref(r: &RTCRay) -> &RTCRay {
        r
    }
}
