//! Front-to-back stack traversal (the recursive ray traversal algorithm in
//! its classic near/far form, Havran's TA_B without the entry/exit points):
//! at an interior node the ray interval `[t_near, t_far]` is cut at the
//! split plane; the child the ray enters first is visited now and the other
//! is pushed with the rest of the interval, when the ray reaches it. At a
//! leaf the objects are tested; a node popped from the stack is skipped
//! when its interval begins beyond the closest hit found, so a closest-hit
//! query ends at the first leaf whose interval holds a hit, and an any-hit
//! query ends at the first hit. The stack is a fixed array (a tree is never
//! deeper than [`super::MAX_DEPTH`]), so a query allocates nothing.
//!
//! Any hit needs no order, so where the ray crosses both children it takes
//! first the one holding the longer part of its interval
//! ([`AnyOrder::Longer`], the default): a blocker is more likely where
//! more of the ray is. A shadow ray mostly leaves a surface, and near to
//! far it would first walk the finely cut leaves around its origin, whose
//! objects face away from the light. Farthest first skips them too, and
//! is faster, but where the blocker is mostly a neighbour of the origin
//! (balls4, tree11) it takes more steps a ray than the paper's Table 1,
//! which longer first does not. Choosing at every node has its price: the
//! next node's load waits for a comparison that no predictor guesses
//! (docs/measurements.md, "The kd-tree's any-hit order").
//!
//! Speed: a step is bound by the latency of its chain (load the node, load
//! the ray's origin and inverse direction along its axis, subtract,
//! multiply, compare, go on). The parent tells the kind (axis or leaf) of
//! each child ([`super::node`]), so the second load is issued with the
//! first; this made the SPD testing procedure 6% faster. Loading both
//! children ahead, and a branch-free step, were tried and were slower.
//!
//! Robustness: the decision to skip a child compares the split distance
//! with the interval widened by a few ulps, so rounding can only add a
//! visit, never drop one a ray needs. A ray in a split plane, parallel to it
//! (`0 * inf`), visits both children with its whole interval; this is why
//! the end of a query is decided when popping, by the interval of the node
//! popped, and not in the leaf (whose interval then overlaps the other
//! child's). The root box is clipped here rather than with `Aabb::clip`,
//! which misses a ray lying in a face plane of the box.

use crate::geometry::{Aabb, Hit, Ray, NO_HIT};
use crate::stats::{Ctx, Instrument, NodeKind};

use super::node::{Node, LEAF};
use super::{AnyOrder, KdTree};

/// Stack entries: one per level at most.
const STACK: usize = 64;

/// How much the interval is widened for the skip decisions, relative.
const SLACK: f32 = 8.0 * f32::EPSILON;

#[derive(Clone, Copy)]
struct Entry {
    /// The node's index << 2 | its kind.
    node: u32,
    t_near: f32,
    t_far: f32,
}

/// Objects already tested by this query: a small direct-mapped cache (a
/// collision only costs a repeated test, never a wrong answer).
struct Mailbox {
    slots: [u32; 32],
}

impl Mailbox {
    #[inline(always)]
    fn new() -> Self {
        Mailbox {
            slots: [NO_HIT; 32],
        }
    }

    /// True when `id` was seen; records it otherwise.
    #[inline(always)]
    fn seen(&mut self, id: u32) -> bool {
        let s = &mut self.slots[(id & 31) as usize];
        let seen = *s == id;
        *s = id;
        seen
    }
}

/// The interval of `ray` in the closed box `b`, clipped to the ray's
/// segment, the far end widened by a few ulps so that hits on the box's
/// surface are kept. A ray parallel to an axis and lying in a face plane of
/// the box (`0 * inf` is NaN on that axis) is inside on that axis.
#[inline(always)]
fn clip_root(b: &Aabb, ray: &Ray) -> Option<(f32, f32)> {
    let inv = ray.dir.recip();
    let (mut t_near, mut t_far) = (ray.tmin, ray.tmax);
    for k in 0..3 {
        let a = (b.lo[k] - ray.org[k]) * inv[k];
        let c = (b.hi[k] - ray.org[k]) * inv[k];
        let (n, f) = if a <= c {
            (a, c)
        } else if c < a {
            (c, a)
        } else {
            (f32::NEG_INFINITY, f32::INFINITY)
        };
        t_near = t_near.max(n);
        t_far = t_far.min(f);
    }
    let t_far = t_far + t_far.abs() * SLACK;
    (t_near <= t_far).then_some((t_near, t_far))
}

#[inline(always)]
fn leaf_kind(objs: &[u32]) -> NodeKind {
    if objs.is_empty() {
        NodeKind::Empty
    } else {
        NodeKind::Elementary
    }
}

impl KdTree {
    #[inline(always)]
    fn objects<'a>(&'a self, n: &'a Node) -> &'a [u32] {
        match n.count() {
            1 => n.inline_object(),
            c => &self.refs[n.first() as usize..(n.first() + c) as usize],
        }
    }

