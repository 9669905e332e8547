//! balls: the sphereflake.
//!
//! A sphere of radius 0.5 at the origin sits on a 24 x 24 floor square.
//! Each sphere carries nine spheres of a third of its radius, touching it:
//! six around its "equator" and three above it, in the frame whose z axis
//! is the direction from the parent's centre to the sphere's. Recursion
//! depth is the size factor n, so there are (9^(n+1) - 1) / 8 spheres.
//!
//! The nine child directions are the SPD's: three unit vectors at 45
//! degrees, tilted about (1, -1, 0) by asin(2 / sqrt 6), then repeated at
//! 0, 120 and 240 degrees about z. A child's frame comes from rotating +z
//! onto its direction about their cross product. The SPD's 2021 fix is
//! kept: a direction within 1e-4 of straight down is turned by 180 degrees
//! about y instead of about an ill-defined axis (the older generator, which
//! produced `balls4_pre2021.nff`, turned 90 spheres differently).

use super::spdlib::*;
use crate::spd::nff::NffScene;

type C4 = [f64; 4];

/// The nine child directions (w = 0).
fn child_set() -> [C4; 9] {
    let dist = 1.0 / 2.0f64.sqrt();
    let mut trio: [C4; 3] = [
        [dist, dist, 0.0, 0.0],
        [dist, 0.0, -dist, 0.0],
        [0.0, dist, -dist, 0.0],
    ];
    let mut axis = [1.0, -1.0, 0.0];
    normalize(&mut axis);
    let mx = axis_rotate(axis, (2.0 / 6.0f64.sqrt()).asin());
    for t in trio.iter_mut() {
        *t = transform_coord(*t, &mx);
    }
    let mut set = [[0.0; 4]; 9];
    for s in 0..3 {
        let mx = rotate(Axis::Z, s as f64 * 2.0 * PI / 3.0);
        for v in 0..3 {
            set[s * 3 + v] = transform_coord(trio[v], &mx);
        }
    }
    set
}

/// Writes the sphere at `center` (w = radius) and, below depth 0, its nine
/// children; `dir` is the direction from the parent (w = radius ratio).
fn flake(b: &mut Builder, set: &[C4; 9], depth: u32, center: C4, dir: C4) {
    b.sphere([center[0], center[1], center[2]], center[3]);
    if depth == 0 {
        return;
    }
    let mx = if dir[2] >= 0.9999 {
        identity()
    } else if dir[2] <= -0.9999 {
        rotate(Axis::Y, PI)
    } else {
        let z = [0.0, 0.0, 1.0];
        let mut axis = cross(z, [dir[0], dir[1], dir[2]]);
        normalize(&mut axis);
        axis_rotate(axis, dot(z, [dir[0], dir[1], dir[2]]).acos())
    };
    let scale = center[3] * (1.0 + dir[3]);
    for s in set {
        let mut p = transform_coord(*s, &mx);
        p[0] = p[0] * scale + center[0];
        p[1] = p[1] * scale + center[1];
        p[2] = p[2] * scale + center[2];
        p[3] = center[3] * dir[3];
        let child_dir = [
            (p[0] - center[0]) / scale,
            (p[1] - center[1]) / scale,
            (p[2] - center[2]) / scale,
            dir[3],
        ];
        flake(b, set, depth - 1, p, child_dir);
    }
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("balls", n) as usize);
    let radius = 1.0;
    b.background(SKY_BLUE);
    b.view(
        [2.1, 1.3, 1.7],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        45.0,
        0.01,
        [512, 512],
    );
    b.light([4.0, 3.0, 2.0]);
    b.light([1.0, -4.0, 4.0]);
    b.light([-3.0, 1.0, 5.0]);

    // floor, beige
    b.surface([1.0, 0.75, 0.33], 0.8, 0.0, 0.0, 0.0, 1.0);
    let (x, y, z) = (12.0 * radius, 12.0 * radius, -radius / 2.0);
    b.polygon(&[[x, y, z], [-x, y, z], [-x, -y, z], [x, -y, z]]);

    // the mirrored spheres
    b.surface([1.0, 0.9, 0.7], 0.5, 0.5, 37.0, 0.0, 1.0);
    let set = child_set();
    flake(
        &mut b,
        &set,
        n,
        [0.0, 0.0, 0.0, radius / 2.0],
        [0.0, 0.0, 1.0, 1.0 / 3.0],
    );
    b.finish()
}
