//! The SSE2 kernel, which x86-64 always has: the box test four children
//! at a time and the watertight test of four lanes, both of which the
//! AVX kernels use too (the triangle test as it is, the box test for
//! nodes other than eight wide).

use std::arch::x86_64::*;

use super::{scalar_lanes, Kernel, LaneHits, RayPre};
use crate::accel::bvh::node::{Block, WideNode};
use crate::accel::bvh::traverse::queries;

#[derive(Debug, Clone, Copy)]
pub struct Sse2(());

queries!(query_sse2, Sse2(()));

/// The box test of four children with SSE: planes of 4 floats at
/// `p + plane * stride`, distances to `dist`.
///
/// # Safety
/// `p + plane * stride` must hold 4 floats for planes 0..6 and `dist`
/// room for 4 (SSE2 is part of x86-64).
#[inline(always)]
unsafe fn box4_sse(p: *const f32, stride: usize, r: &RayPre, tmax: f32, dist: *mut f32) -> u32 {
    let tn = _mm_max_ps(
        _mm_max_ps(
            slab!(4, p, stride, r.near[0], r, inv, 0),
            slab!(4, p, stride, r.near[1], r, inv, 1),
        ),
        _mm_max_ps(
            slab!(4, p, stride, r.near[2], r, inv, 2),
            _mm_set1_ps(r.ray.tmin),
        ),
    );
    // Operand order matters: a NaN far plane must not reach `tf`
    // (the box test in the doc of `kernel`).
    let tf = _mm_min_ps(
        _mm_min_ps(
            slab!(4, p, stride, r.far[0], r, inv_far, 0),
            slab!(4, p, stride, r.far[1], r, inv_far, 1),
        ),
        _mm_min_ps(
            slab!(4, p, stride, r.far[2], r, inv_far, 2),
            _mm_set1_ps(tmax),
        ),
    );
    _mm_storeu_ps(dist, tn);
    _mm_movemask_ps(_mm_cmple_ps(tn, tf)) as u32
}

/// The box test of `W` children four at a time with SSE.
#[inline(always)]
pub(super) fn boxes_sse<const W: usize>(
    n: &WideNode<W>,
    r: &RayPre,
    tmax: f32,
    dist: &mut [f32; W],
) -> u32 {
    const { assert!(W.is_multiple_of(4)) };
    let p = n.planes.as_ptr().cast::<f32>();
    let mut mask = 0;
    let mut q = 0;
    while q < W {
        // SAFETY: `planes` is 6 rows of W floats (so rows are W apart)
        // and `dist` W floats, with `q + 4 <= W`; the plane indices of
        // a `RayPre` are below 6.
        mask |= unsafe { box4_sse(p.add(q), W, r, tmax, dist.as_mut_ptr().add(q)) } << q;
        q += 4;
    }
    mask
}

