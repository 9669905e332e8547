//! The O(N log N) SAH builder of Wald & Havran 2006 ("On building fast
//! kd-trees for ray tracing, and on doing that in O(N log N)", section 4.3).
//!
//! Each node holds, per axis, the *events* of its objects' extents (clipped
//! to the node) sorted by position: a start and an end, or one "planar"
//! event for an extent that is flat along the axis. The events are sorted
//! once, at the root. A node sweeps each list once to find the cheapest
//! plane, then splits its lists in one stable pass each: objects wholly on
//! one side keep their events, in order; objects that straddle the plane
//! are clipped to each child ([`super::clip`]), and only their new events
//! are sorted and merged in. Planar objects in the split plane go to the
//! side the cost model prefers.
//!
//! Termination: a node becomes a leaf when it holds at most `leaf_size`
//! objects, is at `max_depth`, has no area, when no split costs less than
//! the leaf, or when splitting would exceed its share of the reference
//! budget. The budget bounds the memory of split clipping: the root may hand
//! out [`REF_FACTOR`] times N references, and each split divides its
//! node's share between the children in proportion to their counts, so the
//! references of all leaves never exceed the root's budget, and the build
//! stays deterministic.

use crate::error::{Error, Result, Status};
use crate::geometry::{Aabb, Primitive};

use super::clip::{intersection, Clipper};
use super::cost::Cost;
use super::node::{Node, MAX_INDEX};

/// The references of all leaves are at most this many times the objects
/// (plus [`REF_SLACK`]).
pub const REF_FACTOR: f64 = 16.0;
const REF_SLACK: f64 = 4096.0;

/// The kinds of event, in their order at one position: ends first, so that
/// an object ending where another starts is on neither side's count.
const END: u8 = 0;
const PLANAR: u8 = 1;
const START: u8 = 2;

const LEFT: u8 = 1;
const RIGHT: u8 = 2;
const BOTH: u8 = 3;

#[derive(Debug, Clone, Copy)]
struct Event {
    pos: f32,
    prim: u32,
    kind: u8,
}

impl Event {
    #[inline]
    fn before(&self, o: &Event) -> bool {
        self.pos < o.pos || (self.pos == o.pos && self.kind < o.kind)
    }
}

type Events = [Vec<Event>; 3];

/// What the builder is asked for.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub cost: Cost,
    pub max_depth: u32,
    pub leaf_size: u32,
}

/// Facts of a built tree.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Stats {
    pub interior: u64,
    pub leaves: u64,
    pub empty_leaves: u64,
    pub references: u64,
    /// The deepest leaf (the root has depth 0).
    pub depth: u32,
    pub max_leaf_objects: u32,
    /// Leaves made at `max_depth` holding more than `leaf_size` objects.
    pub depth_limited_leaves: u64,
    /// Leaves made because a split would have exceeded the reference budget.
    pub budget_limited_leaves: u64,
}

/// The flat tree: nodes in depth-first order, the leaves' references.
pub struct Tree {
    pub nodes: Vec<Node>,
    pub refs: Vec<u32>,
    pub bounds: Aabb,
    pub stats: Stats,
}

#[derive(Debug, Clone, Copy)]
struct Split {
    axis: usize,
    pos: f32,
    planar_left: bool,
}

struct Builder<'a> {
    prims: &'a [Primitive],
    boxes: Vec<Aabb>,
    params: Params,
    /// The side of each object of the node being split.
    side: Vec<u8>,
    clip: Clipper,
    nodes: Vec<Node>,
    refs: Vec<u32>,
    stats: Stats,
}

