use std::sync::Arc;

use glam::Vec3;

use super::cone::Cone;
use super::polygon::Polygon;
use super::sphere::Sphere;
use super::triangle::Triangle;
use super::user::UserGeometry;
use super::{Aabb, Hit, Ray};

/// One object of a scene. The variant decides the bounds and the test; the
/// scene's ids index a `Vec<Primitive>`.
#[derive(Clone)]
pub enum Primitive {
    Triangle(Triangle),
    /// A triangle tested as Embree 3 tests it ([`super::moeller`]), for
    /// the Embree 3 shim.
    Moeller(Triangle),
    Sphere(Sphere),
    Polygon(Arc<Polygon>),
    Cone(Cone),
    User(Arc<dyn UserGeometry>, u32),
    /// A triangle or polygon of zero area (collinear or coincident
    /// vertices), with its vertices. It keeps its id, as Embree keeps such
    /// triangles, but bounds no surface, so it is never hit: its test
    /// answers no without arithmetic that rounding could turn into a hit,
    /// and the RSAs place it nowhere ([`Primitive::never_hit`]).
    ZeroArea(Arc<[Vec3]>),
}

impl std::fmt::Debug for Primitive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Primitive::Triangle(t) => t.fmt(f),
            Primitive::Moeller(t) => write!(f, "Moeller({:?})", t.v),
            Primitive::Sphere(s) => s.fmt(f),
            Primitive::Polygon(p) => write!(f, "Polygon({:?})", p.vertices()),
            Primitive::Cone(c) => c.fmt(f),
            Primitive::User(_, i) => write!(f, "User(index {i})"),
            Primitive::ZeroArea(v) => write!(f, "ZeroArea({v:?})"),
        }
    }
}

impl Primitive {
    pub fn bounds(&self) -> Aabb {
        match self {
            Primitive::Triangle(t) | Primitive::Moeller(t) => t.bounds(),
            Primitive::Sphere(s) => s.bounds(),
            Primitive::Polygon(p) => p.bounds(),
            Primitive::Cone(c) => c.bounds(),
            Primitive::User(g, i) => g.bounds(*i),
            Primitive::ZeroArea(v) => {
                let mut b = Aabb::EMPTY;
                for p in v.iter() {
                    b.grow(*p);
                }
                b
            }
        }
    }

    /// Whether no ray can hit this primitive whatever the test: builders
    /// leave such primitives out of their structures (a point or a segment
    /// for a box would only cost tests that never succeed).
    #[inline]
    pub fn never_hit(&self) -> bool {
        matches!(self, Primitive::ZeroArea(_))
    }

    /// The raw intersection test. Do not call it from an RSA: go through
    /// [`crate::stats::Ctx::test`], which counts it.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        match self {
            Primitive::Triangle(t) => t.intersect(ray),
            Primitive::Moeller(t) => super::moeller::intersect(t, ray),
            Primitive::Sphere(s) => s.intersect(ray),
            Primitive::Polygon(p) => p.intersect(ray),
            Primitive::Cone(c) => c.intersect(ray),
            Primitive::User(g, i) => {
                let h = g.intersect(*i, ray)?;
                // A callback's answer is trusted only inside the segment.
                (h.t > ray.tmin && h.t < ray.tmax).then_some(h)
            }
            Primitive::ZeroArea(_) => None,
        }
    }

    pub fn kind_name(&self) -> &'static str {
        match self {
            Primitive::Triangle(_) => "triangle",
            Primitive::Moeller(_) => "triangle (Embree's test)",
            Primitive::Sphere(_) => "sphere",
            Primitive::Polygon(_) => "polygon",
            Primitive::Cone(_) => "cone",
            Primitive::User(..) => "user",
            Primitive::ZeroArea(_) => "zero-area triangle or polygon",
        }
    }
}
