//! gears: an n x n x n array of meshed gears above a reflective floor.
//!
//! Each gear is a closed solid: a top and a bottom face, both one concave
//! polygon of 144 vertices (36 teeth of 4 outline points), and 144
//! rectangular walls joining them, all facing outwards: 146 n^3 polygons
//! plus the 4 x 4 ground square. Neighbouring gears are turned by half a
//! tooth so that they mesh, and their outer radius is 0.995 of the spacing
//! so that meshing teeth never touch. Every fifth gear (by the SPD's
//! `(4 ix + 2 iy + iz) mod 5` rule) is transparent (T 0.8, ior 1.1); the
//! others are opaque. Gear colours are the SPD's pseudo-random fractions.
//!
//! The bottom face runs its outline the other way round (negated angles),
//! which makes it face down; the first three vertices of both faces form a
//! convex corner, as the SPD promises.

use super::spdlib::*;
use crate::spd::nff::{NffScene, P3};

const TEETH: usize = 36;
const OUTER_EDGE_RATIO: f64 = 0.995;
const INNER_EDGE_RATIO: f64 = 0.9;
const EDGE_DIFF: f64 = 1.0 - INNER_EDGE_RATIO;
const DEPTH_RATIO: f64 = 0.1;

/// The four outline points of one tooth.
fn tooth(gear_angle: f64, tooth_angle: f64, center: P3, outer: P3, inner: P3, out: &mut [P3]) {
    let pts = [
        (gear_angle - 0.19 * tooth_angle, outer),
        (gear_angle + 0.19 * tooth_angle, outer),
        (gear_angle + 0.3 * tooth_angle, inner),
        (gear_angle + 0.7 * tooth_angle, inner),
    ];
    for (o, (a, p)) in out.iter_mut().zip(pts) {
        *o = add(transform_vector(p, &rotate(Axis::Z, a)), center);
    }
}

fn gear(
    b: &mut Builder,
    center: P3,
    offset_angle: f64,
    outer_r: f64,
    inner_r: f64,
    thickness: f64,
) {
    let mut outer = [outer_r, 0.0, 0.0];
    let mut inner = [inner_r, 0.0, 0.0];
    let tooth_angle = 2.0 * PI / TEETH as f64;
    let mut pts = [[0.0; 3]; 4 * TEETH];

    // top face
    for t in 0..TEETH {
        let a = offset_angle + 2.0 * PI * t as f64 / TEETH as f64;
        tooth(
            a,
            tooth_angle,
            center,
            outer,
            inner,
            &mut pts[t * 4..t * 4 + 4],
        );
    }
    b.polygon(&pts);

    // walls
    for k in 0..4 * TEETH {
        let next = (k + 1) % (4 * TEETH);
        let mut side = [pts[k], pts[k], pts[next], pts[next]];
        side[1][2] -= thickness;
        side[2][2] -= thickness;
        b.polygon(&side);
    }

    // bottom face
    outer[2] = -thickness;
    inner[2] = -thickness;
    for t in 0..TEETH {
        let a = offset_angle - 2.0 * PI * t as f64 / TEETH as f64;
        tooth(
            a,
            -tooth_angle,
            center,
            outer,
            inner,
            &mut pts[t * 4..t * 4 + 4],
        );
    }
    b.polygon(&pts);
}

/// C's `FRACTION`: the part after the point (by truncation).
fn fraction(a: f64) -> f64 {
    a - (a as i32) as f64
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("gears", n) as usize);
    b.background(SKY_BLUE);
    b.view(
        [-1.1, -2.1, 2.6],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        45.0,
        1.0,
        [512, 512],
    );
    b.light([2.0, 4.0, 4.0]);
    b.light([-2.0, 4.0, 3.0]);
    b.light([2.0, -2.5, 2.5]);
    b.light([-1.0, -4.0, 2.0]);
    // just behind the eye
    b.light([-1.111, -2.121, 2.626]);

    // ground, off white and reflective
    b.surface([1.0, 0.85, 0.7], 0.3, 0.6, 37.0, 0.0, 0.0);
    b.polygon(&[
        [2.0, 2.0, 0.0],
        [-2.0, 2.0, 0.0],
        [-2.0, -2.0, 0.0],
        [2.0, -2.0, 0.0],
    ]);

    let sf = n as f64;
    let outer_radius = 1.0 / (sf - (n as f64 - 1.0) * EDGE_DIFF / 2.0);
    let zero = [-1.0 + outer_radius, -1.0 + outer_radius, 1.0];
    let offset = [
        outer_radius * (2.0 - EDGE_DIFF),
        outer_radius * (2.0 - EDGE_DIFF),
        -1.0 / sf,
    ];
    let n = n as i64;
    for iz in 0..n {
        let cz = zero[2] + iz as f64 * offset[2];
        for iy in 0..n {
            let cy = zero[1] + iy as f64 * offset[1];
            for ix in 0..n {
                let cx = zero[0] + ix as f64 * offset[0];
                let mut c = [
                    0.01 + fraction((ix * 3 + iy * 2 + iz + 1) as f64 * 5.0 / 7.0),
                    0.01 + fraction((iy * 3 + iz * 2 + ix + 1) as f64 * 3.0 / 7.0),
                    0.01 + fraction((iz * 3 + ix * 2 + iy + 1) as f64 * 2.0 / 7.0),
                ];
                let s = if c[0] > c[1] { c[0] } else { c[1] };
                let s = if s > c[2] { s } else { c[2] };
                c = [c[0] / s, c[1] / s, c[2] / s];
                if (ix * 4 + iy * 2 + iz) % 5 == 0 {
                    b.surface(c, 0.2, 0.0, 0.0, 0.8, 1.1);
                } else {
                    b.surface(c, 1.0, 0.0, 0.0, 0.0, 0.0);
                }
                let angle = PI * ((ix + iy + iz) % 2) as f64 / TEETH as f64;
                let thickness = DEPTH_RATIO.min(1.0 / (2.0 * sf));
                gear(
                    &mut b,
                    [cx, cy, cz],
                    angle,
                    OUTER_EDGE_RATIO * outer_radius,
                    (1.0 - EDGE_DIFF) * outer_radius,
                    thickness,
                );
            }
        }
    }
    b.finish()
}
