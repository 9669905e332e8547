//! The traversal, written once in [`queries!`] and stamped out per kernel
//! inside a function compiled for the kernel's instruction set (`kernel`
//! does that), generic over the instrument, the width and the stack size,
//! so each combination compiles to its own straight code.
//!
//! Children entered are visited near to far (sorted by entry distance; the
//! nearest is descended into at once, the others pushed). Closest hit:
//! `tmax` shrinks with every hit, and a popped node whose entry distance
//! lies beyond it is skipped. Any hit: the first hit ends the query (near
//! to far finds one sooner on average). The stack is a fixed array: a node pushes at most `W - 1`
//! children, so `(W - 1) * depth + 1` entries always suffice, and `Bvh`
//! picks a stack size that covers the depth of the tree it built.
//!
//! Through `Ctx`: every wide node visited is a generic step, every leaf an
//! elementary step; every lane of a triangle block tested is one counted
//! test (`Ctx::test_packed`), every other object one `Ctx::test`.

use crate::geometry::triangle::Triangle;
use crate::geometry::{Hit, Ray};

use super::node::{Block, NodeRef, WideNode};

/// The nodes and leaf blocks of one wide BVH.
pub struct Tree<const W: usize> {
    pub nodes: Vec<WideNode<W>>,
    pub blocks: Vec<Block>,
    pub root: NodeRef,
}

/// Whether to prefetch the children entered when there are several.
pub const PREFETCH: bool = true;

/// The best hit so far.
pub enum Best {
    None,
    /// Lane `.1` of triangle block `.0`.
    Triangle(usize, usize),
    /// Another object, whose test gave the hit record.
    Other(Hit),
}

/// The fixed stack of nodes still to visit, with their entry distances.
pub struct Stack<const S: usize> {
    refs: [NodeRef; S],
    dist: [f32; S],
    pub len: usize,
}

impl<const S: usize> Stack<S> {
    #[inline(always)]
    pub fn new() -> Self {
        Stack {
            refs: [NodeRef::NONE; S],
            dist: [0.0; S],
            len: 0,
        }
    }
    #[inline(always)]
    pub fn push(&mut self, r: NodeRef, d: f32) {
        self.refs[self.len] = r;
        self.dist[self.len] = d;
        self.len += 1;
    }
    #[inline(always)]
    pub fn pop(&mut self) -> Option<(NodeRef, f32)> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some((self.refs[self.len], self.dist[self.len]))
    }
    /// Sorts the entries from `base` up so that the nearest is on top.
    #[inline(always)]
    pub fn sort_from(&mut self, base: usize) {
        for a in base + 1..self.len {
            let (r, d) = (self.refs[a], self.dist[a]);
            let mut b = a;
            while b > base && self.dist[b - 1] < d {
                self.refs[b] = self.refs[b - 1];
                self.dist[b] = self.dist[b - 1];
                b -= 1;
            }
            self.refs[b] = r;
            self.dist[b] = d;
        }
    }
}

