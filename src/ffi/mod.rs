//! The C ABI (API.md): handles, status codes, the last error, and a panic
//! boundary at every entry. No algorithm lives here: every function checks
//! and converts its arguments and forwards to the Rust API.
//!
//! - [`boundary`]: the `entry!` panic boundary and the per-thread last error;
//! - [`handle`]: opaque handles with magic tags, and the checked casts of
//!   every pointer from C;
//! - [`types`]: the C types (`rsa_status`, `rsa_ray`, `rsa_output`, ...);
//! - one file per section of API.md: [`version`], [`scene`] (with the user
//!   geometry callbacks of [`user`]; meshes in and the geometry out in
//!   [`mesh`]), [`accel`], [`report`], [`probe`];
//!   [`registry`] keeps the accels and probes whose trace is closed and
//!   report written at exit.
//!
//! `include/rsa.h` is generated from these files by cbindgen
//! (`cbindgen.toml`; `tests/header.rs` checks it is fresh).

pub mod boundary;
mod handle;
mod registry;
mod user;

pub mod types;

pub mod version;

pub mod scene;

pub mod mesh;

pub mod accel;

pub mod report;

pub mod probe;

pub use accel::*;
pub use mesh::*;
pub use probe::*;
pub use report::*;
pub use scene::*;
pub use types::*;
pub use version::*;
