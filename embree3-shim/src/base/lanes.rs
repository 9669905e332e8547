//! The packet and stream queries (`rtcIntersect4/8/16`, `rtcOccluded4/8/16`,
//! `rtcIntersectNM`, `rtcIntersectNp`, `rtcIntersect1Mp` and their occluded
//! forms) in swap mode, and the counting of their lanes in passthrough
//! mode.
//!
//! librsa shoots one ray at a time, so each active lane is copied into an
//! `RTCRayHit` (or `RTCRay`), answered by [`query::intersect1`] /
//! [`query::occluded1`] exactly as `rtcIntersect1` / `rtcOccluded1` answer
//! it (masks, filters, Ng, u/v, tfar), and its result copied back as
//! Embree's stream code does: tfar and the hit only when something was hit,
//! tfar (= -inf) only when the ray is occluded. Inactive lanes are not
//! touched. Filter functions are called with N = 1 for each lane, on the
//! lane's copy (Embree's filter contract allows any N of 1, 4, 8 or 16, and
//! the `valid` flag of that one lane is honoured); a filter that reads
//! past the `RTCRay` it is given (a ray structure extended by the
//! application) sees the copy's neighbours, not the application's.
//!
//! [`query::intersect1`]: crate::swap::query::intersect1
//! [`query::occluded1`]: crate::swap::query::occluded1

use crate::base::abi::*;

/// Where the 4-byte fields of lane `i` are: ray fields 0..12 in the order
/// of `RTCRay`, hit fields 12..20 in the order of `RTCHit`.
#[derive(Clone, Copy)]
pub enum Lanes {
    /// SOA packets of `n` lanes (`RTCRayHit4/8/16`, `RTCRayHitN`):
    /// field `f` of lane `i` is word `f * n + i`.
    Soa { base: *mut u8, n: usize },
    /// Arrays of pointers (`RTCRayHitNp`, `RTCRayNp`): field `f` of lane
    /// `i` is element `i` of the `f`-th pointer, which may be NULL for the
    /// optional fields.
    Np { fields: *const *mut u32 },
}

const TNEAR: usize = 3;
const TIME: usize = 7;
const TFAR: usize = 8;
const MASK: usize = 9;
const ID: usize = 10;
const FLAGS: usize = 11;
const HIT: usize = 12;
const GEOM_ID: usize = HIT + 6;

impl Lanes {
    /// The address of field `f` of lane `i`, NULL when an `Np` field is
    /// absent.
    ///
    /// # Safety
    /// `i` is a lane of the packet or stream, `f` a field it has (0..12
    /// for rays, 0..20 for ray-hits).
    unsafe fn at(self, f: usize, i: usize) -> *mut u32 {
        match self {
            // SAFETY: within the packet by the caller's contract.
            Lanes::Soa { base, n } => unsafe { (base as *mut u32).add(f * n + i) },
            Lanes::Np { fields } => {
                // SAFETY: `fields` points to the struct's pointers.
                let p = unsafe { *fields.add(f) };
                if p.is_null() {
                    p
                } else {
                    // SAFETY: an array of at least `i + 1` values.
                    unsafe { p.add(i) }
                }
            }
        }
    }

    /// # Safety
    /// As [`Lanes::at`]; the field is present.
    unsafe fn get(self, f: usize, i: usize) -> u32 {
        // SAFETY: the caller's contract; unaligned reads accept any layout.
        unsafe { self.at(f, i).read_unaligned() }
    }

    /// Field `f`, or `default` when an optional `Np` field is absent.
    ///
    /// # Safety
    /// As [`Lanes::at`].
    unsafe fn get_or(self, f: usize, i: usize, default: u32) -> u32 {
        // SAFETY: the caller's contract.
        let p = unsafe { self.at(f, i) };
        if p.is_null() {
            default
        } else {
            // SAFETY: present, within the packet.
            unsafe { p.read_unaligned() }
        }
    }

    /// # Safety
    /// As [`Lanes::at`]; absent fields are skipped.
    unsafe fn set(self, f: usize, i: usize, v: u32) {
        // SAFETY: the caller's contract.
        let p = unsafe { self.at(f, i) };
        if !p.is_null() {
            // SAFETY: present, within the application's packet.
            unsafe { p.write_unaligned(v) }
        }
    }

    /// Lane `i` as an `RTCRay`, with Embree's defaults for the optional
    /// `Np` fields (tnear and time 0, mask, id and flags all ones).
    ///
    /// # Safety
    /// As [`Lanes::at`], the required fields present.
    unsafe fn ray(self, i: usize) -> RTCRay {
        // SAFETY: the caller's contract, for every field read.
        unsafe {
            let f = |k| f32::from_bits(self.get(k, i));
            RTCRay {
                org_x: f(0),
                org_y: f(1),
                org_z: f(2),
                tnear: f32::from_bits(self.get_or(TNEAR, i, 0)),
                dir_x: f(4),
                dir_y: f(5),
                dir_z: f(6),
                time: f32::from_bits(self.get_or(TIME, i, 0)),
                tfar: f(TFAR),
                mask: self.get_or(MASK, i, u32::MAX),
                id: self.get_or(ID, i, u32::MAX),
                flags: self.get_or(FLAGS, i, u32::MAX),
            }
        }
    }

