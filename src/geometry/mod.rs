//! Rays, hits, boxes and the primitives, each primitive in its own file with
//! its bounds and its intersection test (the tests are only ever called
//! through [`crate::stats::Ctx::test`], the one counted choke point).

mod aabb;
pub mod cone;
pub mod moeller;
pub mod polygon;
mod primitive;
mod ray;
pub mod sphere;
pub mod triangle;
pub mod triangulate;
pub mod user;

pub use aabb::Aabb;
pub use glam::{DVec3, Vec3};
pub use primitive::Primitive;
pub use ray::{Hit, Ray, NO_HIT};
