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
//!   own ([`user`]); at
//!   `rtcCommitScene` the scene becomes one librsa [`rsa::run::Accel`],
//!   built through the Rust API with the environment (modes, K, reports
//!   as in librsa), which answers `rtcIntersect1`, `rtcOccluded1` and their
//!   `1M` streams with Embree's hit semantics ([`query`]), and the packets
//!   and other streams lane by lane the same way ([`packet`]); buffer
//!   objects are counted handles ([`buffer`]);
//! - passthrough mode (`RSA_ACCEL=embree`): every call goes to the real
//!   `libembree3.so.3`, the queries counted per thread ([`real`]); with
//!   the modes of librsa (record, replay as the ideal RSA, verify; K; the
//!   report) so that multiple run profiling measures Embree itself
//!   ([`pass`]); with `RSA_EMBREE_MASKS=ignore` the rays go with every
//!   mask bit set, which is the reference for swap mode with masks ignored.
//!
//! The exports, all 101 `rtc*` functions of `libembree3.so.3` (so that no
//! call of a preloaded program reaches the real Embree with one of this
//! library's handles), are in [`exports`], every query path written once
//! for closest-hit and any-hit queries ([`kind`]); the ABI types (the
//! value types, enums and context shared with librsa's own Embree
//! binding), checked against the real header by `tests/c/layout.c`, in
//! [`abi`]; errors and handles in [`boundary`].

// `!(a <= b)` is how this crate says "not ordered, or NaN", as in librsa.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod abi;
pub mod answers;
pub mod boundary;
pub mod buffer;
pub mod countdown;
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
pub mod counted1;
pub mod device;
pub mod exports;
pub mod forward;
pub mod geometry;
pub mod guarded;
pub mod inside;
pub mod kind;
pub mod packet;
pub mod pass;
pub mod query;
pub mod real;
pub mod report;
pub mod scene;
pub mod user;
