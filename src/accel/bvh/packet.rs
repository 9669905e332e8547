//! Closest hits and occlusion of packets of coherent rays: up to [`P`]
//! rays that go the same way on every axis traverse the wide tree
//! together, each node's boxes and each triangle tested for all of them at
//! once, lane by ray. An any-hit packet takes the child entered farthest
//! first, as a single ray does (`Config::any_far`), and drops each ray at
//! its first hit.
//!
//! Why: rays that start near one another and go the same way (a
//! camera's, a light's) enter mostly the same nodes. One ray at a time,
//! every node is loaded and its eight boxes tested once a ray; a packet
//! loads it once and tests each box for all its rays in one pass of
//! 16-lane arithmetic, and each triangle likewise. The loops are plain
//! arrays of `P` lanes, which the compiler vectorises inside the
//! functions compiled for AVX2 and AVX-512 (`kernel`).
//!
//! The answers are the single ray's, bit for bit: the box test is the
//! kernels' (the same slabs, widening and operand order, so the same
//! boxes pass for the same `tmax`), and the triangle test is
//! `Triangle::intersect`'s arithmetic in the same order, with its
//! double-precision decision of a ray through an edge made by
//! `Triangle::intersect` itself. The order in which a packet visits the
//! children differs from a ray's own (nearest entry over the packet's
//! rays first), so a ray may test more triangles than alone, never fewer
//! than it needs: a box holding its closest hit always passes, since the
//! ray's `tmax` never falls below that hit. Two triangles at exactly the
//! same distance are the one case the order decides, as it does between
//! Embree's and this library's trees.
//!
//! Only the non-counting query takes packets (`count=off`, K = 1): the
//! counts of the model are those of the single-ray traversal. A tree
//! with objects other than triangles in its leaves, with Embree's
//! triangle test, or deeper than the usual stack, answers ray by ray, as
//! do the SSE2 and scalar kernels, whose lanes are too few to gain. Where
//! [`FEW`] rays or fewer are left at a node or leaf, each goes on alone
//! through that subtree by the single ray's query: the packet's lanes
//! would mostly idle, and each ray then takes its own order, which an
//! any-hit ray on hair needs (docs/measurements.md, "Packets of coherent
//! rays through `rsa_shoot_n`").

use crate::geometry::triangle::Triangle;
use crate::geometry::{Hit, Ray};

use super::kernel::RayPre;
use super::node::{NodeRef, LANES, PAD, PIECE};
use super::traverse::{hit_record, Tree};

/// Rays in a packet.
pub const P: usize = 16;

/// The most rays active at a node or leaf that go on alone, each by the
/// single ray's query of the subtree, rather than all lanes at once:
/// below it, most of the packet's lanes would be idle work.
const FEW: u32 = 4;

/// Stack entries of a packet: as many as a ray's stack
/// ([`super::STACK`]), the same pushes bounding both.
const STACK: usize = super::STACK;