/// Build the tree over `prims`.
pub fn build(prims: &[Primitive], params: Params) -> Result<Tree> {
    if prims.len() > MAX_INDEX as usize {
        return Err(Error::new(
            Status::ErrNoMemory,
            format!(
                "kdtree: {} objects exceed the limit of {MAX_INDEX}",
                prims.len()
            ),
        ));
    }
    let boxes: Vec<Aabb> = prims.iter().map(|p| p.bounds()).collect();
    let mut bounds = Aabb::EMPTY;
    let mut events: Events = Default::default();
    for e in events.iter_mut() {
        e.reserve(2 * prims.len());
    }
    for (i, b) in boxes.iter().enumerate() {
        // The scene checks its objects; this keeps a NaN from poisoning the
        // sort if one slips through (such an object is in no leaf).
        if b.is_empty() || !(b.lo.is_finite() && b.hi.is_finite()) {
            continue;
        }
        bounds = bounds.union(b);
        push_events(&mut events, i as u32, b);
    }
    for e in events.iter_mut() {
        e.sort_unstable_by(|a, b| a.pos.total_cmp(&b.pos).then(a.kind.cmp(&b.kind)));
    }
    let n = count_objects(&events[0]);
    let mut b = Builder {
        prims,
        boxes,
        params,
        side: vec![0; prims.len()],
        clip: Clipper::new(),
        nodes: Vec::new(),
        refs: Vec::new(),
        stats: Stats::default(),
    };
    let budget = REF_FACTOR * n as f64 + REF_SLACK;
    b.node(events, n, bounds, 0, budget)?;
    b.stats.references = b.refs.len() as u64 + count_inline(&b.nodes);
    Ok(Tree {
        nodes: b.nodes,
        refs: b.refs,
        bounds,
        stats: b.stats,
    })
}

fn count_inline(nodes: &[Node]) -> u64 {
    nodes.iter().filter(|n| n.is_leaf() && n.count() == 1).count() as u64
}

/// Each object has exactly one start or planar event per axis.
fn count_objects(ev: &[Event]) -> usize {
    ev.iter().filter(|e| e.kind != END).count()
}

fn push_events(ev: &mut Events, prim: u32, b: &Aabb) {
    for (k, list) in ev.iter_mut().enumerate() {
        // `+ 0.0` turns -0 into +0, so equal positions compare equal in the
        // sort as in the sweep.
        let (lo, hi) = (b.lo[k] + 0.0, b.hi[k] + 0.0);
        if lo == hi {
            list.push(Event {
                pos: lo,
                prim,
                kind: PLANAR,
            });
        } else {
            list.push(Event {
                pos: lo,
                prim,
                kind: START,
            });
            list.push(Event {
                pos: hi,
                prim,
                kind: END,
            });
        }
    }
}

fn surface_area(b: &Aabb) -> f64 {
    let e = b.extent().as_dvec3();
    2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
}