impl<const W: usize> Tree<W> {
    /// Starts loading what visiting `r` will read first.
    #[inline(always)]
    pub fn prefetch(&self, r: NodeRef) {
        if r.is_leaf() {
            let b = self.blocks.as_ptr().wrapping_add(r.blocks().start);
            super::kernel::prefetch(b, std::mem::size_of::<Block>());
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

/// The hit record of the winning lane: the library's scalar test on that
/// one triangle gives the same `t` bit for bit (the kernels perform its
/// operations), and its barycentrics and normal. Not a test of its own:
/// the lane was tested, and counted, in its block.
#[cold]
pub fn hit_record(b: &Block, lane: usize, ray: &Ray, t: f32) -> Hit {
    let tri = Triangle {
        v: b.vertices(lane),
    };
    let r = Ray {
        tmax: f32::INFINITY,
        ..*ray
    };
    let mut h = tri.intersect(&r).unwrap_or(Hit {
        t,
        id: 0,
        u: 0.0,
        v: 0.0,
        normal: tri.normal(),
    });
    h.t = t;
    h.id = b.id[lane];
    h
}

/// Defines `$name`, the query with kernel `$kernel`, with the attributes
/// given (the instruction set to compile for): the closest hit, or with
/// `ANY` whether there is any (`Some` of a placeholder at the first hit
/// found). The body is here, not in a generic function, so that its
/// closures are compiled for the same instruction set.
macro_rules! queries {
    ($(#[$attr:meta])* $name:ident, $kernel:expr) => {
        $(#[$attr])*
        pub fn $name<I: $crate::stats::Instrument, const W: usize, const S: usize, const ANY: bool>(
            tree: &$crate::accel::bvh::traverse::Tree<W>,
            ray: &$crate::geometry::Ray,
            ctx: &mut $crate::stats::Ctx<'_, I>,
        ) -> Option<$crate::geometry::Hit> {
            use $crate::accel::bvh::kernel::{Kernel as _, RayPre};
            use $crate::accel::bvh::node::{LANES, OTHER, PAD};
            use $crate::accel::bvh::traverse::{hit_record, pop_bit, Best, Stack, PREFETCH};
            use $crate::geometry::{Hit, Ray};
            use $crate::stats::NodeKind;
            let k = $kernel;
            let pre = RayPre::new(ray);
            let mut tmax = ray.tmax;
            let mut best = Best::None;
            let mut stack = Stack::<S>::new();
            let mut dist = [0.0f32; W];
            let mut cur = tree.root;
            'query: loop {
                'descend: while !cur.is_leaf() {
                    ctx.step(NodeKind::Generic);
                    let node = &tree.nodes[cur.index()];
                    let mut mask = k.boxes(node, &pre, tmax, &mut dist);
                    if mask == 0 {
                        break 'descend;
                    }
                    if PREFETCH && mask & (mask - 1) != 0 {
                        let mut m = mask;
                        while m != 0 {
                            tree.prefetch(node.child[pop_bit(&mut m)]);
                        }
                    }
                    let i0 = pop_bit(&mut mask);
                    if mask == 0 {
                        cur = node.child[i0];
                        continue;
                    }
                    let i1 = pop_bit(&mut mask);
                    if mask == 0 {
                        let (near, far) = if dist[i0] <= dist[i1] { (i0, i1) } else { (i1, i0) };
                        stack.push(node.child[far], dist[far]);
                        cur = node.child[near];
                        continue;
                    }
                    let base = stack.len;
                    stack.push(node.child[i0], dist[i0]);
                    stack.push(node.child[i1], dist[i1]);
                    while mask != 0 {
                        let i = pop_bit(&mut mask);
                        stack.push(node.child[i], dist[i]);
                    }
                    stack.sort_from(base);
                    cur = stack.pop().expect("just pushed").0;
                }
                if cur.is_leaf() {
                    ctx.step(NodeKind::Elementary);
                    for bi in cur.blocks() {
                        let b = &tree.blocks[bi];
                        if b.is_triangles() {
                            let lanes = if I::COUNTING { b.lanes() } else { LANES as u32 };
                            let mut t = [0.0f32; LANES];
                            let mut m =
                                ctx.test_packed(lanes, || k.triangles(b, &pre, tmax, &mut t));
                            if ANY && m != 0 {
                                return Some(Hit::none());
                            }
                            while m != 0 {
                                let l = pop_bit(&mut m);
                                if t[l] < tmax {
                                    tmax = t[l];
                                    best = Best::Triangle(bi, l);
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
                    match stack.pop() {
                        None => break 'query,
                        Some((r, d)) if d <= tmax => {
                            cur = r;
                            break;
                        }
                        Some(_) => {}
                    }
                }
            }
            match best {
                Best::None => None,
                Best::Other(h) => Some(h),
                Best::Triangle(bi, lane) => Some(hit_record(&tree.blocks[bi], lane, ray, tmax)),
            }
        }
    };
}
pub(crate) use queries;
