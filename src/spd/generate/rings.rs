//! rings: a pyramid of dodecahedral ring objects, seen from its apex.
//!
//! One object is six pentagonal rings through the edge midpoints of a
//! dodecahedron (the SPD's construction: a pentagon in the xy plane, five
//! copies turned about x by the dihedral-related angle
//! 2 acos(cos(60) / sin(36)) and then about z by odd multiples of 36
//! degrees), each ring five cylinders with a sphere at every corner, all of
//! radius 0.07412, so joints are exactly flush. Layer k (k = 1..n) of the
//! pyramid is a k x k square of objects at y = k / sin(22.5 degrees);
//! n(n+1)(2n+1)/6 objects of 30 spheres and 30 cylinders. A white backdrop
//! square, just wider than the 45 degree view, closes the scene behind.
//! Each ring gets its own `f` line in the SPD (six colours: RGB and their
//! complements).

use super::spdlib::*;
use crate::spd::nff::{NffScene, P3};

const SPREAD_OUT: f64 = 1.0;

/// The 30 ring corners, 5 per ring.
fn dodec(minor_radius: f64) -> [P3; 30] {
    let mut v = [[0.0; 3]; 30];
    let scale = 1.0 / (1.0 + minor_radius);
    for (i, v) in v.iter_mut().take(5).enumerate() {
        v[0] = scale * (i as f64 * 2.0 * PI / 5.0).cos();
        v[1] = scale * (i as f64 * 2.0 * PI / 5.0).sin();
        v[2] = 0.0;
    }
    let x_rotation = 2.0 * ((PI / 3.0).cos() / (PI / 5.0).sin()).acos();
    let xm = rotate(Axis::X, x_rotation);
    for p in 1..6 {
        let z_rotation = PI * (2.0 * (p - 1) as f64 + 1.0) / 5.0;
        let zm = rotate(Axis::Z, z_rotation);
        for i in 0..5 {
            let t = transform_point(v[i], &xm);
            v[5 * p + i] = transform_point(t, &zm);
        }
    }
    v
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("rings", n) as usize);
    let radius = 0.07412;
    let spread = 1.0 / (PI / 8.0).sin();
    let (y_diff, xz_diff) = if SPREAD_OUT <= spread {
        (spread / SPREAD_OUT, 1.0)
    } else {
        (1.0, SPREAD_OUT / spread)
    };

    b.background(SKY_BLUE);
    let from = [-1.0, -spread, 0.5];
    b.view(
        from,
        [from[0], from[1] + 1.0, from[2]],
        [0.0, 0.0, 1.0],
        45.0,
        1.0,
        [512, 512],
    );
    b.light([3.0, -spread, 3.0]);
    b.light([-4.0, -spread, 1.0]);
    b.light([2.0, -spread, -4.0]);

    // backdrop, white; just spans the 45 degree view + 1%
    b.surface([1.0, 1.0, 1.0], 1.0, 0.0, 0.0, 0.0, 0.0);
    let wy = y_diff * (n as f64 + 1.0);
    let wx = 1.01 * (wy - from[1]) * (PI / 8.0).tan();
    let wz = wx;
    b.polygon(&[
        [wx + from[0], wy, wz + from[2]],
        [-wx + from[0], wy, wz + from[2]],
        [-wx + from[0], wy, -wz + from[2]],
        [wx + from[0], wy, -wz + from[2]],
    ]);

    let ring_color: [P3; 6] = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
    ];
    let corners = dodec(radius);
    for depth in 0..n as i64 {
        let oy = y_diff * (depth + 1) as f64;
        for oz_i in 0..=depth {
            let oz = xz_diff * (2 * oz_i - depth) as f64;
            for ox_i in 0..=depth {
                let ox = xz_diff * (2 * ox_i - depth) as f64;
                let offset = [ox, oy, oz];
                for e in 0..30 {
                    let base = add(corners[e], offset);
                    let prev = if e % 5 == 0 {
                        b.surface(ring_color[e / 5], 0.5, 0.2, 37.0, 0.0, 0.0);
                        e + 4
                    } else {
                        e - 1
                    };
                    let apex = add(corners[prev], offset);
                    b.cone(base, radius, apex, radius);
                    b.sphere(base, radius);
                }
            }
        }
    }
    b.finish()
}
