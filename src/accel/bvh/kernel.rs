//! The SIMD kernels: the box test of all children of a wide node at once,
//! and the packed watertight triangle test of a block of four. One kernel
//! per instruction set, chosen at run time from what the CPU has
//! (AVX-512, AVX2, SSE2; the scalar one everywhere else), and a whole
//! query runs inside one function compiled for that instruction set
//! ([`Detected::query`]), so that every kernel call inlines into the
//! traversal. For that the kernels are `#[inline(always)]` and use no
//! closures (a closure outside a `#[target_feature]` function does not
//! get its features, and the intrinsics inside it would stay calls).
//!
//! Box test: the slab test with the near and far planes picked once per ray
//! by the signs of its direction, so that an empty slot (+inf, -inf) is
//! never entered, `(plane - org) * inv` (no fused form, whose cancellation
//! error is unbounded), and the far distances widened by a few ulps (by a
//! widened inverse, at no cost) so that rounding never loses a box the ray
//! touches. A direction component that is zero (or nearly) gets a large
//! finite inverse: no NaN ever appears.
//!
//! Triangle test: the same floating-point operations, in the same order, as
//! `geometry::triangle::Triangle::intersect` (Woop, Benthin and Wald's
//! watertight test) on four lanes, so the answers are bit-identical; a lane
//! whose edge functions include an exact zero (the ray through an edge or
//! vertex) is decided by that scalar test itself, in double precision, as
//! the library always does.
//!
//! Embree's triangle test (a scene of the Embree 3 shim's): `moeller4`,
//! the operations of `geometry::moeller`'s lane test on four lanes, with
//! the same fused products and reciprocal, where this kernel's instruction
//! set has Embree's arithmetic for this CPU; lane by lane elsewhere.
//!
//! `unsafe` is in this file only: calling a function compiled for an
//! instruction set (sound because the kernel's token exists only after the
//! set was detected) and the SIMD loads and stores (in bounds by the
//! array types).

use crate::geometry::triangle::Triangle;
use crate::geometry::{Hit, Ray};
use crate::stats::{Ctx, Instrument};

use super::node::{Block, WideNode, LANES};
use super::traverse::{queries, Tree};

/// The far distances of a box are widened by this factor (through the
/// inverse direction they are computed with): its 2^-20 exceeds the
/// relative error of `(plane - org) * inv` on both distances (three
/// roundings each, 2^-24 apiece) with room to spare.
const FAR_WIDEN: f32 = 1.0 + 1.0 / (1 << 20) as f32;

/// A direction component below this in magnitude is treated as this (its
/// inverse stays finite).
const TINY_DIR: f32 = 1e-18;

/// What both tests need of a ray, computed once per query.
#[derive(Debug, Clone, Copy)]
pub struct RayPre {
    ray: Ray,
    org: [f32; 3],
    inv: [f32; 3],
    /// `inv` widened by `FAR_WIDEN`, for the far planes.
    inv_far: [f32; 3],
    /// Plane index (in `WideNode::planes`) of the near and far side of a
    /// box on each axis.
    near: [usize; 3],
    far: [usize; 3],
    /// The watertight test's axes (kx, ky, kz) and shear (sx, sy, sz).
    k: [usize; 3],
    shear: [f32; 3],
}

impl RayPre {
    #[inline(always)]
    pub fn new(ray: &Ray) -> RayPre {
        let d = ray.dir;
        let mut inv = [0.0; 3];
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            let da = if d[a].abs() < TINY_DIR {
                TINY_DIR.copysign(d[a])
            } else {
                d[a]
            };
            inv[a] = 1.0 / da;
            let neg = d[a].is_sign_negative() as usize;
            near[a] = 2 * a + neg;
            far[a] = 2 * a + 1 - neg;
        }
        // Exactly as Triangle::intersect chooses them.
        let ad = d.abs();
        let kz = if ad.x > ad.y {
            if ad.x > ad.z {
                0
            } else {
                2
            }
        } else if ad.y > ad.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        RayPre {
            ray: *ray,
            org: ray.org.to_array(),
            inv,
            inv_far: [inv[0] * FAR_WIDEN, inv[1] * FAR_WIDEN, inv[2] * FAR_WIDEN],
            near,
            far,
            k: [kx, ky, kz],
            shear: [d[kx] * sz, d[ky] * sz, sz],
        }
    }
}

