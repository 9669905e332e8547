//! The node layout: 8 bytes a node, in depth-first order, so that the child
//! below a split follows its parent and only the child above needs an index
//! (the classic layout of Havran's thesis and of pbrt).
//!
//! | node     | `word`                         | `bits` (low 2 bits = tag)       |
//! |----------|--------------------------------|---------------------------------|
//! | interior | split position (`f32` bits)    | index of the child above << 2 | axis (0, 1, 2) |
//! | leaf     | first reference, or the object id itself when the leaf holds one | count << 2 | 3 |
//!
//! A leaf's objects are `refs[word..word + count]`; a leaf of one object
//! holds its id inline (no second memory access), and an empty leaf has
//! count 0.

/// Indices and counts have 30 bits.
pub const MAX_INDEX: u32 = (1 << 30) - 1;

const LEAF: u32 = 3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(8))]
pub struct Node {
    word: u32,
    bits: u32,
}

impl Node {
    /// An interior node; `above` is the index of the child above the split
    /// (the child below is the next node).
    pub fn interior(axis: usize, split: f32, above: u32) -> Node {
        debug_assert!(axis < 3 && above <= MAX_INDEX);
        Node {
            word: split.to_bits(),
            bits: (above << 2) | axis as u32,
        }
    }

    /// A leaf of `count` objects: `first` is the offset of its references,
    /// or the object id when `count` is 1.
    pub fn leaf(first: u32, count: u32) -> Node {
        debug_assert!(count <= MAX_INDEX);
        Node {
            word: first,
            bits: (count << 2) | LEAF,
        }
    }

    #[inline(always)]
    pub fn is_leaf(&self) -> bool {
        self.bits & 3 == LEAF
    }

    /// The split axis of an interior node (0, 1 or 2).
    #[inline(always)]
    pub fn axis(&self) -> usize {
        (self.bits & 3) as usize
    }

    #[inline(always)]
    pub fn split(&self) -> f32 {
        f32::from_bits(self.word)
    }

    #[inline(always)]
    pub fn above(&self) -> u32 {
        self.bits >> 2
    }

    /// The number of objects of a leaf.
    #[inline(always)]
    pub fn count(&self) -> u32 {
        self.bits >> 2
    }

    /// The leaf's first reference, or its one object id.
    #[inline(always)]
    pub fn first(&self) -> u32 {
        self.word
    }

    /// The one-element slice of a leaf that holds its object inline.
    #[inline(always)]
    pub fn inline_object(&self) -> &[u32] {
        std::slice::from_ref(&self.word)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eight_bytes_and_round_trips() {
        assert_eq!(std::mem::size_of::<Node>(), 8);
        let n = Node::interior(2, -1.25, 12345);
        assert!(!n.is_leaf());
        assert_eq!((n.axis(), n.split(), n.above()), (2, -1.25, 12345));
        let l = Node::leaf(77, MAX_INDEX);
        assert!(l.is_leaf());
        assert_eq!((l.first(), l.count()), (77, MAX_INDEX));
        assert_eq!(Node::leaf(9, 1).inline_object(), &[9]);
    }
}
