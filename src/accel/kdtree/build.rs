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
//! side the cost model prefers. A split that cuts off empty space has no
//! straddlers: its full child takes the node's lists as they are.
//!
//! The work is O(N log N) on every mesh: its time over N log2 N stays flat
//! or falls from 10k to 630k triangles. Its constant is the sum over the
//! nodes of the objects each holds, which grows with the copies of
//! straddling objects and with the depth. A closed curved mesh is the
//! costly case: every plane through it cuts triangles, so the leaves of a
//! bumpy sphere hold 5.1 references a triangle (a height field's 1.5) and
//! the sum comes to 57 a triangle (30). Most of the time goes to the nodes
//! of at most 16 objects, where clipping and the fixed costs of a node
//! weigh most. A lower `max_depth` would cut it, but the SAH cost of the
//! sphere's tree still falls down to the default depth. The figures are in
//! docs/measurements.md, "The kd-tree's build".
//!
//! Termination: a node becomes a leaf when it holds at most `leaf_size`
//! objects, is at `max_depth`, has no area, when no split costs less than
//! the leaf, or when splitting would exceed its share of the reference
//! budget. The budget bounds the memory of split clipping: the root may hand
//! out [`REF_FACTOR`] times N references, and each split divides its
//! node's share between the children in proportion to their counts, so the
//! references of all leaves never exceed the root's budget, and the build
//! stays deterministic. (16 N cut short a thousand leaves of a plain
//! million-triangle heightfield, whose deepest paths duplicate their objects
//! twenty-fold, with no gain in SAH cost; 64 N cuts none there, and in the
//! SPD scenes only 24 of teapot12's 33k leaves, where dozens of slivers meet
//! in one point and every split copies them all.)
//!
//! With more than one thread, subtrees of at least [`PARALLEL_MIN`]
//! references are built as rayon tasks, each with its own scratch, and
//! joined in depth-first order: the tree is the same as the one-thread one.
//! Two threads take 0.55 to 0.59 of one thread's time on large meshes; the
//! levels above the first tasks run on one thread, which bounds the gain
//! on many cores (docs/measurements.md, "The kd-tree's build").

use crate::accel::options::MAX_THREADS;
use crate::error::{try_reserve, try_vec, Error, Result, Status};
use crate::geometry::{Aabb, Primitive};

use super::clip::{intersection, Clipper};
use super::cost::Cost;
use super::node::{Node, MAX_COUNT, MAX_INDEX};

/// The references of all leaves are at most this many times the objects
/// (plus 4096).
pub const REF_FACTOR: f64 = 64.0;
const REF_SLACK: f64 = 4096.0;

/// Subtrees with at least this many references are built in parallel.
pub const PARALLEL_MIN: usize = 16384;

/// The kinds of event, in their order at one position: ends first, so that
/// an object ending where another starts is on neither side's count.
const END: u32 = 0;
const PLANAR: u32 = 1;
const START: u32 = 2;

const LEFT: u8 = 1;
const RIGHT: u8 = 2;
const BOTH: u8 = 3;

/// An event in 8 bytes: its position, and its object's id << 2 | its kind
/// (ids have 30 bits).
#[derive(Debug, Clone, Copy)]
struct Event {
    pos: f32,
    tag: u32,
}

impl Event {
    #[inline(always)]
    fn new(pos: f32, prim: u32, kind: u32) -> Event {
        Event {
            pos,
            tag: (prim << 2) | kind,
        }
    }

    #[inline(always)]
    fn kind(&self) -> u32 {
        self.tag & 3
    }

    #[inline(always)]
    fn prim(&self) -> usize {
        (self.tag >> 2) as usize
    }

    /// The sort order: by position, then kind.
    #[inline(always)]
    fn before(&self, o: &Event) -> bool {
        self.pos < o.pos || (self.pos == o.pos && self.kind() < o.kind())
    }
}

