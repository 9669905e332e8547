//! teapot: the Utah teapot on a checkerboard.
//!
//! Each of the 32 Bezier patches ([`super::teapot_data`]) is evaluated on
//! an (n+1) x (n+1) grid of parameter values, and each of its n x n cells
//! becomes two triangles with vertex normals (`pp`); the n x n board of
//! squares on z = 0 spans [-4, 4]^2, written as all white squares, then
//! all grey ones. Positions and tangents come from the power basis times
//! the Bezier matrix times the control points (the SPD's brute-force
//! evaluation), the normal is (dP/dt x dP/ds) normalised.
//!
//! The lid knob and the bottom centre are cusps where a patch edge
//! collapses to a point on the z axis: a triangle with two vertices there
//! (within 1e-4 of the axis) is degenerate and left out (n per patch on 8
//! patches, hence 64 n^2 - 8 n triangles), and a triangle with one such
//! vertex gets the normal (0, 0, 1) at the lid or (0, 0, -1) at the bottom
//! there, where the tangents vanish.

use super::spdlib::*;
use super::teapot_data::{PATCHES, VERTS};
use crate::spd::nff::{NffScene, P3};

/// The Bezier basis matrix.
const MS: M4 = [
    [-1.0, 3.0, -3.0, 1.0],
    [3.0, -6.0, 3.0, 0.0],
    [-3.0, 3.0, 0.0, 0.0],
    [1.0, 0.0, 0.0, 0.0],
];

fn dot4(a: [f64; 4], b: [f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Point and normal at (s, t) of a patch given its M G M^T matrices.
fn eval(mgm: &[M4; 3], s: f64, t: f64) -> (P3, P3) {
    let (mut sp, mut tp, mut dsp, mut dtp) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    let (mut sval, mut tval, mut dsval, mut dtval) = (1.0, 1.0, 0.0, 0.0);
    for p in (0..4).rev() {
        sp[p] = sval;
        tp[p] = tval;
        sval *= s;
        tval *= t;
        if p == 3 {
            dsp[p] = 0.0;
            dtp[p] = 0.0;
            dsval = 1.0;
            dtval = 1.0;
        } else {
            dsp[p] = dsval * (3 - p) as f64;
            dtp[p] = dtval * (3 - p) as f64;
            dsval *= s;
            dtval *= t;
        }
    }
    let (mut v, mut sdir, mut tdir) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for i in 0..3 {
        let c = transform_coord(sp, &mgm[i]);
        v[i] = dot4(c, tp);
        sdir[i] = dot4(transform_coord(dsp, &mgm[i]), tp);
        tdir[i] = dot4(c, dtp);
    }
    let mut n = cross(tdir, sdir);
    normalize(&mut n);
    (v, n)
}

/// False for a triangle with more than one vertex on the z axis; fixes
/// the normal of a single vertex there.
fn check_cusp(v: &[P3; 3], n: &mut [P3; 3]) -> bool {
    let on_axis = |p: &P3| p[0].abs() <= 0.0001 && p[1].abs() <= 0.0001;
    let count = v.iter().filter(|p| on_axis(p)).count();
    if count > 1 {
        return false;
    }
    if let Some(k) = v.iter().position(on_axis) {
        n[k] = if v[k][2] > 1.5 {
            [0.0, 0.0, 1.0]
        } else {
            [0.0, 0.0, -1.0]
        };
    }
    true
}

fn teapot(b: &mut Builder, n: u32) {
    b.surface([1.0, 0.5, 0.1], 0.75, 0.25, 37.0, 0.0, 0.0);
    let mst = transpose(&MS);
    let nf = n as f64;
    for patch in &PATCHES {
        let mut mgm = [[[0.0; 4]; 4]; 3];
        for (i, m) in mgm.iter_mut().enumerate() {
            let mut g = [[0.0; 4]; 4];
            for r in 0..4 {
                for c in 0..4 {
                    g[r][c] = VERTS[patch[r][c] as usize][i];
                }
            }
            *m = mul(&mul(&MS, &g), &mst);
        }
        for ss in 0..n {
            for ts in 0..n {
                for tri in 0..2 {
                    let mut v = [[0.0; 3]; 3];
                    let mut nrm = [[0.0; 3]; 3];
                    for k in 0..3 {
                        let corner = (k + tri * 2) % 4;
                        let s = (ss + u32::from(corner / 2 != 0)) as f64 / nf;
                        let t = (ts + u32::from(corner % 3 != 0)) as f64 / nf;
                        (v[k], nrm[k]) = eval(&mgm, s, t);
                    }
                    if check_cusp(&v, &mut nrm) {
                        b.patch(&v, &nrm);
                    }
                }
            }
        }
    }
}

/// One board square: vertices 0 and 3 at the low x, 0 and 1 at the low y.
fn square(n: u32, ss: u32, ts: u32) -> [P3; 4] {
    let mut v = [[0.0; 3]; 4];
    for (i, v) in v.iter_mut().enumerate() {
        let sx = ss + u32::from(i % 3 != 0);
        let ty = ts + u32::from(i / 2 != 0);
        v[0] = 4.0 * (2.0 * sx as f64 / n as f64 - 1.0);
        v[1] = 4.0 * (2.0 * ty as f64 / n as f64 - 1.0);
        v[2] = 0.0;
    }
    v
}

fn checkerboard(b: &mut Builder, n: u32) {
    for (color, odd) in [([1.0, 1.0, 1.0], 1), ([0.5, 0.5, 0.5], 0)] {
        b.surface(color, 0.5, 0.5, 30.0, 0.0, 0.0);
        for ss in 0..n {
            for ts in 0..n {
                if (ss + ts) % 2 == odd {
                    b.polygon(&square(n, ss, ts));
                }
            }
        }
    }
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("teapot", n) as usize);
    b.background(SKY_BLUE);
    b.view(
        [4.86, 7.2, 5.4],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        45.0,
        1.0,
        [512, 512],
    );
    b.light([-3.1, 9.8, 12.1]);
    b.light([11.3, 5.1, 8.8]);
    checkerboard(&mut b, n);
    teapot(&mut b, n);
    b.finish()
}
