//! Passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//! `libembree3.so.3`, opened with `dlopen` (the preloaded shim's symbols
//! do not hide the real ones from `dlsym` on that library's handle). The
//! ray queries are counted per thread (one shared atomic would cost
//! ~11 % of Embree's throughput) and the run is timed from the first call
//! to exit; the counts go to `RSA_REPORT` at exit.

use std::cell::Cell;
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use crossbeam_utils::CachePadded;

use crate::abi::RTCRay;

pub use crate::exports::Real;

pub const LIBRARY: &str = "libembree3.so.3";

struct Run {
    real: Option<Real>,
    start: Instant,
}

static RUN: OnceLock<Run> = OnceLock::new();

/// The accelerator name of `RSA_ACCEL` (before any `:` or `;`).
pub fn accel_name() -> String {
    let v = std::env::var("RSA_ACCEL").unwrap_or_default();
    v.split([':', ';']).next().unwrap_or("").trim().to_string()
}

fn run() -> &'static Run {
    RUN.get_or_init(|| {
        let real = if accel_name() == "embree" {
            match Real::load(LIBRARY) {
                Ok(r) => Some(r),
                Err(e) => {
                    eprintln!(
                        "rsa_embree3: RSA_ACCEL=embree forwards every call to {LIBRARY}, which \
                         could not be loaded: {e}"
                    );
                    std::process::exit(2);
                }
            }
        } else {
            None
        };
        if real.is_some() {
            crate::report::at_exit_once();
        }
        Run {
            real,
            start: Instant::now(),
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

/// The real library when in passthrough mode.
#[inline]
pub fn get() -> Option<&'static Real> {
    run().real.as_ref()
}

#[derive(Default)]
pub struct Counts {
    pub closest: Cell<u64>,
    pub closest_hits: Cell<u64>,
    pub any: Cell<u64>,
    pub any_hits: Cell<u64>,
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
    /// This thread's counts: a plain thread-local reference, one TLS read
    /// a query. Under `viewer --threads 1 --benchmark` passthrough kept
    /// about 0.91 of Embree's throughput with the `thread_local` crate's
    /// lookup and 0.95 with this (medians of 6 and 8 interleaved runs). It
    /// has no destructor, so it stays readable while the thread's other
    /// thread-locals are destroyed.
    static MINE: &'static CachePadded<Counts> = {
        let c: &'static CachePadded<Counts> = Box::leak(Box::default());
        ALL.lock().unwrap_or_else(|e| e.into_inner()).push(c);
        c
    };
}

#[inline]
pub fn counts() -> &'static Counts {
    MINE.with(|c| -> &'static Counts { c })
}

#[inline]
pub fn add(c: &Cell<u64>, n: u64) {
    c.set(c.get() + n);
}

/// The passthrough run's report, when `RSA_REPORT` is set.
pub fn write_report() {
    let Some(run) = RUN.get() else { return };
    if run.real.is_none() {
        return;
    }
    let Ok(path) = std::env::var("RSA_REPORT") else {
        return;
    };
    let t_r = run.start.elapsed().as_secs_f64();
    let (mut c, mut ch, mut a, mut ah) = (0, 0, 0, 0);
    for t in ALL.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        c += t.closest.get();
        ch += t.closest_hits.get();
        a += t.any.get();
        ah += t.any_hits.get();
    }
    let json = serde_json::json!({
        "accel": "embree (passthrough to libembree3.so.3)",
        "mode": "normal",
        "queries": {
            "closest": { "queries": c, "hits": ch },
            "any": { "queries": a, "hits": ah },
            "all": { "queries": c + a, "hits": ch + ah },
        },
        "n_ts": null,
        "n_it": null,
        "n_ts_note": "Embree does not expose its traversal steps: N_TS is unknown",
        "t_r": t_r,
        "valid": true,
    });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default();
    if let Err(e) = std::fs::write(&path, text + "\n") {
        eprintln!("rsa_embree3: writing the report {path}: {e}");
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
