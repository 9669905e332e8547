//! Passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//! `libembree3.so.3`, opened with `dlopen` (the preloaded shim's symbols
//! do not hide the real ones from `dlsym` on that library's handle).
//!
//! This module is the part every call pays for: whether the process is in
//! passthrough mode (decided once, at the first call) and the calling
//! thread's counters. The modes of a passthrough run (record, replay,
//! verify, the report) are in [`crate::pass`].
//!
//! The ray queries are counted per thread (one shared atomic would cost
//! ~11 % of Embree's throughput), each thread finding its counts in one
//! load from static TLS ([`counts`]; [`crate::counted1`]), the allocation
//! of a thread's counts on a cold path the first time.

use std::cell::Cell;
use std::ptr::null_mut;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::{Mutex, OnceLock};

use crossbeam_utils::CachePadded;

use crate::abi::{RTCRay, RTCRayHit};
pub use crate::countdown::Countdown;
use crate::countdown::{ANY, CLOSEST, WORDS};
use crate::kind::Real1;

pub use crate::exports::Real;
use crate::pass::Pass;

pub const LIBRARY: &str = "libembree3.so.3";

/// `Some` in passthrough mode.
static PASS: OnceLock<Option<Pass>> = OnceLock::new();

/// The accelerator name of `RSA_ACCEL` (before any `:` or `;`).
pub fn accel_name() -> String {
    let v = std::env::var("RSA_ACCEL").unwrap_or_default();
    v.split([':', ';']).next().unwrap_or("").trim().to_string()
}

/// The functions the exports `rtcIntersect1` and `rtcOccluded1` jump to
/// (on x86-64 Linux the export is that one jump):
/// - at first, and in swap mode and the modes that need more than a call,
///   the general way ([`crate::exports::intersect1_general`]: [`pass`],
///   [`Pass::query1`]);
/// - Embree's own, in passthrough in normal mode without a report, the
///   caller's masks as they are ([`Pass::forwards_plain`]). Through
///   [`pass`] (the `OnceLock`, the mode's flags) the compiler saved six
///   registers in a prologue that the other paths share, and the shim ran
///   25 instructions per `rtcIntersect1` of `viewer`, whose query takes
///   some 430 (5.8 % more in all); by a pointer in the export 5 (1.2 %;
///   `callgrind`, README); now 1.
/// - The counting ones of [`crate::counted1`] (x86-64 Linux), in normal
///   mode with a report, masks as they are ([`Pass::counts_plain`]): the
///   call forwarded, counted and sometimes timed. Each instruction there
///   is about 0.1-0.2 % of `viewer`'s throughput (README).
pub static INTERSECT1: AtomicPtr<()> =
    AtomicPtr::new(crate::exports::intersect1_general as *mut ());
pub static OCCLUDED1: AtomicPtr<()> = AtomicPtr::new(crate::exports::occluded1_general as *mut ());

/// The function in `slot`. The slot of `RTCRayHit` holds an
/// `rtcIntersect1`, that of `RTCRay` an `rtcOccluded1`, as the two
/// functions below pair them.
#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
#[inline(always)]
fn stored<R>(slot: &AtomicPtr<()>) -> Real1<R> {
    let p = slot.load(Ordering::Acquire);
    // SAFETY: a function of this type, as initialised or stored by
    // `init`: the real library's (which `PASS` keeps loaded to the end of
    // the process) or this library's.
    unsafe { std::mem::transmute::<*mut (), Real1<R>>(p) }
}

/// Where `rtcIntersect1` goes.
#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
#[inline(always)]
pub fn intersect1() -> Real1<RTCRayHit> {
    stored(&INTERSECT1)
}

/// Where `rtcOccluded1` goes.
#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
#[inline(always)]
pub fn occluded1() -> Real1<RTCRay> {
    stored(&OCCLUDED1)
}