/// Sort by position, then kind (`f32::total_cmp`, then the kind), as one
/// integer comparison: the order is the same for every pair, so the sort
/// makes the same permutation, ties included.
fn sort(v: &mut [Event]) {
    v.sort_unstable_by_key(|e| {
        let bits = e.pos.to_bits();
        // The bits of an `f32` in `total_cmp`'s order, as an unsigned number.
        let ordered = if bits >> 31 == 1 {
            !bits
        } else {
            bits | 1 << 31
        };
        (ordered as u64) << 2 | e.kind() as u64
    });
}

/// A node's events: the three sorted lists, one after the other in one
/// allocation.
#[derive(Default)]
struct Events {
    ev: Vec<Event>,
    /// Axis `k` is `ev[bound[k]..bound[k + 1]]`.
    bound: [usize; 4],
}

impl Events {
    #[inline]
    fn axis(&self, k: usize) -> &[Event] {
        &self.ev[self.bound[k]..self.bound[k + 1]]
    }
}

/// Events of a few objects, one list an axis, before sorting.
type Lists = [Vec<Event>; 3];

/// What the builder is asked for.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub cost: Cost,
    pub max_depth: u32,
    pub leaf_size: u32,
    /// Build threads: 1 builds in the calling thread, 0 uses every core.
    pub threads: usize,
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
    /// The objects of each child, as the sweep counts them (straddlers on
    /// both sides, planar objects in the plane on the side chosen).
    n_below: usize,
    n_above: usize,
}

/// What every task of a build reads.
struct Shared<'a> {
    prims: &'a [Primitive],
    boxes: Vec<Aabb>,
    params: Params,
    parallel: bool,
}

/// One task's state: a subtree in depth-first order, and scratch.
struct Builder<'s, 'a> {
    sh: &'s Shared<'a>,
    /// The side of each object of the node being split.
    side: Vec<u8>,
    clip: Clipper,
    /// Scratch: the straddling objects of a split, and their events in
    /// each child.
    both: Vec<u32>,
    new_l: Lists,
    new_r: Lists,
    nodes: Vec<Node>,
    refs: Vec<u32>,
    stats: Stats,
}

/// Build the tree over `prims`.
pub fn build(prims: &[Primitive], params: Params) -> Result<Tree> {
    if prims.len() > MAX_COUNT as usize {
        return Err(Error::new(
            Status::ErrNoMemory,
            format!(
                "kdtree: {} objects exceed the limit of {MAX_COUNT}",
                prims.len()
            ),
        ));
    }
    let mut boxes: Vec<Aabb> = try_vec(prims.len(), "the kdtree's object boxes")?;
    boxes.extend(prims.iter().map(|p| p.bounds()));
    let mut bounds = Aabb::EMPTY;
    let mut lists: Lists = Default::default();
    for e in lists.iter_mut() {
        try_reserve(e, 2 * prims.len(), "the kdtree's events")?;
    }
    for (i, b) in boxes.iter().enumerate() {
        // Zero-area primitives are never hit, so in no leaf. The scene
        // checks its objects; the rest keeps a NaN from poisoning the
        // sort if one slips through (such an object is in no leaf).
        if prims[i].never_hit() || b.is_empty() || !(b.lo.is_finite() && b.hi.is_finite()) {
            continue;
        }
        bounds = bounds.union(b);
        push_events(&mut lists, i as u32, b);
    }
    let mut events = Events {
        ev: try_vec(lists.iter().map(Vec::len).sum(), "the kdtree's events")?,
        ..Default::default()
    };
    for (k, mut l) in lists.into_iter().enumerate() {
        sort(&mut l);
        events.ev.extend_from_slice(&l);
        events.bound[k + 1] = events.ev.len();
    }
    let n = count_objects(events.axis(0));
    let threads = match params.threads {
        0 => std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(MAX_THREADS as usize),
        t => t,
    };
    let sh = Shared {
        prims,
        boxes,
        params,
        parallel: threads > 1,
    };
    let budget = REF_FACTOR * n as f64 + REF_SLACK;
    let run = || -> Result<Builder<'_, '_>> {
        let mut b = Builder::new(&sh)?;
        b.node(events, n, bounds, 0, budget)?;
        Ok(b)
    };
    let mut b = if sh.parallel {
        crate::accel::build_pool("kdtree", threads)?.install(run)?
    } else {
        run()?
    };
    b.stats.references = b.refs.len() as u64 + count_inline(&b.nodes);
    Ok(Tree {
        nodes: b.nodes,
        refs: b.refs,
        bounds,
        stats: b.stats,
    })
}

