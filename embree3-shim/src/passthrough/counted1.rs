//! The counting passthrough's `rtcIntersect1` and `rtcOccluded1` on
//! x86-64 Linux, in assembly.
//!
//! Why assembly: Embree spends some tens of nanoseconds on a ray, and what
//! the shim adds to a query shows in the throughput, about a tenth of a
//! per cent an instruction (docs/measurements.md, "Measurements behind
//! choices in the code"). Compiled from Rust, the counted call takes
//! about 40 instructions (a hash of the thread pointer into a table of
//! counts, a stack frame of three registers, three counters, a countdown
//! to the next timed call). Here it is 16 and the export's jump, one add
//! to memory: the countdown word in static
//! TLS ([`crate::base::countdown`]), which counts the call and its hit, the
//! flag of a query in progress set and cleared around the call, and the
//! caller's frame kept as it is but for one push (docs/embree-shim.md).
//!
//! The thread's words are in static TLS ([`crate::base::counts`], which
//! says why), one load from `%fs`.
//!
//! The assembly never unwinds: Embree's `rtcIntersect1` and
//! `rtcOccluded1` catch every exception inside (`RTC_CATCH_END`), and a
//! call that needs anything but counting (a thread's first query, a
//! timed call, a query nested in another, a NULL ray) jumps to the Rust
//! path, which then is the whole call.

use std::arch::naked_asm;
use std::mem::offset_of;
use std::sync::atomic::{AtomicPtr, Ordering};

use crate::base::abi::{RTCHit, RTCIntersectContext, RTCRay, RTCRayHit, RTCScene};
use crate::base::countdown::{ANY, BUSY, CALL, CLOSEST};
use crate::base::kind::{Any, Closest, Real1};
use rsa::stats::clock;

/// Embree's `rtcIntersect1` and `rtcOccluded1`, which the functions
/// below call, and the general ones, to which they go for a call they do
/// not count themselves (set by [`enable`] before any export jumps to
/// them).
static REAL_INTERSECT1: AtomicPtr<()> = AtomicPtr::new(std::ptr::null_mut());
static REAL_OCCLUDED1: AtomicPtr<()> = AtomicPtr::new(std::ptr::null_mut());
static GENERAL_INTERSECT1: AtomicPtr<()> = AtomicPtr::new(std::ptr::null_mut());
static GENERAL_OCCLUDED1: AtomicPtr<()> = AtomicPtr::new(std::ptr::null_mut());

/// Stores Embree's two functions (`real`) and the general ones for the
/// assembly and gives the functions the exports are to jump to; `None`
/// where librsa's clock does not count the time-stamp counter, which the
/// assembly reads.
pub fn enable(
    real: (Real1<RTCRayHit>, Real1<RTCRay>),
    general: (Real1<RTCRayHit>, Real1<RTCRay>),
) -> Option<(Real1<RTCRayHit>, Real1<RTCRay>)> {
    if !clock_is_the_tsc() {
        return None;
    }
    REAL_INTERSECT1.store(real.0 as *mut (), Ordering::Release);
    REAL_OCCLUDED1.store(real.1 as *mut (), Ordering::Release);
    GENERAL_INTERSECT1.store(general.0 as *mut (), Ordering::Release);
    GENERAL_OCCLUDED1.store(general.1 as *mut (), Ordering::Release);
    Some((counted_intersect1, counted_occluded1))
}

/// Whether librsa's clock ([`clock::clock`], `quanta`) reads the
/// time-stamp counter itself, as the assembly does (it falls back to the
/// OS's monotonic clock where the counter is not invariant): the two
/// advance alike over a millisecond.
fn clock_is_the_tsc() -> bool {
    let c = clock::clock();
    let tsc = || {
        // SAFETY: `rdtsc` reads the counter; it touches no memory.
        unsafe { std::arch::x86_64::_rdtsc() }
    };
    let (a, t) = (c.raw(), tsc());
    std::thread::sleep(std::time::Duration::from_millis(1));
    let (b, u) = (c.raw(), tsc());
    let (d_clock, d_tsc) = (b.wrapping_sub(a) as f64, u.wrapping_sub(t) as f64);
    d_tsc > 0.0 && (d_clock / d_tsc - 1.0).abs() < 0.01
}