#[cold]
#[inline(never)]
fn init() -> &'static Option<Pass> {
    PASS.get_or_init(|| {
        if accel_name() != "embree" {
            return None;
        }
        let real = match Real::load(LIBRARY) {
            Ok(r) => r,
            Err(e) => {
                eprintln!(
                    "rsa_embree3: RSA_ACCEL=embree forwards every call to {LIBRARY}, which \
                     could not be loaded: {e}"
                );
                std::process::exit(2);
            }
        };
        match Pass::new(real) {
            Ok(p) => {
                crate::report::at_exit_once();
                if let Some((intersect, occluded)) = direct(&p) {
                    INTERSECT1.store(intersect as *mut (), Ordering::Release);
                    OCCLUDED1.store(occluded as *mut (), Ordering::Release);
                }
                Some(p)
            }
            Err(e) => {
                eprintln!("rsa_embree3: RSA_ACCEL=embree: {e}");
                std::process::exit(2);
            }
        }
    })
}

/// The functions for [`INTERSECT1`] and [`OCCLUDED1`] in the run `p`,
/// if other than the general ones.
fn direct(p: &Pass) -> Option<(Real1<RTCRayHit>, Real1<RTCRay>)> {
    let (intersect, occluded) = (p.real.rtcIntersect1, p.real.rtcOccluded1);
    if p.forwards_plain() {
        return Some((intersect, occluded));
    }
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    if p.counts_plain() {
        return crate::counted1::enable(intersect, occluded);
    }
    None
}

/// Forwards one ray query to the real library (`forward`, on `m` rays at
/// `rays`, `byte_stride` bytes apart; an `RTCRayHit` starts with its
/// `RTCRay`). With `RSA_EMBREE_MASKS=ignore` every ray goes with mask
/// 0xFFFFFFFF and gets the caller's mask back after the call, so that
/// passthrough is "the real Embree when masks are not in the way", the
/// reference for swap mode with masks ignored (Debian's Open3D sends mask
/// 0, which this Embree build, masks compiled in, never hits). Otherwise
/// it is just the call: one flag read once per process.
///
/// # Safety
/// `rays` is NULL or points to `m` writable rays `byte_stride` apart, for
/// the duration of the call, as the query's contract says.
#[inline]
pub unsafe fn masks_open<R>(
    rays: *mut RTCRay,
    m: usize,
    byte_stride: usize,
    forward: impl FnOnce() -> R,
) -> R {
    if crate::query::masks_apply() || rays.is_null() || m == 0 {
        return forward();
    }
    // SAFETY: the contract, passed on.
    unsafe { with_masks_open(rays, m, byte_stride, forward) }
}

/// `forward` with the masks of the `m` rays all ones, the caller's given
/// back after it.
///
/// # Safety
/// `rays` points to `m` writable rays `byte_stride` apart.
unsafe fn with_masks_open<R>(
    rays: *mut RTCRay,
    m: usize,
    byte_stride: usize,
    forward: impl FnOnce() -> R,
) -> R {
    let mask = |i: usize| (rays as *mut u8).wrapping_add(i * byte_stride) as *mut RTCRay;
    // SAFETY: ray `i` < m of the contract; unaligned since the stride is
    // the caller's (no reference made).
    let get = |i: usize| unsafe { std::ptr::addr_of!((*mask(i)).mask).read_unaligned() };
    // SAFETY: as above, and the rays are writable.
    let set =
        |i: usize, v: u32| unsafe { std::ptr::addr_of_mut!((*mask(i)).mask).write_unaligned(v) };
    if m == 1 {
        let saved = get(0);
        set(0, u32::MAX);
        let r = forward();
        set(0, saved);
        return r;
    }
    let saved: Vec<u32> = (0..m)
        .map(|i| {
            let v = get(i);
            set(i, u32::MAX);
            v
        })
        .collect();
    let r = forward();
    for (i, v) in saved.into_iter().enumerate() {
        set(i, v);
    }
    r
}

