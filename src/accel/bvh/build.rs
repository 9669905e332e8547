//! The binned SAH builder of the binary BVH that `collapse` turns into the
//! wide one (Wald 2007, "On fast construction of SAH-based bounding volume
//! hierarchies"): at each node the centroids are binned on all three axes,
//! the best of the `bins - 1` planes per axis is taken by the surface area
//! heuristic, and the node becomes a leaf when that is cheaper (and it has
//! at most `leaf_size` objects). Subtrees above a few thousand objects are
//! built in parallel with `rayon::join`, and so is the binning of large
//! nodes.
//!
//! The nodes are pushed in depth-first order, so they take the room of
//! the nodes made and no more (a leaf of several objects leaves no gap),
//! and the collapse reads them in the order they lie. A subtree built as
//! a parallel task pushes into its own list, which its parent appends
//! after the left subtree with its indices moved; the left subtree pushes
//! into the parent's list itself.

use glam::Vec3A;

use crate::error::{try_vec, Result};
use crate::geometry::Aabb;

use super::node::OTHER;
use super::sah::SahCost;

/// The most bins a build may ask for.
pub const MAX_BINS: usize = 32;

/// Beyond this depth the SAH is no longer asked: nodes are split at the
/// object median of their widest centroid axis, so the tree stays
/// shallow (depth <= MAX_SAH_DEPTH + log2 n) whatever the scene.
const MAX_SAH_DEPTH: u32 = 40;

/// Subtrees of at least this many objects are built in parallel.
const PAR_SUBTREE: usize = 4096;
/// Nodes of at least this many objects are binned in parallel.
const PAR_BINNING: usize = 1 << 16;

/// An object as the builder sees it: its box and its id (with `OTHER` set
/// for non-triangles, which cost a test each instead of a lane).
#[derive(Debug, Clone, Copy)]
pub struct PrimRef {
    pub lo: Vec3A,
    pub hi: Vec3A,
    pub id: u32,
}

impl PrimRef {
    #[inline(always)]
    fn centroid2(&self) -> Vec3A {
        self.lo + self.hi
    }
}

/// A node of the binary BVH. Inner: `count == 0`, left child in the next
/// slot, right child at `index`. Leaf: objects `refs[index..index + count]`,
/// `others` of them not triangles (the room is there beside the boxes).
#[derive(Debug, Clone, Copy)]
pub struct BNode {
    pub lo: Vec3A,
    pub hi: Vec3A,
    pub index: u32,
    pub count: u32,
    pub others: u32,
}

impl BNode {
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
    pub fn aabb(&self) -> Aabb {
        Aabb::new(self.lo.into(), self.hi.into())
    }
    pub fn area(&self) -> f32 {
        half_area(self.lo, self.hi)
    }
}

