//! `stadium`: the teapot in a stadium. Two huge ground triangles, a
//! thousand times the size of a finely tessellated small object (a bumpy
//! sphere) standing on them: nearly all the triangles in a tiny part of
//! the scene's box, which defeats uniform subdivision.

use crate::error::{try_reserve, Result};

use super::super::Mesh;
use super::sphere;

/// Half the side of the ground square, the object's radius being 1.
pub const GROUND: f32 = 1000.0;

/// The ground (two triangles) and a bumpy sphere of radius 1 above its
/// centre, for about `triangles` triangles.
pub fn generate(triangles: usize, seed: u64) -> Result<Mesh> {
    let (rings, segments) = sphere::grid_for(triangles.saturating_sub(2));
    let mut mesh = sphere::bumpy(rings, segments, [0.0, 0.0, 1.2], 1.0, seed)?;
    let base = mesh.vertices.len() as u32;
    let g = GROUND;
    try_reserve(&mut mesh.vertices, 4, "the vertices")?;
    mesh.vertices
        .extend([[-g, -g, 0.0], [g, -g, 0.0], [g, g, 0.0], [-g, g, 0.0]]);
    try_reserve(&mut mesh.triangles, 2, "the triangles")?;
    mesh.triangles
        .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    Ok(mesh)
}
