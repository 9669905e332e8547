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
//! touches. The inverse is the true one, whatever the ray's scale (an
//! origin at 1e19, a direction of length 1e-19: the distances a ray
//! reaches are not bounded by any finite clamp). Near planes use it
//! clamped to the largest finite float, which only ever shrinks their
//! distances, so no NaN arises there; far planes use it as is, infinite
//! for a zero component, so `0 * inf` gives NaN exactly when the origin
//! lies on a far plane of an axis the ray does not move along. That NaN
//! never reaches the comparison: `f32::min` answers the other operand,
//! and `minps`, which answers its second operand when either is NaN, has
//! `min(far_z, tmax)`, never NaN, as the second operand of the last
//! minimum. A NaN plane drops out (in SIMD with, at worst, the plane it
//! was paired with), which can only widen the box.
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
//! Each kernel has its file: `scalar`; `sse2`, x86-64's baseline, whose
//! four-wide box test and triangle test the AVX kernels reuse; `avx2`,
//! with the box test of eight children at once and Embree's test packed;
//! `avx512`, which differs from AVX2 only in the compare that gives the
//! box mask and in the reciprocal of Embree's AVX-512 test, so the two
//! are one generic implementation over `avx2::Avx`, monomorphised into
//! each query so that it inlines there as a kernel's own would. This file
//! has what they all share: the ray's terms computed once, the results,
//! the trait, and the choice of kernel at run time.
//!
//! `unsafe` is in this module's files only: calling a function compiled
//! for an instruction set (sound because the kernel's token exists only
//! after the set was detected), the SIMD loads and stores (in bounds
//! by the array types), and the reads of the traversal's [`Stack`],
//! whose slots are initialised only as they are pushed.

use crate::geometry::triangle::Triangle;
use crate::geometry::{Hit, Ray};
use crate::stats::{Ctx, Instrument};

use super::node::{Block, NodeRef, WideNode, LANES};
use super::traverse::Tree;

/// `(plane - org) * inv` for the 4 (`_mm`) or 8 (`_mm256`) floats of
/// one plane (`$inv` is `inv` or `inv_far`), for the SSE2 and AVX box
/// tests.
#[cfg(target_arch = "x86_64")]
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

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod scalar;
#[cfg(target_arch = "x86_64")]
mod sse2;
#[cfg(all(test, target_arch = "x86_64"))]
mod tests;

/// The far distances of a box are widened by this factor (through the
/// inverse direction they are computed with): its 2^-20 exceeds the
/// relative error of `(plane - org) * inv` on both distances (three
/// roundings each, 2^-24 apiece) with room to spare.
const FAR_WIDEN: f32 = 1.0 + 1.0 / (1 << 20) as f32;

/// What both tests need of a ray, computed once per query.
#[derive(Debug, Clone, Copy)]
pub struct RayPre {
    pub(in crate::accel::bvh) ray: Ray,
    pub(in crate::accel::bvh) org: [f32; 3],
    /// The inverse direction, finite, for the near planes.
    pub(in crate::accel::bvh) inv: [f32; 3],
    /// The inverse direction widened by `FAR_WIDEN`, infinite for a zero
    /// component, for the far planes.
    pub(in crate::accel::bvh) inv_far: [f32; 3],
    /// Plane index (in `WideNode::planes`) of the near and far side of a
    /// box on each axis.
    pub(in crate::accel::bvh) near: [usize; 3],
    pub(in crate::accel::bvh) far: [usize; 3],
    /// The watertight test's axes (kx, ky, kz) and shear (sx, sy, sz).
    pub(in crate::accel::bvh) k: [usize; 3],
    pub(in crate::accel::bvh) shear: [f32; 3],
}

impl RayPre {
    #[inline(always)]
    pub fn new(ray: &Ray) -> RayPre {
        let d = ray.dir;
        let mut inv = [0.0; 3];
        let mut inv_far = [0.0; 3];
        let mut near = [0; 3];
        let mut far = [0; 3];
        for a in 0..3 {
            // +-inf for a zero (or subnormal) component, with its sign.
            let q = 1.0 / d[a];
            inv[a] = q.clamp(-f32::MAX, f32::MAX);
            inv_far[a] = q * FAR_WIDEN;
            let neg = d[a].is_sign_negative() as usize;
            near[a] = 2 * a + neg;
            far[a] = 2 * a + 1 - neg;
        }
        // The axes exactly as Triangle::intersect chooses them, but by
        // selects rather than branches: a ray's largest axis and the sign
        // along it are a coin toss from one query to the next, so
        // branches on them mispredict on about every other ray, the
        // largest cost of a query that misses the scene
        // (docs/measurements.md, "The fixed cost of a call, cut").
        let ad = d.abs();
        let x_gt_y = ad.x > ad.y;
        let is_x = x_gt_y & (ad.x > ad.z);
        let is_y = !x_gt_y & (ad.y > ad.z);
        let kz = 2 - 2 * is_x as usize - is_y as usize;
        let da = d.to_array();
        let (kx, ky) = ([1, 2, 0][kz], [2, 0, 1][kz]);
        let (kx, ky) = if da[kz] < 0.0 { (ky, kx) } else { (kx, ky) };
        let sz = 1.0 / da[kz];
        RayPre {
            ray: *ray,
            org: ray.org.to_array(),
            inv,
            inv_far,
            near,
            far,
            k: [kx, ky, kz],
            shear: [da[kx] * sz, da[ky] * sz, sz],
        }
    }
}