fn count_inline(nodes: &[Node]) -> u64 {
    nodes
        .iter()
        .filter(|n| n.is_leaf() && n.count() == 1)
        .count() as u64
}

/// Each object has exactly one start or planar event per axis.
fn count_objects(ev: &[Event]) -> usize {
    ev.iter().filter(|e| e.kind() != END).count()
}

fn push_events(lists: &mut Lists, prim: u32, b: &Aabb) {
    for (k, list) in lists.iter_mut().enumerate() {
        // `+ 0.0` turns -0 into +0, so equal positions compare equal in the
        // sort as in the sweep.
        let (lo, hi) = (b.lo[k] + 0.0, b.hi[k] + 0.0);
        if lo == hi {
            list.push(Event::new(lo, prim, PLANAR));
        } else {
            list.push(Event::new(lo, prim, START));
            list.push(Event::new(hi, prim, END));
        }
    }
}

fn surface_area(b: &Aabb) -> f64 {
    let e = b.extent().as_dvec3();
    2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
}

fn too_many_nodes() -> Error {
    Error::new(
        Status::ErrNoMemory,
        format!("kdtree: more than {MAX_INDEX} nodes (26-bit node indices)"),
    )
}

impl<'s, 'a> Builder<'s, 'a> {
    fn new(sh: &'s Shared<'a>) -> Result<Self> {
        // One side an object, and a spare slot (see `divide`).
        let mut side = try_vec(sh.prims.len() + 1, "the kdtree's object sides")?;
        side.resize(sh.prims.len() + 1, 0);
        Ok(Builder {
            sh,
            side,
            clip: Clipper::new(),
            both: Vec::new(),
            new_l: Default::default(),
            new_r: Default::default(),
            nodes: Vec::new(),
            refs: Vec::new(),
            stats: Stats::default(),
        })
    }

    /// Append a subtree built by another task.
    fn append(&mut self, sub: Builder) -> Result<()> {
        let (off, roff) = (self.nodes.len(), self.refs.len());
        if off + sub.nodes.len() > MAX_INDEX as usize + 1 {
            return Err(too_many_nodes());
        }
        if roff + sub.refs.len() > u32::MAX as usize {
            return Err(Error::new(
                Status::ErrNoMemory,
                "kdtree: more than 2^32 references",
            ));
        }
        try_reserve(&mut self.nodes, sub.nodes.len(), "the kdtree's nodes")?;
        try_reserve(&mut self.refs, sub.refs.len(), "the kdtree's references")?;
        self.nodes.extend(
            sub.nodes
                .iter()
                .map(|n| n.relocated(off as u32, roff as u32)),
        );
        self.refs.extend_from_slice(&sub.refs);
        let (s, o) = (&mut self.stats, &sub.stats);
        s.interior += o.interior;
        s.leaves += o.leaves;
        s.empty_leaves += o.empty_leaves;
        s.depth = s.depth.max(o.depth);
        s.max_leaf_objects = s.max_leaf_objects.max(o.max_leaf_objects);
        s.depth_limited_leaves += o.depth_limited_leaves;
        s.budget_limited_leaves += o.budget_limited_leaves;
        Ok(())
    }

