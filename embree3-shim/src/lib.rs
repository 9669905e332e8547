//! `librsa_embree3.so`: the Embree 3 API over librsa, for programs written
//! against Embree that are to be measured, and their accelerator swapped,
//! without touching their code:
//!
//! ```text
//! LD_PRELOAD=target/release/librsa_embree3.so RSA_ACCEL=kdtree triangle_geometry -o x.ppm
//! ```
//!
//! - swap mode (`RSA_ACCEL` names a librsa accel, or is unset): devices,
//!   scenes and triangle, quad and user geometries are this library's
//!   own; at `rtcCommitScene` the scene becomes one librsa
//!   [`rsa::run::Accel`], built through the Rust API with the environment
//!   (modes, K, reports as in librsa), which answers `rtcIntersect1`,
//!   `rtcOccluded1` and their `1M` streams with Embree's hit semantics,
//!   and the packets and other streams lane by lane the same way
//!   ([`swap`]); what it lacks goes to the real Embree
//!   ([`base::fallback`]);
//! - passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//!   `libembree3.so.3`, the queries counted per thread, with the modes of
//!   librsa (record, replay as the ideal RSA, verify; K; the report) so
//!   that multiple run profiling measures Embree itself
//!   ([`passthrough`]); with `RSA_EMBREE_MASKS=ignore` the rays go with
//!   every mask bit set, which is the reference for swap mode with masks
//!   ignored.
//!
//! The exports, all 101 `rtc*` functions of `libembree3.so.3` (so that no
//! call of a preloaded program reaches the real Embree with one of this
//! library's handles), are in [`exports`], each dispatching to a mode,
//! every query path written once for closest-hit and any-hit queries
//! ([`base::kind`]); the ABI types (the value types, enums and context
//! shared with librsa's own Embree binding), checked against the real
//! header by `tests/c/layout.c`, in [`base::abi`]; errors and handles in
//! [`base::boundary`].
//!
//! # Layers
//!
//! Four rooms, each importing only those below it, so that no import
//! goes in a circle and each mode can be read, and changed, without the
//! other:
//!
//! | room          | may import                     |
//! |---------------|--------------------------------|
//! | `base`        | nothing of the crate's         |
//! | `swap`        | `base`                         |
//! | `passthrough` | `base`                         |
//! | `exports`     | `base`, `swap`, `passthrough`  |
//!
//! The two modes never import each other: what both need is in `base`,
//! and where a mode must reach the other or the exports, the base holds a
//! trait or a slot that the upper room fills (the instanced scenes of
//! [`base::fallback::Instanced`], the exit hooks of [`base::exit`], the
//! general paths the counting passthrough falls back to). The panic
//! boundary's catching and the loading of Embree are librsa's
//! ([`rsa::ffi::boundary::catch`], [`rsa::embree::load`]), one of each for
//! the workspace. `tests/layering.rs` reads every file and holds the crate
//! to this table.

// `!(a <= b)` is how this crate says "not ordered, or NaN", as in librsa.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod base;
pub mod exports;
pub mod passthrough;
pub mod swap;
