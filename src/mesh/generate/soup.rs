//! `soup`: small random triangles scattered through the unit box, each on
//! vertices of its own, overlapping and crossing one another: no surface,
//! the case where no structure can separate the triangles well.

use crate::error::{try_vec, Result};

use super::super::Mesh;
use super::rng::Rng;

/// Exactly `triangles` triangles in [0, 1]^3, each within a cube of side
/// about three times the mean spacing of their centres (at most half the
/// box).
pub fn generate(triangles: usize, seed: u64) -> Result<Mesh> {
    let mut rng = Rng::new(seed);
    // Centres kept far enough in for every vertex to stay in the box.
    let half = (1.5 / (triangles as f64).cbrt()).min(0.25);
    let mut vertices = try_vec(3 * triangles, "the vertices")?;
    let mut tris = try_vec(triangles, "the triangles")?;
    for t in 0..triangles {
        let c = [0; 3].map(|_| rng.range(half, 1.0 - half));
        for _ in 0..3 {
            vertices.push([0, 1, 2].map(|k| (c[k] + rng.range(-half, half)) as f32));
        }
        let i = 3 * t as u32;
        tris.push([i, i + 1, i + 2]);
    }
    Ok(Mesh {
        vertices,
        triangles: tris,
    })
}
