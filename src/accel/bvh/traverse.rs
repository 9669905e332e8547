//! The traversal, written once in [`queries!`] and stamped out per kernel
//! inside a function compiled for the kernel's instruction set (`kernel`
//! does that), generic over the instrument, the width and the stack size,
//! so each combination compiles to its own straight code.
//!
//! Closest hit: children entered are visited near to far (sorted by entry
//! distance; the nearest is descended into at once, the others pushed),
//! `tmax` shrinks with every hit, and a popped node whose entry distance
//! lies beyond it is skipped. Any hit: the first hit ends the query, and
//! the child entered farthest along the ray is descended into first, the
//! others pushed unsorted. An any-hit ray mostly leaves a surface (a
//! shadow ray to a light), and the nearest child holds that surface and
//! its neighbours, which face away and rarely block it: farthest first is
//! faster on most meshes and scenes measured, up to 2.3 x on hair
//! (docs/measurements.md, "The order of an any-hit traversal"). When
//! several children are
//! entered, all their first cache lines are prefetched (on the 1M-triangle
//! sphere that made occlusion queries 1.3x faster).
//!
//! The stack is a fixed array (`kernel::Stack`, uninitialised until
//! pushed). A node with `c` children puts at most `c`
//! entries on it and leaves `c - 1`, so the most a query can ever hold is
//! the largest sum of `c - 1` along a root-to-leaf path, plus one: the
//! collapse computes it and `Bvh` picks a stack size above it.
//!
//! Through `Ctx`: every wide node visited is a generic step, every leaf an
//! elementary step; every lane of a triangle block tested is one counted
//! test (`Ctx::test_packed`), every other object one `Ctx::test`.

use crate::geometry::triangle::Triangle;
use crate::geometry::Hit;

use super::node::{Block, NodeRef, WideNode};

/// The nodes and leaf blocks of one wide BVH.
pub struct Tree<const W: usize> {
    pub nodes: Vec<WideNode<W>>,
    pub blocks: Vec<Block>,
    pub root: NodeRef,
    /// Whether the triangle blocks hold triangles with Embree's test
    /// ([`crate::geometry::moeller`]) rather than the library's.
    pub moeller: bool,
    /// Any hit: farthest child first (`Config::any_far`).
    pub any_far: bool,
    /// The polygons whose triangles are in the blocks (lanes marked
    /// `PIECE`), which answer for them.
    pub pieces: super::polygons::Pieces,
}

/// Whether to prefetch the children entered when there are several (a
/// switch for measuring).
pub const PREFETCH: bool = true;

/// The best hit so far.
pub enum Best {
    None,
    /// A lane of a triangle block: block, lane, and the barycentric terms
    /// of `LaneHits`.
    Triangle(usize, usize, f32, f32, f32),
    /// Another object, whose test gave the hit record.
    Other(Hit),
}

impl<const W: usize> Tree<W> {
    /// Starts loading what visiting `r` will read first.
    #[inline(always)]
    pub fn prefetch(&self, r: NodeRef) {
        if r.is_leaf() {
            let bs = r.blocks();
            let b = self.blocks.as_ptr().wrapping_add(bs.start);
            super::kernel::prefetch(b, bs.len() * std::mem::size_of::<Block>());
        } else {
            let n = self.nodes.as_ptr().wrapping_add(r.index());
            super::kernel::prefetch(n, std::mem::size_of::<WideNode<W>>());
        }
    }
}

#[inline(always)]
pub fn pop_bit(mask: &mut u32) -> usize {
    let i = mask.trailing_zeros() as usize;
    *mask &= *mask - 1;
    i
}

/// The hit record of the winning lane, exactly as `Triangle::intersect`
/// makes it: `u = v / det`, `v = w / det`, the normal of the vertices. Not
/// a test: the lane was tested, and counted, in its block.
#[inline(never)]
pub fn hit_record(b: &Block, lane: usize, t: f32, v: f32, w: f32, det: f32) -> Hit {
    Hit {
        t,
        id: b.id[lane],
        u: v / det,
        v: w / det,
        normal: Triangle {
            v: b.vertices(lane),
        }
        .normal(),
    }
}

