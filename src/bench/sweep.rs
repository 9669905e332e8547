//! The triangle-mesh sweep: the SPD teapot at growing size factors, made a
//! pure triangle mesh (its triangles, and each square of the checkerboard
//! cut in two), from about a thousand to about a million triangles, log
//! spaced, to show how the cost per ray grows with N.

use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::spd::generate;
use crate::spd::nff::{Shape, View};

/// Triangles of the teapot mesh at size factor `n` (64 n^2 - 8 n
/// triangles, and n^2 squares cut in two).
pub fn triangles_at(n: u32) -> u64 {
    let n = n as u64;
    66 * n * n - 8 * n
}

/// Teapot size factors for about `points` meshes from about `min` to about
/// `max` triangles, log spaced; no size twice.
pub fn sizes(min: u64, max: u64, points: usize) -> Vec<u32> {
    let top = generate::max_size("teapot");
    let factor = |tris: f64| -> u32 { ((tris / 66.0).sqrt().round() as u32).clamp(1, top) };
    let (lo, hi) = (min.max(1) as f64, max.max(min.max(1)) as f64);
    let mut out: Vec<u32> = (0..points.max(1))
        .map(|k| {
            let f = if points > 1 {
                k as f64 / (points - 1) as f64
            } else {
                1.0
            };
            factor(lo * (hi / lo).powf(f))
        })
        .collect();
    out.dedup();
    out
}

/// The teapot at size factor `n` as a triangle mesh, and its view.
pub fn mesh(n: u32) -> Result<(Scene, Option<View>)> {
    let nff = generate::generate("teapot", n).map_err(Error::invalid)?;
    let mut xyz: Vec<[f32; 3]> = Vec::with_capacity(3 * triangles_at(n) as usize);
    let f = |p: &[f64; 3]| p.map(|x| x as f32);
    for obj in &nff.objects {
        let verts = match &obj.shape {
            Shape::Polygon { verts } | Shape::Patch { verts, .. } => verts,
            _ => continue,
        };
        // A fan: the teapot's polygons are triangles and convex squares.
        for k in 1..verts.len().saturating_sub(1) {
            let tri = [f(&verts[0]), f(&verts[k]), f(&verts[k + 1])];
            let t = crate::geometry::triangle::Triangle {
                v: tri.map(glam::Vec3::from),
            };
            if !t.is_degenerate() {
                xyz.extend_from_slice(&tri);
            }
        }
    }
    let idx: Vec<[u32; 3]> = (0..xyz.len() as u32 / 3)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    let mut scene = Scene::new();
    scene.add_triangles(&xyz, &idx)?;
    Ok((scene, nff.view))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_span_the_range() {
        let s = sizes(1_000, 1_000_000, 8);
        assert_eq!(s.len(), 8);
        assert!(triangles_at(s[0]) > 500 && triangles_at(s[0]) < 2_000);
        let last = triangles_at(*s.last().unwrap());
        assert!(last > 900_000 && last < 1_100_000, "{last}");
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn the_mesh_is_all_triangles() {
        let (scene, view) = mesh(3).unwrap();
        assert!(view.is_some());
        assert_eq!(scene.len() as u64, triangles_at(3));
        assert!(scene
            .primitives()
            .iter()
            .all(|p| matches!(p, crate::geometry::Primitive::Triangle(_))));
    }
}
