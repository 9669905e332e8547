//! The answer log (`RSA_EMBREE_ANSWERS=FILE`): every one-ray query
//! (`rtcIntersect1`, `rtcOccluded1`, and each ray of their `1M` and `1Mp`
//! streams) with the ray as the application gave it and the answer as it
//! got it back, in both modes. Two logs of one program, one under
//! `RSA_ACCEL=embree` (Embree's answers) and one under a librsa accel,
//! tell why two images differ: the queries are matched by their rays'
//! bits, and each difference is a ray through a shared edge or vertex, a
//! tie at one distance, or a real difference (the shim's image tests
//! classify them so).
//!
//! The file is written whole at exit (temporary name, renamed): a header
//! `"RSAANSW1"`, then one record of [`RECORD_BYTES`] per query,
//! little-endian: the kind (`u32`: 0 closest, 1 any hit), the `RTCRay`
//! before the call (48 bytes), `tfar` after it, and the `RTCHit` after it
//! (32 bytes; zeros for an any-hit query). Records come in the order the
//! calls returned, which differs between runs of a multithreaded program.
//! Inactive rays (`tnear > tfar`, or NaN) are no queries and are not
//! logged. It costs a lock a query: a diagnostic, not a way to measure.

use std::sync::{Mutex, Once, OnceLock};

use crate::base::abi::*;
use crate::base::kind::Kind;

/// The file's first bytes.
pub const MAGIC: &[u8; 8] = b"RSAANSW1";
/// Bytes per query.
pub const RECORD_BYTES: usize = 4 + 48 + 4 + 32;

static LOG: Mutex<Vec<u8>> = Mutex::new(Vec::new());
static AT_EXIT: Once = Once::new();

/// Where the log goes, when asked for.
pub fn path() -> Option<&'static str> {
    static PATH: OnceLock<Option<String>> = OnceLock::new();
    PATH.get_or_init(|| {
        std::env::var("RSA_EMBREE_ANSWERS")
            .ok()
            .filter(|p| !p.is_empty())
    })
    .as_deref()
}

/// Whether queries are logged.
#[inline]
pub fn enabled() -> bool {
    path().is_some()
}

fn words(bytes: &mut Vec<u8>, w: &[u32]) {
    for x in w {
        bytes.extend_from_slice(&x.to_le_bytes());
    }
}

fn ray_words(r: &RTCRay) -> [u32; 12] {
    [
        r.org_x.to_bits(),
        r.org_y.to_bits(),
        r.org_z.to_bits(),
        r.tnear.to_bits(),
        r.dir_x.to_bits(),
        r.dir_y.to_bits(),
        r.dir_z.to_bits(),
        r.time.to_bits(),
        r.tfar.to_bits(),
        r.mask,
        r.id,
        r.flags,
    ]
}

/// Log the query whose ray was `before` and whose struct is now `after`.
///
/// # Safety
/// `after` is a valid query struct of kind `K`.
pub unsafe fn log<K: Kind>(before: &RTCRay, after: *const K::Ray) {
    if !(before.tnear <= before.tfar) {
        // An inactive ray (a stream's unused slot holds whatever memory
        // held): no query.
        return;
    }
    let mut rec = Vec::with_capacity(RECORD_BYTES);
    words(&mut rec, &[u32::from(!K::HIT)]);
    words(&mut rec, &ray_words(before));
    // SAFETY: the caller's contract; every query struct starts with its
    // `RTCRay`.
    let ray = unsafe { &*after.cast::<RTCRay>() };
    words(&mut rec, &[ray.tfar.to_bits()]);
    let hit = if K::HIT {
        // SAFETY: a query struct with a hit is an `RTCRayHit`.
        unsafe { (*after.cast::<RTCRayHit>()).hit.words() }
    } else {
        [0; 8]
    };
    words(&mut rec, &hit);
    AT_EXIT.call_once(|| {
        super::exit::on_exit(write_at_exit);
    });
    LOG.lock()
        .unwrap_or_else(|e| e.into_inner())
        .extend_from_slice(&rec);
}

/// Run the query `call` on `r`, logged when the log is on.
///
/// # Safety
/// `r` is NULL or a valid query struct of kind `K`, which `call` answers.
#[inline]
pub unsafe fn logged<K: Kind>(r: *mut K::Ray, call: impl FnOnce()) {
    if !enabled() || r.is_null() {
        return call();
    }
    // SAFETY: the caller's contract.
    let before = unsafe { *K::ray(r) };
    call();
    // SAFETY: as above.
    unsafe { log::<K>(&before, r) };
}

/// The log, written whole at exit (inside the exit's panic boundary).
fn write_at_exit() {
    let Some(p) = path() else { return };
    let body = std::mem::take(&mut *LOG.lock().unwrap_or_else(|e| e.into_inner()));
    let mut all = Vec::with_capacity(MAGIC.len() + body.len());
    all.extend_from_slice(MAGIC);
    all.extend_from_slice(&body);
    if let Err(e) = rsa::report::write_whole(std::path::Path::new(p), &all) {
        eprintln!("rsa_embree3: RSA_EMBREE_ANSWERS: {}", e.message);
    }
}

/// As [`logged`], for a stream: `m` query structs, the `i`th at `at(i)`.
///
/// # Safety
/// `at(i)` is NULL or a valid query struct of kind `K` for each `i < m`,
/// which `call` answers.
#[inline]
pub unsafe fn logged_stream<K: Kind>(m: u32, at: impl Fn(u32) -> *mut K::Ray, call: impl FnOnce()) {
    if !enabled() {
        return call();
    }
    let before: Vec<Option<RTCRay>> = (0..m)
        .map(|i| {
            let r = at(i);
            // SAFETY: the caller's contract.
            (!r.is_null()).then(|| unsafe { *K::ray(r) })
        })
        .collect();
    call();
    for (i, b) in before.iter().enumerate() {
        if let Some(b) = b {
            // SAFETY: as above.
            unsafe { log::<K>(b, at(i as u32)) };
        }
    }
}
