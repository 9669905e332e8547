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

    /// Why [`Triangle::intersect`] cannot answer this triangle in single
    /// precision, or `None` when it can (or when it has zero area, and is
    /// never tested).
    ///
    /// The test multiplies two coordinates of the vertices relative to the
    /// ray (the edge functions `u`, `v`, `w`; their sum `det` is the
    /// doubled area projected along the ray), then each of those by a
    /// third (`a[kz] / d[kz]`), so that the numerator of `t` is `det * t`.
    /// The triangle alone sets the size of `det`: the largest component
    /// `n` of its edges' cross product (exact in `f64`) is `det` for a ray
    /// along that axis. With a direction of unit length from within the
    /// range of the triangle's coordinates, `t` is about its largest
    /// coordinate `m`. Where `n` or `n * m` leaves `f32::MIN_POSITIVE ..=
    /// f32::MAX`, `det` or the numerator is subnormal, zero or infinite,
    /// and the test misses the triangle or misplaces the hit: refused,
    /// never answered wrong. For a triangle whose edges and coordinates
    /// are all about `s`, that accepts `s` from about 2.3e-13 to 7e12 (the
    /// cube roots of the range).
    pub fn float_range_problem(&self) -> Option<String> {
        let a = self.v[0].as_dvec3();
        let n = (self.v[1].as_dvec3() - a)
            .cross(self.v[2].as_dvec3() - a)
            .abs()
            .max_element();
        let m = self
            .v
            .iter()
            .map(|p| p.abs().max_element() as f64)
            .fold(0.0, f64::max);
        let (lo, hi) = (f32::MIN_POSITIVE as f64, f32::MAX as f64);
        let why = if n == 0.0 {
            return None;
        } else if n < lo {
            format!("its edges' cross product (largest component {n:.3e}) is below {lo:.3e}")
        } else if !(lo..=hi).contains(&(n * m)) {
            format!(
                "its edges' cross product (largest component {n:.3e}) times its largest \
                 coordinate ({m:.3e}), the size of the test's distance numerator for a \
                 unit-length direction, is {:.3e}, outside {lo:.3e} ..= {hi:.3e}",
                n * m
            )
        } else {
            return None;
        };
        Some(format!(
            "has coordinates whose products leave single precision's normal range: {why}"
        ))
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
