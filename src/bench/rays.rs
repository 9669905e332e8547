//! Ray lists: the queries a benchmark shoots, generated once and kept in
//! memory, each with whether it is a closest-hit or an any-hit query.
//!
//! - [`RayList::from_traced`]: the queries of the SPD testing procedure
//!   (eye, shadow, reflection and refraction rays, in the order a single
//!   thread issues them), as [`crate::spd::tracer::ray_list`] lists them.
//! - [`RayList::camera_and_random`]: for the mesh sweep, the corner rays of
//!   the scene's camera (closest hit), then random rays from inside the
//!   scene's box in uniform directions, half closest hit, half any hit on
//!   a segment of random length.

use std::collections::BTreeMap;

use glam::Vec3;

use crate::error::Result;
use crate::geometry::{Aabb, Ray};
use crate::spd::nff::View;
use crate::spd::tracer::{Camera, TracedRay};

/// One query of a list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Query {
    pub ray: Ray,
    /// An any-hit (occlusion) query; else closest hit.
    pub any: bool,
}

/// A list of queries and how many there are of each kind.
#[derive(Debug, Clone, Default)]
pub struct RayList {
    pub queries: Vec<Query>,
    /// Queries per kind name (eye, shadow, ...).
    pub kinds: BTreeMap<String, usize>,
}

impl RayList {
    pub fn len(&self) -> usize {
        self.queries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.queries.is_empty()
    }

    fn push(&mut self, ray: Ray, any: bool, kind: &str) {
        self.queries.push(Query { ray, any });
        *self.kinds.entry(kind.to_string()).or_default() += 1;
    }

    /// The queries of the SPD testing procedure, in their order.
    pub fn from_traced(traced: &[TracedRay]) -> RayList {
        let mut list = RayList {
            queries: Vec::with_capacity(traced.len()),
            ..Default::default()
        };
        for t in traced {
            list.push(t.ray, t.kind.is_any_hit(), t.kind.name());
        }
        list
    }

    /// About `n` rays: half the corner rays of `view`'s camera (when there
    /// is a view), the rest random rays inside `bounds`, half of them
    /// closest hit, half any hit on a segment up to the box's diagonal.
    /// The same `seed` gives the same list.
    pub fn camera_and_random(
        view: Option<&View>,
        bounds: Aabb,
        n: usize,
        seed: u64,
    ) -> Result<RayList> {
        let mut list = RayList {
            queries: Vec::with_capacity(n + 2 * (n as f64).sqrt() as usize + 2),
            ..Default::default()
        };
        if let Some(view) = view {
            // (side + 1)^2 corner rays, about n / 2 of them.
            let side = (((n / 2) as f64).sqrt() as u32).saturating_sub(1).max(1);
            let cam = Camera::new(view, side)?;
            for j in 0..cam.corners() {
                for i in 0..cam.corners() {
                    list.push(cam.ray(i, j), false, "camera");
                }
            }
        }
        let random = n.saturating_sub(list.len());
        let mut rng = Rng::new(seed);
        let (lo, ext) = (bounds.lo, bounds.extent());
        let diag = ext.length().max(f32::MIN_POSITIVE);
        for k in 0..random {
            let org = lo + ext * Vec3::new(rng.f32(), rng.f32(), rng.f32());
            let dir = rng.unit();
            if k % 2 == 0 {
                list.push(Ray::new(org, dir, 0.0, f32::INFINITY), false, "random");
            } else {
                let tmax = diag * rng.f32().max(1e-3);
                list.push(Ray::new(org, dir, 0.0, tmax), true, "random occlusion");
            }
        }
        Ok(list)
    }
}

/// A small seeded generator (SplitMix64): the lists must be the same from
/// run to run, and the library has no random dependency.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9e37_79b9_7f4a_7c15)
    }

    pub fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// A direction uniform on the unit sphere.
    pub fn unit(&mut self) -> Vec3 {
        let z = 2.0 * self.f32() - 1.0;
        let phi = std::f32::consts::TAU * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        let v = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        if v == Vec3::ZERO {
            Vec3::Z
        } else {
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_lists_are_reproducible() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let a = RayList::camera_and_random(None, b, 101, 7).unwrap();
        let c = RayList::camera_and_random(None, b, 101, 7).unwrap();
        assert_eq!(a.queries, c.queries);
        assert_eq!(a.len(), 101);
        assert_eq!(a.kinds["random"] + a.kinds["random occlusion"], 101);
        assert!(a.queries.iter().all(|q| q.ray.invalid_reason().is_none()));
    }
}
