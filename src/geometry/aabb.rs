use glam::Vec3;

use super::Ray;

/// An axis-aligned box; the empty box has `lo > hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub lo: Vec3,
    pub hi: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb {
        lo: Vec3::splat(f32::INFINITY),
        hi: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn new(lo: Vec3, hi: Vec3) -> Self {
        Aabb { lo, hi }
    }

    pub fn is_empty(&self) -> bool {
        self.lo.x > self.hi.x || self.lo.y > self.hi.y || self.lo.z > self.hi.z
    }

    pub fn grow(&mut self, p: Vec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    pub fn extent(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.hi - self.lo
        }
    }

    pub fn center(&self) -> Vec3 {
        (self.lo + self.hi) * 0.5
    }

    pub fn surface_area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.lo.x <= o.hi.x
            && self.hi.x >= o.lo.x
            && self.lo.y <= o.hi.y
            && self.hi.y >= o.lo.y
            && self.lo.z <= o.hi.z
            && self.hi.z >= o.lo.z
    }

    /// The parametric interval of `ray` inside the box, clipped to
    /// `[tmin, tmax]`, or `None` when the ray misses it. An axis-parallel
    /// ray (a zero direction component) gives infinities, and `0 * inf` a
    /// NaN when it lies exactly in a face plane: such an axis does not bound
    /// the ray (it is on the box surface, which counts as inside).
    pub fn clip(&self, ray: &Ray) -> Option<(f32, f32)> {
        let inv = ray.dir.recip();
        let t0 = (self.lo - ray.org) * inv;
        let t1 = (self.hi - ray.org) * inv;
        let on_face = t0.is_nan_mask() | t1.is_nan_mask();
        let near = Vec3::select(on_face, Vec3::NEG_INFINITY, t0.min(t1));
        let far = Vec3::select(on_face, Vec3::INFINITY, t0.max(t1));
        let tn = near.x.max(near.y).max(near.z).max(ray.tmin);
        let tf = far.x.min(far.y).min(far.z).min(ray.tmax);
        // Widen by a few ulps so that hits on the box surface are kept.
        let tf = tf + tf.abs() * (4.0 * f32::EPSILON);
        (tn <= tf).then_some((tn, tf))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_parallel_rays_in_a_face_plane_are_inside() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        for org in [Vec3::new(0.0, 0.5, -1.0), Vec3::new(1.0, 0.5, -1.0)] {
            let r = Ray::new(org, Vec3::Z, 0.0, f32::INFINITY);
            let (tn, tf) = b.clip(&r).expect("the ray runs along a face");
            assert!((tn - 1.0).abs() < 1e-6 && (tf - 2.0).abs() < 1e-5);
        }
        let outside = Ray::new(Vec3::new(1.5, 0.5, -1.0), Vec3::Z, 0.0, f32::INFINITY);
        assert!(b.clip(&outside).is_none());
    }
}
