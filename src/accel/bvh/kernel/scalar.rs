//! The scalar kernel ([`Scalar`]). Its query is compiled for no
//! instruction set of its own, so the closures of its box test lose
//! nothing.

use super::{scalar_lanes, Kernel, LaneHits, RayPre};
use crate::accel::bvh::node::{Block, WideNode, LANES};
use crate::accel::bvh::traverse::queries;

queries!(query_scalar, Scalar);

/// The portable kernel: plain loops, the reference the SIMD ones are
/// checked against.
#[derive(Debug, Clone, Copy)]
pub struct Scalar;

impl Kernel for Scalar {
    #[inline(always)]
    fn boxes<const W: usize>(
        self,
        n: &WideNode<W>,
        r: &RayPre,
        tmax: f32,
        dist: &mut [f32; W],
    ) -> u32 {
        let mut mask = 0;
        for (i, d) in dist.iter_mut().enumerate() {
            let tn = |plane: usize, a: usize| (n.planes[plane][i] - r.org[a]) * r.inv[a];
            let tf = |plane: usize, a: usize| (n.planes[plane][i] - r.org[a]) * r.inv_far[a];
            let tn = tn(r.near[0], 0)
                .max(tn(r.near[1], 1))
                .max(tn(r.near[2], 2))
                .max(r.ray.tmin);
            let tf = tf(r.far[0], 0)
                .min(tf(r.far[1], 1))
                .min(tf(r.far[2], 2))
                .min(tmax);
            *d = tn;
            mask |= ((tn <= tf) as u32) << i;
        }
        mask
    }

    #[inline(always)]
    fn triangles(self, b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
        scalar_lanes(b, r, tmax, (1 << LANES) - 1, out)
    }
}
