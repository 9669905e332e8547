//! A scene's geometry handed back out as plain arrays, so that another ray
//! tracer can be given exactly what an RSA here is built over.
//!
//! Triangles come as they were added, zero-area ones included (they keep
//! their ids here too). A polygon comes as the triangles Embree gets of it
//! ([`pieces`]), each carrying the polygon's id; a polygon of zero area as
//! a fan of zero-area triangles from its first vertex, so that its id is
//! there as a triangle's is. Spheres come as centre and radius. Cones and
//! the application's own objects have no such form and are left out.

use crate::geometry::triangulate::pieces;
use crate::geometry::{Primitive, Vec3};
use crate::scene::Scene;

/// Call `f(id, [v0, v1, v2])` for each triangle of the scene's triangles
/// and polygons, in id order.
pub fn triangles(scene: &Scene, mut f: impl FnMut(u32, [Vec3; 3])) {
    for (id, p) in scene.primitives().iter().enumerate() {
        let id = id as u32;
        match p {
            Primitive::Triangle(t) | Primitive::Moeller(t) => f(id, t.v),
            Primitive::Polygon(poly) => match poly.triangles() {
                Some(ts) => ts.iter().for_each(|t| f(id, *t)),
                None => pieces(poly).into_iter().for_each(|t| f(id, t)),
            },
            Primitive::ZeroArea(v) => {
                for i in 1..v.len().saturating_sub(1) {
                    f(id, [v[0], v[i], v[i + 1]]);
                }
            }
            Primitive::Sphere(_) | Primitive::Cone(_) | Primitive::User(..) => {}
        }
    }
}

/// Call `f(id, [cx, cy, cz, r])` for each sphere, in id order.
pub fn spheres(scene: &Scene, mut f: impl FnMut(u32, [f32; 4])) {
    for (id, p) in scene.primitives().iter().enumerate() {
        if let Primitive::Sphere(s) = p {
            f(id as u32, [s.center.x, s.center.y, s.center.z, s.radius]);
        }
    }
}
