//! Triangles tested as Embree 3 tests them, for the Embree 3 shim: a
//! program that swaps its accelerator should see the answers it sees under
//! stock Embree, and where a ray runs through an edge shared by two
//! triangles the answer is decided by rounding. There the watertight test
//! of [`super::triangle`] and Embree's variant of Möller and Trumbore's
//! test (Embree 3.13's `triangle_intersector_moeller.h`, the kernel of its
//! BVHs of `triangle4` leaves) part ways, by a few pixels in an image.
//!
//! So this is Embree's test with its floating-point operations in its
//! order: `e1 = v0 - v1`, `e2 = v2 - v0`, `Ng = e2 × e1`, the edge
//! functions `U`, `V` and the distance `T` unnormalised with the sign of
//! `Ng · D` folded in, and `t`, `u`, `v` through Embree's reciprocal (the
//! instruction set's approximation and one Newton step). One comparison
//! differs: `T < |den| · tmax` where Embree has `≤`, so the segment is
//! open at both ends as everywhere in librsa (API.md). An RSA narrows
//! `tmax` to the closest hit so far, so a second triangle at exactly that
//! distance (a ray through a shared edge, which both neighbours claim)
//! does not replace the first: the first tested wins, as within one of
//! Embree's leaves (its lanes keep the first of equal distances). With
//! `≤` the last would win, and small scenes, one leaf in Embree, would
//! answer otherwise than Embree on every such ray. And `t` itself, after
//! the reciprocal, must lie inside the segment too, as librsa's contract
//! says (Embree checks only `T`). Its products are
//! fused where Embree's kernel for this CPU fuses them (its AVX2 and
//! AVX-512 kernels; its SSE and AVX ones round each), and its reciprocal
//! starts from the approximation that kernel uses (`rcp14` or `rcp`), so
//! the same bits come out on the same CPU.
//!
//! It is not watertight: a ray through a shared edge may hit both
//! neighbours or neither, as under Embree. Nothing but the shim (and a
//! scene that asks for it) uses it.
//!
//! `unsafe` here: the reciprocal's intrinsics, and calling the test
//! compiled for an instruction set, both only after that set was detected.

use std::sync::OnceLock;

use glam::Vec3;

use super::triangle::Triangle;
use super::{Hit, Ray, NO_HIT};

/// The arithmetic of one of Embree's kernels.
trait Arith {
    /// Whether its products are fused (its AVX2, AVX-512 and NEON kernels).
    const FUSED: bool;
    /// Whether its reciprocal takes a Newton step after the approximation
    /// (all but NEON, whose "approximation" is a division).
    const NEWTON: bool = true;
    /// The instruction set's approximate reciprocal.
    fn approx_rcp(a: f32) -> f32;
}

/// Embree's AVX-512 kernel: fused products, `rcp14`.
#[cfg(target_arch = "x86_64")]
struct Avx512;

/// Embree's AVX2 kernel: fused products, `rcp`.
#[cfg(target_arch = "x86_64")]
struct Avx2;

/// Embree's SSE and AVX kernels: each product rounded, `rcp`.
#[cfg(target_arch = "x86_64")]
struct Sse;

/// Elsewhere (Embree's NEON kernel): fused products, a true division.
#[cfg(not(target_arch = "x86_64"))]
struct Portable;

#[cfg(target_arch = "x86_64")]
impl Arith for Avx512 {
    const FUSED: bool = true;
    #[inline(always)]
    fn approx_rcp(a: f32) -> f32 {
        use std::arch::x86_64::{_mm_cvtss_f32, _mm_rcp14_ps, _mm_set1_ps};
        // SAFETY: only reached from `intersect_avx512`, which runs only
        // once AVX-512 F and VL were detected.
        unsafe { _mm_cvtss_f32(_mm_rcp14_ps(_mm_set1_ps(a))) }
    }
}

#[cfg(target_arch = "x86_64")]
impl Arith for Avx2 {
    const FUSED: bool = true;
    #[inline(always)]
    fn approx_rcp(a: f32) -> f32 {
        sse_rcp(a)
    }
}