#[inline(always)]
fn half_area(lo: Vec3A, hi: Vec3A) -> f32 {
    let e = (hi - lo).max(Vec3A::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

#[derive(Debug, Clone, Copy)]
pub struct Params {
    pub leaf_size: usize,
    pub bins: usize,
    pub parallel: bool,
    pub cost: SahCost,
}

/// The binary BVH of `refs` (reordered so that leaves index it); slot 0
/// is the root. `refs` must not be empty.
pub fn build(refs: &mut [PrimRef], p: &Params) -> Result<Vec<BNode>> {
    assert!(!refs.is_empty());
    // A tree of n leaves has 2n - 1 nodes, so the pushes stay within the
    // room reserved here; the pages of room no node takes are never
    // touched.
    let mut nodes = try_vec(2 * refs.len() - 1, "the bvh's binary nodes")?;
    let (lo, hi, clo, chi) = bounds_of(refs, p.parallel);
    let set = Set {
        lo,
        hi,
        clo,
        chi,
        depth: 0,
        tris: refs.iter().filter(|r| !is_other(r)).count() as u32,
    };
    node(refs, &mut nodes, 0, set, p, &mut new_bins())?;
    Ok(nodes)
}

/// Bounds and centroid bounds of the set being split.
#[derive(Clone, Copy)]
struct Set {
    lo: Vec3A,
    hi: Vec3A,
    clo: Vec3A,
    chi: Vec3A,
    depth: u32,
    /// Triangles among the objects (the rest cost a test each).
    tris: u32,
}

fn bounds_of(refs: &[PrimRef], parallel: bool) -> (Vec3A, Vec3A, Vec3A, Vec3A) {
    let one = |rs: &[PrimRef]| {
        let mut b = (
            Vec3A::INFINITY,
            Vec3A::NEG_INFINITY,
            Vec3A::INFINITY,
            Vec3A::NEG_INFINITY,
        );
        for r in rs {
            let c = r.centroid2();
            b.0 = b.0.min(r.lo);
            b.1 = b.1.max(r.hi);
            b.2 = b.2.min(c);
            b.3 = b.3.max(c);
        }
        b
    };
    if parallel && refs.len() >= PAR_BINNING {
        use rayon::prelude::*;
        refs.par_chunks(PAR_BINNING / 4).map(one).reduce(
            || one(&[]),
            |a, b| (a.0.min(b.0), a.1.max(b.1), a.2.min(b.2), a.3.max(b.3)),
        )
    } else {
        one(refs)
    }
}

fn is_other(r: &PrimRef) -> bool {
    r.id & OTHER != 0
}

#[derive(Clone, Copy)]
struct Bin {
    lo: Vec3A,
    hi: Vec3A,
    tris: u32,
    others: u32,
}

const EMPTY_BIN: Bin = Bin {
    lo: Vec3A::INFINITY,
    hi: Vec3A::NEG_INFINITY,
    tris: 0,
    others: 0,
};

impl Bin {
    #[inline(always)]
    fn add(&mut self, o: &Bin) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
        self.tris += o.tris;
        self.others += o.others;
    }
}

/// The bins of the three axes, bin `i` of axis `a` at `a * MAX_BINS + i`:
/// a scratch buffer reused by a whole sequential subtree, so that each node
/// only resets the bins it uses.
type Bins = Vec<Bin>;

fn new_bins() -> Bins {
    vec![EMPTY_BIN; 3 * MAX_BINS]
}

/// Maps a doubled centroid to its bin on each axis.
#[derive(Clone, Copy)]
struct Binner {
    origin: Vec3A,
    scale: Vec3A,
    last: i32,
}

impl Binner {
    fn new(s: &Set, bins: usize) -> Binner {
        let ext = s.chi - s.clo;
        // Just below `bins / extent`, so the largest centroid falls in the
        // last bin; a flat axis gets scale 0 (every centroid in bin 0).
        let k = bins as f32 * (1.0 - 1e-5);
        let scale = Vec3A::select(ext.cmpgt(Vec3A::ZERO), Vec3A::splat(k) / ext, Vec3A::ZERO);
        Binner {
            origin: s.clo,
            scale,
            last: bins as i32 - 1,
        }
    }

    #[inline(always)]
    fn bins(&self, r: &PrimRef) -> [usize; 3] {
        let f = (r.centroid2() - self.origin) * self.scale;
        let i = f
            .as_ivec3()
            .clamp(glam::IVec3::ZERO, glam::IVec3::splat(self.last));
        [i.x as usize, i.y as usize, i.z as usize]
    }

    #[inline(always)]
    fn bin(&self, r: &PrimRef, axis: usize) -> i32 {
        let f = (r.centroid2()[axis] - self.origin[axis]) * self.scale[axis];
        (f as i32).clamp(0, self.last)
    }
}

fn bin_refs(refs: &[PrimRef], b: &Binner, nb: usize, bins: &mut Bins) {
    let bins: &mut [Bin; 3 * MAX_BINS] = (&mut bins[..3 * MAX_BINS])
        .try_into()
        .expect("the bins of three axes");
    for a in 0..3 {
        bins[a * MAX_BINS..a * MAX_BINS + nb].fill(EMPTY_BIN);
    }
    for r in refs {
        let ix = b.bins(r);
        let other = is_other(r) as u32;
        for a in 0..3 {
            // A bin index is below `nb <= MAX_BINS` already; the mask
            // only lets the compiler see it.
            let bin = &mut bins[a * MAX_BINS + (ix[a] & (MAX_BINS - 1))];
            bin.lo = bin.lo.min(r.lo);
            bin.hi = bin.hi.max(r.hi);
            bin.tris += 1 - other;
            bin.others += other;
        }
    }
}

fn bin_all(refs: &[PrimRef], b: &Binner, nb: usize, parallel: bool, bins: &mut Bins) {
    if parallel && refs.len() >= PAR_BINNING {
        use rayon::prelude::*;
        let all = refs
            .par_chunks(PAR_BINNING / 4)
            .map(|c| {
                let mut x = new_bins();
                bin_refs(c, b, nb, &mut x);
                x
            })
            .reduce_with(|mut x, y| {
                for (a, b) in x.iter_mut().zip(&y) {
                    a.add(b);
                }
                x
            });
        if let Some(all) = all {
            *bins = all;
        }
    } else {
        bin_refs(refs, b, nb, bins)
    }
}

struct Split {
    axis: usize,
    /// Objects in bins `< plane` go left.
    plane: i32,
    cost: f32,
    left: Bin,
    right: Bin,
}

fn best_split(bins: &Bins, nb: usize, cost: &SahCost) -> Option<Split> {
    let mut best: Option<Split> = None;
    for a in 0..3 {
        let axis_bins = &bins[a * MAX_BINS..a * MAX_BINS + nb];
        // Right sweep: cost of bins i.. for each i (area times leaf cost).
        let mut right_cost = [0.0f32; MAX_BINS];
        let mut acc = EMPTY_BIN;
        for i in (1..nb).rev() {
            acc.add(&axis_bins[i]);
            right_cost[i] = if acc.tris + acc.others == 0 {
                f32::INFINITY
            } else {
                half_area(acc.lo, acc.hi) * cost.leaf(acc.tris, acc.others)
            };
        }
        let mut left = EMPTY_BIN;
        let mut found = None;
        for i in 1..nb {
            left.add(&axis_bins[i - 1]);
            if left.tris + left.others == 0 {
                continue;
            }
            let c = half_area(left.lo, left.hi) * cost.leaf(left.tris, left.others) + right_cost[i];
            if c < found.map_or(f32::INFINITY, |(_, fc)| fc)
                && c < best.as_ref().map_or(f32::INFINITY, |b| b.cost)
            {
                found = Some((i, c));
            }
        }
        if let Some((i, c)) = found {
            let mut l = EMPTY_BIN;
            let mut r = EMPTY_BIN;
            for (j, bin) in axis_bins.iter().enumerate() {
                if j < i {
                    l.add(bin);
                } else {
                    r.add(bin);
                }
            }
            best = Some(Split {
                axis: a,
                plane: i as i32,
                cost: c,
                left: l,
                right: r,
            });
        }
    }
    best
}

/// Moves the refs going left to the front; returns how many and the
/// centroid bounds of both sides.
fn partition(
    refs: &mut [PrimRef],
    left: impl Fn(&PrimRef) -> bool,
) -> (usize, (Vec3A, Vec3A), (Vec3A, Vec3A)) {
    let mut cl = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
    let mut cr = cl;
    let grow = |c: &mut (Vec3A, Vec3A), r: &PrimRef| {
        let p = r.centroid2();
        c.0 = c.0.min(p);
        c.1 = c.1.max(p);
    };
    let (mut i, mut j) = (0, refs.len());
    loop {
        while i < j && left(&refs[i]) {
            grow(&mut cl, &refs[i]);
            i += 1;
        }
        while i < j && !left(&refs[j - 1]) {
            grow(&mut cr, &refs[j - 1]);
            j -= 1;
        }
        if i >= j {
            break;
        }
        refs.swap(i, j - 1);
        grow(&mut cl, &refs[i]);
        grow(&mut cr, &refs[j - 1]);
        i += 1;
        j -= 1;
    }
    (i, cl, cr)
}

fn make_leaf(nodes: &mut Vec<BNode>, first: usize, s: &Set, n: usize) {
    nodes.push(BNode {
        lo: s.lo,
        hi: s.hi,
        index: first as u32,
        count: n as u32,
        others: n as u32 - s.tris,
    });
}

/// Pushes the subtree of `refs` (which start at `first` in the whole
/// array) onto `nodes` in depth-first order, its indices those of
/// `nodes`. `nodes` has room for `2 * refs.len() - 1` more.
fn node(
    refs: &mut [PrimRef],
    nodes: &mut Vec<BNode>,
    first: usize,
    s: Set,
    p: &Params,
    bins: &mut Bins,
) -> Result<()> {
    let n = refs.len();
    debug_assert!(nodes.capacity() - nodes.len() >= 2 * n - 1);
    if n == 1 {
        make_leaf(nodes, first, &s, n);
        return Ok(());
    }
    let leaf_cost = half_area(s.lo, s.hi) * p.cost.leaf(s.tris, n as u32 - s.tris);

    let flat = (s.chi - s.clo).max_element() <= 0.0;
    let mut nl = 0;
    let mut sides = None;
    if !flat && s.depth < MAX_SAH_DEPTH {
        // Fewer bins for few objects: most would stay empty.
        let nb = p.bins.min((n / 2).max(4));
        let binner = Binner::new(&s, nb);
        bin_all(refs, &binner, nb, p.parallel, bins);
        if let Some(sp) = best_split(bins, nb, &p.cost) {
            let split_cost = half_area(s.lo, s.hi) * p.cost.node + sp.cost;
            if n <= p.leaf_size && leaf_cost <= split_cost {
                make_leaf(nodes, first, &s, n);
                return Ok(());
            }
            let (k, cl, cr) = partition(refs, |r| binner.bin(r, sp.axis) < sp.plane);
            debug_assert_eq!(k as u32, sp.left.tris + sp.left.others);
            nl = k;
            sides = Some((
                (sp.left.lo, sp.left.hi, cl, sp.left.tris),
                (sp.right.lo, sp.right.hi, cr, sp.right.tris),
            ));
        }
    }
    if sides.is_none() {
        if n <= p.leaf_size {
            make_leaf(nodes, first, &s, n);
            return Ok(());
        }
        // No plane separates the centroids (or the SAH is done): split at
        // the object median of the widest centroid axis.
        let e = s.chi - s.clo;
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        nl = n / 2;
        refs.select_nth_unstable_by(nl, |a, b| {
            a.centroid2()[axis].total_cmp(&b.centroid2()[axis])
        });
        let (l, r) = refs.split_at(nl);
        let (a, b) = (bounds_of(l, false), bounds_of(r, false));
        let tris = |x: &[PrimRef]| x.iter().filter(|r| !is_other(r)).count() as u32;
        sides = Some((
            (a.0, a.1, (a.2, a.3), tris(l)),
            (b.0, b.1, (b.2, b.3), tris(r)),
        ));
    }
    let ((llo, lhi, lc, ltris), (rlo, rhi, rc, rtris)) = sides.unwrap();
    let ls = Set {
        lo: llo,
        hi: lhi,
        clo: lc.0,
        chi: lc.1,
        depth: s.depth + 1,
        tris: ltris,
    };
    let rs = Set {
        lo: rlo,
        hi: rhi,
        clo: rc.0,
        chi: rc.1,
        depth: s.depth + 1,
        tris: rtris,
    };
    let me = nodes.len();
    nodes.push(BNode {
        lo: s.lo,
        hi: s.hi,
        index: 0,
        count: 0,
        others: 0,
    });
    let (lrefs, rrefs) = refs.split_at_mut(nl);
    let rfirst = first + nl;
    if p.parallel && n >= PAR_SUBTREE {
        // The right subtree's own list: room for its nodes was counted in
        // `nodes`, so appending it allocates nothing.
        let mut right = try_vec(2 * rrefs.len() - 1, "the bvh's binary nodes")?;
        let (l, r) = rayon::join(
            || node(lrefs, nodes, first, ls, p, bins),
            || node(rrefs, &mut right, rfirst, rs, p, &mut new_bins()),
        );
        l?;
        r?;
        let off = nodes.len() as u32;
        nodes[me].index = off;
        nodes.extend(right.into_iter().map(|mut b| {
            if !b.is_leaf() {
                b.index += off;
            }
            b
        }));
    } else {
        node(lrefs, nodes, first, ls, p, bins)?;
        nodes[me].index = nodes.len() as u32;
        node(rrefs, nodes, rfirst, rs, p, bins)?;
    }
    Ok(())
}
