//! PLY (Stanford's polygon format): ASCII, binary little-endian and binary
//! big-endian, version 1.0.
//!
//! Hand-written rather than taken from a crate: the maintained PLY crate
//! brings a parser generator and reads every element into a map of its
//! properties, and the reader needed here (the positions of `vertex`, the
//! index list of `face`, everything else skipped by its declared types) is
//! a few hundred lines. [`header`] reads the header and finds the
//! properties that matter; [`body`] reads the elements in either encoding;
//! [`write`] writes binary little-endian.

pub mod body;
pub mod header;
pub mod write;

pub use body::parse;
pub use write::write;