/// A counting passthrough's one-ray query `$name` of `$ray`, in the
/// countdown word `$mine`: Embree's answer (`$real`), counted in the
/// thread's word ([`crate::base::countdown`]), a countdown step and, when
/// `$hit` (instructions that leave the carry set exactly for a hit of the
/// query at `rdx`) says so, a hit, in one add; at one call left, the call
/// timed here by two reads of the time-stamp counter around it, and the
/// rest done by `$timed`; or, for a call the assembly does not count
/// itself (the thread's first, one nested in a query of the thread's, a
/// NULL ray), the general function in `$general`.
macro_rules! counted_query {
    (
        $(#[$doc:meta])*
        $name:ident($ray:ty), $mine:expr, real: $real:path, timed: $timed:path,
        general: $general:path, hit: [$($hit:literal),*], $($operand:tt)*
    ) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Embree's contract for the query; only called once [`enable`]
        /// has stored the real function.
        #[unsafe(naked)]
        pub unsafe extern "C-unwind" fn $name(
            scene: RTCScene,
            context: *mut RTCIntersectContext,
            query: *mut $ray,
        ) {
            naked_asm!(
                // Inside a query of the thread's, or with no ray: the Rust
                // path.
                "mov r10, qword ptr [rip + rsa_embree3_thread_words@GOTTPOFF]",
                "cmp byte ptr fs:[r10 + {busy}], 0",
                "jne 2f",
                "test rdx, rdx",
                "jz 2f",
                // At one call left (none before the thread's first timed
                // call: the Rust path), timed.
                "mov rax, qword ptr fs:[r10 + {mine}]",
                "cmp rax, {two_left}",
                "jl 3f",
                // A query of the thread's in progress; the query across the
                // call, which also aligns the stack to 16 bytes at the call
                // as at the caller's.
                "mov byte ptr fs:[r10 + {busy}], 1",
                "push rdx",
                "call qword ptr [rip + {real}]",
                "pop rdx",
                "mov r10, qword ptr [rip + rsa_embree3_thread_words@GOTTPOFF]",
                // The hit and one call fewer left, in one add.
                $($hit,)*
                "adc qword ptr fs:[r10 + {mine}], {one_less}",
                "mov byte ptr fs:[r10 + {busy}], 0",
                "ret",
                "3:",
                "cmp rax, {one_left}",
                "jl 2f",
                "mov byte ptr fs:[r10 + {busy}], 1",
                // [rsp + 16]: the query, [rsp + 8]: the counter at the
                // start; the stack aligned at the calls.
                "push rdx",
                "rdtsc",
                "shl rdx, 32",
                "or rax, rdx",
                "push rax",
                "sub rsp, 8",
                "mov rdx, qword ptr [rsp + 16]",
                "call qword ptr [rip + {real}]",
                "rdtsc",
                "shl rdx, 32",
                "or rax, rdx",
                "sub rax, qword ptr [rsp + 8]",
                "mov rdi, qword ptr [rsp + 16]",
                "mov rsi, rax",
                "call {timed}",
                "add rsp, 24",
                "ret",
                "2:",
                "jmp qword ptr [rip + {general}]",
                mine = const 8 * $mine,
                busy = const 8 * BUSY,
                two_left = const 2 * CALL,
                one_left = const CALL,
                one_less = const -(CALL as i64),
                real = sym $real,
                timed = sym $timed,
                general = sym $general,
                $($operand)*
            )
        }
    };
}

counted_query! {
    /// `rtcIntersect1` of a counting passthrough (`counted_query!`): a
    /// hit is `hit.geomID` set.
    counted_intersect1(RTCRayHit), CLOSEST,
    real: REAL_INTERSECT1, timed: intersect1_timed,
    general: GENERAL_INTERSECT1,
    // Carry set exactly when geomID is below RTC_INVALID_GEOMETRY_ID.
    hit: ["cmp dword ptr [rdx + {geom_id}], -1"],
    geom_id = const offset_of!(RTCRayHit, hit) + offset_of!(RTCHit, geom_id),
}

counted_query! {
    /// `rtcOccluded1` of a counting passthrough (`counted_query!`): a hit
    /// is `tfar` set to -inf.
    counted_occluded1(RTCRay), ANY,
    real: REAL_OCCLUDED1, timed: occluded1_timed,
    general: GENERAL_OCCLUDED1,
    // Carry set exactly when tfar's bits are those of -inf.
    hit: [
        "mov eax, dword ptr [rdx + {tfar}]",
        "xor eax, {neg_inf}",
        "cmp eax, 1"
    ],
    tfar = const offset_of!(RTCRay, tfar),
    neg_inf = const f32::NEG_INFINITY.to_bits(),
}

/// The rest of a call of [`counted_intersect1`] timed there, `ticks`
/// long ([`super::run::Pass::assembly_timed`]).
///
/// # Safety
/// `rayhit` is the query Embree just answered.
unsafe extern "C" fn intersect1_timed(rayhit: *mut RTCRayHit, ticks: u64) {
    if let Some(p) = super::pass() {
        // SAFETY: the caller's contract.
        unsafe { p.assembly_timed::<Closest>(rayhit, ticks) };
    }
}

/// The rest of a call of [`counted_occluded1`] timed there.
///
/// # Safety
/// `ray` is the query Embree just answered.
unsafe extern "C" fn occluded1_timed(ray: *mut RTCRay, ticks: u64) {
    if let Some(p) = super::pass() {
        // SAFETY: the caller's contract.
        unsafe { p.assembly_timed::<Any>(ray, ticks) };
    }
}
