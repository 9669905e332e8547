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
//! ~11 % of Embree's throughput), each thread finding its counts from its
//! thread pointer without a call ([`counts`]), the allocation of a
//! thread's counts on a cold path the first time.

use std::cell::Cell;
use std::ptr::null_mut;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::{Mutex, OnceLock};

use crossbeam_utils::CachePadded;

use crate::abi::{RTCRay, RTCRayHit};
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

/// Embree's own `rtcIntersect1` and `rtcOccluded1` once a query of this
/// process is nothing but a call to them (passthrough in normal mode
/// without a report, the caller's masks as they are;
/// [`Pass::forwards_plain`]), null before and otherwise. The exports jump
/// straight there: on the way through [`pass`] (the `OnceLock`, the
/// mode's flags) the compiler saved six registers in a prologue that the
/// other paths share, and the shim ran 25 instructions per `rtcIntersect1`
/// of `viewer`, whose query takes some 430 (5.8 % more in all); now 5
/// (1.2 %; `callgrind`, README).
static FAST_INTERSECT1: AtomicPtr<()> = AtomicPtr::new(null_mut());
static FAST_OCCLUDED1: AtomicPtr<()> = AtomicPtr::new(null_mut());

/// Embree's `rtcIntersect1` and `rtcOccluded1` once a query of this
/// process is a call to them, counted and sometimes timed, and nothing
/// else (normal mode with a report, the caller's masks as they are;
/// [`Pass::counts_plain`]), null before and otherwise. The exports count
/// an untimed call of a thread found at its home place in the table
/// themselves, inline ([`counts_at_home`]); the rest goes the general
/// way. Each instruction here is about 0.1 % of `viewer`'s throughput:
/// through [`pass`] and [`Pass::query1`] the counting passthrough ran 53
/// instructions a query and gave 0.936 of stock, the thread's lookup in
/// the table alone 0.960, the call alone 0.988; inline, about 40
/// instructions, 0.951 (interleaved rounds, README).
static COUNTED_INTERSECT1: AtomicPtr<()> = AtomicPtr::new(null_mut());
static COUNTED_OCCLUDED1: AtomicPtr<()> = AtomicPtr::new(null_mut());

/// The function that `init` stored in `slot`, if any. The slots of
/// `RTCRayHit` hold the real library's `rtcIntersect1`, those of `RTCRay`
/// its `rtcOccluded1`, as the four functions below pair them.
#[inline(always)]
fn stored<R>(slot: &AtomicPtr<()>) -> Option<Real1<R>> {
    let p = slot.load(Ordering::Acquire);
    // SAFETY: non-null only as stored by `init` from the real library's
    // function of this type; `PASS` keeps the library loaded to the end
    // of the process.
    (!p.is_null()).then(|| unsafe { std::mem::transmute::<*mut (), Real1<R>>(p) })
}

/// Embree's `rtcIntersect1`, when a query is a counted call to it.
#[inline(always)]
pub fn counted_intersect1() -> Option<Real1<RTCRayHit>> {
    stored(&COUNTED_INTERSECT1)
}

/// Embree's `rtcOccluded1`, when a query is a counted call to it.
#[inline(always)]
pub fn counted_occluded1() -> Option<Real1<RTCRay>> {
    stored(&COUNTED_OCCLUDED1)
}

/// Embree's `rtcIntersect1`, when a query is only a call to it.
#[inline(always)]
pub fn fast_intersect1() -> Option<Real1<RTCRayHit>> {
    stored(&FAST_INTERSECT1)
}

