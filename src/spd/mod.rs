//! The Standard Procedural Database (SPD): the NFF format, the generators of
//! the ten scene types, and the SPD testing procedure.
//!
//! Everything here works on [`nff::NffScene`], the scene description with its
//! view, lights and materials; [`crate::scene::Scene`] is only the geometry
//! that an RSA is built over (see [`load::to_scene`]).

pub mod generate;
pub mod load;
pub mod nff;
pub mod tracer;