/// The passthrough run, when in passthrough mode.
#[inline(always)]
pub fn pass() -> Option<&'static Pass> {
    match PASS.get() {
        Some(p) => p.as_ref(),
        None => init().as_ref(),
    }
}

/// The real library when in passthrough mode.
#[inline(always)]
pub fn get() -> Option<&'static Real> {
    pass().map(|p| &p.real)
}

/// One thread's counts. Only the owning thread writes them (and its
/// exit, [`Counts::word`]).
pub struct Counts {
    /// Where the thread's words of [`crate::countdown`] are ([`Counts::word`]):
    /// null for `home_words`.
    words: AtomicPtr<[Cell<u64>; WORDS]>,
    home_words: [Cell<u64>; WORDS],
    /// By query kind, the rest of the countdown to the next timed call,
    /// with the calls and hits of [`crate::counted1`] (added to those
    /// below in [`totals`]).
    pub closest_clock: Countdown,
    pub any_clock: Countdown,
    /// The thread's xorshift state, drawing the calls to time.
    pub draw: Cell<u32>,
    pub closest: Cell<u64>,
    pub closest_hits: Cell<u64>,
    pub any: Cell<u64>,
    pub any_hits: Cell<u64>,
    /// Query calls forwarded to Embree (none in replay).
    pub forwarded: Cell<u64>,
    /// Intersection tests of the ideal RSA (replay), counted when the run
    /// counts, by query kind.
    pub closest_succ: Cell<u64>,
    pub closest_fail: Cell<u64>,
    pub any_succ: Cell<u64>,
    pub any_fail: Cell<u64>,
    /// The query calls that were timed, and the queries they answered.
    pub timed_calls: Cell<u64>,
    pub sampled: Cell<u64>,
    /// The timed calls' counter ticks (the clock's reads included: they
    /// come off the sum, `clock::net_ns`), each times the calls it stands
    /// for, and the sum of the latter ([`Countdown::restart`]).
    pub inside_weighted: Cell<u64>,
    pub stood: Cell<u64>,
    /// The Rust path's query calls nested in another query of the
    /// thread's, never timed ([`crate::countdown`]).
    pub nested: Cell<u64>,
    /// The timed calls taken to have been interrupted, and the calls they
    /// would have stood for ([`crate::pass::INTERRUPTED_NS`]).
    pub interrupted: Cell<u64>,
    pub stood_interrupted: Cell<u64>,
    /// The table of the scene this thread queried last (record, replay,
    /// verify).
    pub last_table: crate::pass::TableCache,
}

impl Default for Counts {
    fn default() -> Self {
        Counts {
            words: AtomicPtr::new(null_mut()),
            home_words: [Cell::new(0), Cell::new(0), Cell::new(0)],
            closest_clock: Countdown::default(),
            any_clock: Countdown::default(),
            draw: Cell::new(0),
            closest: Cell::new(0),
            closest_hits: Cell::new(0),
            any: Cell::new(0),
            any_hits: Cell::new(0),
            forwarded: Cell::new(0),
            closest_succ: Cell::new(0),
            closest_fail: Cell::new(0),
            any_succ: Cell::new(0),
            any_fail: Cell::new(0),
            timed_calls: Cell::new(0),
            sampled: Cell::new(0),
            inside_weighted: Cell::new(0),
            stood: Cell::new(0),
            nested: Cell::new(0),
            interrupted: Cell::new(0),
            stood_interrupted: Cell::new(0),
            last_table: Default::default(),
        }
    }
}

impl Counts {
    /// The word `k` of [`crate::countdown`] (`CLOSEST`, `ANY` or `BUSY`):
    /// in the thread's static TLS while the thread lives, where
    /// [`crate::counted1`] counts in it (x86-64 Linux); here before and
    /// after, and on other systems.
    #[inline(always)]
    pub fn word(&self, k: usize) -> &Cell<u64> {
        let p = self.words.load(Ordering::Acquire);
        if p.is_null() {
            &self.home_words[k]
        } else {
            // SAFETY: non-null only while the thread that set it lives
            // (`WordsHome` moves the words here at its exit, under the
            // lock of `ALL`, which the report at exit holds as well).
            unsafe { &(*p)[k] }
        }
    }
}

