//! Swap mode (`RSA_ACCEL` names a librsa accel, or is unset): the scenes
//! and user geometries are this library's own, and at `rtcCommitScene` a
//! scene becomes one librsa accel, which answers the queries with
//! Embree's hit semantics.
//!
//! - [`scene`]: a scene, its commit and its built accel (or the real scene
//!   it went to, through the fallback of `crate::base::fallback`);
//! - [`user`]: user geometries' callbacks; [`query`]: the one-ray queries;
//! - [`inside`]: the in-library clock at the entry points;
//! - [`forwarded`]: the scenes that went to Embree; [`report`]: the
//!   accels' reports and traces, finished when a build goes or at exit.
//!
//! It uses the base only: the exports dispatch to it.

pub mod forwarded;
pub mod inside;
pub mod query;
pub mod report;
pub mod scene;
pub mod user;
