//! Planar polygons with any number of vertices, convex or concave (the gear
//! faces of gears4 are concave 144-gons, where a fan from vertex 0 would be
//! wrong): plane intersection, then an even-odd crossings test in the plane
//! projected along the normal's dominant axis.

use glam::{DVec2, DVec3, Vec3};

use super::{Aabb, Hit, Ray, NO_HIT};

#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    verts: Vec<Vec3>,
    /// Newell normal: the front normal, whatever the vertex count.
    normal: DVec3,
    /// The two axes kept by the projection.
    axes: (usize, usize),
    proj: Vec<DVec2>,
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
}

impl Polygon {
    /// A polygon from its vertices, or why they do not make one.
    pub fn new(verts: Vec<Vec3>) -> Result<Polygon, String> {
        if verts.len() < 3 {
            return Err(format!("has {} vertices (at least 3 needed)", verts.len()));
        }
        if let Some(i) = verts.iter().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} is NaN or infinite"));
        }
        let dv: Vec<DVec3> = verts.iter().map(|v| v.as_dvec3()).collect();
        let mut normal = DVec3::ZERO;
        for i in 0..dv.len() {
            let (a, b) = (dv[i], dv[(i + 1) % dv.len()]);
            normal += DVec3::new(
                (a.y - b.y) * (a.z + b.z),
                (a.z - b.z) * (a.x + b.x),
                (a.x - b.x) * (a.y + b.y),
            );
        }
        let len = normal.length();
        if len == 0.0 || !len.is_finite() {
            return Err("is degenerate (zero area)".into());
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
        Ok(Polygon {
            verts,
            normal,
            axes,
            proj,
            origin,
            e1,
            e2,
        })
    }

    pub fn vertices(&self) -> &[Vec3] {
        &self.verts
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

    /// Two-sided. `u`, `v` are the coordinates of the hit in the polygon's
    /// plane, from vertex 0 along the first edge and across it.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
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
        let p = o + d * t;
        let q = DVec2::new(p[self.axes.0], p[self.axes.1]);
        if !inside(&self.proj, q) {
            return None;
        }
        let r = p - self.origin;
        Some(Hit {
            t: t32,
            id: NO_HIT,
            u: r.dot(self.e1) as f32,
            v: r.dot(self.e2) as f32,
            normal: self.normal(),
        })
    }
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
