//! rayshoot: ray shooting algorithms (RSAs) behind a C ABI, measured with
//! Havran & Purgathofer's comparison methodology.
//!
//! Data flows one way:
//! [`scene`] (primitives with ids) -> [`accel`] (an RSA built over them,
//! answering queries through the one counted test of [`stats::Ctx`]) ->
//! [`stats`] (per-thread counters, merged) -> [`report`] (the minimum testing
//! output). [`spd`] reads and generates the SPD scenes and runs the SPD
//! testing procedure; [`ffi`] is the C skin over all of it and the only place
//! with `unsafe extern "C"`.

pub mod accel;
pub mod error;
pub mod ffi;
pub mod geometry;
pub mod report;
pub mod scene;
pub mod spd;
pub mod stats;

pub use error::{Error, Status};
