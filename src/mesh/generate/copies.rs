//! `copies`: one small mesh many times, a thousand bumpy spheres on a
//! jittered grid in the unit box: the instanced scene flattened, many
//! small separate clusters.

use crate::error::{try_vec, Result};

use super::super::Mesh;
use super::rng::Rng;
use super::sphere;

/// The copies when there are triangles enough for them.
pub const COPIES: usize = 1000;
/// The fewest triangles of one copy.
const MIN_PER_COPY: usize = 128;

/// `COPIES` copies (fewer for small counts) of one bumpy sphere, for
/// about `triangles` triangles.
pub fn generate(triangles: usize, seed: u64) -> Result<Mesh> {
    let copies = (triangles / MIN_PER_COPY).clamp(1, COPIES);
    let side = (copies as f64).cbrt().ceil() as usize;
    let (rings, segments) = sphere::grid_for(triangles / copies);
    let cell = 1.0 / side as f64;
    let one = sphere::bumpy(rings, segments, [0.0; 3], 0.3 * cell, seed)?;
    let mut rng = Rng::new(seed ^ 0xC0_7135);
    let mut vertices = try_vec(copies * one.vertices.len(), "the vertices")?;
    let mut tris = try_vec(copies * one.triangles.len(), "the triangles")?;
    for k in 0..copies {
        let (i, j, l) = (k % side, (k / side) % side, k / (side * side));
        let at = [i, j, l].map(|c| (c as f64 + 0.5 + rng.range(-0.15, 0.15)) * cell);
        let base = vertices.len() as u32;
        vertices.extend(
            one.vertices
                .iter()
                .map(|v| [0, 1, 2].map(|c| (v[c] as f64 + at[c]) as f32)),
        );
        tris.extend(one.triangles.iter().map(|t| t.map(|x| x + base)));
    }
    Ok(Mesh {
        vertices,
        triangles: tris,
    })
}