/// The watertight test of a block's four lanes with SSE: the same
/// operations as `Triangle::intersect`, in the same order.
#[inline(always)]
pub(super) fn triangles_sse(b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
    let [kx, ky, kz] = r.k;
    let v = &b.v;
    // SAFETY: SSE2 is part of x86-64; every load reads one row of 4
    // floats of the block, every store writes one array of 4 floats of
    // `out`.
    let (mut mask, zero) = unsafe {
        let (ox, oy, oz) = (
            _mm_set1_ps(r.org[kx]),
            _mm_set1_ps(r.org[ky]),
            _mm_set1_ps(r.org[kz]),
        );
        let (sx, sy, sz) = (
            _mm_set1_ps(r.shear[0]),
            _mm_set1_ps(r.shear[1]),
            _mm_set1_ps(r.shear[2]),
        );
        let az = _mm_sub_ps(_mm_loadu_ps(v[0][kz].as_ptr()), oz);
        let bz = _mm_sub_ps(_mm_loadu_ps(v[1][kz].as_ptr()), oz);
        let cz = _mm_sub_ps(_mm_loadu_ps(v[2][kz].as_ptr()), oz);
        let ax = _mm_sub_ps(
            _mm_sub_ps(_mm_loadu_ps(v[0][kx].as_ptr()), ox),
            _mm_mul_ps(sx, az),
        );
        let ay = _mm_sub_ps(
            _mm_sub_ps(_mm_loadu_ps(v[0][ky].as_ptr()), oy),
            _mm_mul_ps(sy, az),
        );
        let bx = _mm_sub_ps(
            _mm_sub_ps(_mm_loadu_ps(v[1][kx].as_ptr()), ox),
            _mm_mul_ps(sx, bz),
        );
        let by = _mm_sub_ps(
            _mm_sub_ps(_mm_loadu_ps(v[1][ky].as_ptr()), oy),
            _mm_mul_ps(sy, bz),
        );
        let cx = _mm_sub_ps(
            _mm_sub_ps(_mm_loadu_ps(v[2][kx].as_ptr()), ox),
            _mm_mul_ps(sx, cz),
        );
        let cy = _mm_sub_ps(
            _mm_sub_ps(_mm_loadu_ps(v[2][ky].as_ptr()), oy),
            _mm_mul_ps(sy, cz),
        );
        let u = _mm_sub_ps(_mm_mul_ps(cx, by), _mm_mul_ps(cy, bx));
        let vv = _mm_sub_ps(_mm_mul_ps(ax, cy), _mm_mul_ps(ay, cx));
        let w = _mm_sub_ps(_mm_mul_ps(bx, ay), _mm_mul_ps(by, ax));
        let z = _mm_setzero_ps();
        let zero = _mm_movemask_ps(_mm_or_ps(
            _mm_or_ps(_mm_cmpeq_ps(u, z), _mm_cmpeq_ps(vv, z)),
            _mm_cmpeq_ps(w, z),
        )) as u32;
        let neg = _mm_or_ps(
            _mm_or_ps(_mm_cmplt_ps(u, z), _mm_cmplt_ps(vv, z)),
            _mm_cmplt_ps(w, z),
        );
        let pos = _mm_or_ps(
            _mm_or_ps(_mm_cmpgt_ps(u, z), _mm_cmpgt_ps(vv, z)),
            _mm_cmpgt_ps(w, z),
        );
        let inside = (_mm_movemask_ps(_mm_and_ps(neg, pos)) as u32 ^ 0xf) & !zero;
        if inside == 0 {
            (0, zero)
        } else {
            let det = _mm_add_ps(_mm_add_ps(u, vv), w);
            let num = _mm_add_ps(
                _mm_add_ps(
                    _mm_mul_ps(u, _mm_mul_ps(sz, az)),
                    _mm_mul_ps(vv, _mm_mul_ps(sz, bz)),
                ),
                _mm_mul_ps(w, _mm_mul_ps(sz, cz)),
            );
            let tt = _mm_div_ps(num, det);
            let ok = _mm_and_ps(
                _mm_and_ps(
                    _mm_cmpneq_ps(det, z),
                    _mm_cmpgt_ps(tt, _mm_set1_ps(r.ray.tmin)),
                ),
                _mm_cmplt_ps(tt, _mm_set1_ps(tmax)),
            );
            let hit = inside & _mm_movemask_ps(ok) as u32;
            if hit != 0 {
                _mm_storeu_ps(out.t.as_mut_ptr(), tt);
                _mm_storeu_ps(out.v.as_mut_ptr(), vv);
                _mm_storeu_ps(out.w.as_mut_ptr(), w);
                _mm_storeu_ps(out.det.as_mut_ptr(), det);
            }
            (hit, zero)
        }
    };
    if zero != 0 {
        mask |= edge_lanes(b, r, tmax, zero, out);
    }
    mask
}

/// The lanes of `zero` (edge functions with an exact zero), decided by
/// the library's scalar test, which goes to double precision there.
#[cold]
#[inline(never)]
fn edge_lanes(b: &Block, r: &RayPre, tmax: f32, zero: u32, out: &mut LaneHits) -> u32 {
    scalar_lanes(b, r, tmax, zero, out)
}

impl Kernel for Sse2 {
    #[inline(always)]
    fn boxes<const W: usize>(
        self,
        n: &WideNode<W>,
        r: &RayPre,
        tmax: f32,
        dist: &mut [f32; W],
    ) -> u32 {
        boxes_sse(n, r, tmax, dist)
    }
    #[inline(always)]
    fn triangles(self, b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
        triangles_sse(b, r, tmax, out)
    }
}
