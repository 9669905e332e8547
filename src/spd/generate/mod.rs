//! The generators of the ten SPD scene types, in Rust.
//!
//! Each reproduces what the SPD's generator of the same name (release 3.14,
//! Eric Haines et al.) writes in its default mode (NFF with true spheres and
//! cones) for a size factor n: the same background, view, lights and
//! surfaces, the same objects by type, the same geometry to within
//! floating-point rounding, so that `generate(kind, table1_size(kind))`
//! matches the Table 1 files of the SPD folder. The constructions follow
//! the SPD's, in its order of operations, including its quirks (they are
//! named in each module's documentation), because the comparison scenes are
//! defined by what the SPD produced. The generators are self-contained: no
//! file is read.
//!
//! How close: for the ten Table 1 scenes, [`crate::spd::nff::write`] of
//! the generated scene is byte for byte the SPD's file (checked by
//! `tests/spd_scenes.rs` on x86-64 Linux with glibc, whose libm the SPD
//! build used; another libm may round a last bit differently, which can
//! move a sixth digit). In the [`NffScene`] itself materials are
//! deduplicated (by their printed `f` line: lattice writes an `f` line
//! before every primitive, rings one per ring, gears one per gear, and two
//! gear colours that print alike differ in their last bits), which is what reading
//! the SPD's file gives too; objects come in the SPD's order.
//!
//! Sizes are limited ([`max_size`]) to what fits comfortably in memory
//! (about five million objects at most); larger sizes are an error, as is
//! size 0.

mod spdlib;

pub mod balls;
pub mod gears;
pub mod jacks;
pub mod lattice;
pub mod mount;
pub mod rings;
pub mod sombrero;
pub mod teapot;
pub mod teapot_data;
pub mod tetra;
pub mod tree;

use crate::spd::nff::NffScene;

/// The ten scene types, in the order of Table 1.
pub const KINDS: [&str; 10] = [
    "balls", "gears", "jacks", "lattice", "mount", "rings", "sombrero", "teapot", "tetra", "tree",
];

/// The ten scenes of Havran & Purgathofer's Table 1, in their order.
pub const TABLE1: [&str; 10] = [
    "balls4",
    "gears4",
    "jacks4",
    "lattice12",
    "mount6",
    "rings7",
    "sombrero2",
    "teapot12",
    "tetra6",
    "tree11",
];

/// The size factor of a type's Table 1 scene (0 for an unknown type).
/// These are the SPD's defaults except for jacks and sombrero (default 1)
/// and teapot (default 6).
pub fn table1_size(kind: &str) -> u32 {
    match kind {
        "balls" => 4,
        "gears" => 4,
        "jacks" => 4,
        "lattice" => 12,
        "mount" => 6,
        "rings" => 7,
        "sombrero" => 2,
        "teapot" => 12,
        "tetra" => 6,
        "tree" => 11,
        _ => 0,
    }
}

/// The largest size factor [`generate`] accepts for a type (0 for an
/// unknown type): each keeps the scene at about five million objects or
/// fewer.
pub fn max_size(kind: &str) -> u32 {
    match kind {
        "balls" => 7,
        "gears" => 25,
        "jacks" => 7,
        "lattice" => 100,
        "mount" => 10,
        "rings" => 60,
        "sombrero" => 6,
        "teapot" => 200,
        "tetra" => 11,
        "tree" => 20,
        _ => 0,
    }
}

/// The number of objects (NFF primitives, a polygon of any vertex count
/// counting as one) the generator of `kind` writes at size `n`, by the
/// formulas of the SPD folder's README; 0 for an unknown type or size 0.
/// Saturates at `u64::MAX` for sizes far beyond [`max_size`].
pub fn expected_count(kind: &str, n: u32) -> u64 {
    if n == 0 {
        return 0;
    }
    let n = n as u128;
    let pow = |b: u128, e: u128| -> u128 {
        let mut r: u128 = 1;
        for _ in 0..e {
            r = r.saturating_mul(b);
        }
        r
    };
    let c: u128 = match kind {
        // spheres (9^(n+1) - 1) / 8, plus the floor
        "balls" => (pow(9, n + 1) - 1) / 8 + 1,
        // n^3 gears of 2 faces and 144 walls, plus the ground
        "gears" => 146u128.saturating_mul(pow(n, 3)) + 1,
        // (8^n - 1) / 7 jacks of 3 cylinders and 6 spheres
        "jacks" => 9u128.saturating_mul((pow(8, n) - 1) / 7),
        // (n+1)^3 spheres and 3 n (n+1)^2 cylinders
        "lattice" => pow(n + 1, 3) + 3 * n * pow(n + 1, 2),
        // 2 * 4^n triangles and 4 spheres
        "mount" => 2u128.saturating_mul(pow(4, n)) + 4,
        // n(n+1)(2n+1)/6 objects of 30 spheres and 30 cylinders, backdrop
        "rings" => 10 * n * (n + 1) * (2 * n + 1) + 1,
        // 2 (w-1)^2 triangles, w = 2^(n+4)
        "sombrero" => {
            let w = pow(2, n + 4);
            2u128.saturating_mul(pow(w - 1, 2))
        }
        // 64 n^2 - 8 n triangles and n^2 squares
        "teapot" => 64 * n * n - 8 * n + n * n,
        // 4^n triangles
        "tetra" => pow(4, n),
        // 2^(n+1) - 1 cones and as many spheres, plus the field
        "tree" => 2u128.saturating_mul(pow(2, n + 1) - 1) + 1,
        _ => 0,
    };
    u64::try_from(c).unwrap_or(u64::MAX)
}