/// Defines `$name`, the query with kernel `$kernel`, with the attributes
/// given (the instruction set to compile for): the closest hit, or with
/// `ANY` whether there is any (`Some` of a placeholder at the first hit
/// found), in the subtree of `from` (the root for a query; a node of the
/// tree for a packet's rays that go on alone, `packet`). The body is
/// here, not in a generic function, so that its closures are compiled for
/// the same instruction set.
macro_rules! queries {
    ($(#[$attr:meta])* $name:ident, $kernel:expr) => {
        $(#[$attr])*
        pub fn $name<I: $crate::stats::Instrument, const W: usize, const S: usize, const ANY: bool>(
            tree: &$crate::accel::bvh::traverse::Tree<W>,
            from: $crate::accel::bvh::node::NodeRef,
            ray: &$crate::geometry::Ray,
            ctx: &mut $crate::stats::Ctx<'_, I>,
        ) -> Option<$crate::geometry::Hit> {
            use $crate::accel::bvh::kernel::{Kernel as _, LaneHits, MoellerHits, RayPre, Stack};
            use $crate::accel::bvh::node::{LANES, OTHER, PAD, PIECE};
            use $crate::accel::bvh::traverse::{hit_record, pop_bit, Best, PREFETCH};
            use $crate::geometry::{Hit, Ray};
            use $crate::stats::NodeKind;
            const { assert!(W.is_power_of_two() && S.is_power_of_two()) };
            let k = $kernel;
            let pre = RayPre::new(ray);
            let mut tmax = ray.tmax;
            let mut best = Best::None;
            // The stack, uninitialised until pushed (`Stack`), whose
            // count stays in a register.
            let mut st = Stack::<S>::new();
            let mut dist = [0.0f32; W];
            // Written by the triangle test for the lanes it hits, read
            // only for those: one for the whole query.
            let mut out = LaneHits::default();
            let mut mh = MoellerHits::default();
            let mut cur = from;
            'query: loop {
                'descend: while !cur.is_leaf() {
                    ctx.step(NodeKind::Generic);
                    let node = &tree.nodes[cur.index()];
                    let mut mask = k.boxes(node, &pre, tmax, &mut dist);
                    if mask == 0 {
                        break 'descend;
                    }
                    let i0 = pop_bit(&mut mask) & (W - 1);
                    if mask == 0 {
                        cur = node.child[i0];
                        continue;
                    }
                    if PREFETCH {
                        tree.prefetch(node.child[i0]);
                        let mut m = mask;
                        while m != 0 {
                            tree.prefetch(node.child[pop_bit(&mut m) & (W - 1)]);
                        }
                    }
                    if ANY && tree.any_far {
                        // Any hit: the child entered farthest along the
                        // ray first, then the others unsorted (see the
                        // module's documentation).
                        let mut far = i0;
                        let mut m = mask;
                        while m != 0 {
                            let i = pop_bit(&mut m) & (W - 1);
                            if dist[i] > dist[far] {
                                far = i;
                            }
                        }
                        let mut m = (mask | (1 << i0)) & !(1 << far);
                        while m != 0 {
                            let i = pop_bit(&mut m) & (W - 1);
                            st.push(node.child[i], dist[i]);
                        }
                        cur = node.child[far];
                        continue;
                    }
                    let i1 = pop_bit(&mut mask) & (W - 1);
                    if mask == 0 {
                        let (near, far) = if dist[i0] <= dist[i1] { (i0, i1) } else { (i1, i0) };
                        st.push(node.child[far], dist[far]);
                        cur = node.child[near];
                        continue;
                    }
                    // Three or more: push all, sorted so that the nearest
                    // is on top (insertion sort of at most W entries).
                    let base = st.len();
                    let mut todo = [i0, i1];
                    let mut n_todo = 2;
                    loop {
                        let i = if n_todo > 0 {
                            n_todo -= 1;
                            todo[n_todo]
                        } else if mask != 0 {
                            pop_bit(&mut mask) & (W - 1)
                        } else {
                            break;
                        };
                        st.insert_sorted(base, node.child[i], dist[i]);
                    }
                    let _ = &mut todo;
                    // At least three were pushed: the pop finds the nearest.
                    cur = match st.pop() {
                        Some((r, _)) => r,
                        None => break 'query,
                    };
                }
                if cur.is_leaf() {
                    ctx.step(NodeKind::Elementary);
                    for bi in cur.blocks() {
                        let b = &tree.blocks[bi];
                        if b.is_triangles() && tree.moeller {
                            let lanes = if I::COUNTING { b.lanes() } else { LANES as u32 };
                            let mut m =
                                ctx.test_packed(lanes, || k.moeller(b, &pre, tmax, &mut mh));
                            if ANY && m != 0 {
                                return Some(Hit::none());
                            }
                            // In lane order against the block's tmax: the
                            // first of equal distances keeps the ray, as
                            // in Embree's leaves.
                            while m != 0 {
                                let l = pop_bit(&mut m) & (LANES - 1);
                                if mh.t[l] < tmax {
                                    tmax = mh.t[l];
                                    best = Best::Other(mh.hit(l, b.id[l]));
                                }
                            }
                        } else if b.is_triangles() {
                            let lanes = if I::COUNTING { b.lanes() } else { LANES as u32 };
                            let mut m =
                                ctx.test_packed(lanes, || k.triangles(b, &pre, tmax, &mut out));
                            while m != 0 {
                                let l = pop_bit(&mut m) & (LANES - 1);
                                if b.id[l] & PIECE != 0 {
                                    // A polygon's triangle: the polygon
                                    // answers (its plane's distance).
                                    if let Some(h) = tree.pieces.hit(b.id[l], ray, tmax) {
                                        if ANY {
                                            return Some(h);
                                        }
                                        tmax = h.t;
                                        best = Best::Other(h);
                                    }
                                } else if ANY {
                                    return Some(Hit::none());
                                } else if out.t[l] < tmax {
                                    tmax = out.t[l];
                                    best = Best::Triangle(bi, l, out.v[l], out.w[l], out.det[l]);
                                }
                            }
                        } else {
                            for &id in &b.id {
                                if id == PAD {
                                    break;
                                }
                                let r = Ray { tmax, ..*ray };
                                if let Some(h) = ctx.test(id & !OTHER, &r) {
                                    if ANY {
                                        return Some(h);
                                    }
                                    tmax = h.t;
                                    best = Best::Other(h);
                                }
                            }
                        }
                    }
                }
                loop {
                    let Some((r, d)) = st.pop() else {
                        break 'query;
                    };
                    if d <= tmax {
                        cur = r;
                        break;
                    }
                }
            }
            match best {
                Best::None => None,
                Best::Other(h) => Some(h),
                Best::Triangle(bi, lane, v, w, det) => {
                    Some(hit_record(&tree.blocks[bi], lane, tmax, v, w, det))
                }
            }
        }
    };
}
pub(crate) use queries;
