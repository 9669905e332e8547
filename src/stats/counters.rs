use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

use crossbeam_utils::CachePadded;
use thread_local::ThreadLocal;

use super::{Counting, NodeKind};

/// The two kinds of ray shooting query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QueryKind {
    /// Closest hit (`rsa_shoot`).
    Closest = 0,
    /// Any hit (`rsa_occluded`).
    Any = 1,
}

/// The fields of a slot: what one query adds, as the instrument keeps it
/// (node counts by kind, tests and successes), so that flushing a query
/// adds its counts and derives nothing; the model's totals are derived
/// when merged.
const FIELDS: usize = 7;
const QUERIES: usize = 0;
const HITS: usize = 1;
const GENERIC: usize = 2;
const ELEM: usize = 3;
const EMPTY: usize = 4;
const TESTS: usize = 5;
const SUCC: usize = 6;

/// One thread's running totals. Only the owning thread writes, so a plain
/// load and store (no locked read-modify-write) is exact; other threads
/// only read when a report is made.
#[derive(Default)]
struct Slot {
    by_kind: [[AtomicU64; FIELDS]; 2],
    invalid: AtomicU64,
}

#[inline(always)]
fn bump(a: &AtomicU64, by: u64) {
    a.store(a.load(Relaxed) + by, Relaxed);
}

/// Per-thread counters of one accel, merged when reported. Each slot has
/// cache lines of its own: `ThreadLocal` keeps the slots of neighbouring
/// threads side by side, and two threads storing to one line on every
/// query took the throughput from two threads below that of one.
#[derive(Default)]
pub struct ThreadCounters {
    slots: ThreadLocal<CachePadded<Slot>>,
}

impl ThreadCounters {
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one finished query.
    #[inline]
    pub fn add_query(&self, kind: QueryKind, hit: bool, c: &Counting) {
        self.add_queries(kind, 1, hit as u64, c);
    }

    /// Add `queries` finished queries, `hits` of them hits, whose
    /// operations sum to `c` (a batch counted in one context).
    #[inline]
    pub fn add_queries(&self, kind: QueryKind, queries: u64, hits: u64, c: &Counting) {
        let s = &self.slots.get_or_default().by_kind[kind as usize];
        bump(&s[QUERIES], queries);
        bump(&s[HITS], hits);
        bump(&s[GENERIC], c.nodes[NodeKind::Generic as usize]);
        bump(&s[ELEM], c.nodes[NodeKind::Elementary as usize]);
        bump(&s[EMPTY], c.nodes[NodeKind::Empty as usize]);
        bump(&s[TESTS], c.tests);
        bump(&s[SUCC], c.succ);
    }

    /// Add finished queries whose operations were not counted.
    #[inline]
    pub fn add_uncounted(&self, kind: QueryKind, queries: u64, hits: u64) {
        let s = &self.slots.get_or_default().by_kind[kind as usize];
        bump(&s[QUERIES], queries);
        bump(&s[HITS], hits);
    }

    pub fn add_invalid(&self, n: u64) {
        bump(&self.slots.get_or_default().invalid, n);
    }

    /// The sum over all threads.
    pub fn merged(&self) -> Totals {
        let mut t = Totals::default();
        for s in self.slots.iter() {
            for (k, fields) in s.by_kind.iter().enumerate() {
                let d = &mut t.by_kind[k];
                d.queries += fields[QUERIES].load(Relaxed);
                d.hits += fields[HITS].load(Relaxed);
                let [generic, elem, empty, tests, succ] =
                    [GENERIC, ELEM, EMPTY, TESTS, SUCC].map(|f| fields[f].load(Relaxed));
                d.steps += generic + elem + empty;
                d.elementary += elem + empty;
                d.empty += empty;
                d.succ += succ;
                d.fail += tests - succ;
            }
            t.invalid += s.invalid.load(Relaxed);
        }
        t
    }
}

/// Totals of one query kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct KindTotals {
    pub queries: u64,
    pub hits: u64,
    pub steps: u64,
    pub elementary: u64,
    pub empty: u64,
    pub succ: u64,
    pub fail: u64,
}

impl KindTotals {
    fn add(&self, o: &KindTotals) -> KindTotals {
        KindTotals {
            queries: self.queries + o.queries,
            hits: self.hits + o.hits,
            steps: self.steps + o.steps,
            elementary: self.elementary + o.elementary,
            empty: self.empty + o.empty,
            succ: self.succ + o.succ,
            fail: self.fail + o.fail,
        }
    }
}

/// Merged counters of an accel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Totals {
    pub by_kind: [KindTotals; 2],
    pub invalid: u64,
}

impl Totals {
    pub fn closest(&self) -> &KindTotals {
        &self.by_kind[QueryKind::Closest as usize]
    }
    pub fn any(&self) -> &KindTotals {
        &self.by_kind[QueryKind::Any as usize]
    }
    /// Both kinds together.
    pub fn all(&self) -> KindTotals {
        self.by_kind[0].add(&self.by_kind[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::Instrument;

    #[test]
    fn merged_totals_are_the_models_from_the_raw_fields() {
        let c = ThreadCounters::new();
        let mut q = Counting::default();
        for kind in [NodeKind::Generic, NodeKind::Elementary, NodeKind::Empty] {
            q.step(kind);
        }
        q.tests(4, 1);
        c.add_query(QueryKind::Closest, true, &q);
        c.add_query(QueryKind::Any, false, &q);
        c.add_uncounted(QueryKind::Any, 2, 1);
        std::thread::scope(|s| {
            s.spawn(|| c.add_query(QueryKind::Closest, false, &q));
        });
        let t = c.merged();
        let want = KindTotals {
            queries: 2,
            hits: 1,
            steps: 6,
            elementary: 4,
            empty: 2,
            succ: 2,
            fail: 6,
        };
        assert_eq!(*t.closest(), want);
        assert_eq!(
            *t.any(),
            KindTotals {
                queries: 3,
                hits: 1,
                steps: 3,
                elementary: 2,
                empty: 1,
                succ: 1,
                fail: 3,
            }
        );
    }
}