/// The x86 `max`/`min` of the box kernels: the second operand when
/// either is NaN, so that the slabs combine as they do there.
#[inline(always)]
fn mx(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn mn(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// Component `k` (0, 1 or 2) of `(x, y, z)`, by selects.
#[inline(always)]
fn pick(k: u32, x: f32, y: f32, z: f32) -> f32 {
    if k == 0 {
        x
    } else if k == 1 {
        y
    } else {
        z
    }
}

/// The lanes of `v` that are 1 (each 0 or 1), as the bits of a mask: a
/// multiply gathers each byte's low bit into the top byte, without
/// carries, which is cheaper than the shifts the compiler makes of a
/// loop over the lanes.
#[inline(always)]
fn bits(v: &[u8; P]) -> u32 {
    const GATHER: u64 = 0x0102_0408_1020_4080;
    let mut m = 0u32;
    for (j, c) in v.chunks_exact(8).enumerate() {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        let x = u64::from_le_bytes(w);
        m |= ((x.wrapping_mul(GATHER) >> 56) as u32) << (8 * j);
    }
    m
}

/// The best hit of each ray so far.
#[derive(Clone, Copy)]
enum Best {
    None,
    /// Block, lane, and the terms of `hit_record`.
    Triangle(u32, u8, f32, f32, f32),
    Other(Hit),
}

/// The packet's rays, lane by ray, as `RayPre` has each.
struct Lanes {
    n: usize,
    org: [[f32; P]; 3],
    inv: [[f32; P]; 3],
    inv_far: [[f32; P]; 3],
    tmin: [f32; P],
    tmax: [f32; P],
    k: [[u32; P]; 3],
    shear: [[f32; P]; 3],
    /// Plane indices of the near and far sides, the same for every ray.
    near: [usize; 3],
    far: [usize; 3],
}

impl Lanes {
    /// The lanes of `rays` (1 to `P` valid rays that go the same way on
    /// every axis, so that their near and far planes are the first's).
    fn new(rays: &[Ray], pre: &[RayPre; P]) -> Lanes {
        let first = &pre[0];
        let mut l = Lanes {
            n: rays.len(),
            org: [[0.0; P]; 3],
            inv: [[0.0; P]; 3],
            inv_far: [[f32::INFINITY; P]; 3],
            tmin: [f32::INFINITY; P],
            tmax: [f32::NEG_INFINITY; P],
            k: [[0; P]; 3],
            shear: [[1.0; P]; 3],
            near: first.near,
            far: first.far,
        };
        for (i, (ray, r)) in rays.iter().zip(pre).enumerate() {
            debug_assert_eq!(r.near, l.near);
            for a in 0..3 {
                l.org[a][i] = r.org[a];
                l.inv[a][i] = r.inv[a];
                l.inv_far[a][i] = r.inv_far[a];
                l.k[a][i] = r.k[a] as u32;
                l.shear[a][i] = r.shear[a];
            }
            l.tmin[i] = ray.tmin;
            l.tmax[i] = ray.tmax;
        }
        l
    }

    /// The rays of `mask` that enter the box of `slot` in `planes`, and
    /// the nearest entry distance among them.
    #[inline(always)]
    fn enter(&self, planes: &[[f32; 8]; 6], slot: usize, mask: u32) -> (u32, f32) {
        let p = |plane: usize| planes[plane][slot];
        let (nx, ny, nz) = (p(self.near[0]), p(self.near[1]), p(self.near[2]));
        let (fx, fy, fz) = (p(self.far[0]), p(self.far[1]), p(self.far[2]));
        let mut tn = [0.0f32; P];
        let mut ok = [0u8; P];
        for i in 0..P {
            let o = [self.org[0][i], self.org[1][i], self.org[2][i]];
            let sx = (nx - o[0]) * self.inv[0][i];
            let sy = (ny - o[1]) * self.inv[1][i];
            let sz = (nz - o[2]) * self.inv[2][i];
            let near = mx(mx(sx, sy), mx(sz, self.tmin[i]));
            let gx = (fx - o[0]) * self.inv_far[0][i];
            let gy = (fy - o[1]) * self.inv_far[1][i];
            let gz = (fz - o[2]) * self.inv_far[2][i];
            let far = mn(mn(gx, gy), mn(gz, self.tmax[i]));
            let inside = ((mask >> i) & 1 != 0) & (near <= far);
            tn[i] = if inside { near } else { f32::INFINITY };
            ok[i] = inside as u8;
        }
        let key = tn.iter().fold(f32::INFINITY, |k, &t| mn(k, t));
        (bits(&ok), key)
    }

    /// `Triangle::intersect`'s test of the triangle `v` for the rays of
    /// `mask`, against `tmax`: the rays it hits, and the rays whose test
    /// needs its double-precision decision of an edge (`exact`), each
    /// ray's `t`, and the terms `v`, `w`, `det` of its hit record.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn triangle(
        &self,
        v: &[glam::Vec3; 3],
        tmax: &[f32; P],
        mask: u32,
    ) -> (u32, u32, [f32; P], [[f32; P]; 3]) {
        let mut hit = [0u8; P];
        let mut edge = [0u8; P];
        let mut t_out = [0.0f32; P];
        let mut terms = [[0.0f32; P]; 3];
        for i in 0..P {
            let (kx, ky, kz) = (self.k[0][i], self.k[1][i], self.k[2][i]);
            let (sx, sy, sz) = (self.shear[0][i], self.shear[1][i], self.shear[2][i]);
            let o = [self.org[0][i], self.org[1][i], self.org[2][i]];
            let rel = |p: glam::Vec3| [p.x - o[0], p.y - o[1], p.z - o[2]];
            let (a, b, c) = (rel(v[0]), rel(v[1]), rel(v[2]));
            let g = |q: [f32; 3], k: u32| pick(k, q[0], q[1], q[2]);
            let (akz, bkz, ckz) = (g(a, kz), g(b, kz), g(c, kz));
            let ax = g(a, kx) - sx * akz;
            let ay = g(a, ky) - sy * akz;
            let bx = g(b, kx) - sx * bkz;
            let by = g(b, ky) - sy * bkz;
            let cx = g(c, kx) - sx * ckz;
            let cy = g(c, ky) - sy * ckz;
            let u = cx * by - cy * bx;
            let vv = ax * cy - ay * cx;
            let w = bx * ay - by * ax;
            let zero = (u == 0.0) | (vv == 0.0) | (w == 0.0);
            let mixed = ((u < 0.0) | (vv < 0.0) | (w < 0.0)) & ((u > 0.0) | (vv > 0.0) | (w > 0.0));
            let det = u + vv + w;
            let az = sz * akz;
            let bz = sz * bkz;
            let cz = sz * ckz;
            let t = (u * az + vv * bz + w * cz) / det;
            hit[i] = (!zero & !mixed & (det != 0.0) & (t > self.tmin[i]) & (t < tmax[i])) as u8;
            edge[i] = zero as u8;
            t_out[i] = t;
            terms[0][i] = vv;
            terms[1][i] = w;
            terms[2][i] = det;
        }
        (bits(&hit) & mask, bits(&edge) & mask, t_out, terms)
    }
}

/// Whether packets can answer for `tree`: triangles with the library's
/// test in every block.
pub fn takes_packets<const W: usize>(tree: &Tree<W>) -> bool {
    W == 8 && !tree.moeller && tree.blocks.iter().all(|b| b.is_triangles())
}

/// The closest hits of `rays` (1 to `P` valid rays) into `out` (with
/// `ANY`, whether each is occluded: `Some` of a placeholder at its first
/// hit), or false (nothing written) when the rays do not go the same way
/// on every axis. The tree must take packets ([`takes_packets`]) and its
/// stack fit [`STACK`].
#[inline(always)]
pub fn query<const ANY: bool>(
    tree: &Tree<8>,
    rays: &[Ray],
    out: &mut [Option<Hit>],
    alone: impl Fn(NodeRef, &Ray) -> Option<Hit>,
) -> bool {
    debug_assert!(!rays.is_empty() && rays.len() <= P && out.len() >= rays.len());
    // The directions' signs first: a packet of rays that go different
    // ways (a path tracer's bounces) is declined before any set-up.
    let signs = |r: &Ray| r.dir.to_array().map(f32::is_sign_negative);
    if rays.iter().any(|r| signs(r) != signs(&rays[0])) {
        return false;
    }
    let pre: [RayPre; P] = std::array::from_fn(|i| RayPre::new(&rays[i.min(rays.len() - 1)]));
    let mut l = Lanes::new(rays, &pre);
    let all = if l.n == P {
        u32::MAX >> (32 - P)
    } else {
        (1u32 << l.n) - 1
    };
    let mut best = [Best::None; P];
    let mut stack = [(NodeRef::NONE, 0u32); STACK];
    let mut sp = 0usize;
    // Any hit: the rays not yet occluded (a ray that is leaves the packet).
    let mut live = all;
    // Any hit, as a single ray takes it (`Config::any_far`): the child
    // entered farthest first.
    let far_first = ANY && tree.any_far;
    let (mut cur, mut mask) = (tree.root, all);
    loop {
        mask &= live;
        if mask == 0 {
            // Every ray of this entry is occluded: nothing to visit.
        } else if mask.count_ones() <= FEW {
            go_alone::<ANY>(rays, &mut l, cur, mask, &mut best, &alone);
        } else if !cur.is_leaf() {
            let node = &tree.nodes[cur.index()];
            let mut kids = [(NodeRef::NONE, 0u32, 0.0f32); 8];
            let mut n = 0;
            // The slots in use only: a wide node has 3.8 children on the
            // 300k-triangle sphere, and its empty slots' boxes (inverted)
            // would take a whole test each to fail.
            for slot in 0..8 {
                if node.child[slot] == NodeRef::NONE {
                    continue;
                }
                let (m, key) = l.enter(&node.planes, slot, mask);
                if m != 0 {
                    let key = if far_first { -key } else { key };
                    // Sorted by entry, farthest first, by insertion.
                    let mut j = n;
                    while j > 0 && kids[j - 1].2 < key {
                        kids[j] = kids[j - 1];
                        j -= 1;
                    }
                    kids[j] = (node.child[slot], m, key);
                    n += 1;
                }
            }
            if n > 0 {
                for &(r, m, _) in &kids[..n - 1] {
                    stack[sp & (STACK - 1)] = (r, m);
                    sp += 1;
                }
                (cur, mask) = (kids[n - 1].0, kids[n - 1].1);
                continue;
            }
        } else {
            leaf(tree, rays, &mut l, cur, mask, &mut best);
        }
        if ANY {
            let mut m = mask;
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                m &= m - 1;
                if !matches!(best[i], Best::None) {
                    live &= !(1 << i);
                }
            }
            if live == 0 {
                break;
            }
        }
        if sp == 0 {
            break;
        }
        sp -= 1;
        (cur, mask) = stack[sp & (STACK - 1)];
    }
    for (i, o) in out.iter_mut().enumerate().take(l.n) {
        *o = match best[i] {
            Best::None => None,
            _ if ANY => Some(Hit::none()),
            Best::Other(h) => Some(h),
            Best::Triangle(bi, lane, v, w, det) => Some(hit_record(
                &tree.blocks[bi as usize],
                lane as usize,
                l.tmax[i],
                v,
                w,
                det,
            )),
        };
    }
    true
}