/// The scene of type `kind` at size factor `size`.
pub fn generate(kind: &str, size: u32) -> Result<NffScene, String> {
    let max = max_size(kind);
    if max == 0 {
        return Err(format!(
            "unknown SPD scene type '{kind}' (known: {})",
            KINDS.join(", ")
        ));
    }
    if size == 0 {
        return Err(format!("size factor 0 for {kind}: it must be at least 1"));
    }
    if size > max {
        return Err(format!(
            "size factor {size} is too large for {kind}: at most {max} is supported \
             ({} objects; size {size} would need {})",
            expected_count(kind, max),
            match expected_count(kind, size) {
                u64::MAX => "more than 2^64".to_string(),
                c => c.to_string(),
            }
        ));
    }
    Ok(match kind {
        "balls" => balls::generate(size),
        "gears" => gears::generate(size),
        "jacks" => jacks::generate(size),
        "lattice" => lattice::generate(size),
        "mount" => mount::generate(size),
        "rings" => rings::generate(size),
        "sombrero" => sombrero::generate(size),
        "teapot" => teapot::generate(size),
        "tetra" => tetra::generate(size),
        "tree" => tree::generate(size),
        _ => unreachable!("max_size knows only the ten kinds"),
    })
}

/// Splits a built-in scene name into its type and size factor: `balls4`
/// is balls at 4, a bare `balls` is balls at its Table 1 size. None if the
/// name does not start with a known type followed only by digits.
pub fn parse_name(name: &str) -> Option<(&'static str, Result<u32, String>)> {
    let digits_at = name
        .find(|c: char| c.is_ascii_digit())
        .unwrap_or(name.len());
    let (kind, digits) = name.split_at(digits_at);
    let kind = *KINDS.iter().find(|k| **k == kind)?;
    if digits.is_empty() {
        return Some((kind, Ok(table1_size(kind))));
    }
    if !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((
        kind,
        digits
            .parse::<u32>()
            .map_err(|_| format!("size factor '{digits}' of '{name}' is out of range")),
    ))
}

/// A built-in scene by name (`balls4`, `teapot12`, `lattice3`, or a bare
/// type for its Table 1 size); None if the name is not one.
pub fn builtin(name: &str) -> Option<Result<NffScene, String>> {
    let (kind, size) = parse_name(name)?;
    Some(size.and_then(|s| generate(kind, s)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(
            parse_name("balls4").map(|(k, s)| (k, s.ok())),
            Some(("balls", Some(4)))
        );
        assert_eq!(
            parse_name("teapot").map(|(k, s)| (k, s.ok())),
            Some(("teapot", Some(12)))
        );
        assert_eq!(
            parse_name("lattice3").map(|(k, s)| (k, s.ok())),
            Some(("lattice", Some(3)))
        );
        assert!(parse_name("ball4").is_none());
        assert!(parse_name("balls4x").is_none());
        assert!(parse_name("balls4.nff").is_none());
        assert!(parse_name("").is_none());
        assert!(matches!(
            parse_name("tree99999999999"),
            Some(("tree", Err(_)))
        ));
        assert!(builtin("tetra2").unwrap().is_ok());
        assert!(builtin("tetra0").unwrap().is_err());
        assert!(builtin("nonsense").is_none());
        for (name, kind) in TABLE1.iter().zip(KINDS) {
            let (k, s) = parse_name(name).unwrap();
            assert_eq!(k, kind);
            assert_eq!(s.unwrap(), table1_size(kind));
        }
    }

    #[test]
    fn counts_at_table1_sizes() {
        let expected = [7382, 9345, 5265, 8281, 8196, 8401, 7938, 9264, 4096, 8191];
        for (kind, e) in KINDS.iter().zip(expected) {
            assert_eq!(expected_count(kind, table1_size(kind)), e, "{kind}");
        }
        assert_eq!(expected_count("nope", 3), 0);
        assert_eq!(expected_count("balls", 0), 0);
        assert_eq!(expected_count("balls", 1000), u64::MAX);
    }

    #[test]
    fn generators_match_counts_and_are_fast() {
        for kind in KINDS {
            for n in 1..=table1_size(kind) {
                if expected_count(kind, n) > 300_000 {
                    continue;
                }
                let t0 = std::time::Instant::now();
                let s = generate(kind, n).unwrap();
                let dt = t0.elapsed();
                assert_eq!(s.objects.len() as u64, expected_count(kind, n), "{kind}{n}");
                if n == table1_size(kind) {
                    assert!(dt.as_secs_f64() < 1.0, "{kind}{n} took {dt:?}");
                }
            }
        }
    }

    #[test]
    fn size_limits() {
        for kind in KINDS {
            assert!(expected_count(kind, max_size(kind)) <= 5_500_000, "{kind}");
            let e = generate(kind, max_size(kind) + 1).unwrap_err();
            assert!(e.contains("too large"), "{e}");
            assert!(generate(kind, 0).is_err());
        }
        assert!(generate("cube", 1).unwrap_err().contains("unknown"));
    }
}
