//! From the binary BVH to the wide one: each wide node takes a binary
//! node's children and keeps opening the child of largest surface area
//! (the one most rays enter) until it has `W` children or only leaves are
//! left (Wald et al. 2008, "Getting rid of packets"; Embree does the same
//! while building). What a node points to is written together: first the
//! blocks of its leaf children, then its inner children side by side, then
//! their subtrees, so that one node's children share cache lines and pages.
//!
//! With more than one build thread, the subtrees of the root's inner
//! children are collapsed as parallel tasks, each into lists of its own,
//! which are then appended in order with their references moved: the
//! subtree of each child is one run of nodes and one of blocks in the
//! one-thread layout too, so the tree is the same, node for node.

use rayon::prelude::*;

use crate::error::{try_reserve, try_vec, Error, Result, Status};
use crate::geometry::Primitive;

use super::build::{BNode, PrimRef};
use super::node::{Block, NodeRef, WideNode, LANES, OTHER, PIECE};
use super::polygons::Pieces;
use super::sah::SahCost;

/// The wide BVH and the facts of it that the report needs.
pub struct Wide<const W: usize> {
    pub nodes: Vec<WideNode<W>>,
    pub blocks: Vec<Block>,
    pub root: NodeRef,
    /// Wide nodes on the longest root-to-leaf path (0 when the root is a
    /// leaf).
    pub depth: u32,
    /// The most stack entries a traversal can hold at once: over all paths
    /// from the root, the sum of (children - 1) of the nodes, plus one.
    pub stack: u32,
    pub leaves: u64,
    /// Object references in all leaves (N_ER).
    pub refs: u64,
    /// Triangle blocks and the lanes they use.
    pub tri_blocks: u64,
    pub tri_lanes: u64,
    /// SAH cost of the wide hierarchy, relative to the root box.
    pub sah: f64,
}

/// What every task of a collapse reads.
#[derive(Clone, Copy)]
struct Input<'a> {
    bnodes: &'a [BNode],
    refs: &'a [PrimRef],
    prims: &'a [Primitive],
    pieces: &'a Pieces,
    cost: SahCost,
    parallel: bool,
}

struct Collapser<'a, const W: usize> {
    inp: Input<'a>,
    out: Wide<W>,
}

/// A subtree collapsed by a task of its own: `out.nodes[0]` is its root
/// (whose slot the parent holds), the rest its descendants.
struct Part<const W: usize> {
    out: Wide<W>,
    depth: u32,
    sah: f64,
    stack: u32,
}

impl<'a, const W: usize> Collapser<'a, W> {
    /// A collapser with room for about `objects` objects' nodes and blocks.
    fn new(i: Input<'a>, objects: usize) -> Result<Self> {
        Ok(Collapser {
            inp: i,
            out: Wide {
                nodes: try_vec(objects / (2 * W) + 1, "the bvh's wide nodes")?,
                blocks: try_vec(objects / 3 + 1, "the bvh's leaf blocks")?,
                root: NodeRef::NONE,
                depth: 0,
                stack: 1,
                leaves: 0,
                refs: 0,
                tri_blocks: 0,
                tri_lanes: 0,
                sah: 0.0,
            },
        })
    }
}

/// Collapses the subtree of binary node `k` (an inner node) on its own.
fn part<const W: usize>(input: Input<'_>, k: usize) -> Result<Part<W>> {
    // Its objects lie from its leftmost leaf's first to its rightmost
    // leaf's last.
    let b = input.bnodes;
    let (mut lo, mut hi) = (k, k);
    while !b[lo].is_leaf() {
        lo += 1;
    }
    while !b[hi].is_leaf() {
        hi = b[hi].index as usize;
    }
    let objects = (b[hi].index + b[hi].count - b[lo].index) as usize;
    let mut c = Collapser::<W>::new(input, objects)?;
    let root = c.new_node()?;
    let (depth, sah, stack) = c.fill(root, k)?;
    Ok(Part {
        out: c.out,
        depth,
        sah,
        stack,
    })
}

pub fn collapse<const W: usize>(
    bnodes: &[BNode],
    refs: &[PrimRef],
    prims: &[Primitive],
    pieces: &Pieces,
    cost: SahCost,
    parallel: bool,
) -> Result<Wide<W>> {
    let input = Input {
        bnodes,
        refs,
        prims,
        pieces,
        cost,
        parallel,
    };
    let mut c = Collapser::<W>::new(input, refs.len())?;
    let root_area = bnodes[0].area().max(f32::MIN_POSITIVE) as f64;
    let (root, depth, sah) = c.subtree(0)?;
    c.out.root = root;
    c.out.depth = depth;
    c.out.sah = sah / root_area;
    Ok(c.out)
}

