//! The constants of the surface area heuristic, in one place: the builder
//! decides with them and `details()` reports the cost of the hierarchy
//! built, in the same units.

use super::node::LANES;

/// Relative costs: a traversal step (one node's box tests), one packed test
/// of a block of triangles, and one test of another object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SahCost {
    pub node: f32,
    pub pack: f32,
    pub prim: f32,
}

impl Default for SahCost {
    /// A step and a pack of four triangles cost about the same with SIMD
    /// (Embree's choice for its BVH8 with triangle4 leaves). A sphere,
    /// cone or polygon is tested alone, in scalar code, and costs about
    /// twice a pack: with that weight their leaves hold one object where
    /// the objects can be separated (on lattice12 it cut the tests per ray
    /// from 4.2 to 1.6, as many as Embree's, at the same speed).
    fn default() -> Self {
        SahCost {
            node: 1.0,
            pack: 1.0,
            prim: 2.0,
        }
    }
}

impl SahCost {
    /// The cost of testing a leaf of `tris` triangles and `others` other
    /// objects (triangles go by whole packs).
    #[inline(always)]
    pub fn leaf(&self, tris: u32, others: u32) -> f32 {
        tris.div_ceil(LANES as u32) as f32 * self.pack + others as f32 * self.prim
    }
}
