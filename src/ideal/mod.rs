//! What the ideal RSA answers from, and the modes of a run (METHOD.md,
//! "The ideal RSA"; API.md, "The ideal-RSA shim and the modes").
//!
//! - [`fingerprint`]: the 64-bit fingerprint of a query (the bits of its
//!   ray and its kind), stored beside each recorded answer so that a replay
//!   that is asked something else notices at once.
//! - [`trace`]: the trace file (A_S): a versioned header naming the scene,
//!   blocks with checksums, a trailer; written to a temporary name and
//!   renamed when complete, read whole before the timed phase.
//! - [`shim`]: record (answer with the RSA, write each answer), replay (the
//!   next recorded answer, which the ideal RSA, `accel::ideal`, tests
//!   once), keyed replay (answers looked up by fingerprint, for
//!   multithreaded programs) and verify (answer with the RSA, compare with
//!   the trace, ties at equal distance counted apart).
//!
//! In the terms of the computation model the ideal RSA has no nodes and no
//! traversal steps, and performs one intersection test per query that hits
//! (none for a miss): its Sigma is zero and its r_ITM is 1. The K-times
//! repetition of every test is not here but at the one choke point,
//! [`crate::stats::Ctx::test`], so it applies in every mode alike.

pub mod fingerprint;
pub mod shim;
pub mod trace;

pub use fingerprint::{fingerprint, fingerprint_with};
pub use shim::{Recorder, Replayer, Verifier};
pub use trace::{Entry, Header, Trace, TraceWriter, FORMAT_VERSION};