    /// Whether the required fields are there (org, dir, tfar; for hits u,
    /// v, primID, geomID): the name of the first missing one.
    ///
    /// # Safety
    /// `Np` lanes point to a whole `RTCRayNp` (with `hit`, an `RTCRayHitNp`).
    pub unsafe fn missing(self, hit: bool) -> Option<&'static str> {
        let Lanes::Np { fields } = self else {
            return None;
        };
        const NAMES: [(usize, &str); 11] = [
            (0, "org_x"),
            (1, "org_y"),
            (2, "org_z"),
            (4, "dir_x"),
            (5, "dir_y"),
            (6, "dir_z"),
            (TFAR, "tfar"),
            (HIT + 3, "u"),
            (HIT + 4, "v"),
            (HIT + 5, "primID"),
            (GEOM_ID, "geomID"),
        ];
        NAMES
            .iter()
            .filter(|(f, _)| hit || *f < HIT)
            // SAFETY: the caller's contract.
            .find(|(f, _)| unsafe { *fields.add(*f) }.is_null())
            .map(|(_, n)| *n)
    }
}

/// Whether lane `i` of a packet's `valid` mask is active: -1, as Embree's
/// packet kernels test it.
///
/// # Safety
/// `valid` points to at least `i + 1` ints.
pub unsafe fn active(valid: *const i32, i: usize) -> bool {
    // SAFETY: the caller's contract.
    unsafe { valid.add(i).read_unaligned() == -1 }
}

/// Answer lane `i` by `answer`, a one-ray closest-hit query with
/// `rtcIntersect1`'s semantics (librsa's in swap mode, the passthrough's
/// one-ray path in its modes), and copy the result back as Embree does.
///
/// # Safety
/// `lanes` holds lane `i` with all 20 fields (the required ones present);
/// `answer` gets a valid `RTCRayHit` of our own.
pub unsafe fn intersect_lane_with(lanes: Lanes, i: usize, answer: impl FnOnce(&mut RTCRayHit)) {
    let mut rh = RTCRayHit {
        // SAFETY: the caller's contract.
        ray: unsafe { lanes.ray(i) },
        hit: RTCHit {
            prim_id: RTC_INVALID_GEOMETRY_ID,
            geom_id: RTC_INVALID_GEOMETRY_ID,
            inst_id: [RTC_INVALID_GEOMETRY_ID; RTC_MAX_INSTANCE_LEVEL_COUNT],
            ..RTCHit::default()
        },
    };
    answer(&mut rh);
    if rh.hit.geom_id == RTC_INVALID_GEOMETRY_ID {
        return;
    }
    // SAFETY: the caller's contract: lane `i` has these fields.
    unsafe {
        lanes.set(TFAR, i, rh.ray.tfar.to_bits());
        for (k, w) in rh.hit.words().into_iter().enumerate() {
            lanes.set(HIT + k, i, w);
        }
    }
}

/// Answer lane `i` by `answer`, a one-ray any-hit query with
/// `rtcOccluded1`'s semantics, as [`intersect_lane_with`].
///
/// # Safety
/// `lanes` holds lane `i` with the 12 ray fields (the required ones
/// present); `answer` gets a valid `RTCRay` of our own.
pub unsafe fn occluded_lane_with(lanes: Lanes, i: usize, answer: impl FnOnce(&mut RTCRay)) {
    // SAFETY: the caller's contract.
    let mut r = unsafe { lanes.ray(i) };
    answer(&mut r);
    if r.tfar == f32::NEG_INFINITY {
        // SAFETY: the caller's contract.
        unsafe { lanes.set(TFAR, i, r.tfar.to_bits()) };
    }
}

/// Passthrough: lane `i` was hit (its geomID is set).
///
/// # Safety
/// As [`intersect_lane_with`].
pub unsafe fn was_hit(lanes: Lanes, i: usize) -> bool {
    // SAFETY: the caller's contract.
    unsafe { lanes.get(GEOM_ID, i) != RTC_INVALID_GEOMETRY_ID }
}

/// Passthrough: lane `i` was occluded (its tfar is -inf).
///
/// # Safety
/// As [`occluded_lane_with`].
pub unsafe fn was_occluded(lanes: Lanes, i: usize) -> bool {
    // SAFETY: the caller's contract.
    unsafe { f32::from_bits(lanes.get(TFAR, i)) == f32::NEG_INFINITY }
}