// SAFETY: each thread's `Counts` is written only by that thread (through
// `counts`) and, at its exit, by `WordsHome` under the lock of `ALL`;
// other threads read them only at exit, under that lock, when the
// counting threads have finished their queries.
unsafe impl Sync for Counts {}

/// Every thread's counts, for the report at exit. Each is leaked (a few
/// cache lines per thread the program ever made), so that it outlives its
/// thread, and padded to cache lines of its own.
static ALL: Mutex<Vec<&'static CachePadded<Counts>>> = Mutex::new(Vec::new());

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
thread_local! {
    /// This thread's counts where they cannot be in static TLS
    /// ([`crate::counted1`]): null until its first query, `const` and
    /// without a destructor (readable while the thread's other
    /// thread-locals are destroyed).
    static MINE: Cell<*const Counts> = const { Cell::new(std::ptr::null()) };
}

/// The calling thread's counts.
#[inline(always)]
pub fn counts() -> &'static Counts {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    let p = crate::counted1::thread_counts();
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    let p = MINE.with(|m| m.get());
    if p.is_null() {
        return first_counts();
    }
    // SAFETY: a non-null pointer of the thread's is its leaked `Counts`.
    unsafe { &*p }
}

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
thread_local! {
    /// At the thread's exit, moves its countdown words from its static
    /// TLS, which is about to go, into its `Counts`.
    static WORDS_HOME: WordsHome = const { WordsHome };
}

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
struct WordsHome;

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
impl Drop for WordsHome {
    fn drop(&mut self) {
        let p = crate::counted1::thread_counts();
        if p.is_null() {
            return;
        }
        // SAFETY: the thread's leaked `Counts`.
        let c = unsafe { &*p };
        let _all = ALL.lock().unwrap_or_else(|e| e.into_inner());
        let tls = c.words.load(Ordering::Acquire);
        if tls.is_null() {
            return;
        }
        // SAFETY: this thread's own words, alive until its end.
        let tls = unsafe { &*tls };
        for (home, t) in c.home_words.iter().zip(tls) {
            home.set(t.get());
            // Nothing left: any later query of the thread takes the Rust
            // path, which counts in the words at home.
            t.set(0);
        }
        c.words.store(null_mut(), Ordering::Release);
    }
}

/// A thread's counts at its first query: leaked, so that they outlive the
/// thread, and listed for [`totals`].
#[cold]
#[inline(never)]
fn first_counts() -> &'static Counts {
    let c: &'static CachePadded<Counts> = Box::leak(Box::default());
    ALL.lock().unwrap_or_else(|e| e.into_inner()).push(c);
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    {
        crate::counted1::set_thread_counts(c);
        // The words in static TLS only if they can come home at the
        // thread's exit.
        if WORDS_HOME.try_with(|_| ()).is_ok() {
            let words = crate::counted1::thread_words();
            c.words.store(words as *mut _, Ordering::Release);
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    let _ = MINE.try_with(|m| m.set(&**c as *const Counts));
    c
}

#[inline(always)]
pub fn add(c: &Cell<u64>, n: u64) {
    c.set(c.get() + n);
}

/// The sums over all threads' [`Counts`] (the countdowns' calls and hits
/// in the kinds').
#[derive(Default, Debug, Clone, Copy)]
pub struct Sums {
    pub closest: u64,
    pub closest_hits: u64,
    pub any: u64,
    pub any_hits: u64,
    pub forwarded: u64,
    pub closest_succ: u64,
    pub closest_fail: u64,
    pub any_succ: u64,
    pub any_fail: u64,
    pub sampled: u64,
    pub inside_weighted: u64,
    pub stood: u64,
    pub nested: u64,
    pub interrupted: u64,
    pub stood_interrupted: u64,
    /// Calls since each thread's last timed call of a kind, which no timed
    /// call stands for.
    pub tail: u64,
}

pub fn totals() -> Sums {
    let mut s = Sums::default();
    for t in ALL.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        let (closest, closest_hits) = t.closest_clock.assembly(t.word(CLOSEST));
        let (any, any_hits) = t.any_clock.assembly(t.word(ANY));
        s.closest += t.closest.get() + closest;
        s.closest_hits += t.closest_hits.get() + closest_hits;
        s.any += t.any.get() + any;
        s.any_hits += t.any_hits.get() + any_hits;
        s.forwarded += t.forwarded.get() + closest + any;
        s.closest_succ += t.closest_succ.get();
        s.closest_fail += t.closest_fail.get();
        s.any_succ += t.any_succ.get();
        s.any_fail += t.any_fail.get();
        s.sampled += t.sampled.get();
        s.inside_weighted = s.inside_weighted.saturating_add(t.inside_weighted.get());
        s.stood += t.stood.get();
        s.nested += t.nested.get();
        s.interrupted += t.interrupted.get();
        s.stood_interrupted += t.stood_interrupted.get();
        s.tail += t.closest_clock.tail(t.word(CLOSEST)) + t.any_clock.tail(t.word(ANY));
    }
    s
}

