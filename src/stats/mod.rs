//! Counters of the computation model and the one counted intersection test.
//!
//! A traversal is generic over an [`Instrument`]: [`Counting`] adds up one
//! query's operations in a local struct (flushed once per query into the
//! calling thread's slot of [`ThreadCounters`]); [`NoCount`] compiles to
//! nothing, so the non-counting instantiation is the plain traversal.

pub mod clock;
mod counters;
mod ctx;

pub use counters::{KindTotals, QueryKind, ThreadCounters, Totals};
pub use ctx::{Counting, Ctx, Instrument, NoCount, NodeKind};

/// The static properties of a data structure (Sigma of METHOD.md).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Sigma {
    /// Generic nodes: they point only to other nodes.
    pub n_g: u64,
    /// Elementary nodes, empty ones included.
    pub n_e: u64,
    /// Empty elementary nodes.
    pub n_ee: u64,
    /// Object references held in all elementary nodes.
    pub n_er: u64,
}
