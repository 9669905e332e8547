//! mount: a fractal mountain with four glass spheres.
//!
//! Carpenter's midpoint subdivision on a square grid over [-1, 1]^2: each
//! square gets heights at its edge midpoints and centre, the average of
//! its corners plus a Gaussian offset scaled by the square's size and the
//! roughness of fractal dimension 2.2, until 2^n x 2^n cells remain, each
//! written as two triangles facing +z (2 * 4^n triangles). Above it, a
//! pyramid of four touching glass spheres of radius 0.17.
//!
//! The offsets come from the SPD's portable Gaussian generator seeded by
//! the SPD's original hash of the grid position. That hash is known to be
//! poor (the mountain repeats itself), but it is the one the comparison
//! scenes were made with, so it is reproduced exactly, including its shifts
//! of a 64-bit `unsigned long` by `23 - n`, `15 - n` and `7 - n` bits; for
//! n > 7 those counts are negative, which C leaves undefined and x86-64
//! takes modulo 64, as is done here. The SPD's optional better hash is not
//! provided.

use super::spdlib::*;
use crate::spd::nff::NffScene;

const FRACTAL_DIMENSION: f64 = 2.2;
const MOUNTAIN_NO: i64 = 21;
const X_CORNER: f64 = -1.0;
const Y_CORNER: f64 = -1.0;
const WIDTH: f64 = 2.0;

/// The SPD's original (faulty) hash of a grid position.
fn hash_rand(a: i64, b: i64, c: u32) -> i64 {
    let (a, b) = (a as u64, b as u64);
    let c = c as i64;
    let shl = |v: u64, k: i64| v.wrapping_shl(k as u32);
    ((shl(a, 23 - c)
        .wrapping_add(shl(b, 15 - c))
        .wrapping_add(shl(a, 7 - c)))
        & 0xffff) as i64
}

/// The SPD's portable Gaussian deviate (Numerical Recipes' GASDEV on a
/// small linear congruential generator) for a seed.
fn gauss_rand(seed: i64) -> f64 {
    const M1: i64 = 134456;
    const IA1: i64 = 8121;
    const IC1: i64 = 28411;
    let mut ix2 = seed;
    loop {
        let ix1 = (IC1 + ix2 * IA1) % M1;
        ix2 = (IC1 + ix1 * IA1) % M1;
        let v1 = ix1 as f64 * 2.0 * 1.0 / M1 as f64 - 1.0;
        let v2 = ix2 as f64 * 2.0 * 1.0 / M1 as f64 - 1.0;
        let r = v1 * v1 + v2 * v2;
        if r < 1.0 {
            if r == 0.0 {
                // the C code would produce NaN here; no SPD seed gets here
                return 0.0;
            }
            let fac = (-2.0 * r.ln() / r).sqrt();
            return v1 * fac;
        }
    }
}

struct Mountain<'a> {
    b: &'a mut Builder,
    fnum_pts: f64,
    size_factor: u32,
    roughness: f64,
}

impl Mountain<'_> {
    fn z_rand(&self, x: i64, y: i64) -> f64 {
        gauss_rand(MOUNTAIN_NO + hash_rand(x, y, self.size_factor))
    }

    // 1.4142136 is the SPD's rounded sqrt(2); the exact one would move the
    // mountain in the last digits
    #[allow(clippy::too_many_arguments, clippy::approx_constant)]
    fn grow(&mut self, width: i64, ll_x: i64, ll_y: i64, ll: f64, lr: f64, ur: f64, ul: f64) {
        if width == 1 {
            let f = self.fnum_pts;
            let l_fx = X_CORNER + ll_x as f64 * WIDTH / f;
            let r_fx = X_CORNER + (ll_x + 1) as f64 * WIDTH / f;
            let l_fy = Y_CORNER + ll_y as f64 * WIDTH / f;
            let u_fy = Y_CORNER + (ll_y + 1) as f64 * WIDTH / f;
            let corner = [
                [l_fx, l_fy, ll],
                [r_fx, l_fy, lr],
                [r_fx, u_fy, ur],
                [l_fx, u_fy, ul],
            ];
            for tri in 0..2 {
                let mut t = [[0.0; 3]; 3];
                for (v, t) in t.iter_mut().enumerate() {
                    *t = corner[(v + tri * 2) % 4];
                }
                self.b.polygon(&t);
            }
        } else {
            let half = width >> 1;
            let hside_length = half as f64 * WIDTH / self.fnum_pts;
            let rise = hside_length * self.roughness;
            let lower = (ll + lr) / 2.0 + rise * self.z_rand(ll_x + half, ll_y);
            let right = (lr + ur) / 2.0 + rise * self.z_rand(ll_x + width, ll_y + half);
            let upper = (ur + ul) / 2.0 + rise * self.z_rand(ll_x + half, ll_y + width);
            let left = (ul + ll) / 2.0 + rise * self.z_rand(ll_x, ll_y + half);
            let middle = (ll + lr + ur + ul) / 4.0
                + 1.4142136 * rise * self.z_rand(ll_x + half, ll_y + half);
            self.grow(half, ll_x, ll_y, ll, lower, middle, left);
            self.grow(half, ll_x + half, ll_y, lower, lr, right, middle);
            self.grow(half, ll_x + half, ll_y + half, middle, right, ur, upper);
            self.grow(half, ll_x, ll_y + half, left, middle, upper, ul);
        }
    }
}

/// The pyramid of four spheres: one on top, three around below it.
fn spheres(b: &mut Builder, center: [f64; 4]) {
    let mut axis = [1.0, 1.0, 0.0];
    normalize(&mut axis);
    let angle = (-1.0f64 / 3.0).acos();
    let pt = [0.0, 0.0, center[3] * (3.0f64 / 2.0).sqrt()];
    b.sphere(add([center[0], center[1], center[2]], pt), center[3]);
    let new_pt = transform_vector(pt, &axis_rotate(axis, angle));
    for i in 0..3 {
        let mx = rotate(Axis::Z, i as f64 * 2.0 * PI / 3.0);
        let s = add(
            transform_vector(new_pt, &mx),
            [center[0], center[1], center[2]],
        );
        b.sphere(s, center[3]);
    }
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("mount", n) as usize);
    b.background(SKY_BLUE);
    b.view(
        [-1.6, 1.6, 1.7],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        45.0,
        0.01,
        [512, 512],
    );
    b.light([-100.0, -100.0, 100.0]);

    // clear crystal spheres
    b.surface([1.0, 1.0, 1.0], 0.1, 0.1, 6.7, 0.9, 1.5);
    spheres(&mut b, [-0.8, 0.8, 1.0, 0.17]);

    // grey mountain
    b.surface([0.5, 0.45, 0.35], 1.0, 0.0, 0.0, 0.0, 0.0);
    let num_pts: i64 = 1 << n;
    let ratio = 2.0 / (2.0f64.ln() / (FRACTAL_DIMENSION - 1.0)).exp();
    let roughness = (ratio * ratio - 1.0).sqrt();
    let mut m = Mountain {
        b: &mut b,
        fnum_pts: num_pts as f64,
        size_factor: n,
        roughness,
    };
    m.grow(num_pts, 0, 0, 0.0, 0.0, 0.0, 0.0);
    b.finish()
}