/// The traversal stack of one query: `S` (a power of two) node references
/// with their entry distances, and the count of entries.
///
/// Its slots are left uninitialised: zeroing a 128-entry stack of both
/// (1 KiB) at the start of every query is a fixed cost each query would
/// pay whether it pushes anything or not (docs/measurements.md, "The
/// fixed cost of a call, cut"). Soundness rests on one invariant, kept by every
/// method: the slot of every position below `len` (`position & (S - 1)`)
/// has been written. A push writes the slot of `len` before counting it; a
/// pop reads the slot of `len - 1`; a sorted insert reads only positions
/// in `[base, len)` and writes positions in `[base, len]`. Positions are
/// masked, so no access is out of bounds even if a query pushed more than
/// `S` (`Bvh` picks `S` above the deepest possible use; past it, entries
/// would be overwritten, never read uninitialised: every slot below
/// `min(len, S)` has been written).
pub struct Stack<const S: usize> {
    refs: [std::mem::MaybeUninit<NodeRef>; S],
    dist: [std::mem::MaybeUninit<f32>; S],
    len: usize,
}

impl<const S: usize> Stack<S> {
    const MASK: usize = {
        assert!(S.is_power_of_two());
        S - 1
    };

    #[inline(always)]
    pub fn new() -> Self {
        Stack {
            refs: [std::mem::MaybeUninit::uninit(); S],
            dist: [std::mem::MaybeUninit::uninit(); S],
            len: 0,
        }
    }

    #[inline(always)]
    pub fn push(&mut self, r: NodeRef, d: f32) {
        let i = self.len & Self::MASK;
        self.refs[i] = std::mem::MaybeUninit::new(r);
        self.dist[i] = std::mem::MaybeUninit::new(d);
        self.len += 1;
    }

    /// The entries pushed so far (a base for [`Stack::insert_sorted`]).
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// The top entry, removed.
    #[inline(always)]
    pub fn pop(&mut self) -> Option<(NodeRef, f32)> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        let i = self.len & Self::MASK;
        // SAFETY: position `len - 1` is below the old `len`, so its slot
        // has been written (the invariant in the type's documentation).
        Some(unsafe { (self.refs[i].assume_init(), self.dist[i].assume_init()) })
    }

    /// Pushes `(r, d)` among the entries above `base` so that they stay
    /// sorted by decreasing distance from `base` up (the nearest on top):
    /// an insertion sort's step, with equal distances kept in the order
    /// pushed below the new entry.
    #[inline(always)]
    pub fn insert_sorted(&mut self, base: usize, r: NodeRef, d: f32) {
        let base = base.min(self.len);
        let mut j = self.len;
        while j > base {
            let below = (j - 1) & Self::MASK;
            // SAFETY: `base <= j - 1 < len`: a position below `len`, whose
            // slot has been written.
            let dj = unsafe { self.dist[below].assume_init() };
            if dj < d {
                self.refs[j & Self::MASK] = self.refs[below];
                self.dist[j & Self::MASK] = self.dist[below];
                j -= 1;
            } else {
                break;
            }
        }
        self.refs[j & Self::MASK] = std::mem::MaybeUninit::new(r);
        self.dist[j & Self::MASK] = std::mem::MaybeUninit::new(d);
        self.len += 1;
    }
}

impl<const S: usize> Default for Stack<S> {
    fn default() -> Self {
        Self::new()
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

/// The library's scalar test of the lanes of `lanes` in block `b` (all
/// four in the scalar kernel, those on an edge in the SIMD ones): the
/// mask of those hit, their distances and barycentrics in `out`.
#[inline(always)]
fn scalar_lanes(b: &Block, r: &RayPre, tmax: f32, lanes: u32, out: &mut LaneHits) -> u32 {
    let ray = Ray { tmax, ..r.ray };
    let mut mask = 0;
    for lane in 0..LANES {
        if lanes & (1 << lane) != 0 {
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

    /// The closest hits (with `ANY`, whether each ray is occluded) of a
    /// packet of rays ([`super::packet::query`]),
    /// compiled for this kernel; false (nothing answered) for the kernels
    /// whose lanes are too narrow to gain (SSE2, scalar).
    #[inline(always)]
    pub fn packet<const ANY: bool>(
        self,
        tree: &Tree<8>,
        rays: &[Ray],
        out: &mut [Option<Hit>],
    ) -> bool {
        match self.0 {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Detected` holds `Avx512` only if AVX-512F/VL and
            // the AVX2 set were detected.
            Simd::Avx512 => unsafe { avx512::packet_avx512::<ANY>(tree, rays, out) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Detected` holds `Avx2` only if AVX2, AVX, FMA,
            // BMI1/2, LZCNT and POPCNT were detected.
            Simd::Avx2 => unsafe { avx2::packet_avx2::<ANY>(tree, rays, out) },
            _ => false,
        }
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
            Simd::Avx512 => unsafe {
                avx512::query_avx512::<I, W, S, ANY>(tree, tree.root, ray, ctx)
            },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: a `Detected` holds `Avx2` only if AVX2, AVX, FMA,
            // BMI1/2, LZCNT and POPCNT were detected.
            Simd::Avx2 => unsafe { avx2::query_avx2::<I, W, S, ANY>(tree, tree.root, ray, ctx) },
            #[cfg(target_arch = "x86_64")]
            Simd::Sse2 => sse2::query_sse2::<I, W, S, ANY>(tree, tree.root, ray, ctx),
            _ => scalar::query_scalar::<I, W, S, ANY>(tree, tree.root, ray, ctx),
        }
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
