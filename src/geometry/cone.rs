//! Open cones and cylinders as NFF's `c`: the lateral surface of the frustum
//! from the base disc to the apex disc, no caps. Double precision for the
//! same reason as spheres (thin SPD branches, radii down to 0.0012).

use glam::{DVec3, Vec3};

use super::sphere::pad;
use super::{Aabb, Hit, Ray, NO_HIT};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    pub base: Vec3,
    pub base_radius: f32,
    pub apex: Vec3,
    pub apex_radius: f32,
}

impl Cone {
    /// Why this cone cannot be intersected, or `None` when it is valid.
    pub fn invalid_reason(&self) -> Option<String> {
        if !(self.base.is_finite()
            && self.apex.is_finite()
            && self.base_radius.is_finite()
            && self.apex_radius.is_finite())
        {
            return Some("has a NaN or infinite value".into());
        }
        if self.base == self.apex {
            return Some(format!(
                "has coincident base and apex {:?}",
                self.base.to_array()
            ));
        }
        if self.base_radius < 0.0 || self.apex_radius < 0.0 {
            return Some(format!(
                "has a negative radius (base {}, apex {})",
                self.base_radius, self.apex_radius
            ));
        }
        if self.base_radius == 0.0 && self.apex_radius == 0.0 {
            return Some("has zero radius at both ends".into());
        }
        None
    }

    /// The boxes of the two end discs, united.
    pub fn bounds(&self) -> Aabb {
        let axis = (self.apex - self.base).as_dvec3().normalize();
        let ext = |r: f32| -> Vec3 {
            let e = DVec3::ONE - axis * axis;
            (e.max(DVec3::ZERO).to_array().map(f64::sqrt))
                .map(|x| (x * r as f64) as f32)
                .into()
        };
        let eb = ext(self.base_radius);
        let ea = ext(self.apex_radius);
        let b = Aabb::new(self.base - eb, self.base + eb)
            .union(&Aabb::new(self.apex - ea, self.apex + ea));
        pad(b)
    }

    /// Two-sided. The normal points away from the axis; `u` is the angle
    /// around the axis over `2 pi`, `v` the fraction of the way from base to
    /// apex.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let b = self.base.as_dvec3();
        let axis = self.apex.as_dvec3() - b;
        let h = axis.length();
        let n = axis / h;
        let rb = self.base_radius as f64;
        let k = (self.apex_radius as f64 - rb) / h;
        let o = ray.org.as_dvec3();
        let d = ray.dir.as_dvec3();
        let w = o - b;
        let s0 = w.dot(n);
        let ds = d.dot(n);
        let r0 = rb + k * s0;
        // |w + t d|^2 - s(t)^2 - (rb + k s(t))^2 = 0, s(t) = s0 + t ds.
        let qa = d.dot(d) - ds * ds * (1.0 + k * k);
        let qb = w.dot(d) - s0 * ds - k * ds * r0;
        let qc = w.dot(w) - s0 * s0 - r0 * r0;
        let mut roots = [f64::NAN; 2];
        if qa.abs() < 1e-300 {
            if qb != 0.0 {
                roots[0] = -qc / (2.0 * qb);
            }
        } else {
            let disc = qb * qb - qa * qc;
            if disc < 0.0 {
                return None;
            }
            let sq = disc.sqrt();
            let q = if qb >= 0.0 { -(qb + sq) } else { -(qb - sq) };
            roots = [q / qa, if q != 0.0 { qc / q } else { q / qa }];
            if roots[0] > roots[1] {
                roots.swap(0, 1);
            }
        }
        let (tmin, tmax) = (ray.tmin, ray.tmax);
        for t in roots {
            if t.is_nan() {
                continue;
            }
            let t32 = t as f32;
            if !(t32 > tmin && t32 < tmax) {
                continue;
            }
            let s = s0 + t * ds;
            if !(0.0..=h).contains(&s) || rb + k * s < 0.0 {
                continue;
            }
            let p = w + d * t;
            let radial = p - n * s;
            let normal = radial - n * (k * (rb + k * s));
            let (e1, e2) = frame(n);
            let ang = radial.dot(e2).atan2(radial.dot(e1));
            return Some(Hit {
                t: t32,
                id: NO_HIT,
                u: (ang / std::f64::consts::TAU).rem_euclid(1.0) as f32,
                v: (s / h) as f32,
                normal: normal.as_vec3(),
            });
        }
        None
    }
}

/// Two unit vectors perpendicular to `n` and to each other.
fn frame(n: DVec3) -> (DVec3, DVec3) {
    let a = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let e1 = n.cross(a).normalize();
    (e1, n.cross(e1))
}