    /// Visit the leaves `ray` crosses, front to back, calling
    /// `leaf(objects, ctx)`, which returns the distance beyond which nothing
    /// more is needed (the closest hit so far, or minus infinity to stop).
    /// Every node visited is one traversal step; the root is visited (its
    /// box is tested) even when the ray misses it.
    #[inline(always)]
    fn walk<'c, I: Instrument, const ORDER: u8>(
        &self,
        ray: &Ray,
        ctx: &mut Ctx<'c, I>,
        mut leaf: impl FnMut(&[u32], &mut Ctx<'c, I>) -> f32,
    ) {
        let Some((t0, t1)) = clip_root(&self.bounds, ray) else {
            let root = &self.nodes[0];
            ctx.step(if root.is_leaf() {
                leaf_kind(self.objects(root))
            } else {
                NodeKind::Generic
            });
            return;
        };
        // Four lanes, so that a kind from two bits needs no bounds check.
        let org = [ray.org.x, ray.org.y, ray.org.z, 0.0];
        let inv = ray.dir.recip();
        let inv = [inv.x, inv.y, inv.z, 0.0];
        let mut stack = [Entry {
            node: 0,
            t_near: 0.0,
            t_far: 0.0,
        }; STACK];
        let mut sp = 0usize;
        let (mut t_near, mut t_far) = (t0, t1);
        // The node to visit and its kind, known from its parent before the
        // node itself is loaded.
        let (mut index, mut kind) = (0u32, self.nodes[0].kind());
        loop {
            let n = &self.nodes[index as usize];
            if kind == LEAF {
                let objs = self.objects(n);
                ctx.step(leaf_kind(objs));
                let cull = leaf(objs, ctx);
                loop {
                    if sp == 0 {
                        return;
                    }
                    sp -= 1;
                    let e = stack[sp];
                    if e.t_near <= cull {
                        (index, kind) = (e.node >> 2, e.node & 3);
                        (t_near, t_far) = (e.t_near, e.t_far);
                        break;
                    }
                }
                continue;
            }
            ctx.step(NodeKind::Generic);
            let axis = (kind & 3) as usize;
            let t_split = (n.split() - org[axis]) * inv[axis];
            // The ray runs from below the plane to above it when its
            // direction is positive (+0 included, with inv = +inf).
            let below = (index + 1, n.below_kind());
            let above = (n.above(), n.above_kind());
            let (first, second) = if inv[axis].is_sign_positive() {
                (below, above)
            } else {
                (above, below)
            };
            // Three cases: the ray crosses only the first child, only the
            // second, or both (the second is then pushed with the rest of
            // the interval). A branch-free form (the entry always written,
            // the stack pointer advanced by a flag) measured 3-4% slower:
            // a predicted branch lets the next node's load start before
            // the compare is done.
            if t_split > t_far + t_far.abs() * SLACK {
                (index, kind) = first;
            } else if t_split < t_near - t_near.abs() * SLACK {
                (index, kind) = second;
            } else if ORDER == AnyOrder::FAR
                || (ORDER == AnyOrder::LONGER && t_split - t_near < t_far - t_split)
            {
                // The second child now, with the rest of the interval; the
                // first waits with its part (max/min as below).
                stack[sp] = Entry {
                    node: (first.0 << 2) | first.1,
                    t_near,
                    t_far: t_split.min(t_far),
                };
                sp += 1;
                (index, kind) = second;
                t_near = t_split.max(t_near);
            } else {
                // max/min ignore a NaN t_split: both children then get the
                // whole interval.
                stack[sp] = Entry {
                    node: (second.0 << 2) | second.1,
                    t_near: t_split.max(t_near),
                    t_far,
                };
                sp += 1;
                (index, kind) = first;
                t_far = t_split.min(t_far);
            }
        }
    }

    #[inline(always)]
    pub(super) fn closest_impl<I: Instrument, const MAILBOX: bool>(
        &self,
        ray: &Ray,
        ctx: &mut Ctx<'_, I>,
    ) -> Option<Hit> {
        let mut r = *ray;
        let mut best = None;
        let mut mb = MAILBOX.then(Mailbox::new);
        self.walk::<I, { AnyOrder::NEAR }>(ray, ctx, |objs, ctx| {
            for &id in objs {
                if let Some(mb) = mb.as_mut() {
                    if mb.seen(id) {
                        continue;
                    }
                }
                if let Some(h) = ctx.test(id, &r) {
                    r.tmax = h.t;
                    best = Some(h);
                }
            }
            r.tmax
        });
        best
    }

    #[inline(always)]
    pub(super) fn occluded_impl<I: Instrument, const MAILBOX: bool, const ORDER: u8>(
        &self,
        ray: &Ray,
        ctx: &mut Ctx<'_, I>,
    ) -> bool {
        let mut hit = false;
        let mut mb = MAILBOX.then(Mailbox::new);
        self.walk::<I, ORDER>(ray, ctx, |objs, ctx| {
            for &id in objs {
                if let Some(mb) = mb.as_mut() {
                    if mb.seen(id) {
                        continue;
                    }
                }
                if ctx.test(id, ray).is_some() {
                    hit = true;
                    return f32::NEG_INFINITY;
                }
            }
            ray.tmax
        });
        hit
    }
}