/// What the packed triangle test gives of each lane it hits: the distance
/// and the terms of the barycentrics, `u = v / det` and `v = w / det` as
/// `Triangle::intersect` computes them (a lane decided by that scalar test
/// itself has its barycentrics in `v`, `w` and `det = 1`).
#[derive(Debug, Default, Clone, Copy)]
pub struct LaneHits {
    pub t: [f32; LANES],
    pub v: [f32; LANES],
    pub w: [f32; LANES],
    pub det: [f32; LANES],
}

impl LaneHits {
    #[inline(always)]
    fn set_scalar(&mut self, lane: usize, h: &Hit) {
        self.t[lane] = h.t;
        self.v[lane] = h.u;
        self.w[lane] = h.v;
        self.det[lane] = 1.0;
    }
}

/// A kernel: a zero-sized token of an instruction set that exists only
/// once the set has been detected.
pub trait Kernel: Copy {
    /// Tests `ray` against the `W` child boxes of `n` within `(tmin,
    /// tmax)`: the mask of the children entered, their entry distances in
    /// `dist`.
    fn boxes<const W: usize>(
        self,
        n: &WideNode<W>,
        r: &RayPre,
        tmax: f32,
        dist: &mut [f32; W],
    ) -> u32;
    /// The watertight test of the four lanes of triangle block `b` within
    /// `(tmin, tmax)`: the mask of the lanes hit, their distances and
    /// barycentric terms in `out` (lanes not hit are left as they were).
    fn triangles(self, b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32;
    /// Embree's test ([`crate::geometry::moeller`]) of the four lanes of
    /// triangle block `b` within `(tmin, tmax)`: the mask of the lanes hit,
    /// their hits in `out`. One lane at a time here; the AVX2 and AVX-512
    /// kernels test the four at once when Embree's arithmetic for this CPU
    /// is theirs.
    #[inline(always)]
    fn moeller(self, b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
        moeller_lanes(b, r, tmax, out)
    }
}

/// What Embree's test gives of each lane it hits.
#[derive(Debug, Default, Clone, Copy)]
pub struct MoellerHits {
    pub t: [f32; LANES],
    pub u: [f32; LANES],
    pub v: [f32; LANES],
    pub ng: [[f32; LANES]; 3],
}

impl MoellerHits {
    /// The hit record of lane `lane`, for object `id`.
    #[inline(always)]
    pub fn hit(&self, lane: usize, id: u32) -> Hit {
        Hit {
            t: self.t[lane],
            id,
            u: self.u[lane],
            v: self.v[lane],
            normal: glam::Vec3::new(self.ng[0][lane], self.ng[1][lane], self.ng[2][lane]),
        }
    }
}

/// Embree's test of a block, one lane at a time (lanes not in use have NaN
/// vertices and fail it).
#[inline(never)]
fn moeller_lanes(b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
    let ray = Ray { tmax, ..r.ray };
    let mut mask = 0;
    for lane in 0..LANES {
        if let Some(h) = crate::geometry::moeller::intersect(
            &Triangle {
                v: b.vertices(lane),
            },
            &ray,
        ) {
            out.t[lane] = h.t;
            out.u[lane] = h.u;
            out.v[lane] = h.v;
            for a in 0..3 {
                out.ng[a][lane] = h.normal[a];
            }
            mask |= 1 << lane;
        }
    }
    mask
}

/// The instruction sets there are kernels for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    Avx512,
    Avx2,
    Sse2,
    Scalar,
}

impl Simd {
    pub const ALL: [Simd; 4] = [Simd::Avx512, Simd::Avx2, Simd::Sse2, Simd::Scalar];

