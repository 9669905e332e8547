//! The ideal RSA (METHOD.md, "The ideal RSA"): answers from a recorded
//! trace ([`crate::ideal::Replayer`]), with no data structure. The recorded
//! object is tested once (K times, counted once, through [`Ctx::test`]), a
//! recorded miss tests nothing; no node, no traversal step.

use std::sync::Arc;

use crate::error::Result;
use crate::geometry::{Hit, Ray, NO_HIT};
use crate::ideal::Replayer;
use crate::stats::{Ctx, Instrument, QueryKind, Sigma};

use super::Rsa;

/// The ideal RSA's closest-hit query: the recorded object tested once
/// (none for a recorded miss), or the error that stops the replay.
#[inline]
pub fn ideal_closest<I: Instrument>(
    r: &Replayer,
    ray: &Ray,
    ctx: &mut Ctx<'_, I>,
) -> Result<Option<Hit>> {
    let (i, id) = r.next_numbered(ray, QueryKind::Closest)?;
    if id == NO_HIT {
        return Ok(None);
    }
    match ctx.test(id, ray) {
        Some(h) => Ok(Some(h)),
        None => Err(r.test_failed(i, id, ray, QueryKind::Closest)),
    }
}

/// The ideal RSA's any-hit query.
#[inline]
pub fn ideal_occluded<I: Instrument>(
    r: &Replayer,
    ray: &Ray,
    ctx: &mut Ctx<'_, I>,
) -> Result<bool> {
    let (i, id) = r.next_numbered(ray, QueryKind::Any)?;
    if id == NO_HIT {
        return Ok(false);
    }
    match ctx.test(id, ray) {
        Some(_) => Ok(true),
        None => Err(r.test_failed(i, id, ray, QueryKind::Any)),
    }
}

/// The ideal RSA: answers from a trace, with no data structure.
pub struct IdealRsa {
    pub replayer: Arc<Replayer>,
}

impl Rsa for IdealRsa {
    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit> {
        ideal_closest(&self.replayer, ray, ctx).unwrap_or(None)
    }
    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool {
        ideal_occluded(&self.replayer, ray, ctx).unwrap_or(false)
    }
    fn sigma(&self) -> Sigma {
        Sigma::default()
    }
    fn describe(&self) -> String {
        format!("ideal({})", self.replayer.recorded_accel())
    }
    fn memory_bytes(&self) -> Option<usize> {
        Some(self.replayer.entries() * 12)
    }
}