impl Builder<'_> {
    /// Build the subtree of a node holding `n` objects with events `ev` in
    /// box `bx`, appending it to `nodes` in depth-first order.
    fn node(&mut self, ev: Events, n: usize, bx: Aabb, depth: u32, budget: f64) -> Result<()> {
        let index = self.nodes.len();
        if index > MAX_INDEX as usize {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!("kdtree: more than {MAX_INDEX} nodes"),
            ));
        }
        let p = self.params;
        let split = if n <= p.leaf_size as usize || n == 0 {
            None
        } else if depth >= p.max_depth {
            self.stats.depth_limited_leaves += 1;
            None
        } else {
            self.find_split(&ev, n, &bx)
        };
        let Some(split) = split else {
            return self.leaf(&ev[0], depth);
        };

        let (left_box, right_box) = {
            let (mut l, mut r) = (bx, bx);
            l.hi[split.axis] = split.pos;
            r.lo[split.axis] = split.pos;
            (l, r)
        };
        let (left, n_l, right, n_r) = self.divide(&ev, &split, &left_box, &right_box);
        if (n_l + n_r) as f64 > budget {
            self.stats.budget_limited_leaves += 1;
            return self.leaf(&ev[0], depth);
        }
        drop(ev);
        let share = budget / (n_l + n_r) as f64;
        self.nodes.push(Node::leaf(0, 0));
        self.stats.interior += 1;
        self.node(left, n_l, left_box, depth + 1, share * n_l as f64)?;
        let above = self.nodes.len();
        if above > MAX_INDEX as usize {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!("kdtree: more than {MAX_INDEX} nodes"),
            ));
        }
        self.node(right, n_r, right_box, depth + 1, share * n_r as f64)?;
        self.nodes[index] = Node::interior(split.axis, split.pos, above as u32);
        Ok(())
    }

    fn leaf(&mut self, ev0: &[Event], depth: u32) -> Result<()> {
        let first = self.refs.len();
        self.refs
            .extend(ev0.iter().filter(|e| e.kind != END).map(|e| e.prim));
        let count = self.refs.len() - first;
        if count > MAX_INDEX as usize || self.refs.len() > u32::MAX as usize {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!("kdtree: a leaf of {count} objects, or more than 2^32 references"),
            ));
        }
        let node = if count == 1 {
            let id = self.refs.pop().unwrap_or(0);
            Node::leaf(id, 1)
        } else {
            Node::leaf(first as u32, count as u32)
        };
        self.nodes.push(node);
        let s = &mut self.stats;
        s.leaves += 1;
        s.empty_leaves += (count == 0) as u64;
        s.depth = s.depth.max(depth);
        s.max_leaf_objects = s.max_leaf_objects.max(count as u32);
        Ok(())
    }

    /// The cheapest split, when it is cheaper than a leaf (the sweep of
    /// Wald & Havran's `FindPlane`).
    fn find_split(&self, ev: &Events, n: usize, bx: &Aabb) -> Option<Split> {
        let sa = surface_area(bx);
        if !(sa > 0.0) {
            return None;
        }
        let inv_sa = 1.0 / sa;
        let ext = bx.extent().as_dvec3();
        let cost = &self.params.cost;
        let mut best: Option<Split> = None;
        let mut best_cost = cost.leaf(n);
        for (axis, list) in ev.iter().enumerate() {
            let (lo, hi) = (bx.lo[axis], bx.hi[axis]);
            if !(hi > lo) {
                continue;
            }
            let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
            let cross = ext[a1] * ext[a2];
            let perim = ext[a1] + ext[a2];
            let (mut n_l, mut n_r) = (0usize, n);
            let mut i = 0;
            while i < list.len() {
                let pos = list[i].pos;
                let (mut ends, mut planars, mut starts) = (0, 0, 0);
                while i < list.len() && list[i].pos == pos && list[i].kind == END {
                    ends += 1;
                    i += 1;
                }
                while i < list.len() && list[i].pos == pos && list[i].kind == PLANAR {
                    planars += 1;
                    i += 1;
                }
                while i < list.len() && list[i].pos == pos && list[i].kind == START {
                    starts += 1;
                    i += 1;
                }
                n_r -= planars + ends;
                let w_l = (pos - lo) as f64;
                let w_r = (hi - pos) as f64;
                let p_l = 2.0 * (cross + w_l * perim) * inv_sa;
                let p_r = 2.0 * (cross + w_r * perim) * inv_sa;
                // An empty child earns the bonus only when it has volume.
                let empty = |l: usize, r: usize| (l == 0 && w_l > 0.0) || (r == 0 && w_r > 0.0);
                let c_left = cost.split(p_l, p_r, n_l + planars, n_r, empty(n_l + planars, n_r));
                let c_right = cost.split(p_l, p_r, n_l, n_r + planars, empty(n_l, n_r + planars));
                let (c, planar_left) = if c_left <= c_right {
                    (c_left, true)
                } else {
                    (c_right, false)
                };
                if c < best_cost {
                    best_cost = c;
                    best = Some(Split {
                        axis,
                        pos,
                        planar_left,
                    });
                }
                n_l += starts + planars;
            }
        }
        best
    }

    /// The events of the two children, and their object counts.
    fn divide(
        &mut self,
        ev: &Events,
        split: &Split,
        left_box: &Aabb,
        right_box: &Aabb,
    ) -> (Events, usize, Events, usize) {
        let k = split.axis;
        let side = &mut self.side;
        for e in &ev[k] {
            if e.kind != END {
                side[e.prim as usize] = BOTH;
            }
        }
        for e in &ev[k] {
            let s = &mut side[e.prim as usize];
            match e.kind {
                END if e.pos <= split.pos => *s = LEFT,
                START if e.pos >= split.pos => *s = RIGHT,
                PLANAR => {
                    *s = if e.pos < split.pos || (e.pos == split.pos && split.planar_left) {
                        LEFT
                    } else {
                        RIGHT
                    }
                }
                _ => {}
            }
        }
        let (mut only_l, mut only_r) = (0usize, 0usize);
        let mut both = Vec::new();
        for e in ev[k].iter().filter(|e| e.kind != END) {
            match side[e.prim as usize] {
                LEFT => only_l += 1,
                RIGHT => only_r += 1,
                _ => both.push(e.prim),
            }
        }

        // The straddling objects, clipped to each child.
        let mut new_l: Events = Default::default();
        let mut new_r: Events = Default::default();
        let (mut n_l, mut n_r) = (only_l, only_r);
        for &id in &both {
            let (prim, pbox) = (&self.prims[id as usize], self.boxes[id as usize]);
            let mut bl = self.clip.bounds_in(prim, &pbox, left_box);
            let mut br = self.clip.bounds_in(prim, &pbox, right_box);
            if bl.is_none() && br.is_none() {
                // Rounding lost it on both sides: keep it where its box is.
                bl = intersection(&pbox, left_box);
                br = intersection(&pbox, right_box);
            }
            if let Some(b) = bl {
                push_events(&mut new_l, id, &b);
                n_l += 1;
            }
            if let Some(b) = br {
                push_events(&mut new_r, id, &b);
                n_r += 1;
            }
        }

        let side = &self.side;
        let mut left: Events = Default::default();
        let mut right: Events = Default::default();
        for axis in 0..3 {
            let sort = |v: &mut Vec<Event>| {
                v.sort_unstable_by(|a, b| a.pos.total_cmp(&b.pos).then(a.kind.cmp(&b.kind)))
            };
            sort(&mut new_l[axis]);
            sort(&mut new_r[axis]);
            let src = &ev[axis];
            // Start and planar events of objects on one side, to size the
            // lists: at most two events each.
            let (mut l, mut r) = (
                Vec::with_capacity(2 * only_l + new_l[axis].len()),
                Vec::with_capacity(2 * only_r + new_r[axis].len()),
            );
            merge_side(src, side, LEFT, &new_l[axis], &mut l);
            merge_side(src, side, RIGHT, &new_r[axis], &mut r);
            left[axis] = l;
            right[axis] = r;
        }
        (left, n_l, right, n_r)
    }
}

