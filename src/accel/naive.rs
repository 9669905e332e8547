//! The naive RSA, the reference every other RSA is checked against.
//!
//! Mapping onto the computation model: 0 generic nodes and one elementary
//! node holding all N objects (N_E = 1, N_ER = N; N_EE = 1 only for an empty
//! scene). Every query makes one traversal step, into that node, and tests
//! all objects (an any-hit query stops at the first hit). Zero-area
//! objects, which no ray hits, are not in the node, as in every RSA: N_ER
//! is N less `n_degenerate`.

use crate::error::Result;
use crate::geometry::{Hit, Ray};
use crate::scene::Scene;
use crate::stats::{Ctx, Instrument, NodeKind, Sigma};

use super::options::Options;
use super::{DynRsa, Rsa};

pub struct Naive {
    /// The ids of the objects that can be hit, in id order.
    ids: Vec<u32>,
}

pub fn build(scene: &Scene, opts: &Options) -> Result<Box<dyn DynRsa>> {
    opts.expect_only("naive", &[])?;
    let ids = (0..scene.len() as u32)
        .filter(|&id| !scene.primitives()[id as usize].never_hit())
        .collect();
    Ok(Box::new(Naive { ids }))
}

impl Naive {
    fn kind(&self) -> NodeKind {
        if self.ids.is_empty() {
            NodeKind::Empty
        } else {
            NodeKind::Elementary
        }
    }
}

impl Rsa for Naive {
    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit> {
        ctx.step(self.kind());
        let mut r = *ray;
        let mut best = None;
        for &id in &self.ids {
            if let Some(h) = ctx.test(id, &r) {
                r.tmax = h.t;
                best = Some(h);
            }
        }
        best
    }

    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool {
        ctx.step(self.kind());
        self.ids.iter().any(|&id| ctx.test(id, ray).is_some())
    }

    fn sigma(&self) -> Sigma {
        Sigma {
            n_g: 0,
            n_e: 1,
            n_ee: self.ids.is_empty() as u64,
            n_er: self.ids.len() as u64,
        }
    }

    fn describe(&self) -> String {
        "naive".into()
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(0)
    }
}