    pub fn name(self) -> &'static str {
        match self {
            Simd::Avx512 => "avx512",
            Simd::Avx2 => "avx2",
            Simd::Sse2 => "sse2",
            Simd::Scalar => "scalar",
        }
    }

    pub fn parse(s: &str) -> Option<Simd> {
        Simd::ALL.into_iter().find(|k| k.name() == s)
    }

    /// The instruction set level of the kernel.
    pub fn level(self) -> crate::isa::Level {
        use crate::isa::Level;
        match self {
            Simd::Avx512 => Level::Avx512,
            Simd::Avx2 => Level::Avx2,
            Simd::Sse2 => Level::Sse2,
            Simd::Scalar => Level::Scalar,
        }
    }

    /// Whether this CPU can run the kernel and `RSA_ISA` lets it
    /// ([`crate::isa`]).
    pub fn available(self) -> bool {
        crate::isa::allows(self.level()) && self.on_cpu()
    }

    /// Whether this CPU can run the kernel.
    fn on_cpu(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512vl")
                    && Simd::Avx2.on_cpu()
            }
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => {
                is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("avx")
                    && is_x86_feature_detected!("fma")
                    && is_x86_feature_detected!("bmi1")
                    && is_x86_feature_detected!("bmi2")
                    && is_x86_feature_detected!("lzcnt")
                    && is_x86_feature_detected!("popcnt")
            }
            #[cfg(target_arch = "x86_64")]
            Simd::Sse2 => true,
            Simd::Scalar => true,
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best kernel this CPU has.
    pub fn best() -> Simd {
        Simd::ALL
            .into_iter()
            .find(|k| k.available())
            .unwrap_or(Simd::Scalar)
    }
}

/// A kernel this CPU was found to have: the only way to run one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Detected(Simd);

impl Detected {
    pub fn new(simd: Simd) -> Option<Detected> {
        simd.available().then_some(Detected(simd))
    }

    pub fn simd(self) -> Simd {
        self.0
    }

    /// The closest hit (with `ANY`, whether there is one: `Some` of a
    /// placeholder), by the traversal compiled for this kernel.
    #[inline(always)]
    pub fn query<I: Instrument, const W: usize, const S: usize, const ANY: bool>(
        self,
        tree: &Tree<W>,
        ray: &Ray,
        ctx: &mut Ctx<'_, I>,
    ) -> Option<Hit> {
        match self.0 {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Detected` holds `Avx512` only if AVX-512F/VL and
            // the AVX2 set were detected.
            Simd::Avx512 => unsafe { x86::query_avx512::<I, W, S, ANY>(tree, ray, ctx) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Detected` holds `Avx2` only if AVX2, AVX, FMA,
            // BMI1/2, LZCNT and POPCNT were detected.
            Simd::Avx2 => unsafe { x86::query_avx2::<I, W, S, ANY>(tree, ray, ctx) },
            #[cfg(target_arch = "x86_64")]
            Simd::Sse2 => x86::query_sse2::<I, W, S, ANY>(tree, ray, ctx),
            _ => query_scalar::<I, W, S, ANY>(tree, ray, ctx),
        }
    }
}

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
        let mut mask = 0;
        let ray = Ray { tmax, ..r.ray };
        for lane in 0..LANES {
            if let Some(h) = (Triangle {
                v: b.vertices(lane),
            })
            .intersect(&ray)
            {
                out.set_scalar(lane, &h);
                mask |= 1 << lane;
            }
        }
        mask
    }
}

/// Asks for the cache lines of `bytes` bytes from `p` (a hint: it never
/// faults, whatever the address).
#[inline(always)]
pub fn prefetch<T>(p: *const T, bytes: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = p.cast::<i8>();
        let mut off = 0;
        while off < bytes {
            // SAFETY: a prefetch is only a hint and cannot fault, so any
            // address will do; SSE is part of x86-64.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off)) };
            off += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, bytes);
}