/// The events of `src` whose object is on `which` side, merged with the
/// sorted `extra`, into `out` (sorted).
fn merge_side(src: &[Event], side: &[u8], which: u8, extra: &[Event], out: &mut Vec<Event>) {
    let mut j = 0;
    for e in src {
        if side[e.prim as usize] != which {
            continue;
        }
        while j < extra.len() && extra[j].before(e) {
            out.push(extra[j]);
            j += 1;
        }
        out.push(*e);
    }
    out.extend_from_slice(&extra[j..]);
}

/// The model's expectations for a ray that crosses the root box.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Expected {
    /// The SAH cost: the sum over nodes of (area / root area) times
    /// `c_ts` for an interior node, `c_it * objects` for a leaf.
    pub sah_cost: f64,
    /// Interior nodes crossed (area ratios summed).
    pub interior_steps: f64,
    /// Leaves crossed.
    pub leaf_steps: f64,
    /// Intersection tests, without mailboxing or early termination.
    pub tests: f64,
}

pub fn expected(tree: &Tree, cost: &Cost) -> Expected {
    let mut x = Expected::default();
    let root_sa = surface_area(&tree.bounds);
    if tree.nodes.is_empty() {
        return x;
    }
    let mut stack = vec![(0u32, tree.bounds)];
    while let Some((i, b)) = stack.pop() {
        let node = tree.nodes[i as usize];
        // A root without area (an empty scene) is crossed by every ray.
        let p = if root_sa > 0.0 {
            surface_area(&b) / root_sa
        } else {
            1.0
        };
        if node.is_leaf() {
            x.leaf_steps += p;
            x.tests += p * node.count() as f64;
        } else {
            x.interior_steps += p;
            let (mut l, mut r) = (b, b);
            l.hi[node.axis()] = node.split();
            r.lo[node.axis()] = node.split();
            stack.push((i + 1, l));
            stack.push((node.above(), r));
        }
    }
    x.sah_cost = cost.c_ts * x.interior_steps + cost.c_it * x.tests;
    x
}
