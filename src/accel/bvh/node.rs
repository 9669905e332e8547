//! The memory layout of the wide BVH: nodes, child references and the
//! packed leaf blocks. Only a layout: building is in `build` and
//! `collapse`, testing in `kernel`, walking in `traverse`.

use crate::geometry::Aabb;

/// Triangles (or other objects) per leaf block: one SSE register of lanes.
pub const LANES: usize = 4;

/// The id of an unused lane of a block.
pub const PAD: u32 = u32::MAX;

/// Marks the ids of a block of non-triangle objects (tested one by one
/// through `Ctx::test`).
pub const OTHER: u32 = 1 << 31;

/// Marks a triangle lane that is a piece of a polygon (the rest of the
/// lane's id is the polygon's index in `polygons::Pieces`, which answers
/// for it), and a builder's reference to such a piece (its index among
/// the pieces). Object ids are below 2^30 (checked at build).
pub const PIECE: u32 = 1 << 30;

/// A child reference: an inner node's index, or a leaf as a range of
/// blocks (`LEAF` set, start in the low 27 bits, count - 1 in the next 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeRef(pub u32);

impl NodeRef {
    const LEAF: u32 = 1 << 31;
    const START_BITS: u32 = 27;
    /// Blocks a leaf can address.
    pub const MAX_START: u32 = (1 << Self::START_BITS) - 1;
    /// Blocks one leaf can hold.
    pub const MAX_BLOCKS: u32 = 16;
    /// Reference of an unused child slot (its box is empty, so it is
    /// never entered).
    pub const NONE: NodeRef = NodeRef(0);

    pub fn inner(index: u32) -> NodeRef {
        debug_assert!(index < Self::LEAF);
        NodeRef(index)
    }

    pub fn leaf(start: u32, blocks: u32) -> NodeRef {
        debug_assert!(start <= Self::MAX_START && (1..=Self::MAX_BLOCKS).contains(&blocks));
        NodeRef(Self::LEAF | ((blocks - 1) << Self::START_BITS) | start)
    }

    #[inline(always)]
    pub fn is_leaf(self) -> bool {
        self.0 & Self::LEAF != 0
    }

    /// The node index of an inner reference.
    #[inline(always)]
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// A leaf reference with its blocks `by` further on.
    pub fn moved_by(self, by: u32) -> NodeRef {
        debug_assert!(self.is_leaf());
        let r = self.blocks();
        NodeRef::leaf(r.start as u32 + by, r.len() as u32)
    }

    /// The blocks of a leaf reference.
    #[inline(always)]
    pub fn blocks(self) -> std::ops::Range<usize> {
        let start = (self.0 & Self::MAX_START) as usize;
        let count = (((self.0 >> Self::START_BITS) & 15) + 1) as usize;
        start..start + count
    }
}

/// A node of `W` children, their boxes in SoA order so one SIMD operation
/// tests one plane of all children: `planes[2a]` holds the lower bounds on
/// axis `a` (x, y, z), `planes[2a + 1]` the upper ones. An unused slot has
/// the empty box (+inf, -inf), which no ray enters.
#[repr(C, align(64))]
#[derive(Debug, Clone, Copy)]
pub struct WideNode<const W: usize> {
    pub planes: [[f32; W]; 6],
    pub child: [NodeRef; W],
}

impl<const W: usize> WideNode<W> {
    pub fn empty() -> Self {
        let mut planes = [[f32::INFINITY; W]; 6];
        for a in 0..3 {
            planes[2 * a + 1] = [f32::NEG_INFINITY; W];
        }
        WideNode {
            planes,
            child: [NodeRef::NONE; W],
        }
    }

    pub fn set(&mut self, slot: usize, b: &Aabb, r: NodeRef) {
        for a in 0..3 {
            self.planes[2 * a][slot] = b.lo[a];
            self.planes[2 * a + 1][slot] = b.hi[a];
        }
        self.child[slot] = r;
    }
}

/// A leaf block of four lanes. A triangle block holds the vertices in SoA
/// order, `v[vertex][axis][lane]`, exactly as given (the watertight test
/// needs the vertices themselves); unused lanes have NaN vertices, which
/// fail every comparison of the test, and id `PAD`. A block of other
/// objects holds only ids, each with `OTHER` set.
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy)]
pub struct Block {
    pub id: [u32; LANES],
    pub v: [[[f32; LANES]; 3]; 3],
}

impl Block {
    pub fn triangles(tris: &[(u32, [glam::Vec3; 3])]) -> Block {
        debug_assert!(!tris.is_empty() && tris.len() <= LANES);
        let mut b = Block {
            id: [PAD; LANES],
            v: [[[f32::NAN; LANES]; 3]; 3],
        };
        for (lane, (id, v)) in tris.iter().enumerate() {
            b.id[lane] = *id;
            for (k, p) in v.iter().enumerate() {
                for a in 0..3 {
                    b.v[k][a][lane] = p[a];
                }
            }
        }
        b
    }

    pub fn others(ids: &[u32]) -> Block {
        debug_assert!(!ids.is_empty() && ids.len() <= LANES);
        let mut b = Block {
            id: [PAD; LANES],
            v: [[[0.0; LANES]; 3]; 3],
        };
        for (lane, id) in ids.iter().enumerate() {
            b.id[lane] = id | OTHER;
        }
        b
    }

    #[inline(always)]
    pub fn is_triangles(&self) -> bool {
        self.id[0] & OTHER == 0
    }

    /// Lanes in use of a triangle block. Only the counting traversal asks,
    /// once per block tested, and a filtered count over the ids was about a
    /// fifth of the instructions counting added: here it is two mask
    /// counts. Unused
    /// lanes are `PAD`, whose bit 31 is set, and the ids of a triangle
    /// block never have it (`OTHER` is clear, ids are below 2^31).
    #[inline(always)]
    pub fn lanes(&self) -> u32 {
        const { assert!(LANES == 4) };
        const HIGH_BITS: u64 = 0x8000_0000_8000_0000;
        let lo = self.id[0] as u64 | (self.id[1] as u64) << 32;
        let hi = self.id[2] as u64 | (self.id[3] as u64) << 32;
        LANES as u32 - (lo & HIGH_BITS).count_ones() - (hi & HIGH_BITS).count_ones()
    }

    /// The vertices of lane `lane` of a triangle block.
    pub fn vertices(&self, lane: usize) -> [glam::Vec3; 3] {
        [0, 1, 2]
            .map(|k| glam::Vec3::new(self.v[k][0][lane], self.v[k][1][lane], self.v[k][2][lane]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_in_use_of_a_triangle_block() {
        let v = [glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y];
        for n in 1..=LANES {
            // Ids up to the largest a triangle may have (2^31 - 1).
            let tris: Vec<(u32, [glam::Vec3; 3])> =
                (0..n).map(|i| ((OTHER - 1) - i as u32, v)).collect();
            assert_eq!(Block::triangles(&tris).lanes(), n as u32);
            let tris: Vec<(u32, [glam::Vec3; 3])> = (0..n).map(|i| (i as u32, v)).collect();
            assert_eq!(Block::triangles(&tris).lanes(), n as u32);
        }
    }
}
