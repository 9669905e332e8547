//! The fingerprint of a query: a 64-bit hash of the bits of its origin,
//! direction, `tmin`, `tmax` and its kind. Two queries with the same
//! fingerprint are, but for a chance of about `n^2 / 2^65` among `n`
//! queries, the same query; so a replay compares the fingerprint of each
//! query with the recorded one, and keyed replay looks answers up by it.

use xxhash_rust::xxh3::xxh3_64;

use crate::geometry::Ray;
use crate::stats::QueryKind;

/// The fingerprint of the query `ray` of kind `kind`.
#[inline]
pub fn fingerprint(ray: &Ray, kind: QueryKind) -> u64 {
    fingerprint_with(ray, kind, &[])
}

/// Words a caller may add to a fingerprint ([`fingerprint_with`]).
pub const MAX_EXTRA: usize = 7;

/// The fingerprint of a query that is more than a ray and a kind (the
/// Embree shim's: the ray's mask and the scene asked), `extra` (at most
/// [`MAX_EXTRA`] words) hashed after the ray and the kind. With no extra
/// word it is [`fingerprint`], so traces keyed either way stay readable.
#[inline]
pub fn fingerprint_with(ray: &Ray, kind: QueryKind, extra: &[u32]) -> u64 {
    assert!(extra.len() <= MAX_EXTRA, "at most {MAX_EXTRA} extra words");
    let words = [
        ray.org.x.to_bits(),
        ray.org.y.to_bits(),
        ray.org.z.to_bits(),
        ray.tmin.to_bits(),
        ray.dir.x.to_bits(),
        ray.dir.y.to_bits(),
        ray.dir.z.to_bits(),
        ray.tmax.to_bits(),
        kind as u32,
    ];
    let mut bytes = [0u8; 4 * (9 + MAX_EXTRA)];
    for (chunk, w) in bytes.chunks_exact_mut(4).zip(words.iter().chain(extra)) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    xxh3_64(&bytes[..4 * (9 + extra.len())])
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn extra_words_extend_the_hash_of_the_same_bytes() {
        let r = Ray::new(
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            10.0,
        );
        let k = QueryKind::Any;
        assert_eq!(fingerprint_with(&r, k, &[]), fingerprint(&r, k));
        // The bytes hashed are the ray's, the kind's, then the extra
        // words', little-endian: what traces keyed this way hold.
        let words = [
            1.0f32.to_bits(),
            2.0f32.to_bits(),
            3.0f32.to_bits(),
            0.0f32.to_bits(),
            0.0f32.to_bits(),
            0.0f32.to_bits(),
            1.0f32.to_bits(),
            10.0f32.to_bits(),
            k as u32,
            7,
            8,
            9,
        ];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        assert_eq!(fingerprint_with(&r, k, &[7, 8, 9]), xxh3_64(&bytes));
        assert_ne!(
            fingerprint_with(&r, k, &[7, 8, 9]),
            fingerprint_with(&r, k, &[7, 8, 10])
        );
    }

    #[test]
    fn every_field_and_the_kind_change_it() {
        let r = Ray::new(
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            10.0,
        );
        let base = fingerprint(&r, QueryKind::Closest);
        assert_eq!(base, fingerprint(&r, QueryKind::Closest));
        assert_ne!(base, fingerprint(&r, QueryKind::Any));
        let changed = [
            Ray {
                org: Vec3::new(1.0, 2.0, 3.000001),
                ..r
            },
            Ray {
                dir: Vec3::new(0.0, 1e-30, 1.0),
                ..r
            },
            Ray { tmin: -0.0, ..r },
            Ray {
                tmax: f32::INFINITY,
                ..r
            },
        ];
        for c in changed {
            assert_ne!(base, fingerprint(&c, QueryKind::Closest), "{c:?}");
        }
    }
}
