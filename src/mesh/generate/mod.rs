//! The benchmark kinds of mesh, each the case of a known weakness of some
//! acceleration structure, generated from a seed to about a given
//! triangle count: the same kind, count and seed give the same mesh, bit
//! for bit, on one platform (the spheres use its `sin` and `cos`).
//!
//! - [`sphere`]: a bumpy UV sphere with zero-area triangles at its poles;
//! - [`soup`]: small random triangles, overlapping, in the unit box;
//! - [`heightfield`]: a noisy terrain grid;
//! - [`hair`]: long thin triangles, strands standing on a patch;
//! - [`stadium`]: two huge ground triangles and a fine small object;
//! - [`copies`]: a thousand copies of one small sphere.

pub mod copies;
pub mod hair;
pub mod heightfield;
mod noise;
mod rng;
pub mod soup;
pub mod sphere;
pub mod stadium;

use crate::error::{Error, Result};

use super::Mesh;

/// The kinds, by name.
pub const KINDS: &[&str] = &["sphere", "soup", "heightfield", "hair", "stadium", "copies"];

/// The count when none is given: a mesh a benchmark takes a while over.
pub const DEFAULT_TRIANGLES: usize = 200_000;

/// The most triangles asked for (some 2.4 GB of mesh).
pub const MAX_TRIANGLES: usize = 100_000_000;

/// The mesh of `kind`, of about `triangles` triangles (each kind says how
/// near; the smallest have a few more than asked), from `seed`.
pub fn generate(kind: &str, triangles: usize, seed: u64) -> Result<Mesh> {
    if !(1..=MAX_TRIANGLES).contains(&triangles) {
        return Err(Error::invalid(format!(
            "{triangles} triangles: expected 1 to {MAX_TRIANGLES}"
        )));
    }
    let make = match kind {
        "sphere" => sphere::generate,
        "soup" => soup::generate,
        "heightfield" => heightfield::generate,
        "hair" => hair::generate,
        "stadium" => stadium::generate,
        "copies" => copies::generate,
        _ => {
            return Err(Error::invalid(format!(
                "unknown mesh kind '{kind}': expected one of {}",
                KINDS.join(", ")
            )))
        }
    };
    make(triangles, seed)
}
