//! The AVX2 kernel, and with it what the AVX-512 one shares: the whole
//! kernel but for the two points that [`Avx`] names. Its box test takes
//! the eight children of an eight-wide node at once; its triangle test is
//! SSE2's (four lanes); Embree's test runs packed where Embree's
//! arithmetic for this CPU is one this kernel has.

use std::arch::x86_64::*;

use super::sse2::{boxes_sse, triangles_sse};
use super::{moeller_lanes, Kernel, LaneHits, MoellerHits, RayPre};
use crate::accel::bvh::node::{Block, WideNode};
use crate::accel::bvh::packet::packets;
use crate::accel::bvh::traverse::queries;
use crate::geometry::moeller::{kernel as embree_kernel, Kernel as EmbreeKernel};

#[derive(Debug, Clone, Copy)]
pub struct Avx2(());

queries!(
    #[target_feature(enable = "avx2,avx,fma,bmi1,bmi2,lzcnt,popcnt")]
    query_avx2,
    Avx2(())
);

packets!(
    /// The packet traversal ([`crate::accel::bvh::packet`]) compiled for AVX2.
    ///
    /// # Safety
    /// Only after AVX2, AVX, FMA, BMI1/2, LZCNT and POPCNT were detected.
    #[target_feature(enable = "avx2,avx,fma,bmi1,bmi2,lzcnt,popcnt")]
    packet_avx2,
    query_avx2
);

/// What sets the AVX-512 kernel apart from the AVX2 one; the rest of both
/// is the one implementation of [`Kernel`] for every `Avx`, generic
/// rather than written twice, and monomorphised into each query so that
/// its calls inline there as a kernel's own would.
///
/// # Safety
/// Implemented only for tokens that exist only inside functions compiled
/// for AVX2, AVX and FMA (and, with `RCP14`, AVX-512F/VL), run after those
/// were detected.
pub(super) unsafe trait Avx: Copy {
    /// Whether the token's instruction sets have `rcp14` (AVX-512F/VL),
    /// the reciprocal of Embree's AVX-512 test, so that test runs packed.
    const RCP14: bool;

    /// The mask of the lanes where `tn <= tf` (ordered, so a NaN lane is
    /// not entered).
    ///
    /// # Safety
    /// Only inside the functions compiled for the token's instruction
    /// sets, run after they were detected.
    unsafe fn le_mask(tn: __m256, tf: __m256) -> u32;
}

// SAFETY: an `Avx2` token is made only by `query_avx2`, compiled for AVX2,
// AVX and FMA and run only after they were detected (`Detected`).
unsafe impl Avx for Avx2 {
    const RCP14: bool = false;

    #[inline(always)]
    unsafe fn le_mask(tn: __m256, tf: __m256) -> u32 {
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(tn, tf)) as u32
    }
}

impl<T: Avx> Kernel for T {
    #[inline(always)]
    fn boxes<const W: usize>(
        self,
        n: &WideNode<W>,
        r: &RayPre,
        tmax: f32,
        dist: &mut [f32; W],
    ) -> u32 {
        if W != 8 {
            return boxes_sse(n, r, tmax, dist);
        }
        // SAFETY: a `T` token exists only inside the functions compiled for
        // its instruction sets, AVX among them, run after they were
        // detected (the `Avx` contract); with W == 8 the node has 6 planes
        // of 8 floats (a `RayPre`'s plane indices are below 6) and `dist`
        // 8 floats.
        unsafe {
            let (tn, tf) = box8_avx(n.planes.as_ptr().cast(), r, tmax, dist.as_mut_ptr());
            T::le_mask(tn, tf)
        }
    }
    #[inline(always)]
    fn triangles(self, b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
        triangles_sse(b, r, tmax, out)
    }
    #[inline(always)]
    fn moeller(self, b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
        match embree_kernel() {
            // SAFETY: with `RCP14` a `T` token exists only inside the
            // functions compiled for AVX-512F/VL and FMA, run after they
            // were detected (the `Avx` contract).
            EmbreeKernel::Avx512 if T::RCP14 => unsafe { moeller4::<true>(b, r, tmax, out) },
            // SAFETY: a `T` token exists only inside the functions compiled
            // for AVX2 and FMA, run after they were detected (the `Avx`
            // contract).
            EmbreeKernel::Avx2 => unsafe { moeller4::<false>(b, r, tmax, out) },
            _ => moeller_lanes(b, r, tmax, out),
        }
    }
}

/// The box test of eight children with AVX: the entry distances to
/// `dist`, and the near and far distances `(tn, tf)`, whose comparison
/// each token makes as its instruction sets do best ([`Avx::le_mask`]).
///
/// # Safety
/// Only for kernels whose tokens exist after AVX was detected; `p`
/// must hold the 6 planes of 8 floats and `dist` room for 8.
#[inline(always)]
unsafe fn box8_avx(p: *const f32, r: &RayPre, tmax: f32, dist: *mut f32) -> (__m256, __m256) {
    let tn = _mm256_max_ps(
        _mm256_max_ps(
            slab!(8, p, r.near[0], r, inv, 0),
            slab!(8, p, r.near[1], r, inv, 1),
        ),
        _mm256_max_ps(
            slab!(8, p, r.near[2], r, inv, 2),
            _mm256_set1_ps(r.ray.tmin),
        ),
    );
    // Operand order matters: a NaN far plane must not reach `tf`
    // (the box test in the doc of `kernel`).
    let tf = _mm256_min_ps(
        _mm256_min_ps(
            slab!(8, p, r.far[0], r, inv_far, 0),
            slab!(8, p, r.far[1], r, inv_far, 1),
        ),
        _mm256_min_ps(slab!(8, p, r.far[2], r, inv_far, 2), _mm256_set1_ps(tmax)),
    );
    _mm256_storeu_ps(dist, tn);
    (tn, tf)
}

