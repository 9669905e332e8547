//! Where spawned rays go: mirror reflection and Snell refraction about the
//! geometric normal, and the start point a small distance off the surface.

use glam::DVec3;

use crate::geometry::Primitive;

/// The mirror direction of the unit direction `d` about the unit normal `n`
/// (either orientation of `n` gives the same result).
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    (d - n * (2.0 * d.dot(n))).normalize()
}

/// The refracted unit direction of the unit direction `d` through a surface
/// with unit outward normal `n` and index of refraction `ior` (inside
/// relative to outside), or `None` for total internal reflection. A ray
/// against the outward normal enters (from 1 into `ior`), a ray along it
/// leaves (from `ior` into 1). An `ior` that is not positive counts as 1.
pub fn refract(d: DVec3, n: DVec3, ior: f64) -> Option<DVec3> {
    let ior = if ior > 0.0 && ior.is_finite() {
        ior
    } else {
        1.0
    };
    let (eta, nn) = if d.dot(n) < 0.0 {
        (1.0 / ior, n)
    } else {
        (ior, -n)
    };
    let cos_i = -d.dot(nn);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    Some((d * eta + nn * (eta * cos_i - k.sqrt())).normalize())
}

/// The start of a ray that leaves the surface point `p` in direction `dir`:
/// `eps` off the surface along the unit normal `n`, on the side `dir` goes
/// to (the side it leaves from).
pub fn offset(p: DVec3, n: DVec3, dir: DVec3, eps: f64) -> DVec3 {
    if dir.dot(n) >= 0.0 {
        p + n * eps
    } else {
        p - n * eps
    }
}

