//! jacks: recursive jacks (by Alexander Enzmann).
//!
//! A jack is three perpendicular cylinders of radius 0.1 through its
//! centre, from -1 to 1 on each axis, with a sphere of radius 0.2 at each
//! of the six ends, all scaled by 0.75 to keep jacks apart. In each of the
//! eight octants of a jack sits a copy at half the size, centred at
//! (+-0.5, +-0.5, +-0.5) of the parent's frame, down to depth n:
//! (8^n - 1) / 7 jacks of 3 cylinders and 6 spheres. The whole thing is
//! turned by -30 degrees about x and then -20 degrees about y (in the
//! SPD's transformation stack, the later call acts first).
//!
//! The SPD writes these through its transformation stack, which for NFF
//! moves the end points and scales the radii by the x scale of the current
//! matrix; the same is done here.

use super::spdlib::*;
use crate::spd::nff::{NffScene, P3};

/// The x scale factor of a matrix: the length of its first row.
fn x_scale(m: &M4) -> f64 {
    let mut row = [m[0][0], m[0][1], m[0][2]];
    normalize(&mut row).abs()
}

fn jack(b: &mut Builder, tx: &M4) {
    let m = mul(&scale([0.75; 3]), tx);
    let s = x_scale(&m);
    let axes: [P3; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for a in axes {
        let base = transform_point([-a[0], -a[1], -a[2]], &m);
        let apex = transform_point(a, &m);
        b.cone(base, 0.1 * s, apex, 0.1 * s);
    }
    for c in [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, -1.0],
    ] {
        b.sphere(transform_point(c, &m), 0.2 * s);
    }
}

fn rec_jack(b: &mut Builder, tx: &M4, depth: u32, max_depth: u32) {
    jack(b, tx);
    if depth < max_depth {
        for i in [-0.5, 0.5] {
            for j in [-0.5, 0.5] {
                for k in [-0.5, 0.5] {
                    let m = mul(&translate([i, j, k]), tx);
                    let m = mul(&scale([0.5; 3]), &m);
                    rec_jack(b, &m, depth + 1, max_depth);
                }
            }
        }
    }
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("jacks", n) as usize);
    b.background([0.2, 0.05, 0.2]);
    b.view(
        [0.0, 0.0, -8.0],
        [0.0; 3],
        [0.0, 1.0, 0.0],
        25.0,
        0.001,
        [256, 256],
    );
    b.light([-10.0, 3.0, -20.0]);

    let tx = mul(&rotate(Axis::X, -30.0 * PI / 180.0), &identity());
    let tx = mul(&rotate(Axis::Y, -20.0 * PI / 180.0), &tx);
    // pink
    b.surface([0.737, 0.561, 0.561], 0.7, 0.7, 20.0, 0.0, 1.0);
    rec_jack(&mut b, &tx, 1, n);
    b.finish()
}
