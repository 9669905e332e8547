//! `hair`: blades of grass (or strands of hair) standing on a square
//! patch, each a chain of thin quads that bends over and narrows towards
//! its tip: long thin triangles, whose boxes are mostly empty, the case
//! that punishes structures built on bounding boxes.

use std::f64::consts::PI;

use crate::error::{try_vec, Result};

use super::super::Mesh;
use super::rng::Rng;

/// Quads along a strand.
pub const SEGMENTS: usize = 8;
/// The width of a strand at its root.
const WIDTH: f64 = 0.004;

/// The patch [0, 1]^2 at z = 0 (two triangles) and strands of 2 x
/// [`SEGMENTS`] triangles each, for about `triangles` triangles.
pub fn generate(triangles: usize, seed: u64) -> Result<Mesh> {
    let mut rng = Rng::new(seed);
    let strands = (triangles.saturating_sub(2) / (2 * SEGMENTS)).max(1);
    let per = 2 * (SEGMENTS + 1);
    let mut vertices = try_vec(4 + strands * per, "the vertices")?;
    let mut tris = try_vec(2 + strands * 2 * SEGMENTS, "the triangles")?;
    vertices.extend([
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    tris.extend([[0, 1, 2], [0, 2, 3]]);
    for s in 0..strands {
        let root = [rng.range(0.0, 1.0), rng.range(0.0, 1.0)];
        let height = rng.range(0.1, 0.25);
        let (sin_a, cos_a) = rng.range(0.0, 2.0 * PI).sin_cos();
        let lean = rng.range(0.1, 0.5) * height;
        // The blade's face turned towards where it leans.
        let side = [-sin_a, cos_a];
        for i in 0..=SEGMENTS {
            let t = i as f64 / SEGMENTS as f64;
            let bend = lean * t * t;
            let c = [root[0] + cos_a * bend, root[1] + sin_a * bend, height * t];
            let half = 0.5 * WIDTH * (1.0 - 0.8 * t);
            for sign in [-1.0, 1.0] {
                vertices.push([
                    (c[0] + sign * half * side[0]) as f32,
                    (c[1] + sign * half * side[1]) as f32,
                    c[2] as f32,
                ]);
            }
        }
        let base = (4 + s * per) as u32;
        for i in 0..SEGMENTS as u32 {
            let (l, r) = (base + 2 * i, base + 2 * i + 1);
            tris.push([l, r, l + 2]);
            tris.push([r, r + 2, l + 2]);
        }
    }
    Ok(Mesh {
        vertices,
        triangles: tris,
    })
}