/// The hit distance `t` (single precision, from the accel) made accurate to
/// double precision on the primitive's own surface (its `f32` geometry
/// taken exactly): the plane of a triangle or polygon intersected in
/// `f64`, one Newton step on the implicit surface of a sphere or cone. The
/// accel's `f32` distance puts the hit point up to a few single-precision
/// ulps of `t` off the surface, which can exceed the spawn offset and let a
/// shadow ray hit its own surface; the refined point is within double
/// rounding of it. A refinement that moves `t` by more than 1e-4 of it is
/// refused (the accel's answer stands), as is any for user geometry.
pub fn refine(prim: &Primitive, o: DVec3, d: DVec3, t: f64) -> f64 {
    let plane = |v0: DVec3, n: DVec3| {
        let nd = n.dot(d);
        if nd == 0.0 {
            None
        } else {
            Some(n.dot(v0 - o) / nd)
        }
    };
    let newton = |f: f64, grad: DVec3| {
        let g = grad.dot(d);
        if g == 0.0 || !g.is_finite() {
            None
        } else {
            Some(t - f / g)
        }
    };
    let refined = match prim {
        Primitive::Triangle(tri) | Primitive::Moeller(tri) => {
            let [a, b, c] = tri.v.map(|v| v.as_dvec3());
            plane(a, (b - a).cross(c - a))
        }
        Primitive::Polygon(poly) => plane(poly.vertices()[0].as_dvec3(), poly.normal().as_dvec3()),
        Primitive::Sphere(s) => {
            let c = s.center.as_dvec3();
            let r = s.radius as f64;
            let q = o + d * t - c;
            newton(q.dot(q) - r * r, q * 2.0)
        }
        Primitive::Cone(cone) => {
            let b = cone.base.as_dvec3();
            let axis = cone.apex.as_dvec3() - b;
            let h = axis.length();
            let n = axis / h;
            let rb = cone.base_radius as f64;
            let k = (cone.apex_radius as f64 - rb) / h;
            let w = o + d * t - b;
            let s = w.dot(n);
            let r = rb + k * s;
            // Across the axis before squaring, as the cone's test does.
            let wp = w - n * s;
            let f = wp.dot(wp) - r * r;
            newton(f, (wp - n * (k * r)) * 2.0)
        }
        Primitive::User(..) | Primitive::ZeroArea(_) => None,
    };
    match refined {
        Some(r) if r.is_finite() && (r - t).abs() <= 1e-4 * t.abs() => r,
        _ => t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror() {
        let d = DVec3::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(d, DVec3::Y);
        assert!((r - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-15);
        assert!((reflect(d, -DVec3::Y) - r).length() < 1e-15);
    }

    #[test]
    fn snell_and_total_internal_reflection() {
        let n = DVec3::Z;
        // entering glass at 45 degrees: sin t = sin 45 / 1.5
        let d = DVec3::new(1.0, 0.0, -1.0).normalize();
        let t = refract(d, n, 1.5).unwrap();
        let sin_t = t.x;
        assert!((sin_t - 45f64.to_radians().sin() / 1.5).abs() < 1e-14);
        assert!(t.z < 0.0);
        // leaving glass at 45 degrees: beyond the critical angle (41.8)
        let up = DVec3::new(1.0, 0.0, 1.0).normalize();
        assert!(refract(up, n, 1.5).is_none());
        // leaving at 30 degrees: sin t = 1.5 sin 30
        let up = DVec3::new(30f64.to_radians().sin(), 0.0, 30f64.to_radians().cos());
        let t = refract(up, n, 1.5).unwrap();
        assert!((t.x - 0.75).abs() < 1e-14);
        assert!(t.z > 0.0);
        // a meaningless ior passes straight through
        assert!((refract(d, n, 0.0).unwrap() - d).length() < 1e-15);
    }

    #[test]
    fn refined_hits_lie_on_the_surface() {
        use crate::geometry::cone::Cone;
        use crate::geometry::sphere::Sphere;
        use crate::geometry::triangle::Triangle;
        use glam::Vec3;
        let o = DVec3::new(0.1, 0.2, 5.0);
        let d = DVec3::new(0.01, -0.02, -1.0).normalize();
        // triangle in the plane z = 0.25
        let tri = Primitive::Triangle(Triangle {
            v: [
                Vec3::new(-1.0, -1.0, 0.25),
                Vec3::new(1.0, -1.0, 0.25),
                Vec3::new(0.0, 1.0, 0.25),
            ],
        });
        let t = refine(&tri, o, d, 4.75f32 as f64 / d.z.abs() + 1e-6);
        assert!(((o + d * t).z - 0.25).abs() < 1e-15);
        // sphere of radius 0.75 at the origin
        let s = Primitive::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 0.75,
        });
        let exact = {
            let b = o.dot(d);
            -b - (b * b - o.dot(o) + 0.5625).sqrt()
        };
        let t = refine(&s, o, d, (exact as f32) as f64);
        assert!(((o + d * t).length() - 0.75).abs() < 1e-12);
        assert!((t - exact).abs() < 1e-12);
        // a cylinder of radius 0.5 along z
        let c = Primitive::Cone(Cone {
            base: Vec3::new(0.0, 0.0, -1.0),
            base_radius: 0.5,
            apex: Vec3::new(0.0, 0.0, 1.0),
            apex_radius: 0.5,
        });
        let o = DVec3::new(-3.0, 0.1, 0.2);
        let d = DVec3::new(1.0, 0.05, 0.0).normalize();
        let exact = {
            let (o2, d2) = (o.truncate(), d.truncate());
            let (a, b, c) = (d2.dot(d2), o2.dot(d2), o2.dot(o2) - 0.25);
            (-b - (b * b - a * c).sqrt()) / a
        };
        let t = refine(&c, o, d, (exact as f32) as f64);
        assert!((t - exact).abs() < 1e-12);
        let p = o + d * t;
        assert!((p.truncate().length() - 0.5).abs() < 1e-12, "{p}");
        // a refinement far from the answer is refused
        assert_eq!(refine(&s, o, d, 1.0), 1.0);
    }

    #[test]
    fn offset_side() {
        let p = DVec3::ZERO;
        assert_eq!(
            offset(p, DVec3::Z, DVec3::new(0.3, 0.0, 1.0), 0.1),
            DVec3::new(0.0, 0.0, 0.1)
        );
        assert_eq!(
            offset(p, DVec3::Z, DVec3::new(0.3, 0.0, -1.0), 0.1),
            DVec3::new(0.0, 0.0, -0.1)
        );
    }
}
