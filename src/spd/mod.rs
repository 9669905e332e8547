//! The Standard Procedural Database (SPD): the NFF format, the generators of
//! the ten scene types, and the SPD testing procedure.
//!
//! Everything here works on [`nff::NffScene`], the scene description with its
//! view, lights and materials; [`crate::scene::Scene`] is only the geometry
//! that an RSA is built over (see [`load::to_scene`]). A mesh file (OBJ,
//! PLY) is an SPD scene too, with a view and a light made for it
//! ([`from_mesh`]).

pub mod from_mesh;
pub mod generate;
pub mod load;
pub mod nff;
pub mod tracer;