    /// Build the subtree of a node holding `n` objects with events `ev` in
    /// box `bx`, appending it to `nodes` in depth-first order.
    fn node(&mut self, ev: Events, n: usize, bx: Aabb, depth: u32, budget: f64) -> Result<()> {
        let index = self.nodes.len();
        if index > MAX_INDEX as usize {
            return Err(too_many_nodes());
        }
        let p = self.sh.params;
        let split = if n <= p.leaf_size as usize || n == 0 {
            None
        } else if depth >= p.max_depth {
            self.stats.depth_limited_leaves += 1;
            None
        } else {
            self.find_split(&ev, n, &bx)
        };
        let Some(split) = split else {
            return self.leaf(ev.axis(0), depth);
        };

        let (left_box, right_box) = {
            let (mut l, mut r) = (bx, bx);
            l.hi[split.axis] = split.pos;
            r.lo[split.axis] = split.pos;
            (l, r)
        };
        // A split that cuts off empty space (most splits of a fine mesh:
        // the clipped straddlers of a split leave room to cut off in the
        // other axes) has no straddlers: the full child's events are the
        // node's, in order, and move down without a pass over them.
        let (left, n_l, right, n_r) = if split.n_below == 0 {
            (Events::default(), 0, ev, n)
        } else if split.n_above == 0 {
            (ev, n, Events::default(), 0)
        } else {
            let (left, n_l, right, n_r) = self.divide(&ev, &split, n, &left_box, &right_box)?;
            if (n_l + n_r) as f64 > budget {
                self.stats.budget_limited_leaves += 1;
                return self.leaf(ev.axis(0), depth);
            }
            (left, n_l, right, n_r)
        };
        let share = budget / (n_l + n_r) as f64;
        let (b_l, b_r) = (share * n_l as f64, share * n_r as f64);
        try_reserve(&mut self.nodes, 1, "the kdtree's nodes")?;
        self.nodes.push(Node::leaf(0, 0));
        self.stats.interior += 1;
        let above = if self.sh.parallel && n_l + n_r >= PARALLEL_MIN {
            let sh = self.sh;
            let task = |ev: Events, n: usize, bx: Aabb, budget: f64| -> Result<Builder<'s, 'a>> {
                let mut b = Builder::new(sh)?;
                b.node(ev, n, bx, depth + 1, budget)?;
                Ok(b)
            };
            let (l, r) = rayon::join(
                || task(left, n_l, left_box, b_l),
                || task(right, n_r, right_box, b_r),
            );
            self.append(l?)?;
            let above = self.nodes.len();
            self.append(r?)?;
            above
        } else {
            self.node(left, n_l, left_box, depth + 1, b_l)?;
            let above = self.nodes.len();
            self.node(right, n_r, right_box, depth + 1, b_r)?;
            above
        };
        if above > MAX_INDEX as usize {
            return Err(too_many_nodes());
        }
        let (below_kind, above_kind) = (self.nodes[index + 1].kind(), self.nodes[above].kind());
        self.nodes[index] =
            Node::interior(split.axis, split.pos, above as u32, below_kind, above_kind);
        Ok(())
    }

