//! Open cones and cylinders as NFF's `c`: the lateral surface of the frustum
//! from the base disc to the apex disc, no caps. Double precision for the
//! same reason as spheres (thin SPD branches, radii down to 0.0012).

use glam::{DVec3, Vec3};

use super::sphere::pad;
use super::{Aabb, Hit, Ray, NO_HIT};

/// The shortest axis a cone may have, relative to its largest coordinate
/// or radius. Shorter, the axis is a few float steps of its end points
/// and the slope between the radii is so steep that the double-precision
/// test answers points off the surface (measured: hits stay within
/// 1e-6 of the scale down to an axis of 2e-6 of it, and stray by 0.4% at
/// 1e-6); such a cone is refused, never answered wrong.
pub const MIN_AXIS: f64 = 1e-5;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    pub base: Vec3,
    pub base_radius: f32,
    pub apex: Vec3,
    pub apex_radius: f32,
}

impl Cone {
    /// Why this cone cannot be intersected, or `None` when it is valid:
    /// NaN or infinite values, coincident ends, a negative radius, zero
    /// radii at both ends, or an axis too short to be computed
    /// ([`MIN_AXIS`]).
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
        let h = (self.apex.as_dvec3() - self.base.as_dvec3()).length();
        let scale = self.scale();
        if h < MIN_AXIS * scale {
            return Some(format!(
                "has an axis of length {:e}, too short against its coordinates and radii \
                 (largest {:e}) for its surface to be computed (at least {:e})",
                h as f32,
                scale as f32,
                (MIN_AXIS * scale) as f32
            ));
        }
        None
    }

    /// The largest coordinate or radius: the magnitude that rounding errors
    /// of the intersection scale with.
    fn scale(&self) -> f64 {
        let big = |v: Vec3| v.abs().max_element() as f64;
        big(self.base)
            .max(big(self.apex))
            .max(self.base_radius as f64)
            .max(self.apex_radius as f64)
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
        // The parts of w and d across the axis, taken apart before they are
        // squared: |w|^2 - s0^2 would cancel away the radius when the base
        // lies far from the ray's origin (a cone billions long).
        let wp = w - n * s0;
        let dp = d - n * ds;
        // |wp + t dp|^2 - (r0 + k ds t)^2 = 0.
        let qa = dp.dot(dp) - k * k * ds * ds;
        let qb = wp.dot(dp) - k * ds * r0;
        let qc = wp.dot(wp) - r0 * r0;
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
            let radial = wp + dp * t;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A xorshift stream in [0, 1).
    fn rng(seed: &mut u64) -> f32 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 40) as f32 / (1u64 << 24) as f32
    }

    /// How far `p` lies from the surface of `c`, in the half-plane of the
    /// axis and the radius.
    fn off_surface(c: &Cone, p: DVec3) -> f64 {
        let b = c.base.as_dvec3();
        let axis = c.apex.as_dvec3() - b;
        let h = axis.length();
        let n = axis / h;
        let w = p - b;
        let s = w.dot(n);
        let q = glam::DVec2::new(s, (w - n * s).length());
        let p0 = glam::DVec2::new(0.0, c.base_radius as f64);
        let e = glam::DVec2::new(h, c.apex_radius as f64) - p0;
        let u = ((q - p0).dot(e) / e.dot(e)).clamp(0.0, 1.0);
        (q - (p0 + e * u)).length()
    }

    #[test]
    fn an_axis_too_short_for_its_radii_is_refused() {
        let ring = Cone {
            base: Vec3::ZERO,
            base_radius: 1.0,
            apex: Vec3::new(1e-30, 0.0, 0.0),
            apex_radius: 2.0,
        };
        let why = ring.invalid_reason().expect("refused");
        assert!(why.contains("axis of length 1e-30"), "{why}");
        assert!(why.contains("too short"), "{why}");
        // A short band far from the origin: its axis is a few float steps.
        let band = Cone {
            base: Vec3::new(1000.0, 0.0, 0.0),
            base_radius: 1.0,
            apex: Vec3::new(1000.0001, 0.0, 0.0),
            apex_radius: 1.0,
        };
        assert!(band.invalid_reason().is_some());
        // The same shapes with axes that can be computed, and a thin SPD
        // branch, are accepted.
        for ok in [
            Cone {
                apex: Vec3::new(0.01, 0.0, 0.0),
                ..ring
            },
            Cone {
                apex: Vec3::new(1000.5, 0.0, 0.0),
                ..band
            },
            Cone {
                base: Vec3::new(0.3, 1.2, 0.7),
                base_radius: 0.0012,
                apex: Vec3::new(0.3, 1.21, 0.7),
                apex_radius: 0.0008,
            },
        ] {
            assert_eq!(ok.invalid_reason(), None, "{ok:?}");
        }
    }

    /// A cone billions long whose base is far from the rays: its radius
    /// must not cancel away against the distance to the base (it did: hits
    /// 128 off the surface of a cone of radius at most 0.1).
    #[test]
    fn a_cone_billions_long_is_hit_on_its_surface() {
        let mut seed = 0x2545_f491_4f6c_dd1d;
        let mut hits = 0;
        let mut worst = 0.0f64;
        for k in 0..40 {
            let mut v = || Vec3::new(rng(&mut seed), rng(&mut seed), rng(&mut seed)) * 2.0 - 1.0;
            let c = Cone {
                base: Vec3::new(4.3e9, 0.0, 0.0) + v() * if k % 2 == 0 { 1.0 } else { 1e3 },
                base_radius: 0.1,
                apex: v(),
                apex_radius: 0.02 + 0.08 * rng(&mut seed),
            };
            assert_eq!(c.invalid_reason(), None);
            for _ in 0..2000 {
                let o = Vec3::new(rng(&mut seed), rng(&mut seed), rng(&mut seed)) * 6.0 - 3.0;
                let d = (Vec3::new(rng(&mut seed), rng(&mut seed), rng(&mut seed)) * 2.0 - 1.0)
                    .normalize();
                let ray = Ray::new(o, d, 0.0, f32::INFINITY);
                if let Some(h) = c.intersect(&ray) {
                    hits += 1;
                    let p = o.as_dvec3() + d.as_dvec3() * h.t as f64;
                    worst = worst.max(off_surface(&c, p));
                }
            }
        }
        assert!(hits > 200, "{hits} hits");
        assert!(worst < 1e-5, "a hit lies {worst} off the surface");
    }
}