/// The blocks of leaf `cur` for the rays of `mask`, lane after lane as a
/// single ray takes them: each block's lanes tested against the `tmax`
/// of its start, then taken in order against the `tmax` so far.
#[inline(always)]
fn leaf(
    tree: &Tree<8>,
    rays: &[Ray],
    l: &mut Lanes,
    cur: NodeRef,
    mask: u32,
    best: &mut [Best; P],
) {
    for bi in cur.blocks() {
        let b = &tree.blocks[bi];
        let tm0 = l.tmax;
        let mut found = [(0u32, 0u32, [0.0f32; P], [[0.0f32; P]; 3]); LANES];
        for (lane, f) in found.iter_mut().enumerate() {
            if b.id[lane] != PAD {
                *f = l.triangle(&b.vertices(lane), &tm0, mask);
            }
        }
        for (lane, &(hits, edges, t, terms)) in found.iter().enumerate() {
            let mut m = hits | edges;
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                m &= m - 1;
                let id = b.id[lane];
                let ray = &rays[i];
                // A lane on an edge: Triangle::intersect decides it, in
                // double precision, as the single ray's kernel does.
                let t_i = if edges >> i & 1 != 0 {
                    let tri = Triangle {
                        v: b.vertices(lane),
                    };
                    match tri.intersect(&Ray {
                        tmax: tm0[i],
                        ..*ray
                    }) {
                        Some(h) if id & PIECE == 0 => {
                            if h.t < l.tmax[i] {
                                l.tmax[i] = h.t;
                                best[i] = Best::Other(Hit { id, ..h });
                            }
                            continue;
                        }
                        Some(h) => h.t,
                        None => continue,
                    }
                } else {
                    t[i]
                };
                if id & PIECE != 0 {
                    // A polygon's triangle: the polygon answers.
                    if let Some(h) = tree.pieces.hit(id, ray, l.tmax[i]) {
                        l.tmax[i] = h.t;
                        best[i] = Best::Other(h);
                    }
                } else if t_i < l.tmax[i] {
                    l.tmax[i] = t_i;
                    best[i] = Best::Triangle(
                        bi as u32,
                        lane as u8,
                        terms[0][i],
                        terms[1][i],
                        terms[2][i],
                    );
                }
            }
        }
    }
}

