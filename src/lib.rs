//! rayshoot: ray shooting algorithms (RSAs) behind a C ABI, measured with
//! Havran & Purgathofer's comparison methodology.
//!
//! Data flows one way, each step a room that imports only the rooms below
//! it (`docs/architecture.md`; `tests/layering.rs` checks it):
//! [`scene`] (primitives with ids) -> [`accel`] (the RSAs, answering
//! through the one counted test of [`stats::Ctx`]) -> [`run`] (a built RSA
//! with its mode, K and clock) -> [`stats`] (per-thread counters) ->
//! [`report`] (the minimum testing output and its formats) -> [`profile`]
//! (multiple run profiling) -> `compare`. [`ideal`] holds what the ideal
//! RSA answers from, [`embree`] the binding to Debian's Embree, [`mesh`]
//! triangle meshes (OBJ, PLY, the benchmark kinds), [`spd`] the SPD scenes
//! and testing procedure; [`ffi`] is the C skin over all of it
//! and the only place with `unsafe extern "C"`.

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the negated
// comparison is the point, so clippy's preference for `partial_cmp` is off.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

// Every module but `ffi` is kept out of `include/rsa.h` when cbindgen reads
// the whole crate (`cbindgen --crate rayshoot`), so that the header it makes
// is the one `tests/header.rs` makes from `ffi` alone.
/// cbindgen:ignore
pub mod accel;
/// cbindgen:ignore
pub mod bench;
/// cbindgen:ignore
#[cfg(feature = "cli")]
pub mod compare;
/// cbindgen:ignore
pub mod embree;
/// cbindgen:ignore
pub mod error;
pub mod ffi;
/// cbindgen:ignore
pub mod files;
/// cbindgen:ignore
pub mod geometry;
/// cbindgen:ignore
pub mod ideal;
/// cbindgen:ignore
pub mod isa;
/// cbindgen:ignore
pub mod mesh;
/// cbindgen:ignore
pub mod profile;
/// cbindgen:ignore
pub mod report;
/// cbindgen:ignore
pub mod run;
/// cbindgen:ignore
pub mod scene;
/// cbindgen:ignore
pub mod spd;
/// cbindgen:ignore
pub mod stats;

pub use error::{Error, Status};
