//! The SPD testing procedure: a Whitted tracer over an [`NffScene`], as the
//! SPD Readme defines it and as Havran & Purgathofer use it (README
//! sections 2, 3 and 6 of `shared/spd`).
//!
//! - [`camera`]: the (N + 1) x (N + 1) corner eye rays, s = 1.
//! - [`whitted`]: the recursive tracer: which rays are spawned, from where,
//!   and what they count.
//! - [`optics`]: reflection, refraction, the spawn offset.
//! - [`shading`]: Phong with ambient, sqrt(L)/(2L) per light, smooth `pp`
//!   patches.
//! - [`stats`]: Havran's invariants, and his published values.
//! - [`render`]: the whole procedure over threads, pixels from corners, and
//!   the list of every query ([`ray_list`]) for tests and benchmarks.
//! - [`ppm`]: the image and its P6 file.
//!
//! In the terms of the computation model, everything here is the
//! application: its time is `T_app` inside `T_R` (bracketed by
//! [`Accel::tp_begin`] and [`Accel::tp_end`]); every ray query goes
//! through the [`Accel`] and is counted there, closest-hit for eye,
//! reflection and refraction rays, any-hit for shadow rays. So the accel's
//! query split matches the invariants: closest queries = PrimaryRay +
//! SecondaryRay, any queries = ShadowRay, and likewise for hits.
//!
//! ```no_run
//! use rsa::run::Accel;
//! use rsa::spd::{load, tracer};
//! let nff = load::load("balls4").unwrap();
//! let accel = Accel::build(&load::to_scene(&nff).unwrap(), Some("grid")).unwrap();
//! let run = tracer::render(&nff, &accel, &tracer::Options::with_size(64)).unwrap();
//! println!("{}", run.stats.to_text("  "));
//! ```
//!
//! [`NffScene`]: crate::spd::nff::NffScene
//! [`Accel`]: crate::run::Accel
//! [`Accel::tp_begin`]: crate::run::Accel::tp_begin
//! [`Accel::tp_end`]: crate::run::Accel::tp_end

pub mod camera;
pub mod optics;
pub mod ppm;
pub mod render;
pub mod shading;
pub mod stats;
pub mod whitted;

pub use camera::Camera;
pub use ppm::Image;
pub use render::{ray_list, render, try_ray_list, Options, Render, MAX_SIZE};
pub use stats::{published_for, Published, RayStats, HAVRAN_SIXTA_1999};
pub use whitted::{RayKind, TracedRay, Tracer, EPSILON, MAX_DEPTH};