    fn leaf(&mut self, ev0: &[Event], depth: u32) -> Result<()> {
        let first = self.refs.len();
        try_reserve(&mut self.refs, ev0.len(), "the kdtree's references")?;
        try_reserve(&mut self.nodes, 1, "the kdtree's nodes")?;
        self.refs.extend(
            ev0.iter()
                .filter(|e| e.kind() != END)
                .map(|e| e.prim() as u32),
        );
        let count = self.refs.len() - first;
        if count > MAX_COUNT as usize || self.refs.len() > u32::MAX as usize {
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
        let cost = &self.sh.params.cost;
        let mut best: Option<Split> = None;
        let mut best_cost = cost.leaf(n);
        for axis in 0..3 {
            let list = ev.axis(axis);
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
                while i < list.len() && list[i].pos == pos && list[i].kind() == END {
                    ends += 1;
                    i += 1;
                }
                while i < list.len() && list[i].pos == pos && list[i].kind() == PLANAR {
                    planars += 1;
                    i += 1;
                }
                while i < list.len() && list[i].pos == pos && list[i].kind() == START {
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
                let (c, planar_left) = if planars == 0 {
                    (c_left, true)
                } else {
                    let c_right =
                        cost.split(p_l, p_r, n_l, n_r + planars, empty(n_l, n_r + planars));
                    if c_left <= c_right {
                        (c_left, true)
                    } else {
                        (c_right, false)
                    }
                };
                if c < best_cost {
                    best_cost = c;
                    let (n_below, n_above) = if planar_left {
                        (n_l + planars, n_r)
                    } else {
                        (n_l, n_r + planars)
                    };
                    best = Some(Split {
                        axis,
                        pos,
                        planar_left,
                        n_below,
                        n_above,
                    });
                }
                n_l += starts + planars;
            }
        }
        best
    }

    /// The events of the two children, and their object counts, for a
    /// split with objects on both sides.
    fn divide(
        &mut self,
        ev: &Events,
        split: &Split,
        n: usize,
        left_box: &Aabb,
        right_box: &Aabb,
    ) -> Result<(Events, usize, Events, usize)> {
        let (k, p) = (split.axis, split.pos);
        let on_axis = ev.axis(k);
        // The list is sorted: the events below the plane, those in it, and
        // those above are three runs, and each object's side follows from
        // where its events lie.
        let below = on_axis.partition_point(|e| e.pos < p);
        let at = below + on_axis[below..].partition_point(|e| e.pos <= p);
        let side = &mut self.side;
        let dummy = side.len() - 1;
        // Below: a start makes its object straddle, until its end (later in
        // the list, since an extent that is not flat starts before it ends)
        // shows that it is wholly below; a planar object is below.
        const BELOW: [u8; 3] = [LEFT, LEFT, BOTH];
        for e in &on_axis[..below] {
            side[e.prim()] = BELOW[e.kind() as usize];
        }
        // In the plane: an end is below, a start above, a planar object
        // where the sweep put it.
        let in_plane = [LEFT, if split.planar_left { LEFT } else { RIGHT }, RIGHT];
        for e in &on_axis[below..at] {
            side[e.prim()] = in_plane[e.kind() as usize];
        }
        // Above: starts and planar objects are above; an end leaves its
        // object as its start made it (its write goes to a spare slot, so
        // that the kinds, as mixed as the sides, take no branch).
        for e in &on_axis[at..] {
            let i = if e.kind() == END { dummy } else { e.prim() };
            side[i] = RIGHT;
        }
        // The sweep counted the objects with a part on each side.
        let (only_l, only_r) = (n - split.n_above, n - split.n_below);
        let straddling = split.n_below + split.n_above - n;
        self.both.clear();
        if straddling > 0 {
            try_reserve(
                &mut self.both,
                straddling,
                "the kdtree's straddling objects",
            )?;
            self.both.extend(
                on_axis[..below]
                    .iter()
                    .filter(|e| e.kind() == START && side[e.prim()] == BOTH)
                    .map(|e| e.prim() as u32),
            );
        }
        debug_assert_eq!(self.both.len(), straddling);

        // The straddling objects, clipped to each child.
        for l in self.new_l.iter_mut().chain(self.new_r.iter_mut()) {
            l.clear();
            try_reserve(l, 2 * self.both.len() + 1, "the kdtree's events")?;
        }
        let (mut n_l, mut n_r) = (only_l, only_r);
        for &id in &self.both {
            let (prim, pbox) = (&self.sh.prims[id as usize], self.sh.boxes[id as usize]);
            let mut bl = self.clip.bounds_in(prim, &pbox, left_box);
            let mut br = self.clip.bounds_in(prim, &pbox, right_box);
            if bl.is_none() && br.is_none() {
                // Rounding lost it on both sides: keep it where its box is.
                bl = intersection(&pbox, left_box);
                br = intersection(&pbox, right_box);
            }
            if let Some(b) = bl {
                push_events(&mut self.new_l, id, &b);
                n_l += 1;
            }
            if let Some(b) = br {
                push_events(&mut self.new_r, id, &b);
                n_r += 1;
            }
        }
        for l in self.new_l.iter_mut().chain(self.new_r.iter_mut()) {
            sort(l);
            l.push(SENTINEL);
        }

        // At most two events an object and axis, and a spare slot.
        let news = |lists: &Lists| lists.iter().map(Vec::len).sum::<usize>();
        let mut left = Events {
            ev: try_vec(6 * only_l + news(&self.new_l) + 1, "the kdtree's events")?,
            bound: [0; 4],
        };
        let mut right = Events {
            ev: try_vec(6 * only_r + news(&self.new_r) + 1, "the kdtree's events")?,
            bound: [0; 4],
        };
        for axis in 0..3 {
            distribute(
                ev.axis(axis),
                &self.side,
                (&self.new_l[axis], &mut left.ev),
                (&self.new_r[axis], &mut right.ev),
            );
            left.bound[axis + 1] = left.ev.len();
            right.bound[axis + 1] = right.ev.len();
        }
        Ok((left, n_l, right, n_r))
    }
}

/// The end of a list of new events: after every event there can be.
const SENTINEL: Event = Event {
    pos: f32::INFINITY,
    tag: START,
};

/// One pass over the sorted `src`: the events of objects on the left go to
/// the left list, merged with the sorted new events of the straddling
/// objects clipped to the left child (`extra_l`, ending in [`SENTINEL`]);
/// the same on the right. Both lists come out sorted, and an event of
/// `src` goes before a new one at the same position and of the same kind.
///
/// Each event is written to both lists and kept only on its side: the
/// sides of consecutive events are as good as random, and a branch on them
/// costs more than the second write (this and the one pass of `divide`
/// cut the build's mispredicted branches by a third to a half,
/// docs/measurements.md, "The kd-tree's build"). A new event is written
/// out before the first event of `src` it comes before, whatever that
/// event's side: the events of `src` before it on its side come before it
/// too.
fn distribute(
    src: &[Event],
    side: &[u8],
    (extra_l, out_l): (&[Event], &mut Vec<Event>),
    (extra_r, out_r): (&[Event], &mut Vec<Event>),
) {
    // The caller reserves room for the events kept and one more slot, where
    // the last unkept write goes (indexing the spare slots checks it).
    let (len_l, len_r) = (out_l.len(), out_r.len());
    let (spare_l, spare_r) = (out_l.spare_capacity_mut(), out_r.spare_capacity_mut());
    let (mut i, mut j, mut kl, mut kr) = (0, 0, 0, 0);
    for e in src {
        while extra_l[i].before(e) {
            spare_l[kl].write(extra_l[i]);
            kl += 1;
            i += 1;
        }
        while extra_r[j].before(e) {
            spare_r[kr].write(extra_r[j]);
            kr += 1;
            j += 1;
        }
        let s = side[e.prim()];
        spare_l[kl].write(*e);
        kl += (s == LEFT) as usize;
        spare_r[kr].write(*e);
        kr += (s == RIGHT) as usize;
    }
    for e in &extra_l[i..extra_l.len() - 1] {
        spare_l[kl].write(*e);
        kl += 1;
    }
    for e in &extra_r[j..extra_r.len() - 1] {
        spare_r[kr].write(*e);
        kr += 1;
    }
    // SAFETY: the first `kl` (`kr`) spare slots were written: a slot is
    // written before the count passes it.
    unsafe {
        out_l.set_len(len_l + kl);
        out_r.set_len(len_r + kr);
    }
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
