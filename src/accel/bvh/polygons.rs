//! Polygons as triangles: a simple polygon of more than three vertices
//! goes into the leaves as the triangles of its triangulation
//! ([`Polygon::triangles`], the pieces Embree gets), tested four at a
//! time in triangle blocks like any mesh's, with tight boxes where the
//! whole polygon (a gear's face of a hundred corners) would have one box
//! over all of it and a test that walks every edge. A hit on a piece is
//! answered by the polygon itself: its plane's distance, its `u`, `v` and
//! normal ([`Polygon::intersect_inside`]), so that the answer is the one
//! the polygon's own test gives, and a ray leaving the polygon is not hit
//! by the rounding of its triangles' planes.
//! Self-intersecting polygons stay whole (their even-odd inside is not
//! what the pieces cover), tested as other objects.
//!
//! In the computation model each piece tested is one intersection test,
//! as each lane of a block is: what this RSA does.

use std::sync::Arc;

use glam::Vec3;

use crate::error::{try_reserve, Error, Result};
use crate::geometry::polygon::Polygon;
use crate::geometry::{Hit, Primitive, Ray};

use super::node::PIECE;

/// The pieces of a scene's polygons, and the polygons to finish hits with.
#[derive(Default)]
pub struct Pieces {
    /// Each piece: its lane id (`PIECE` | the polygon's index in
    /// `polygons`) and the triangle.
    tris: Vec<(u32, [Vec3; 3])>,
    /// The polygons cut into pieces, by id (sorted).
    polygons: Vec<(u32, Arc<Polygon>)>,
}

impl Pieces {
    /// The pieces of `prims`' simple polygons (none with `cut` false: the
    /// leaves then hold another test's triangles).
    pub fn of(prims: &[Primitive], cut: bool) -> Result<Pieces> {
        let mut p = Pieces::default();
        if !cut {
            return Ok(p);
        }
        for (id, prim) in prims.iter().enumerate() {
            let Primitive::Polygon(poly) = prim else {
                continue;
            };
            let Some(tris) = poly.triangles().filter(|t| !t.is_empty()) else {
                continue;
            };
            try_reserve(&mut p.tris, tris.len(), "the bvh's polygon pieces")?;
            let lane = p.polygons.len() as u32 | PIECE;
            p.tris.extend(tris.iter().map(|t| (lane, *t)));
            try_reserve(&mut p.polygons, 1, "the bvh's polygons")?;
            p.polygons.push((id as u32, poly.clone()));
        }
        if p.tris.len() >= PIECE as usize {
            return Err(Error::invalid(format!(
                "bvh: {} polygon pieces; at most {} are supported",
                p.tris.len(),
                PIECE - 1
            )));
        }
        Ok(p)
    }

    /// Whether object `id` goes in as pieces.
    pub fn has(&self, id: u32) -> bool {
        self.polygons.binary_search_by_key(&id, |p| p.0).is_ok()
    }

    /// The pieces, each with the builder's reference id (`PIECE` | index).
    pub fn refs(&self) -> impl Iterator<Item = (u32, &[Vec3; 3])> {
        self.tris
            .iter()
            .enumerate()
            .map(|(i, (_, t))| (i as u32 | PIECE, t))
    }

    /// The lane id and the triangle of a piece reference.
    pub fn triangle(&self, reference: u32) -> (u32, [Vec3; 3]) {
        self.tris[(reference & !PIECE) as usize]
    }

    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// What the queries need once the leaves are written: the polygons,
    /// not their triangles (the blocks hold those).
    pub fn for_queries(mut self) -> Pieces {
        self.tris = Vec::new();
        self
    }

    /// The polygon's answer for a ray that hit one of its triangles (the
    /// lane id `lane`) before `tmax`: the polygon's own distance, `u`, `v`
    /// and normal ([`Polygon::intersect_inside`]), or none where the
    /// polygon's plane puts the hit out of range (a ray leaving the
    /// polygon, which its triangles' rounding could hit at a tiny
    /// distance).
    #[inline(never)]
    pub fn hit(&self, lane: u32, ray: &Ray, tmax: f32) -> Option<Hit> {
        let (id, poly) = &self.polygons[(lane & !PIECE) as usize];
        poly.intersect_inside(&Ray { tmax, ..*ray })
            .map(|h| Hit { id: *id, ..h })
    }
}
