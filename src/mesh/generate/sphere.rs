//! `sphere`: a bumpy UV sphere, closed, the scanned-like mesh whose poles
//! hold zero-area triangles; and the UV sphere that `stadium` and `copies`
//! are made of.
//!
//! Each pole is a ring of vertices at one point, as a UV sphere written
//! out by a modeller has it, so that the first triangle of each quad
//! around a pole has two equal vertices: 2 x segments zero-area triangles,
//! kept (the scene keeps them for their ids, never hits them).

use std::f64::consts::PI;

use crate::error::{try_vec, Result};

use super::super::Mesh;
use super::noise::Noise;

/// How far the bumps move the surface, relative to the radius.
const BUMP: f64 = 0.08;

/// Rings and segments for about `triangles` triangles (2 per quad), about
/// two segments a ring: of the ring counts next to that ratio's, the one
/// whose product comes nearest.
pub fn grid_for(triangles: usize) -> (usize, usize) {
    let t = triangles as f64;
    let r0 = (t / 4.0).sqrt().round() as usize;
    (r0.saturating_sub(1)..=r0 + 1)
        .map(|r| {
            let r = r.max(2);
            (r, ((t / (2 * r) as f64).round() as usize).max(3))
        })
        .min_by_key(|&(r, s)| (2 * r * s).abs_diff(triangles))
        .unwrap_or((2, 3))
}

/// A bumpy sphere of radius 1 about the origin, of about `triangles`
/// triangles.
pub fn generate(triangles: usize, seed: u64) -> Result<Mesh> {
    let (rings, segments) = grid_for(triangles);
    bumpy(rings, segments, [0.0; 3], 1.0, seed)
}

/// A UV sphere of `rings` x `segments` quads about `center`, its radius
/// `radius` times 1 plus the bumps of `seed`'s noise along each direction.
pub fn bumpy(
    rings: usize,
    segments: usize,
    center: [f64; 3],
    radius: f64,
    seed: u64,
) -> Result<Mesh> {
    let noise = Noise::new(seed);
    let mut vertices = try_vec((rings + 1) * segments, "the vertices")?;
    for r in 0..=rings {
        // The poles exactly on the axis, each a ring of equal vertices.
        let (sin_t, cos_t) = match r {
            0 => (0.0, 1.0),
            _ if r == rings => (0.0, -1.0),
            _ => (PI * r as f64 / rings as f64).sin_cos(),
        };
        for s in 0..segments {
            let (sin_p, cos_p) = (2.0 * PI * s as f64 / segments as f64).sin_cos();
            let dir = [sin_t * cos_p, sin_t * sin_p, cos_t];
            let bump = 1.0 + BUMP * noise.fractal(dir.map(|d| d * 4.0), 4);
            let at = [0, 1, 2].map(|k| (center[k] + dir[k] * radius * bump) as f32);
            vertices.push(at);
        }
    }
    let mut triangles = try_vec(2 * rings * segments, "the triangles")?;
    let index = |r: usize, s: usize| (r * segments + s % segments) as u32;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (index(r, s), index(r, s + 1));
            let (c, d) = (index(r + 1, s), index(r + 1, s + 1));
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    Ok(Mesh {
        vertices,
        triangles,
    })
}
