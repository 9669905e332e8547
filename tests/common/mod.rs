//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use rsa::geometry::{Ray, Vec3};
use rsa::scene::Scene;

/// The reference data folder (`../shared` beside the checkout, or
/// `$RAYSHOOT_SHARED`), when it is there. A user's checkout has none: tests
/// that need it say that they skipped.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("RAYSHOOT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    dir.join("spd/scenes").is_dir().then_some(dir)
}

/// The path of a reference NFF file such as `balls4`, or `None` after
/// printing why the caller skips.
pub fn reference_scene(name: &str) -> Option<PathBuf> {
    match shared_dir() {
        Some(d) => Some(d.join("spd/scenes").join(format!("{name}.nff"))),
        None => {
            eprintln!(
                "SKIPPED: reference scenes not found (set RAYSHOOT_SHARED or put shared/ beside the checkout)"
            );
            None
        }
    }
}

/// The ten scenes of the paper's Table 1.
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

/// Rays from around a scene's box towards random points in it.
pub fn rays_for(scene: &Scene, n: usize) -> Vec<Ray> {
    let b = scene.bounds();
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let e = b.extent() * 1.5;
            let o = b.center() + (Vec3::new(rnd(), rnd(), rnd()) - 0.5) * e;
            let t = b.lo + Vec3::new(rnd(), rnd(), rnd()) * b.extent();
            Ray::new(
                o,
                t - o,
                1e-4,
                if rnd() < 0.5 { 1.0 } else { f32::INFINITY },
            )
        })
        .collect()
}
