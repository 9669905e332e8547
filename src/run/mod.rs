//! A run: an RSA built from an accelerator string, with its counters, its
//! in-library clock and its mode (normal, record, replay, verify), which is
//! what the C ABI's `rsa_accel` holds; the same modes for an application's
//! own RSA measured through probe calls.
//!
//! - [`spec`]: the accelerator string and the run options from it or from
//!   the environment;
//! - [`accel`]: [`Accel`], a built RSA and its run;
//! - [`probe`]: [`Probe`], the run of an application's own RSA;
//! - [`procedure`]: what both share: file numbering and the bracket of the
//!   testing procedure.

pub mod accel;
pub mod probe;
pub mod procedure;
pub mod spec;

pub use accel::Accel;
pub use probe::Probe;
