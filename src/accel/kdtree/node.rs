//! The node layout: 8 bytes a node, in depth-first order, so that the child
//! below a split follows its parent and only the child above needs an index
//! (the classic layout of Havran's thesis and of pbrt).
//!
//! | node     | `word`                      | `bits`                                        |
//! |----------|-----------------------------|-----------------------------------------------|
//! | interior | split position (`f32` bits) | above << 6, above's kind << 4, below's kind << 2, axis |
//! | leaf     | first reference, or the object id itself when the leaf holds one | count << 2, 3 |
//!
//! A node's *kind* is its split axis (0, 1, 2) or 3 for a leaf. An interior
//! node also holds the kinds of its two children, so that the traversal
//! knows which axis the next node splits (and whether it is a leaf) before
//! that node's load completes: the loads of the ray's origin and inverse
//! direction along that axis then overlap the node's load instead of
//! following it. This leaves 26 bits for the index of the child above.
//!
//! A leaf's objects are `refs[word..word + count]`; a leaf of one object
//! holds its id inline (no second memory access), and an empty leaf has
//! count 0.

/// The largest node index (26 bits).
pub const MAX_INDEX: u32 = (1 << 26) - 1;

/// The most objects of a leaf, and of a scene (30 bits).
pub const MAX_COUNT: u32 = (1 << 30) - 1;

/// The kind of a leaf.
pub const LEAF: u32 = 3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(8))]
pub struct Node {
    word: u32,
    bits: u32,
}

impl Node {
    /// An interior node; `above` is the index of the child above the split
    /// (the child below is the next node); `below_kind`, `above_kind` are
    /// the children's [`Node::kind`].
    pub fn interior(axis: usize, split: f32, above: u32, below_kind: u32, above_kind: u32) -> Node {
        debug_assert!(axis < 3 && above <= MAX_INDEX && below_kind <= 3 && above_kind <= 3);
        Node {
            word: split.to_bits(),
            bits: (above << 6) | (above_kind << 4) | (below_kind << 2) | axis as u32,
        }
    }

    /// A leaf of `count` objects: `first` is the offset of its references,
    /// or the object id when `count` is 1.
    pub fn leaf(first: u32, count: u32) -> Node {
        debug_assert!(count <= MAX_COUNT);
        Node {
            word: first,
            bits: (count << 2) | LEAF,
        }
    }

    /// The split axis, or [`LEAF`].
    #[inline(always)]
    pub fn kind(&self) -> u32 {
        self.bits & 3
    }

    #[inline(always)]
    pub fn is_leaf(&self) -> bool {
        self.kind() == LEAF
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
        self.bits >> 6
    }

    /// The kind of the child below the split.
    #[inline(always)]
    pub fn below_kind(&self) -> u32 {
        (self.bits >> 2) & 3
    }

    /// The kind of the child above the split.
    #[inline(always)]
    pub fn above_kind(&self) -> u32 {
        (self.bits >> 4) & 3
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

    /// The node moved, with its subtree, `nodes` places on in the node
    /// array and its references `refs` places on in theirs.
    pub fn relocated(&self, nodes: u32, refs: u32) -> Node {
        if !self.is_leaf() {
            Node {
                word: self.word,
                bits: self.bits + (nodes << 6),
            }
        } else if self.count() == 1 {
            *self
        } else {
            Node::leaf(self.first() + refs, self.count())
        }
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
        let n = Node::interior(2, -1.25, MAX_INDEX, 1, LEAF);
        assert!(!n.is_leaf());
        assert_eq!((n.axis(), n.split(), n.above()), (2, -1.25, MAX_INDEX));
        assert_eq!((n.kind(), n.below_kind(), n.above_kind()), (2, 1, LEAF));
        let m = Node::interior(0, 3.0, 10, 2, 0).relocated(5, 7);
        assert_eq!(
            (m.axis(), m.above(), m.below_kind(), m.above_kind()),
            (0, 15, 2, 0)
        );
        let l = Node::leaf(77, MAX_COUNT);
        assert!(l.is_leaf());
        assert_eq!((l.first(), l.count(), l.kind()), (77, MAX_COUNT, LEAF));
        assert_eq!(Node::leaf(77, 4).relocated(5, 7).first(), 84);
        assert_eq!(Node::leaf(9, 1).relocated(5, 7).first(), 9);
        assert_eq!(Node::leaf(9, 1).inline_object(), &[9]);
    }
}
