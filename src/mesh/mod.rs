//! Triangle meshes from and to files, and the benchmark kinds of them.
//!
//! A [`Mesh`] is the plainest form a triangle scene takes: vertices and
//! index triples, the triangles in file order. The readers ([`obj`],
//! [`ply`]) refuse what they cannot read whole, naming the file and the
//! line, byte or face, and leave the checks of the coordinates to
//! [`Scene::add_triangles`], which refuses NaN and infinite ones and keeps
//! zero-area triangles for their ids. [`file`] picks the format and reads
//! or writes a whole file; [`generate`] makes the benchmark kinds from a
//! seed; [`export`] hands a scene's triangles and spheres back out.

pub mod export;
pub mod file;
pub mod generate;
pub mod obj;
pub mod ply;

#[cfg(test)]
mod tests;

use crate::error::{Error, Result, Status};
use crate::geometry::triangle::Triangle;
use crate::scene::Scene;

/// Vertices and triangles as index triples into them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    pub vertices: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// How many triangles have zero area (collinear or repeated vertices,
    /// as at the poles of a UV sphere): kept by the scene, never hit.
    pub fn zero_area_count(&self) -> usize {
        self.triangles
            .iter()
            .filter(|t| {
                let v = t.map(|i| self.vertices.get(i as usize).copied());
                match v {
                    [Some(a), Some(b), Some(c)] => Triangle {
                        v: [a.into(), b.into(), c.into()],
                    }
                    .is_degenerate(),
                    _ => false,
                }
            })
            .count()
    }

    /// Append the triangles to `scene`, ids in mesh order; returns the id
    /// of the first. Nothing is added on failure, and the message names
    /// `name` (the file) and the vertex or triangle.
    pub fn add_to(&self, scene: &mut Scene, name: &str) -> Result<u32> {
        scene
            .add_triangles(&self.vertices, &self.triangles)
            .map_err(|e| e.context(name))
    }
}

/// A file's content that is not a mesh, with where in it.
pub(crate) fn parse_error(message: impl Into<String>) -> Error {
    Error::new(Status::ErrParse, message)
}
