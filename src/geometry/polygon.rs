//! Planar polygons with any number of vertices, convex or concave (the gear
//! faces of gears4 are concave 144-gons, where a fan from vertex 0 would be
//! wrong): plane intersection, then an even-odd crossings test in the plane
//! projected along the normal's dominant axis.

use std::sync::OnceLock;

use glam::{DVec2, DVec3, Vec3};

use super::{Aabb, Hit, Ray, NO_HIT};

#[derive(Debug, Clone)]
pub struct Polygon {
    verts: Vec<Vec3>,
    /// The triangles of a simple polygon ([`Polygon::triangles`]),
    /// computed when first asked.
    triangles: OnceLock<Option<Vec<[Vec3; 3]>>>,
    /// Newell normal: the front normal, whatever the vertex count.
    normal: DVec3,
    /// The two axes kept by the projection.
    axes: (usize, usize),
    proj: Vec<DVec2>,
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
}

/// Two polygons are equal when their vertices are (all else follows
/// from them).
impl PartialEq for Polygon {
    fn eq(&self, o: &Polygon) -> bool {
        self.verts == o.verts
    }
}

impl Polygon {
    /// A polygon from its vertices, `Ok(None)` when they bound no area
    /// (all collinear or coincident: such a polygon can never be hit), or
    /// why they do not make one.
    ///
    /// The plane comes from Newell's normal, which is the front normal of
    /// a simple polygon; a self-intersecting one (a bow tie) can have a
    /// Newell normal of zero or next to zero, its lobes cancelling, and
    /// then the plane comes from the widest triangle of its vertices
    /// instead. The even-odd test answers either kind exactly.
    pub fn new(verts: Vec<Vec3>) -> Result<Option<Polygon>, String> {
        if verts.len() < 3 {
            return Err(format!("has {} vertices (at least 3 needed)", verts.len()));
        }
        if let Some(i) = verts.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} is NaN or infinite"));
        }
        let dv: Vec<DVec3> = verts.iter().map(|v| v.as_dvec3()).collect();
        let mut newell = DVec3::ZERO;
        for i in 0..dv.len() {
            let (a, b) = (dv[i], dv[(i + 1) % dv.len()]);
            newell += DVec3::new(
                (a.y - b.y) * (a.z + b.z),
                (a.z - b.z) * (a.x + b.x),
                (a.x - b.x) * (a.y + b.y),
            );
        }
        let wide = widest_triangle(&dv);
        if wide == DVec3::ZERO {
            return Ok(None);
        }
        let normal = if newell.length() > 1e-6 * wide.length() {
            newell
        } else if newell.dot(wide) < 0.0 {
            -wide
        } else {
            wide
        };
        let len = normal.length();
        if !len.is_finite() {
            return Err("has coordinates too large for its plane to be computed".into());
        }
        let nn = normal / len;
        let origin = dv[0];
        let offset = nn.dot(origin);
        let size = dv
            .iter()
            .map(|p| (*p - origin).length())
            .fold(0.0f64, f64::max);
        let off_plane = dv
            .iter()
            .map(|p| (nn.dot(*p) - offset).abs())
            .fold(0.0f64, f64::max);
        if off_plane > 1e-4 * size {
            return Err(format!(
                "is not planar (a vertex lies {off_plane:e} off the plane, polygon size {size:e})"
            ));
        }
        let a = nn.abs();
        let drop = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let axes = ((drop + 1) % 3, (drop + 2) % 3);
        let proj = dv
            .iter()
            .map(|p| DVec2::new(p[axes.0], p[axes.1]))
            .collect();
        let e1 = (dv[1] - dv[0]).normalize();
        let e2 = nn.cross(e1);
        Ok(Some(Polygon {
            verts,
            triangles: OnceLock::new(),
            normal,
            axes,
            proj,
            origin,
            e1,
            e2,
        }))
    }

    pub fn vertices(&self) -> &[Vec3] {
        &self.verts
    }

    /// The triangles that cover a simple polygon exactly, as Embree and
    /// the triangle-based RSAs get them ([`super::triangulate::pieces`]),
    /// computed once per polygon; none for one that is not simple (see
    /// [`Polygon::is_simple`]).
    pub fn triangles(&self) -> Option<&[[Vec3; 3]]> {
        self.triangles
            .get_or_init(|| self.is_simple().then(|| super::triangulate::pieces(self)))
            .as_deref()
    }

    /// The front normal (Newell's), unnormalised.
    pub fn normal(&self) -> Vec3 {
        self.normal.as_vec3()
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for v in &self.verts {
            b.grow(*v);
        }
        b
    }

    /// Whether the outline is simple: no two edges cross or touch but
    /// neighbours at their shared vertex, and no corner turns straight
    /// back. A triangulation by ear clipping covers exactly the even-odd
    /// inside of a simple polygon only, so those that are not go where
    /// this test answers them. Quadratic in the vertex count, so it is
    /// computed only where asked. Repeated vertices count as touching:
    /// the answer errs towards "not simple", which costs speed, not
    /// correctness.
    pub fn is_simple(&self) -> bool {
        let p = &self.proj;
        let n = p.len();
        let orient = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
        let on = |a: DVec2, b: DVec2, q: DVec2| {
            q.x >= a.x.min(b.x) && q.x <= a.x.max(b.x) && q.y >= a.y.min(b.y) && q.y <= a.y.max(b.y)
        };
        let meet = |a: DVec2, b: DVec2, c: DVec2, d: DVec2| {
            let (o1, o2) = (orient(a, b, c), orient(a, b, d));
            let (o3, o4) = (orient(c, d, a), orient(c, d, b));
            if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
                return true;
            }
            (o1 == 0.0 && on(a, b, c))
                || (o2 == 0.0 && on(a, b, d))
                || (o3 == 0.0 && on(c, d, a))
                || (o4 == 0.0 && on(c, d, b))
        };
        for i in 0..n {
            let (a, b, c) = (p[i], p[(i + 1) % n], p[(i + 2) % n]);
            // A corner that folds back over its own edge.
            if orient(a, b, c) == 0.0 && (b - a).dot(c - b) <= 0.0 {
                return false;
            }
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                if meet(a, b, p[j], p[(j + 1) % n]) {
                    return false;
                }
            }
        }
        true
    }

    /// Two-sided. `u`, `v` are the coordinates of the hit in the polygon's
    /// plane, from vertex 0 along the first edge and across it.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let (p, t) = self.plane_hit(ray)?;
        let q = DVec2::new(p[self.axes.0], p[self.axes.1]);
        if !inside(&self.proj, q) {
            return None;
        }
        Some(self.record(p, t))
    }

    /// Where the ray meets the polygon's plane within its range: the point
    /// and the distance.
    #[inline]
    fn plane_hit(&self, ray: &Ray) -> Option<(DVec3, f32)> {
        let n = self.normal;
        let o = ray.org.as_dvec3();
        let d = ray.dir.as_dvec3();
        let nd = n.dot(d);
        if nd == 0.0 {
            return None;
        }
        let t = n.dot(self.origin - o) / nd;
        let t32 = t as f32;
        if !(t32 > ray.tmin && t32 < ray.tmax) {
            return None;
        }
        Some((o + d * t, t32))
    }

    /// The answer of a hit at distance `t` along `ray` found by a test of
    /// one of the polygon's triangles (`triangulate::pieces`): that `t`,
    /// with the polygon's own `u`, `v` and normal at the point, as
    /// [`Polygon::intersect`] gives them.
    pub fn hit_at(&self, ray: &Ray, t: f32) -> Hit {
        let p = ray.org.as_dvec3() + ray.dir.as_dvec3() * t as f64;
        self.record(p, t)
    }

    /// [`Polygon::intersect`] for a ray already known to cross the
    /// polygon's outline (one of its triangles was hit): the same plane
    /// distance, range check and answer, without the test of the inside.
    /// A ray leaving the polygon's own surface is not hit by it, whatever
    /// the rounding of its triangles' planes.
    #[inline]
    pub fn intersect_inside(&self, ray: &Ray) -> Option<Hit> {
        let (p, t) = self.plane_hit(ray)?;
        Some(self.record(p, t))
    }

    fn record(&self, p: DVec3, t: f32) -> Hit {
        let r = p - self.origin;
        Hit {
            t,
            id: NO_HIT,
            u: r.dot(self.e1) as f32,
            v: r.dot(self.e2) as f32,
            normal: self.normal(),
        }
    }
}

/// The cross product of the widest triangle of vertex 0, the vertex
/// farthest from it and the vertex farthest from the line of those two
/// (within a small factor of the widest of all); zero exactly when all
/// the vertices lie on one line.
fn widest_triangle(v: &[DVec3]) -> DVec3 {
    let o = v[0];
    let far = v
        .iter()
        .map(|p| *p - o)
        .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
        .unwrap_or(DVec3::ZERO);
    v.iter()
        .map(|p| far.cross(*p - o))
        .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
        .unwrap_or(DVec3::ZERO)
}

/// Even-odd rule with half-open edges, so a point on an edge shared by two
/// polygons of the same plane falls into exactly one of them.
fn inside(poly: &[DVec2], q: DVec2) -> bool {
    let mut c = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > q.y) != (b.y > q.y) {
            let x = a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if q.x < x {
                c = !c;
            }
        }
        j = i;
    }
    c
}
