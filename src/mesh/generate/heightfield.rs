//! `heightfield`: a noisy terrain, a regular grid over the unit square
//! with heights of fractal noise: the mesh of a landscape, big and flat,
//! whose rays from above stop on the first hill.

use crate::error::{try_vec, Result};

use super::super::Mesh;
use super::noise::Noise;

/// The height of the highest hill over the unit square.
const RELIEF: f64 = 0.25;

/// A grid of n x n cells, two triangles each, for about `triangles`
/// triangles; z is up.
pub fn generate(triangles: usize, seed: u64) -> Result<Mesh> {
    let n = ((triangles as f64 / 2.0).sqrt().round() as usize).max(1);
    let noise = Noise::new(seed);
    let mut vertices = try_vec((n + 1) * (n + 1), "the vertices")?;
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            let z = RELIEF * 0.5 * (1.0 + noise.fractal([4.0 * x, 4.0 * y, 0.5], 6));
            vertices.push([x as f32, y as f32, z as f32]);
        }
    }
    let mut tris = try_vec(2 * n * n, "the triangles")?;
    let index = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            let (a, b) = (index(i, j), index(i + 1, j));
            let (c, d) = (index(i, j + 1), index(i + 1, j + 1));
            tris.push([a, b, d]);
            tris.push([a, d, c]);
        }
    }
    Ok(Mesh {
        vertices,
        triangles: tris,
    })
}
