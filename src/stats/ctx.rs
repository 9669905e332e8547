use std::hint::black_box;

use crate::geometry::{Hit, Primitive, Ray};

/// The kinds of node of the computation model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// Points only to other nodes.
    Generic = 0,
    /// Holds object references.
    Elementary = 1,
    /// An elementary node that holds none.
    Empty = 2,
}

/// What a traversal reports of its work. Every method is called at most
/// once per operation and must be cheap: with [`NoCount`] they vanish.
pub trait Instrument: Default {
    /// Whether this instantiation counts (lets code skip work that only
    /// feeds the counters).
    const COUNTING: bool;
    fn step(&mut self, kind: NodeKind);
    fn test(&mut self, success: bool);
    /// `tests` tests at once (a packed test), `succ` of them successful.
    fn tests(&mut self, tests: u32, succ: u32);
}

/// The non-counting instrument: the fast path.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoCount;

impl Instrument for NoCount {
    const COUNTING: bool = false;
    #[inline(always)]
    fn step(&mut self, _: NodeKind) {}
    #[inline(always)]
    fn test(&mut self, _: bool) {}
    #[inline(always)]
    fn tests(&mut self, _: u32, _: u32) {}
}

/// One query's operations, counted locally.
///
/// Every operation is one add, with no branch: a step adds one to the
/// count of its node's kind, a test one to the tests and its success to
/// the successes. The totals of the model (all steps, elementary nodes
/// with the empty ones, failures) are differences and sums taken when
/// reported, not kept up to date at every node: that was two or three adds
/// per step, and the kd-tree's traversal meets many empty leaves.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counting {
    /// Nodes visited, by [`NodeKind`] (empty ones apart from the other
    /// elementary nodes).
    pub nodes: [u64; 3],
    /// Intersection tests performed (logical ones: a K-times test is one).
    pub tests: u64,
    /// Intersection tests that found an intersection (closest or not).
    pub succ: u64,
}

impl Counting {
    /// Traversal steps: nodes of any kind visited.
    pub fn steps(&self) -> u64 {
        self.nodes.iter().sum()
    }

    /// Elementary nodes visited (empty ones included).
    pub fn elementary(&self) -> u64 {
        self.nodes[NodeKind::Elementary as usize] + self.nodes[NodeKind::Empty as usize]
    }

    /// Empty elementary nodes visited.
    pub fn empty(&self) -> u64 {
        self.nodes[NodeKind::Empty as usize]
    }

    /// Intersection tests that found none.
    pub fn fail(&self) -> u64 {
        self.tests - self.succ
    }

    /// Add another query's (or run's) operations.
    pub fn add(&mut self, o: &Counting) {
        for (a, b) in self.nodes.iter_mut().zip(o.nodes) {
            *a += b;
        }
        self.tests += o.tests;
        self.succ += o.succ;
    }
}

impl Instrument for Counting {
    const COUNTING: bool = true;
    #[inline(always)]
    fn step(&mut self, kind: NodeKind) {
        self.nodes[kind as usize] += 1;
    }
    #[inline(always)]
    fn test(&mut self, success: bool) {
        self.tests += 1;
        self.succ += success as u64;
    }
    #[inline(always)]
    fn tests(&mut self, tests: u32, succ: u32) {
        self.tests += tests as u64;
        self.succ += succ as u64;
    }
}

/// What a traversal needs besides its own structure: the primitives, the
/// repetition factor K and the instrument. [`Ctx::test`] is the one place
/// every ray-object intersection test of every RSA goes through.
pub struct Ctx<'a, I: Instrument> {
    prims: &'a [Primitive],
    k: u32,
    pub inst: I,
}

impl<'a, I: Instrument> Ctx<'a, I> {
    pub fn new(prims: &'a [Primitive], k: u32) -> Self {
        Ctx {
            prims,
            k: k.max(1),
            inst: I::default(),
        }
    }

    pub fn primitives(&self) -> &'a [Primitive] {
        self.prims
    }

    #[inline(always)]
    pub fn step(&mut self, kind: NodeKind) {
        self.inst.step(kind);
    }

    /// Test object `id` against `ray`: one logical test, counted once,
    /// performed K times (the repetitions go through `black_box` so the
    /// compiler cannot drop them; user callbacks are called K times).
    #[inline]
    pub fn test(&mut self, id: u32, ray: &Ray) -> Option<Hit> {
        let prim = &self.prims[id as usize];
        let hit = prim.intersect(ray);
        for _ in 1..self.k {
            black_box(black_box(prim).intersect(black_box(ray)));
        }
        self.inst.test(hit.is_some());
        hit.map(|mut h| {
            h.id = id;
            h
        })
    }

    /// A packed (SIMD) test of `lanes` objects at once: `f` performs it and
    /// returns the mask of the lanes that found an intersection. Each lane
    /// is one logical test, counted once (`popcount(mask)` successes,
    /// `lanes - popcount(mask)` failures); the whole pack is performed K
    /// times, the repetitions through `black_box` like [`Ctx::test`]'s.
    /// `f` must give the same answer every time it is called.
    #[inline(always)]
    pub fn test_packed<F: FnMut() -> u32>(&mut self, lanes: u32, mut f: F) -> u32 {
        let mask = f();
        for _ in 1..self.k {
            black_box(black_box(&mut f)());
        }
        if I::COUNTING {
            self.inst.tests(lanes, mask.count_ones());
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counting_derives_the_models_totals_from_one_add_per_operation() {
        let mut c = Counting::default();
        for kind in [
            NodeKind::Generic,
            NodeKind::Generic,
            NodeKind::Generic,
            NodeKind::Elementary,
            NodeKind::Elementary,
            NodeKind::Empty,
        ] {
            c.step(kind);
        }
        c.test(true);
        c.test(false);
        c.tests(4, 1);
        assert_eq!((c.steps(), c.elementary(), c.empty()), (6, 3, 1));
        assert_eq!((c.tests, c.succ, c.fail()), (6, 2, 4));
        let mut sum = c;
        sum.add(&c);
        assert_eq!((sum.steps(), sum.elementary(), sum.empty()), (12, 6, 2));
        assert_eq!((sum.tests, sum.succ, sum.fail()), (12, 4, 8));
    }

    #[test]
    fn a_packed_test_counts_every_lane_once_whatever_k() {
        let prims = [];
        for k in [1, 3] {
            let mut ctx = Ctx::<Counting>::new(&prims, k);
            let mut calls = 0;
            let mask = ctx.test_packed(3, || {
                calls += 1;
                0b101
            });
            assert_eq!((mask, calls), (0b101, k));
            assert_eq!((ctx.inst.tests, ctx.inst.succ, ctx.inst.fail()), (3, 2, 1));
        }
    }
}
