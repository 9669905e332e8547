//! A recorded answer: what the passthrough trace's extra bytes hold, the
//! key it is found by, and how each query kind takes one or records one
//! ([`PassKind`]).

use rsa::geometry::Ray;
use rsa::ideal::fingerprint_with;
use rsa::stats::QueryKind;

use crate::base::abi::*;
use crate::base::kind::{Any, Closest, Kind};

use super::run::Pass;
use super::tables::Table;

/// What the passthrough trace's extra bytes hold: Embree's answer, and
/// what of the query the entry's key ([`query_key`]) covers beside the
/// ray, so that a reader of the trace can tell the scenes apart.
#[derive(Clone, Copy, Debug)]
pub struct Answer {
    /// A hit (closest) or a blocked ray (occluded).
    pub hit: bool,
    pub tfar: f32,
    pub hit_record: RTCHit,
    /// The scene asked: its place in the order of first commits (from 1;
    /// 0 for a scene never committed).
    pub scene: u32,
    /// The ray's mask.
    pub mask: u32,
}

/// Extra bytes per trace entry: the size is the layout's version.
pub const ANSWER_BYTES: u32 = 48;

/// The extra bytes of a trace of an earlier rsa_embree3, whose keys were
/// librsa's fingerprints of the ray alone (no scene, no mask): refused,
/// since its answers cannot be looked up by this one's keys.
pub const ANSWER_BYTES_RAY_KEYED: u32 = 40;

impl Answer {
    pub(super) fn encode(&self) -> [u8; ANSWER_BYTES as usize] {
        // The record's words in the header's order: Ng, u, v, primID,
        // geomID, instID; the trace's order is u, v, Ng, geomID, primID,
        // instID.
        let [ng_x, ng_y, ng_z, u, v, prim_id, geom_id, inst_id] = self.hit_record.words();
        let words = [
            self.hit as u32,
            self.tfar.to_bits(),
            u,
            v,
            ng_x,
            ng_y,
            ng_z,
            geom_id,
            prim_id,
            inst_id,
            self.scene,
            self.mask,
        ];
        let mut b = [0u8; ANSWER_BYTES as usize];
        for (c, w) in b.chunks_exact_mut(4).zip(words) {
            c.copy_from_slice(&w.to_le_bytes());
        }
        b
    }

    pub(super) fn decode(b: &[u8]) -> Answer {
        let w = |i: usize| u32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
        let f = |i: usize| f32::from_bits(w(i));
        Answer {
            hit: w(0) != 0,
            tfar: f(1),
            hit_record: RTCHit {
                u: f(2),
                v: f(3),
                ng_x: f(4),
                ng_y: f(5),
                ng_z: f(6),
                geom_id: w(7),
                prim_id: w(8),
                inst_id: [w(9)],
            },
            scene: w(10),
            mask: w(11),
        }
    }
}

/// The key of a query in the passthrough's trace: librsa's fingerprint
/// covers the ray and the query kind; an Embree query is also the ray's
/// mask and the scene asked ([`Table::ident`]; 0 for a scene never
/// committed, which no recorded key has). One hash of all of it, as
/// cheap as the fingerprint alone.
#[inline]
pub(super) fn query_key(ray: &Ray, kind: QueryKind, mask: u32, table: Option<&Table>) -> u64 {
    let scene = table.map_or(0, |t| t.ident);
    fingerprint_with(ray, kind, &[mask, scene as u32, (scene >> 32) as u32])
}

/// Passthrough's part of a query kind ([`Kind`]): a recorded answer.
pub trait PassKind: Kind {
    /// Write a recorded answer that hit (blocked) into the query (replay).
    fn take(r: &mut Self::Ray, a: &Answer);

    /// Passthrough record or verify: Embree's answer `after` to the query
    /// whose ray was `before`.
    ///
    /// # Safety
    /// `scene` and `ctx` are the query's; `after` a valid query struct.
    unsafe fn record(
        p: &Pass,
        table: Option<&Table>,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        before: &RTCRay,
        after: *const Self::Ray,
    );
}

impl PassKind for Closest {
    fn take(r: &mut RTCRayHit, a: &Answer) {
        r.ray.tfar = a.tfar;
        r.hit = a.hit_record;
    }

    unsafe fn record(
        p: &Pass,
        table: Option<&Table>,
        _scene: RTCScene,
        _ctx: *mut RTCIntersectContext,
        before: &RTCRay,
        after: *const RTCRayHit,
    ) {
        let ray = ray_of(before);
        // SAFETY: the caller's contract.
        p.answered_closest(table, &ray, before.mask, unsafe { &*after })
    }
}

impl PassKind for Any {
    fn take(r: &mut RTCRay, _a: &Answer) {
        r.tfar = f32::NEG_INFINITY;
    }

    unsafe fn record(
        p: &Pass,
        table: Option<&Table>,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        before: &RTCRay,
        after: *const RTCRay,
    ) {
        // SAFETY: the caller's contract.
        let blocked = unsafe { Self::answered(after) };
        // SAFETY: the query's scene and context.
        unsafe { p.answered_any(table, scene, ctx, before, blocked) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_answer_survives_its_bytes_bit_for_bit() {
        let a = Answer {
            hit: true,
            tfar: 1.5,
            hit_record: RTCHit {
                ng_x: -0.0,
                ng_y: f32::from_bits(0x7fc0_1234),
                ng_z: 3.25,
                u: 0.125,
                v: 1e-30,
                prim_id: 77,
                geom_id: 3,
                inst_id: [RTC_INVALID_GEOMETRY_ID],
            },
            scene: 2,
            mask: 0x8000_0001,
        };
        let bytes = a.encode();
        assert_eq!(bytes.len(), ANSWER_BYTES as usize);
        let b = Answer::decode(&bytes);
        assert_eq!((b.scene, b.mask), (a.scene, a.mask));
        assert_eq!(b.hit, a.hit);
        assert_eq!(b.tfar.to_bits(), a.tfar.to_bits());
        assert_eq!(b.hit_record.words(), a.hit_record.words());
        assert!(!Answer::decode(&[0; ANSWER_BYTES as usize]).hit);
    }
}