/// Embree's `rtcOccluded1`, when a query is only a call to it.
#[inline(always)]
pub fn fast_occluded1() -> Option<Real1<RTCRay>> {
    stored(&FAST_OCCLUDED1)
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
                if p.forwards_plain() {
                    FAST_INTERSECT1.store(p.real.rtcIntersect1 as *mut (), Ordering::Release);
                    FAST_OCCLUDED1.store(p.real.rtcOccluded1 as *mut (), Ordering::Release);
                } else if p.counts_plain() {
                    COUNTED_INTERSECT1.store(p.real.rtcIntersect1 as *mut (), Ordering::Release);
                    COUNTED_OCCLUDED1.store(p.real.rtcOccluded1 as *mut (), Ordering::Release);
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

/// One thread's counts. Only the owning thread writes them.
pub struct Counts {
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
    /// Counter ticks inside the query calls that were timed (the clock's
    /// reads included: they come off the sum, `clock::net_ns`), those
    /// calls, and the queries they answered.
    pub inside_ticks: Cell<u64>,
    pub timed_calls: Cell<u64>,
    pub sampled: Cell<u64>,
    /// The thread's xorshift state, drawing the calls to time.
    pub draw: Cell<u32>,
    /// Query calls left before the next timed one (0: time the next).
    pub gap: Cell<u32>,
    /// The table of the scene this thread queried last (record, replay,
    /// verify).
    pub last_table: crate::pass::TableCache,
}

impl Default for Counts {
    fn default() -> Self {
        Counts {
            closest: Cell::new(0),
            closest_hits: Cell::new(0),
            any: Cell::new(0),
            any_hits: Cell::new(0),
            forwarded: Cell::new(0),
            closest_succ: Cell::new(0),
            closest_fail: Cell::new(0),
            any_succ: Cell::new(0),
            any_fail: Cell::new(0),
            inside_ticks: Cell::new(0),
            timed_calls: Cell::new(0),
            sampled: Cell::new(0),
            draw: Cell::new(0),
            gap: Cell::new(0),
            last_table: Default::default(),
        }
    }
}

// SAFETY: each thread's `Counts` is written only by that thread (through
// `counts`); other threads read them only at exit, when the counting
// threads have finished their queries.
unsafe impl Sync for Counts {}

/// Every thread's counts, for the report at exit. Each is leaked (a few
/// cache lines per thread the program ever made), so that it outlives its
/// thread, and padded to cache lines of its own.
static ALL: Mutex<Vec<&'static CachePadded<Counts>>> = Mutex::new(Vec::new());

thread_local! {
    /// This thread's counts where the thread pointer cannot be read, or
    /// the table of [`SLOTS`] is full: null until its first query,
    /// `const` and without a destructor (readable while the thread's other
    /// thread-locals are destroyed).
    static MINE: Cell<*const Counts> = const { Cell::new(std::ptr::null()) };
}

fn leak_counts() -> &'static Counts {
    let c: &'static CachePadded<Counts> = Box::leak(Box::default());
    ALL.lock().unwrap_or_else(|e| e.into_inner()).push(c);
    c
}

/// Threads seen, by thread pointer: on x86-64 Linux a thread finds its
/// counts from `%fs:0` (the thread pointer, which the x86-64 TLS ABI
/// keeps there) through this open-addressing table, with no call. A
/// Rust `thread_local!` in a shared library goes through
/// `__tls_get_addr` on every access (the general-dynamic TLS model; the
/// initial-exec model needs a nightly compiler), a call per query that
/// cost ~2 % of Embree's throughput under `viewer --threads 1
/// --benchmark` (0.955 of stock with it, 0.983 without any counting).
/// A thread pointer reused by a new thread after another's exit shares
/// the dead thread's counts, which are only ever summed.
const SLOTS: usize = 1024;

struct Slots {
    keys: [std::sync::atomic::AtomicUsize; SLOTS],
    counts: [std::sync::atomic::AtomicPtr<Counts>; SLOTS],
}

static TABLE: Slots = Slots {
    keys: [const { std::sync::atomic::AtomicUsize::new(0) }; SLOTS],
    counts: [const { std::sync::atomic::AtomicPtr::new(std::ptr::null_mut()) }; SLOTS],
};

#[inline(always)]
fn thread_pointer() -> usize {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    {
        let tp: usize;
        // SAFETY: on x86-64 Linux `%fs:0` holds the thread pointer (the
        // TCB's pointer to itself, as the x86-64 TLS ABI requires): a
        // readable word in every thread.
        unsafe {
            std::arch::asm!("mov {}, fs:0", out(reg) tp, options(nostack, readonly, preserves_flags, pure));
        }
        tp
    }
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    {
        0
    }
}

#[inline(always)]
fn home(tp: usize) -> usize {
    (tp.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 54) & (SLOTS - 1)
}

/// Where `tp`'s counts are in the table, looking at up to `SLOTS` places
/// from its home (none: a free place, or the table is full).
#[inline(always)]
fn probe(tp: usize, places: usize) -> Result<&'static Counts, Option<usize>> {
    use std::sync::atomic::Ordering::Acquire;
    let h = home(tp);
    for k in 0..places {
        let i = (h + k) & (SLOTS - 1);
        let key = TABLE.keys[i].load(Acquire);
        if key == tp {
            // SAFETY: the counts were published before the key, and are
            // leaked: never freed.
            return Ok(unsafe { &*TABLE.counts[i].load(Acquire) });
        }
        if key == 0 {
            return Err(Some(i));
        }
    }
    Err(None)
}

