use std::hint::black_box;

use crate::geometry::{Hit, Primitive, Ray};

/// The kinds of node of the computation model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// Points only to other nodes.
    Generic,
    /// Holds object references.
    Elementary,
    /// An elementary node that holds none.
    Empty,
}

/// What a traversal reports of its work. Every method is called at most
/// once per operation and must be cheap: with [`NoCount`] they vanish.
pub trait Instrument: Default {
    /// Whether this instantiation counts (lets code skip work that only
    /// feeds the counters).
    const COUNTING: bool;
    fn step(&mut self, kind: NodeKind);
    fn test(&mut self, success: bool);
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
}

/// One query's operations, counted locally.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counting {
    /// Traversal steps: nodes of any kind visited.
    pub steps: u64,
    /// Elementary nodes visited (empty ones included).
    pub elementary: u64,
    /// Empty elementary nodes visited.
    pub empty: u64,
    /// Intersection tests that found an intersection (closest or not).
    pub succ: u64,
    /// Intersection tests that found none.
    pub fail: u64,
}

impl Instrument for Counting {
    const COUNTING: bool = true;
    #[inline(always)]
    fn step(&mut self, kind: NodeKind) {
        self.steps += 1;
        match kind {
            NodeKind::Generic => {}
            NodeKind::Elementary => self.elementary += 1,
            NodeKind::Empty => {
                self.elementary += 1;
                self.empty += 1;
            }
        }
    }
    #[inline(always)]
    fn test(&mut self, success: bool) {
        if success {
            self.succ += 1;
        } else {
            self.fail += 1;
        }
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
            let hits = mask.count_ones();
            for _ in 0..hits {
                self.inst.test(true);
            }
            for _ in hits..lanes {
                self.inst.test(false);
            }
        }
        mask
    }
}
