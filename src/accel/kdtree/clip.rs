//! The extent of an object inside a box, for split clipping ("perfect
//! splits"): for triangles and polygons, the box of the object clipped to
//! the box (Sutherland-Hodgman in `f64`, rounded outwards to `f32`), which is
//! often much smaller than the object's bounding box clipped; for spheres,
//! cones and user geometry, the bounding box clipped.
//!
//! The answer must never be smaller than the truth (an object left out of a
//! child it enters would be missed by rays there), so the rounding is
//! outwards; it may be larger (the object is then referenced from one child
//! more than needed, which costs a test, never an answer). Coordinates that
//! are exact stay exact, so a polygon in an axis plane keeps a flat extent
//! and is a "planar" object of the builder.

use glam::{DVec3, Vec3};

use crate::geometry::{Aabb, Primitive};

/// Scratch buffers for the clipped polygons, reused from call to call.
#[derive(Default)]
pub struct Clipper {
    a: Vec<DVec3>,
    b: Vec<DVec3>,
}

impl Clipper {
    pub fn new() -> Self {
        Self::default()
    }

    /// The box of the part of `prim` inside `b`, given `pbox`, the bounds
    /// of `prim`; `None` when no part of it is inside.
    pub fn bounds_in(&mut self, prim: &Primitive, pbox: &Aabb, b: &Aabb) -> Option<Aabb> {
        match prim {
            Primitive::Triangle(t) | Primitive::Moeller(t) => self.polygon(&t.v, pbox, b),
            Primitive::Polygon(p) => self.polygon(p.vertices(), pbox, b),
            _ => intersection(pbox, b),
        }
    }

    fn polygon(&mut self, verts: &[Vec3], pbox: &Aabb, b: &Aabb) -> Option<Aabb> {
        let inside = (0..3).all(|k| pbox.lo[k] >= b.lo[k] && pbox.hi[k] <= b.hi[k]);
        if inside {
            return Some(*pbox);
        }
        intersection(pbox, b)?;
        self.a.clear();
        self.a.extend(verts.iter().map(|v| v.as_dvec3()));
        for k in 0..3 {
            // Only the planes that cut the bounds can cut the polygon.
            if pbox.lo[k] < b.lo[k] {
                clip_half(&self.a, &mut self.b, k, b.lo[k] as f64, true);
                std::mem::swap(&mut self.a, &mut self.b);
            }
            if !self.a.is_empty() && pbox.hi[k] > b.hi[k] {
                clip_half(&self.a, &mut self.b, k, b.hi[k] as f64, false);
                std::mem::swap(&mut self.a, &mut self.b);
            }
            if self.a.is_empty() {
                return None;
            }
        }
        let mut lo = DVec3::INFINITY;
        let mut hi = DVec3::NEG_INFINITY;
        for v in &self.a {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        let r = Aabb::new(
            Vec3::new(down(lo.x), down(lo.y), down(lo.z)),
            Vec3::new(up(hi.x), up(hi.y), up(hi.z)),
        );
        intersection(&r, b)
    }
}

/// `a` and `b` together, or `None` when they do not meet (touching faces
/// meet, in a flat box).
pub fn intersection(a: &Aabb, b: &Aabb) -> Option<Aabb> {
    let r = Aabb::new(a.lo.max(b.lo), a.hi.min(b.hi));
    (!r.is_empty()).then_some(r)
}

/// Keep the part of the closed polygon `src` with `p[k] >= v` (`keep_ge`)
/// or `p[k] <= v`, in `dst`. Points on the plane are inside, and new points
/// are put exactly on it.
fn clip_half(src: &[DVec3], dst: &mut Vec<DVec3>, k: usize, v: f64, keep_ge: bool) {
    dst.clear();
    let Some(&last) = src.last() else { return };
    let inside = |p: DVec3| if keep_ge { p[k] >= v } else { p[k] <= v };
    let mut prev = last;
    let mut prev_in = inside(prev);
    for &cur in src {
        let cur_in = inside(cur);
        if cur_in != prev_in {
            // One end is strictly outside, so the two differ along k.
            let t = (v - prev[k]) / (cur[k] - prev[k]);
            let mut x = prev + (cur - prev) * t;
            x[k] = v;
            dst.push(x);
        }
        if cur_in {
            dst.push(cur);
        }
        prev = cur;
        prev_in = cur_in;
    }
}

/// The largest `f32` not above `x`.
fn down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        step_down(f)
    } else {
        f
    }
}

/// The smallest `f32` not below `x`.
fn up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        -step_down(-f)
    } else {
        f
    }
}

/// The next `f32` towards minus infinity (finite input).
fn step_down(f: f32) -> f32 {
    if f == 0.0 {
        -f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::triangle::Triangle;

    fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> Primitive {
        Primitive::Triangle(Triangle {
            v: [a.into(), b.into(), c.into()],
        })
    }

    #[test]
    fn diagonal_triangle_is_clipped_tighter_than_its_box() {
        // The triangle (0,0) (4,0) (0,4) in z = 1; the box [2,4]x[2,4] holds
        // only the corner (2,2) of it.
        let t = tri([0.0, 0.0, 1.0], [4.0, 0.0, 1.0], [0.0, 4.0, 1.0]);
        let pb = t.bounds();
        let mut c = Clipper::new();
        let b = Aabb::new(Vec3::new(2.0, 2.0, 0.0), Vec3::new(4.0, 4.0, 2.0));
        let r = c.bounds_in(&t, &pb, &b).unwrap();
        assert_eq!(r.lo, Vec3::new(2.0, 2.0, 1.0));
        assert_eq!(r.hi, Vec3::new(2.0, 2.0, 1.0));
        // Beyond the hypotenuse: nothing.
        let b = Aabb::new(Vec3::new(2.5, 2.5, 0.0), Vec3::new(4.0, 4.0, 2.0));
        assert_eq!(c.bounds_in(&t, &pb, &b), None);
        // The left half: x in [0, 1].
        let b = Aabb::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 5.0, 2.0));
        let r = c.bounds_in(&t, &pb, &b).unwrap();
        assert_eq!(
            (r.lo, r.hi),
            (Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 4.0, 1.0))
        );
    }

    #[test]
    fn rounding_is_outwards() {
        assert!(down(0.1) as f64 <= 0.1 && up(0.1) as f64 >= 0.1);
        assert!(down(-0.1) as f64 <= -0.1 && up(-0.1) as f64 >= -0.1);
        assert_eq!((down(0.5), up(0.5)), (0.5, 0.5));
        assert!(down(1e-50) == 0.0 && up(1e-50) > 0.0);
        assert!(down(-1e-50) < 0.0 && up(-1e-50) == 0.0);
    }
}