/// The passthrough run's report and trace, at exit.
pub fn finish() {
    if let Some(Some(p)) = PASS.get() {
        p.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::abi::RTCRayHit;

    #[test]
    fn masks_are_all_ones_during_the_call_and_the_callers_after_it() {
        for m in [1usize, 5] {
            let mut hits: Vec<RTCRayHit> = (0..m)
                .map(|i| {
                    let mut h = RTCRayHit::default();
                    h.ray.mask = i as u32;
                    h.ray.tfar = 10.0;
                    h
                })
                .collect();
            let p = hits.as_mut_ptr();
            let stride = std::mem::size_of::<RTCRayHit>();
            let forward = || {
                (0..m)
                    .map(|i| {
                        // SAFETY: ray `i` of `hits`, not otherwise borrowed
                        // during the call; the "library" writes tfar.
                        let h = unsafe { &mut *p.add(i) };
                        h.ray.tfar = i as f32;
                        h.ray.mask
                    })
                    .collect::<Vec<_>>()
            };
            // SAFETY: `m` RTCRayHits at their own stride, used only here.
            let seen = unsafe { with_masks_open(p.cast(), m, stride, forward) };
            assert_eq!(seen, vec![u32::MAX; m]);
            for (i, h) in hits.iter().enumerate() {
                assert_eq!(h.ray.mask, i as u32, "mask given back");
                assert_eq!(h.ray.tfar, i as f32, "what the call wrote stays");
            }
        }
    }

    #[test]
    fn any_stride_reaches_each_ray() {
        // 48-byte RTCRays 80 bytes apart, in an unaligned buffer: every
        // mask found, and every byte as it was after the call.
        let mut buf = vec![0xabu8; 80 * 3];
        for i in 0..3 {
            buf[80 * i + 36..80 * i + 40].copy_from_slice(&(7 + i as u32).to_le_bytes());
        }
        let before = buf.clone();
        let p = buf.as_mut_ptr();
        let forward = || {
            (0..3)
                .map(|i| {
                    // SAFETY: inside the buffer.
                    let w = unsafe { std::slice::from_raw_parts(p.add(80 * i + 36), 4) };
                    u32::from_le_bytes([w[0], w[1], w[2], w[3]])
                })
                .collect::<Vec<_>>()
        };
        // SAFETY: three rays' worth of bytes at stride 80 (no alignment is
        // assumed by the unaligned accesses).
        let seen = unsafe { with_masks_open(p.cast(), 3, 80, forward) };
        assert_eq!(seen, vec![u32::MAX; 3]);
        assert_eq!(buf, before);
    }
}