#[cold]
#[inline(never)]
fn counts_slow(tp: usize) -> &'static Counts {
    use std::sync::atomic::Ordering::Release;
    if tp != 0 {
        let fresh: &'static CachePadded<Counts> = Box::leak(Box::default());
        // Inserted under the lock of `ALL`, so that two new threads do
        // not take one free place.
        let mut all = ALL.lock().unwrap_or_else(|e| e.into_inner());
        match probe(tp, SLOTS) {
            // (Another thread cannot have inserted this thread's pointer:
            // only a miss of the fast path comes here.)
            Ok(c) => return c,
            Err(Some(i)) => {
                all.push(fresh);
                TABLE.counts[i].store(&**fresh as *const Counts as *mut Counts, Release);
                TABLE.keys[i].store(tp, Release);
                return fresh;
            }
            Err(None) => {}
        }
    }
    // No thread pointer, or a full table: the thread-local.
    let p = MINE.with(|m| m.get());
    if !p.is_null() {
        // SAFETY: a non-null `MINE` points to leaked `Counts`.
        return unsafe { &*p };
    }
    let c = leak_counts();
    let _ = MINE.try_with(|m| m.set(c as *const Counts));
    c
}

/// The calling thread's counts when they are at the thread's home place
/// in the table (every thread but those whose place another took first;
/// [`counts`] finds those): one load and one compare.
#[inline(always)]
pub fn counts_at_home() -> Option<&'static Counts> {
    use std::sync::atomic::Ordering::Acquire;
    let tp = thread_pointer();
    let i = home(tp);
    // (A thread pointer of 0 matches a free place, whose counts are null.)
    if TABLE.keys[i].load(Acquire) == tp {
        // SAFETY: as in `probe`; null for a free place.
        unsafe { TABLE.counts[i].load(Acquire).as_ref() }
    } else {
        None
    }
}

/// The calling thread's counts.
#[inline(always)]
pub fn counts() -> &'static Counts {
    let tp = thread_pointer();
    if tp != 0 {
        if let Ok(c) = probe(tp, 4) {
            return c;
        }
    }
    counts_slow(tp)
}

#[inline(always)]
pub fn add(c: &Cell<u64>, n: u64) {
    c.set(c.get() + n);
}

/// The sums over all threads, in the order of [`Counts`]' fields.
pub fn totals() -> [u64; 12] {
    let mut s = [0u64; 12];
    for t in ALL.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        let v = [
            &t.closest,
            &t.closest_hits,
            &t.any,
            &t.any_hits,
            &t.forwarded,
            &t.closest_succ,
            &t.closest_fail,
            &t.any_succ,
            &t.any_fail,
            &t.inside_ticks,
            &t.timed_calls,
            &t.sampled,
        ];
        for (a, c) in s.iter_mut().zip(v) {
            *a += c.get();
        }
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