/// Embree's test of a block's four lanes at once, with fused products
/// as Embree's AVX2 and AVX-512 kernels have them and their
/// reciprocal (`rcp14` with `RCP14`, else `rcp`), operation for
/// operation as `geometry::moeller`'s lane test, so the bits are the
/// same.
///
/// # Safety
/// Only inside functions compiled for FMA (and for AVX-512F/VL with
/// `RCP14`), run after those were detected.
#[inline(always)]
pub(super) unsafe fn moeller4<const RCP14: bool>(
    b: &Block,
    r: &RayPre,
    tmax: f32,
    out: &mut MoellerHits,
) -> u32 {
    let v = &b.v;
    // SAFETY: every load reads one row of 4 floats of the block, every
    // store writes one array of 4 floats of `out`; the instruction
    // sets are the caller's promise.
    unsafe {
        let ld = |k: usize, a: usize| _mm_loadu_ps(v[k][a].as_ptr());
        let cross = |ax: __m128, ay: __m128, az: __m128, bx: __m128, by: __m128, bz: __m128| {
            (
                _mm_fmsub_ps(ay, bz, _mm_mul_ps(az, by)),
                _mm_fmsub_ps(az, bx, _mm_mul_ps(ax, bz)),
                _mm_fmsub_ps(ax, by, _mm_mul_ps(ay, bx)),
            )
        };
        let dot = |ax: __m128, ay: __m128, az: __m128, bx: __m128, by: __m128, bz: __m128| {
            _mm_fmadd_ps(ax, bx, _mm_fmadd_ps(ay, by, _mm_mul_ps(az, bz)))
        };
        let (v0x, v0y, v0z) = (ld(0, 0), ld(0, 1), ld(0, 2));
        let e1 = (
            _mm_sub_ps(v0x, ld(1, 0)),
            _mm_sub_ps(v0y, ld(1, 1)),
            _mm_sub_ps(v0z, ld(1, 2)),
        );
        let e2 = (
            _mm_sub_ps(ld(2, 0), v0x),
            _mm_sub_ps(ld(2, 1), v0y),
            _mm_sub_ps(ld(2, 2), v0z),
        );
        let ng = cross(e2.0, e2.1, e2.2, e1.0, e1.1, e1.2);
        let d = r.ray.dir;
        let (dx, dy, dz) = (_mm_set1_ps(d.x), _mm_set1_ps(d.y), _mm_set1_ps(d.z));
        let c = (
            _mm_sub_ps(v0x, _mm_set1_ps(r.org[0])),
            _mm_sub_ps(v0y, _mm_set1_ps(r.org[1])),
            _mm_sub_ps(v0z, _mm_set1_ps(r.org[2])),
        );
        let rr = cross(c.0, c.1, c.2, dx, dy, dz);
        let den = dot(ng.0, ng.1, ng.2, dx, dy, dz);
        let sign = _mm_and_ps(den, _mm_set1_ps(-0.0));
        let abs_den = _mm_andnot_ps(_mm_set1_ps(-0.0), den);
        let u = _mm_xor_ps(dot(rr.0, rr.1, rr.2, e2.0, e2.1, e2.2), sign);
        let vv = _mm_xor_ps(dot(rr.0, rr.1, rr.2, e1.0, e1.1, e1.2), sign);
        let z = _mm_setzero_ps();
        let edges = _mm_and_ps(
            _mm_and_ps(_mm_cmpneq_ps(den, z), _mm_cmpge_ps(u, z)),
            _mm_and_ps(
                _mm_cmpge_ps(vv, z),
                _mm_cmple_ps(_mm_add_ps(u, vv), abs_den),
            ),
        );
        if _mm_movemask_ps(edges) == 0 {
            return 0;
        }
        let t = _mm_xor_ps(dot(ng.0, ng.1, ng.2, c.0, c.1, c.2), sign);
        let (tmin4, tmax4) = (_mm_set1_ps(r.ray.tmin), _mm_set1_ps(tmax));
        let depth = _mm_and_ps(
            _mm_cmplt_ps(_mm_mul_ps(abs_den, tmin4), t),
            _mm_cmplt_ps(t, _mm_mul_ps(abs_den, tmax4)),
        );
        let ok = _mm_and_ps(edges, depth);
        if _mm_movemask_ps(ok) == 0 {
            return 0;
        }
        let r0 = if RCP14 {
            _mm_rcp14_ps(abs_den)
        } else {
            _mm_rcp_ps(abs_den)
        };
        let rcp = _mm_fmadd_ps(r0, _mm_fnmadd_ps(abs_den, r0, _mm_set1_ps(1.0)), r0);
        let tt = _mm_mul_ps(t, rcp);
        let ok = _mm_and_ps(
            ok,
            _mm_and_ps(_mm_cmpgt_ps(tt, tmin4), _mm_cmplt_ps(tt, tmax4)),
        );
        let mask = _mm_movemask_ps(ok) as u32;
        if mask != 0 {
            _mm_storeu_ps(out.t.as_mut_ptr(), tt);
            _mm_storeu_ps(out.u.as_mut_ptr(), _mm_mul_ps(u, rcp));
            _mm_storeu_ps(out.v.as_mut_ptr(), _mm_mul_ps(vv, rcp));
            _mm_storeu_ps(out.ng[0].as_mut_ptr(), ng.0);
            _mm_storeu_ps(out.ng[1].as_mut_ptr(), ng.1);
            _mm_storeu_ps(out.ng[2].as_mut_ptr(), ng.2);
        }
        mask
    }
}
