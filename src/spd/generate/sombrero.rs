//! sombrero: a height field of a damped ripple (by Alexander Enzmann).
//!
//! Heights cos(2 pi r) e^-r (r the distance from the axis) are sampled on a
//! w x w grid, w = 2^(n+4), and written as 2 (w-1)^2 triangles facing +y,
//! with x and z in [-4, 4] and the height added to y = -3. Two quirks of
//! the SPD are kept because they shape the geometry: the heights are
//! stored as single-precision floats, and they are sampled at steps of
//! 8 / w from -4 (so never at +4) while the vertices are spread over the
//! full [-4, 4] at steps of 8 / (w - 1). The ripple uses the SPD's
//! 3.14159265358 for pi.

use super::spdlib::*;
use crate::spd::nff::NffScene;

/// The height samples, row by row (row i is z, column j is x).
// 3.14159265358 is the SPD's truncated pi, kept for the heights' last bits
#[allow(clippy::approx_constant)]
fn heights(w: usize, x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<f32> {
    let (a, b, c) = (1.0, 1.0, 3.0);
    let two_pi_a = 2.0 * 3.14159265358 * a;
    let dx = (x1 - x0) / w as f64;
    let dy = (y1 - y0) / w as f64;
    let mut data = Vec::with_capacity(w * w);
    let mut y = y0;
    for _ in 0..w {
        let mut x = x0;
        for _ in 0..w {
            let r = (x * x + y * y).sqrt();
            data.push((c * (two_pi_a * r).cos() * (-b * r).exp() / 3.0) as f32);
            x += dx;
        }
        y += dy;
    }
    data
}

pub fn generate(n: u32) -> NffScene {
    let mut b = Builder::new(super::expected_count("sombrero", n) as usize);
    b.background(SKY_BLUE);
    b.view(
        [0.0, 5.0, -8.0],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        40.0,
        0.01,
        [512, 512],
    );
    b.light([10.0, 10.0, -10.0]);
    // shiny red
    b.surface([1.0, 0.1, 0.1], 0.8, 0.0, 40.0, 0.0, 1.0);

    let w = 32usize << (n - 1);
    let data = heights(w, -4.0, 4.0, -4.0, 4.0);
    let (x0, x1, y0, z0, z1) = (-4.0, 4.0, -3.0, -4.0, 4.0);
    let xd = (x1 - x0) / (w - 1) as f64;
    let zd = (z1 - z0) / (w - 1) as f64;
    let h = |i: usize, j: usize| data[i * w + j] as f64;
    for i in 0..w - 1 {
        for j in 0..w - 1 {
            let (xj, xj1) = (x0 + j as f64 * xd, x0 + (j + 1) as f64 * xd);
            let (zi, zi1) = (z0 + i as f64 * zd, z0 + (i + 1) as f64 * zd);
            let v0 = [xj, y0 + h(i, j), zi];
            let v1 = [xj1, y0 + h(i + 1, j + 1), zi1];
            let v2 = [xj1, y0 + h(i, j + 1), zi];
            b.polygon(&[v0, v1, v2]);
            b.polygon(&[v0, [xj, y0 + h(i + 1, j), zi1], v1]);
        }
    }
    b.finish()
}
