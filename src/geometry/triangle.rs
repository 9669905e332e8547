//! Triangles: the watertight ray/triangle test of Woop, Benthin and Wald
//! (JCGT 2013), so that a ray through a shared edge or vertex hits one of
//! the two triangles (API.md requires it) and never slips between them.

use glam::{DVec3, Vec3};

use super::{Aabb, Hit, Ray, NO_HIT};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    pub v: [Vec3; 3],
}

impl Triangle {
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in self.v {
            b.grow(p);
        }
        b
    }

    /// The front normal `(v1 - v0) x (v2 - v0)`, unnormalised.
    pub fn normal(&self) -> Vec3 {
        (self.v[1] - self.v[0]).cross(self.v[2] - self.v[0])
    }

    /// Zero area, measured exactly (in `f64`): such a triangle can never be
    /// hit, so the scene keeps it only for its id
    /// ([`super::Primitive::ZeroArea`]), where no rounding of this test can
    /// make it a hit.
    pub fn is_degenerate(&self) -> bool {
        let a = self.v[0].as_dvec3();
        let b = self.v[1].as_dvec3();
        let c = self.v[2].as_dvec3();
        (b - a).cross(c - a) == DVec3::ZERO
    }

    /// Two-sided. `u`, `v` are the barycentrics of `v1` and `v2`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let d = ray.dir;
        let ad = d.abs();
        let kz = if ad.x > ad.y {
            if ad.x > ad.z {
                0
            } else {
                2
            }
        } else if ad.y > ad.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        let sx = d[kx] * sz;
        let sy = d[ky] * sz;
        let a = self.v[0] - ray.org;
        let b = self.v[1] - ray.org;
        let c = self.v[2] - ray.org;
        let ax = a[kx] - sx * a[kz];
        let ay = a[ky] - sy * a[kz];
        let bx = b[kx] - sx * b[kz];
        let by = b[ky] - sy * b[kz];
        let cx = c[kx] - sx * c[kz];
        let cy = c[ky] - sy * c[kz];
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // On an edge in single precision: decide it in double so that
            // exactly one of two neighbours claims the ray.
            let (ax, ay, bx, by, cx, cy) = (
                ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64,
            );
            u = (cx * by - cy * bx) as f32;
            v = (ax * cy - ay * cx) as f32;
            w = (bx * ay - by * ax) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let az = sz * a[kz];
        let bz = sz * b[kz];
        let cz = sz * c[kz];
        let t = (u * az + v * bz + w * cz) / det;
        if !(t > ray.tmin && t < ray.tmax) {
            return None;
        }
        Some(Hit {
            t,
            id: NO_HIT,
            u: v / det,
            v: w / det,
            normal: self.normal(),
        })
    }
}