#[cfg(target_arch = "x86_64")]
impl Arith for Sse {
    const FUSED: bool = false;
    #[inline(always)]
    fn approx_rcp(a: f32) -> f32 {
        sse_rcp(a)
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sse_rcp(a: f32) -> f32 {
    use std::arch::x86_64::{_mm_cvtss_f32, _mm_rcp_ps, _mm_set1_ps};
    // SAFETY: SSE is part of every x86-64 CPU.
    unsafe { _mm_cvtss_f32(_mm_rcp_ps(_mm_set1_ps(a))) }
}

#[cfg(not(target_arch = "x86_64"))]
impl Arith for Portable {
    const FUSED: bool = true;
    const NEWTON: bool = false;
    #[inline(always)]
    fn approx_rcp(a: f32) -> f32 {
        1.0 / a
    }
}

/// `a * b + c` as kernel `A` computes it.
#[inline(always)]
fn madd<A: Arith>(a: f32, b: f32, c: f32) -> f32 {
    if A::FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// `a * b - c` as kernel `A` computes it.
#[inline(always)]
fn msub<A: Arith>(a: f32, b: f32, c: f32) -> f32 {
    if A::FUSED {
        a.mul_add(b, -c)
    } else {
        a * b - c
    }
}

/// Embree's `rcp`: the approximation and one Newton step, `r + r (1 - a r)`.
#[inline(always)]
fn rcp<A: Arith>(a: f32) -> f32 {
    let r = A::approx_rcp(a);
    if !A::NEWTON {
        r
    } else if A::FUSED {
        r.mul_add((-a).mul_add(r, 1.0), r)
    } else {
        r + r * (1.0 - a * r)
    }
}

#[inline(always)]
fn cross<A: Arith>(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(
        msub::<A>(a.y, b.z, a.z * b.y),
        msub::<A>(a.z, b.x, a.x * b.z),
        msub::<A>(a.x, b.y, a.y * b.x),
    )
}

#[inline(always)]
fn dot<A: Arith>(a: Vec3, b: Vec3) -> f32 {
    madd::<A>(a.x, b.x, madd::<A>(a.y, b.y, a.z * b.z))
}

/// `x` with its sign bit flipped where `sign` (0 or the sign bit) has it.
#[inline(always)]
fn xor_sign(x: f32, sign: u32) -> f32 {
    f32::from_bits(x.to_bits() ^ sign)
}

#[inline(always)]
fn test<A: Arith>(tri: &Triangle, ray: &Ray) -> Option<Hit> {
    let [v0, v1, v2] = tri.v;
    let e1 = v0 - v1;
    let e2 = v2 - v0;
    let ng = cross::<A>(e2, e1);
    let c = v0 - ray.org;
    let r = cross::<A>(c, ray.dir);
    let den = dot::<A>(ng, ray.dir);
    let abs_den = den.abs();
    let sign = den.to_bits() & 0x8000_0000;
    let u = xor_sign(dot::<A>(r, e2), sign);
    let v = xor_sign(dot::<A>(r, e1), sign);
    if !(den != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= abs_den) {
        return None;
    }
    let t = xor_sign(dot::<A>(ng, c), sign);
    if !(abs_den * ray.tmin < t && t < abs_den * ray.tmax) {
        return None;
    }
    let rcp = rcp::<A>(abs_den);
    let t = t * rcp;
    // The approximate reciprocal may put t itself a rounding outside the
    // segment that T passed; librsa's contract holds t inside (and a
    // query continued from `tmin = t`, as the shim continues past a hit
    // a filter rejected, must not find the same hit again).
    if !(t > ray.tmin && t < ray.tmax) {
        return None;
    }
    Some(Hit {
        t,
        id: NO_HIT,
        u: u * rcp,
        v: v * rcp,
        normal: ng,
    })
}

/// Which of Embree's kernels this CPU gets, decided as Embree decides it
/// (the BVH's packed test of four lanes follows it), at most the level
/// `RSA_ISA` allows ([`crate::isa`]; Embree itself is not capped, so
/// under a cap below the CPU's the test's bits may differ from Embree's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kernel {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Sse,
    #[cfg(not(target_arch = "x86_64"))]
    Portable,
}

pub(crate) fn kernel() -> Kernel {
    static KERNEL: OnceLock<Kernel> = OnceLock::new();
    *KERNEL.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = is_x86_feature_detected!("avx2")
                && is_x86_feature_detected!("fma")
                && is_x86_feature_detected!("bmi1")
                && is_x86_feature_detected!("bmi2")
                && is_x86_feature_detected!("lzcnt");
            // Embree's AVX-512 kernels are its "SKX" ones.
            let avx512 = avx2
                && is_x86_feature_detected!("avx512f")
                && is_x86_feature_detected!("avx512cd")
                && is_x86_feature_detected!("avx512dq")
                && is_x86_feature_detected!("avx512bw")
                && is_x86_feature_detected!("avx512vl");
            use crate::isa::{allows, Level};
            if avx512 && allows(Level::Avx512) {
                Kernel::Avx512
            } else if avx2 && allows(Level::Avx2) {
                Kernel::Avx2
            } else {
                Kernel::Sse
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Kernel::Portable
        }
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,fma")]
unsafe fn intersect_avx512(tri: &Triangle, ray: &Ray) -> Option<Hit> {
    test::<Avx512>(tri, ray)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn intersect_avx2(tri: &Triangle, ray: &Ray) -> Option<Hit> {
    test::<Avx2>(tri, ray)
}

/// Embree's test of `tri` against `ray`, two-sided; `u`, `v` are the
/// barycentrics of `v1` and `v2`, `normal` is Embree's `Ng`, `e2 × e1`
/// (the direction of `(v1 - v0) × (v2 - v0)`).
///
/// Out of line: inline, its kernels grew [`super::Primitive::intersect`],
/// through which every RSA tests every primitive, and the kd-tree's
/// counting on / off went from 1.01-1.05 to 1.04-1.06 on the SPD scenes
/// (`rayshoot bench --accel kdtree`, processes alternated), which have
/// none of these triangles.
#[inline(never)]
pub fn intersect(tri: &Triangle, ray: &Ray) -> Option<Hit> {
    lane_test(kernel(), tri, ray)
}

/// The test with the arithmetic of Embree's kernel `k`, which must be one
/// this CPU has: `kernel()` itself, or one the caller checked (the tests
/// of the BVH's packed form).
#[inline(always)]
pub(crate) fn lane_test(k: Kernel, tri: &Triangle, ray: &Ray) -> Option<Hit> {
    match k {
        // SAFETY: `kernel()` chooses these only after detecting their
        // sets, and other callers check them first.
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 => unsafe { intersect_avx512(tri, ray) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 => unsafe { intersect_avx2(tri, ray) },
        #[cfg(target_arch = "x86_64")]
        Kernel::Sse => test::<Sse>(tri, ray),
        #[cfg(not(target_arch = "x86_64"))]
        Kernel::Portable => test::<Portable>(tri, ray),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Triangle {
        Triangle {
            v: [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ],
        }
    }

    #[test]
    fn an_inner_point_is_hit_from_both_sides_with_the_barycentrics_of_v1_and_v2() {
        for (z, dz) in [(1.0, -1.0), (-1.0, 1.0)] {
            let ray = Ray::new(Vec3::new(0.5, 0.25, z), Vec3::new(0.0, 0.0, dz), 0.0, 10.0);
            let h = intersect(&tri(), &ray).expect("hit");
            // t, u and v go through Embree's approximate reciprocal: a
            // few ulps off the true quotient.
            assert!((h.t - 1.0).abs() < 1e-6, "{h:?}");
            assert!(
                (h.u - 0.25).abs() < 1e-6 && (h.v - 0.125).abs() < 1e-6,
                "{h:?}"
            );
            assert!(h.normal.dot(tri().normal()) > 0.0);
        }
    }

    #[test]
    fn the_segment_is_open_at_both_ends() {
        let at = |tmin: f32, tmax: f32| {
            let ray = Ray::new(
                Vec3::new(0.5, 0.5, 1.0),
                Vec3::new(0.0, 0.0, -1.0),
                tmin,
                tmax,
            );
            intersect(&tri(), &ray).is_some()
        };
        assert!(at(0.0, 1.5));
        assert!(!at(0.0, 1.0));
        assert!(!at(1.0, 2.0));
        assert!(!at(0.0, 0.5));
    }

    #[test]
    fn it_agrees_with_the_watertight_test_away_from_the_edges() {
        let t = tri();
        let mut n = 0;
        for i in 0..40 {
            for j in 0..40 {
                let (x, y) = (i as f32 * 0.06 - 0.2, j as f32 * 0.06 - 0.2);
                let ray = Ray::new(
                    Vec3::new(x, y, 3.0),
                    Vec3::new(0.1, -0.05, -1.0),
                    0.0,
                    100.0,
                );
                let p = ray.at(3.0);
                let inside = p.x > 1e-3 && p.y > 1e-3 && p.x + p.y < 2.0 - 1e-3;
                let outside = p.x < -1e-3 || p.y < -1e-3 || p.x + p.y > 2.0 + 1e-3;
                let (a, b) = (intersect(&t, &ray), t.intersect(&ray));
                if inside || outside {
                    assert_eq!(a.is_some(), inside, "{x} {y}");
                    assert_eq!(b.is_some(), inside, "{x} {y}");
                    if let (Some(a), Some(b)) = (a, b) {
                        assert!((a.t - b.t).abs() <= 1e-5 * b.t);
                        n += 1;
                    }
                }
            }
        }
        assert!(n > 300, "{n}");
    }
}