/// The lanes of `zero` (edge functions with an exact zero), decided by
/// the library's scalar test, which goes to double precision there.
#[cold]
#[inline(never)]
fn edge_lanes(b: &Block, r: &RayPre, tmax: f32, zero: u32, out: &mut LaneHits) -> u32 {
    let ray = Ray { tmax, ..r.ray };
    let mut mask = 0;
    for lane in 0..LANES {
        if zero & (1 << lane) != 0 {
            if let Some(h) = (Triangle {
                v: b.vertices(lane),
            })
            .intersect(&ray)
            {
                out.set_scalar(lane, &h);
                mask |= 1 << lane;
            }
        }
    }
    mask
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{edge_lanes, moeller_lanes, Kernel, LaneHits, MoellerHits, RayPre};
    use crate::accel::bvh::node::{Block, WideNode};
    use crate::accel::bvh::traverse::queries;
    use crate::geometry::moeller::{kernel as embree_kernel, Kernel as EmbreeKernel};

    #[derive(Debug, Clone, Copy)]
    pub struct Sse2(());
    #[derive(Debug, Clone, Copy)]
    pub struct Avx2(());
    #[derive(Debug, Clone, Copy)]
    pub struct Avx512(());

    queries!(
        #[target_feature(enable = "avx512f,avx512vl,avx2,avx,fma,bmi1,bmi2,lzcnt,popcnt")]
        query_avx512,
        Avx512(())
    );
    queries!(
        #[target_feature(enable = "avx2,avx,fma,bmi1,bmi2,lzcnt,popcnt")]
        query_avx2,
        Avx2(())
    );
    queries!(query_sse2, Sse2(()));

    /// `(plane - org) * inv` for the 4 (`_mm`) or 8 (`_mm256`) floats of
    /// one plane (`$inv` is `inv` or `inv_far`).
    macro_rules! slab {
        (4, $p:expr, $stride:expr, $plane:expr, $r:expr, $inv:ident, $a:expr) => {
            _mm_mul_ps(
                _mm_sub_ps(
                    _mm_loadu_ps($p.add($plane * $stride)),
                    _mm_set1_ps($r.org[$a]),
                ),
                _mm_set1_ps($r.$inv[$a]),
            )
        };
        (8, $p:expr, $plane:expr, $r:expr, $inv:ident, $a:expr) => {
            _mm256_mul_ps(
                _mm256_sub_ps(
                    _mm256_loadu_ps($p.add($plane * 8)),
                    _mm256_set1_ps($r.org[$a]),
                ),
                _mm256_set1_ps($r.$inv[$a]),
            )
        };
    }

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
    fn boxes_sse<const W: usize>(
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

    /// The box test of eight children with AVX: the distances, and the
    /// comparison `tn <= tf` whose sign bits are the mask.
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

    /// The watertight test of a block's four lanes with SSE: the same
    /// operations as `Triangle::intersect`, in the same order.
    #[inline(always)]
    fn triangles_sse(b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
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

    impl Kernel for Avx2 {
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
            // SAFETY: an `Avx2` token exists only inside the functions
            // compiled for AVX2, run after it was detected; with W == 8 the
            // node has 6 planes of 8 floats (a `RayPre`'s plane indices are
            // below 6) and `dist` 8 floats.
            unsafe {
                let (tn, tf) = box8_avx(n.planes.as_ptr().cast(), r, tmax, dist.as_mut_ptr());
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(tn, tf)) as u32
            }
        }
        #[inline(always)]
        fn triangles(self, b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
            triangles_sse(b, r, tmax, out)
        }
        #[inline(always)]
        fn moeller(self, b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
            match embree_kernel() {
                // SAFETY: an `Avx2` token exists only inside the functions
                // compiled for AVX2 and FMA, run after they were detected.
                EmbreeKernel::Avx2 => unsafe { moeller4::<false>(b, r, tmax, out) },
                _ => moeller_lanes(b, r, tmax, out),
            }
        }
    }

    impl Kernel for Avx512 {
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
            // SAFETY: an `Avx512` token exists only inside the functions
            // compiled for AVX-512F/VL, run after they were detected; with
            // W == 8 the node has 6 planes of 8 floats (a `RayPre`'s plane
            // indices are below 6) and `dist` 8 floats.
            unsafe {
                let (tn, tf) = box8_avx(n.planes.as_ptr().cast(), r, tmax, dist.as_mut_ptr());
                _mm256_cmp_ps_mask::<_CMP_LE_OQ>(tn, tf) as u32
            }
        }
        #[inline(always)]
        fn triangles(self, b: &Block, r: &RayPre, tmax: f32, out: &mut LaneHits) -> u32 {
            triangles_sse(b, r, tmax, out)
        }
        #[inline(always)]
        fn moeller(self, b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
            match embree_kernel() {
                // SAFETY: an `Avx512` token exists only inside the functions
                // compiled for AVX-512F/VL and FMA, run after they were
                // detected.
                EmbreeKernel::Avx512 => unsafe { moeller4::<true>(b, r, tmax, out) },
                EmbreeKernel::Avx2 => unsafe { moeller4::<false>(b, r, tmax, out) },
                _ => moeller_lanes(b, r, tmax, out),
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::geometry::moeller::{lane_test, Kernel as EmbreeKernel};
    use glam::Vec3;

    /// A small xorshift, so that the blocks are the same on every run.
    fn next(s: &mut u64) -> f32 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        (*s >> 40) as f32 / (1u64 << 24) as f32
    }

    #[target_feature(enable = "avx2,fma")]
    fn packed_rcp(b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
        // SAFETY: compiled for FMA, called only after AVX2 and FMA were
        // detected.
        unsafe { x86::moeller4::<false>(b, r, tmax, out) }
    }

    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    fn packed_rcp14(b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
        // SAFETY: compiled for AVX-512F/VL and FMA, called only after they
        // were detected.
        unsafe { x86::moeller4::<true>(b, r, tmax, out) }
    }

    /// The packed form of Embree's test gives each lane the bits of the
    /// lane test with the same arithmetic (the one this CPU's Embree uses
    /// is also checked against Embree itself, in `tests/moeller.rs`).
    #[test]
    fn embrees_test_of_four_lanes_is_the_lane_test_bit_for_bit() {
        let fma = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
        let avx512 =
            fma && is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512vl");
        if !fma {
            println!("SKIPPED: no AVX2 and FMA on this CPU");
            return;
        }
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        let mut checked = 0;
        for _ in 0..2000 {
            let base = Vec3::new(next(&mut s), next(&mut s), next(&mut s));
            let tris: Vec<(u32, [Vec3; 3])> = (0..LANES as u32)
                .map(|i| {
                    let mut p = || base + Vec3::new(next(&mut s), next(&mut s), next(&mut s)) * 0.5;
                    (i, [p(), p(), p()])
                })
                .collect();
            let b = Block::triangles(&tris);
            let o = Vec3::new(next(&mut s), next(&mut s), 3.0);
            let ray = Ray::new(o, base + Vec3::splat(0.25) - o, 0.0, f32::INFINITY);
            let pre = RayPre::new(&ray);
            let mut kinds = vec![(EmbreeKernel::Avx2, false)];
            if avx512 {
                kinds.push((EmbreeKernel::Avx512, true));
            }
            for (k, rcp14) in kinds {
                let mut out = MoellerHits::default();
                // SAFETY: the sets of both wrappers were detected above.
                let m = if rcp14 {
                    unsafe { packed_rcp14(&b, &pre, ray.tmax, &mut out) }
                } else {
                    unsafe { packed_rcp(&b, &pre, ray.tmax, &mut out) }
                };
                for (lane, (_, v)) in tris.iter().enumerate() {
                    let want = lane_test(k, &Triangle { v: *v }, &ray);
                    assert_eq!(
                        m & (1 << lane) != 0,
                        want.is_some(),
                        "lane {lane} of {tris:?}"
                    );
                    if let Some(w) = want {
                        let got = out.hit(lane, w.id);
                        let bits = |h: &Hit| {
                            [h.t, h.u, h.v, h.normal.x, h.normal.y, h.normal.z].map(f32::to_bits)
                        };
                        assert_eq!(bits(&got), bits(&w), "lane {lane}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 500, "{checked} lanes hit");
    }
}
