//! The fingerprint of a query: a 64-bit hash (XXH3) of the bits of its origin,
//! direction, `tmin`, `tmax` and its kind. Two queries with the same
//! fingerprint are, but for a chance of about `n^2 / 2^65` among `n`
//! queries, the same query; so a replay compares the fingerprint of each
//! query with the recorded one, and keyed replay looks answers up by it.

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
    let mut words = [0u32; 9 + MAX_EXTRA];
    words[..9].copy_from_slice(&query_words(ray, kind));
    words[9..9 + extra.len()].copy_from_slice(extra);
    xxh3_of_words(&words[..9 + extra.len()])
}

/// The words hashed for a query, in their order: the ray's origin, `tmin`,
/// direction, `tmax` (its fields as they lie in a C `rsa_ray`), the kind.
#[inline(always)]
fn query_words(ray: &Ray, kind: QueryKind) -> [u32; 9] {
    [
        ray.org.x.to_bits(),
        ray.org.y.to_bits(),
        ray.org.z.to_bits(),
        ray.tmin.to_bits(),
        ray.dir.x.to_bits(),
        ray.dir.y.to_bits(),
        ray.dir.z.to_bits(),
        ray.tmax.to_bits(),
        kind as u32,
    ]
}

/// The first 64 bytes of XXH3's default secret (the one `xxh3_64` uses),
/// as little-endian words.
const SECRET: [u64; 8] = [
    0xbe4b_a423_396c_feb8,
    0x1cad_21f7_2c81_017c,
    0xdb97_9083_e96d_d4de,
    0x1f67_b3b7_a4a4_4072,
    0x78e5_c0cc_4ee6_79cb,
    0x2172_ffcc_7dd0_5a82,
    0x8e24_43f7_7446_08b8,
    0x4c26_3a81_e690_35e0,
];
const PRIME64_1: u64 = 0x9e37_79b1_85eb_ca87;

/// XXH3-64 (seed 0) of the little-endian bytes of `w`, 9 to 16 words (36
/// to 64 bytes, XXH3's path for 33 to 64 bytes), computed on the words in
/// registers: `xxh3_64` of the bytes in a buffer loads 8 bytes at every
/// fourth byte, across the 4-byte stores that built the buffer, and the
/// processor cannot forward such stores to the loads; the stalls doubled
/// the fingerprint's cost (docs/measurements.md, "The replay machinery,
/// layer by layer"). The value is the crate's, bit for bit (tested), so
/// that traces written before stay readable.
#[inline(always)]
fn xxh3_of_words(w: &[u32]) -> u64 {
    let n = w.len();
    debug_assert!((9..=16).contains(&n));
    // The 8 bytes at byte 4j.
    let at = |j: usize| u64::from(w[j]) | (u64::from(w[j + 1]) << 32);
    let mix = |j: usize, s: usize| {
        let p = u128::from(at(j) ^ SECRET[s]) * u128::from(at(j + 2) ^ SECRET[s + 1]);
        (p as u64) ^ ((p >> 64) as u64)
    };
    let acc = ((4 * n) as u64)
        .wrapping_mul(PRIME64_1)
        .wrapping_add(mix(0, 0))
        .wrapping_add(mix(n - 4, 2))
        .wrapping_add(mix(4, 4))
        .wrapping_add(mix(n - 8, 6));
    let h = (acc ^ (acc >> 37)).wrapping_mul(0x1656_6791_9e37_79f9);
    h ^ (h >> 32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use xxhash_rust::xxh3::xxh3_64;

    /// The fingerprint as the crate computes it, from the bytes.
    fn by_bytes(ray: &Ray, kind: QueryKind, extra: &[u32]) -> u64 {
        let bytes: Vec<u8> = query_words(ray, kind)
            .iter()
            .chain(extra)
            .flat_map(|w| w.to_le_bytes())
            .collect();
        xxh3_64(&bytes)
    }

    #[test]
    fn the_words_hash_to_the_crates_xxh3_of_their_bytes() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u32
        };
        for i in 0..20_000 {
            let mut f = || f32::from_bits(next());
            let r = Ray {
                org: Vec3::new(f(), f(), f()),
                dir: Vec3::new(f(), f(), f()),
                tmin: f(),
                tmax: f(),
            };
            let kind = if i % 2 == 0 {
                QueryKind::Closest
            } else {
                QueryKind::Any
            };
            let extra: Vec<u32> = (0..i % (MAX_EXTRA + 1)).map(|_| next()).collect();
            assert_eq!(
                fingerprint_with(&r, kind, &extra),
                by_bytes(&r, kind, &extra),
                "{r:?} {extra:?}"
            );
        }
    }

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