impl<const W: usize> Collapser<'_, W> {
    fn right(&self, i: usize) -> usize {
        self.inp.bnodes[i].index as usize
    }

    /// Allocates a wide node, or fails when there would be too many.
    fn new_node(&mut self) -> Result<usize> {
        let index = self.out.nodes.len();
        if index as u32 >= NodeRef::MAX_START {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!("bvh: more than {} wide nodes", NodeRef::MAX_START),
            ));
        }
        try_reserve(&mut self.out.nodes, 1, "the bvh's wide nodes")?;
        self.out.nodes.push(WideNode::empty());
        Ok(index)
    }

    /// Writes binary node `i`'s subtree; returns its reference, its wide
    /// depth and its SAH cost (unnormalised areas).
    fn subtree(&mut self, i: usize) -> Result<(NodeRef, u32, f64)> {
        let bn = self.inp.bnodes[i];
        if bn.is_leaf() {
            let r = self.leaf(&bn)?;
            let (tris, others) = self.kinds(&bn);
            return Ok((
                r,
                0,
                bn.area() as f64 * self.inp.cost.leaf(tris, others) as f64,
            ));
        }
        let index = self.new_node()?;
        let (depth, sah, stack) = self.fill(index, i)?;
        self.out.stack = self.out.stack.max(stack + 1);
        Ok((NodeRef::inner(index as u32), depth, sah))
    }

    /// Fills wide node `index` with the children of binary node `i`: the
    /// leaf children's blocks first, then the inner children's nodes side
    /// by side, then their subtrees, so that what one node points to lies
    /// together in memory. Returns the wide depth, the SAH cost and the
    /// most children - 1 summed along a path down from here.
    fn fill(&mut self, index: usize, i: usize) -> Result<(u32, f64, u32)> {
        let bn = self.inp.bnodes[i];
        let mut kids = [0usize; W];
        kids[0] = i + 1;
        kids[1] = self.right(i);
        let mut len = 2;
        while len < W {
            let mut open = None;
            let mut area = f32::NEG_INFINITY;
            for (slot, &k) in kids[..len].iter().enumerate() {
                let b = &self.inp.bnodes[k];
                if !b.is_leaf() && b.area() > area {
                    area = b.area();
                    open = Some(slot);
                }
            }
            let Some(slot) = open else { break };
            let k = kids[slot];
            kids[slot] = k + 1;
            kids[len] = self.right(k);
            len += 1;
        }
        let kids = &kids[..len];
        let mut depth = 0;
        let mut sah = bn.area() as f64 * self.inp.cost.node as f64;
        let mut inner = [(0usize, 0usize); W];
        let mut n_inner = 0;
        for (slot, &k) in kids.iter().enumerate() {
            let kb = self.inp.bnodes[k];
            let r = if kb.is_leaf() {
                let (tris, others) = self.kinds(&kb);
                sah += kb.area() as f64 * self.inp.cost.leaf(tris, others) as f64;
                self.leaf(&kb)?
            } else {
                let child = self.new_node()?;
                inner[n_inner] = (child, k);
                n_inner += 1;
                NodeRef::inner(child as u32)
            };
            self.out.nodes[index].set(slot, &kb.aabb(), r);
        }
        let mut stack = 0;
        if self.inp.parallel && n_inner > 1 {
            // Only here, at the root: the tasks collapse on one thread.
            self.inp.parallel = false;
            let input = self.inp;
            let parts: Vec<Result<Part<W>>> = inner[..n_inner]
                .par_iter()
                .map(|&(_, k)| part::<W>(input, k))
                .collect();
            for (part, &(child, _)) in parts.into_iter().zip(&inner[..n_inner]) {
                let part = part?;
                self.append(child, part.out)?;
                depth = depth.max(part.depth);
                sah += part.sah;
                stack = stack.max(part.stack);
            }
        } else {
            for &(child, k) in &inner[..n_inner] {
                let (d, s, st) = self.fill(child, k)?;
                depth = depth.max(d);
                sah += s;
                stack = stack.max(st);
            }
        }
        Ok((depth + 1, sah, stack + len as u32 - 1))
    }

    /// Puts a part's root in slot `child` and appends the rest, its node
    /// indices and block starts moved to where they land.
    fn append(&mut self, child: usize, part: Wide<W>) -> Result<()> {
        // The part's node i > 0 lands at `base + i - 1`; no child refers
        // to its node 0, so an inner reference of index 0 is `NONE`.
        let base = self.out.nodes.len() as u32;
        let block_base = self.out.blocks.len() as u32;
        let nodes = self.out.nodes.len() + part.nodes.len() - 1;
        if nodes > NodeRef::MAX_START as usize {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!("bvh: more than {} wide nodes", NodeRef::MAX_START),
            ));
        }
        if self.out.blocks.len() + part.blocks.len() > NodeRef::MAX_START as usize + 1 {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!(
                    "bvh: more than {} leaf blocks",
                    NodeRef::MAX_START as u64 + 1
                ),
            ));
        }
        let moved = |mut n: WideNode<W>| {
            for r in n.child.iter_mut() {
                if r.is_leaf() {
                    *r = r.moved_by(block_base);
                } else if *r != NodeRef::NONE {
                    *r = NodeRef::inner(base + r.0 - 1);
                }
            }
            n
        };
        try_reserve(
            &mut self.out.nodes,
            part.nodes.len() - 1,
            "the bvh's wide nodes",
        )?;
        try_reserve(
            &mut self.out.blocks,
            part.blocks.len(),
            "the bvh's leaf blocks",
        )?;
        self.out.nodes[child] = moved(part.nodes[0]);
        self.out
            .nodes
            .extend(part.nodes[1..].iter().map(|&n| moved(n)));
        self.out.blocks.extend_from_slice(&part.blocks);
        self.out.leaves += part.leaves;
        self.out.refs += part.refs;
        self.out.tri_blocks += part.tri_blocks;
        self.out.tri_lanes += part.tri_lanes;
        Ok(())
    }

    fn kinds(&self, bn: &BNode) -> (u32, u32) {
        (bn.count - bn.others, bn.others)
    }

    fn leaf(&mut self, bn: &BNode) -> Result<NodeRef> {
        let rs = &self.inp.refs[bn.index as usize..(bn.index + bn.count) as usize];
        let start = self.out.blocks.len();
        // Room for every block of this leaf: a block of up to LANES
        // triangles, then of up to LANES others.
        try_reserve(
            &mut self.out.blocks,
            rs.len().div_ceil(LANES) + 1,
            "the bvh's leaf blocks",
        )?;
        // A block's worth of each kind, on the stack.
        let mut tris = [(0u32, [glam::Vec3::ZERO; 3]); LANES];
        let mut n_tris = 0;
        let mut others = [0u32; LANES];
        let mut n_others = 0;
        // Objects in the leaf (N_ER counts a polygon once however many of
        // its pieces are here).
        let object = |r: &PrimRef| {
            if r.id & PIECE != 0 {
                self.inp.pieces.triangle(r.id).0
            } else {
                r.id
            }
        };
        let objects = (0..rs.len())
            .filter(|&i| !rs[..i].iter().any(|q| object(q) == object(&rs[i])))
            .count() as u64;
        for r in rs {
            if r.id & OTHER != 0 {
                continue;
            }
            let lane = if r.id & PIECE != 0 {
                self.inp.pieces.triangle(r.id)
            } else {
                let (Primitive::Triangle(t) | Primitive::Moeller(t)) =
                    &self.inp.prims[r.id as usize]
                else {
                    unreachable!("a reference without OTHER is a triangle")
                };
                (r.id, t.v)
            };
            tris[n_tris] = lane;
            n_tris += 1;
            if n_tris == LANES {
                self.out.blocks.push(Block::triangles(&tris));
                self.out.tri_lanes += LANES as u64;
                self.out.tri_blocks += 1;
                n_tris = 0;
            }
        }
        if n_tris > 0 {
            self.out.blocks.push(Block::triangles(&tris[..n_tris]));
            self.out.tri_lanes += n_tris as u64;
            self.out.tri_blocks += 1;
        }
        for r in rs.iter().filter(|r| r.id & OTHER != 0) {
            others[n_others] = r.id & !OTHER;
            n_others += 1;
            if n_others == LANES {
                self.out.blocks.push(Block::others(&others));
                n_others = 0;
            }
        }
        if n_others > 0 {
            self.out.blocks.push(Block::others(&others[..n_others]));
        }
        let count = self.out.blocks.len() - start;
        if start + count > NodeRef::MAX_START as usize + 1 {
            return Err(Error::new(
                Status::ErrNoMemory,
                format!(
                    "bvh: more than {} leaf blocks",
                    NodeRef::MAX_START as u64 + 1
                ),
            ));
        }
        assert!(count >= 1 && count as u32 <= NodeRef::MAX_BLOCKS);
        self.out.leaves += 1;
        self.out.refs += objects;
        Ok(NodeRef::leaf(start as u32, count as u32))
    }
}
