//! Spheres, intersected in double precision: SPD radii span 81:1 and rays
//! start a tiny epsilon off tangent neighbours, where the single precision
//! quadratic loses the near root.

use glam::Vec3;

use super::{Aabb, Hit, Ray, NO_HIT};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
}

/// Widen a bound computed in `f64` and rounded to `f32` by a couple of ulps,
/// so that the box stays conservative.
pub(crate) fn pad(b: Aabb) -> Aabb {
    let e = (b.lo.abs().max(b.hi.abs()) * (4.0 * f32::EPSILON)).max(Vec3::splat(f32::MIN_POSITIVE));
    Aabb::new(b.lo - e, b.hi + e)
}

impl Sphere {
    pub fn bounds(&self) -> Aabb {
        pad(Aabb::new(
            self.center - Vec3::splat(self.radius),
            self.center + Vec3::splat(self.radius),
        ))
    }

    /// Two-sided: the far root counts when the ray starts inside. The normal
    /// points outwards; `u` is the longitude over `2 pi`, `v` the colatitude
    /// (from +z) over `pi`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let c = self.center.as_dvec3();
        let r = self.radius as f64;
        let o = ray.org.as_dvec3();
        let d = ray.dir.as_dvec3();
        let f = o - c;
        let a = d.dot(d);
        let b = -f.dot(d);
        // Discriminant from the distance of the centre to the line (more
        // accurate than b^2 - ac when the ray starts far away).
        let l = f + d * (b / a);
        let disc = r * r - l.dot(l);
        if disc < 0.0 {
            return None;
        }
        let sq = (a * disc).sqrt();
        // Stable roots: q has the sign of b.
        let q = if b >= 0.0 { b + sq } else { b - sq };
        let c0 = f.dot(f) - r * r;
        let (mut t0, mut t1) = (c0 / q, q / a);
        if q == 0.0 {
            t0 = 0.0;
            t1 = 0.0;
        }
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let (tmin, tmax) = (ray.tmin as f64, ray.tmax as f64);
        let t = if t0 > tmin && t0 < tmax {
            t0
        } else if t1 > tmin && t1 < tmax {
            t1
        } else {
            return None;
        };
        let t32 = t as f32;
        if !(t32 > ray.tmin && t32 < ray.tmax) {
            return None;
        }
        let n = o + d * t - c;
        let phi = n.y.atan2(n.x);
        let theta = (n.z / r).clamp(-1.0, 1.0).acos();
        Some(Hit {
            t: t32,
            id: NO_HIT,
            u: ((phi / std::f64::consts::TAU).rem_euclid(1.0)) as f32,
            v: (theta / std::f64::consts::PI) as f32,
            normal: n.as_vec3(),
        })
    }
}