/// The rays of `mask` on their own from `cur` down, each by a single
/// ray's query of that subtree (`alone`) within its `tmax` so far: where a
/// packet has few rays left, most of its lanes would idle, and each ray
/// takes its own order (an any-hit ray, its own farthest child first).
#[inline(always)]
fn go_alone<const ANY: bool>(
    rays: &[Ray],
    l: &mut Lanes,
    cur: NodeRef,
    mask: u32,
    best: &mut [Best; P],
    alone: &impl Fn(NodeRef, &Ray) -> Option<Hit>,
) {
    let mut m = mask;
    while m != 0 {
        let i = m.trailing_zeros() as usize;
        m &= m - 1;
        let ray = Ray {
            tmax: l.tmax[i],
            ..rays[i]
        };
        if let Some(h) = alone(cur, &ray) {
            if !ANY {
                l.tmax[i] = h.t;
            }
            best[i] = Best::Other(h);
        }
    }
}

/// [`query`] compiled for a kernel's instruction sets (the attributes),
/// as `$name`; the rays a packet leaves to go on alone take `$single`,
/// that kernel's single-ray query, from the node where they part.
macro_rules! packets {
    ($(#[$attr:meta])* $name:ident, $single:ident) => {
        $(#[$attr])*
        pub unsafe fn $name<const ANY: bool>(
            tree: &$crate::accel::bvh::traverse::Tree<8>,
            rays: &[$crate::geometry::Ray],
            out: &mut [Option<$crate::geometry::Hit>],
        ) -> bool {
            // A packet's tree holds triangles only, so the query never
            // asks the context for a primitive.
            let alone = |from, ray: &$crate::geometry::Ray| {
                let mut ctx = $crate::stats::Ctx::<$crate::stats::NoCount>::new(&[], 1);
                // Safe to call here: the closure has this function's
                // instruction sets, which are the query's.
                $single::<_, 8, { $crate::accel::bvh::STACK }, ANY>(tree, from, ray, &mut ctx)
            };
            $crate::accel::bvh::packet::query::<ANY>(tree, rays, out, alone)
        }
    };
}
pub(crate) use packets;
