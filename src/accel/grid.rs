//! The uniform grid with 3D-DDA traversal (Amanatides & Woo 1987).
//!
//! Mapping onto the computation model: the grid itself is 1 generic node
//! (N_G = 1), each cell is an elementary node, empty or not (N_E = cells,
//! N_EE = empty cells), and N_ER counts the object references of all cells
//! (an object is referenced by every cell its bounding box overlaps). A
//! query makes one traversal step into the grid node, then one per cell it
//! visits, in ray order, until the closest hit found lies inside the current
//! cell. With mailboxing an object already tested by this query is not
//! tested again (it would give the same answer), so r_ITM drops; the report
//! states whether it is on.
//!
//! Resolution: the usual heuristic of about `resolution` cells per object
//! (default 1, Havran & Sixta's choice for the SPD scenes; at most
//! [`MAX_RESOLUTION`]), distributed over the axes in proportion to the
//! scene box; or explicit `dims=XxYxZ`. Either way the grid has at most
//! [`MAX_CELLS`] cells, and its cells and object references, 4 bytes
//! each, take at most [`MAX_BYTES`]: a larger grid is `ErrNoMemory`
//! before anything of its size is allocated or counted.

use glam::{DVec3, IVec3, UVec3, Vec3};

use crate::error::{try_vec, Error, Result};
use crate::geometry::{Aabb, Hit, Ray, NO_HIT};
use crate::scene::Scene;
use crate::stats::{Ctx, Instrument, NodeKind, Sigma};

use super::options::Options;
use super::{DynRsa, Rsa};

/// At most this many cells, whatever is asked: 512 MiB of cell offsets,
/// 4 bytes a cell.
pub const MAX_CELLS: u64 = 1 << 27;

/// The most cells per object `resolution=` may ask for. The heuristic's
/// cells stop at [`MAX_CELLS`] anyway; this bound keeps a small scene
/// from asking for the largest grid (`resolution=1e9` on four objects
/// took 1.5 GiB), and is hundreds of times the resolutions a grid is
/// built with (1 to 8).
pub const MAX_RESOLUTION: f64 = 1000.0;

/// The most memory the cell offsets and the object references of a grid
/// may take together: a grid of large objects in many cells references
/// each object from every cell it overlaps.
pub const MAX_BYTES: u64 = 4 << 30;

pub struct Grid {
    bounds: Aabb,
    dims: UVec3,
    cell: Vec3,
    /// Cell `c`'s objects are `refs[offsets[c]..offsets[c + 1]]`.
    offsets: Vec<u32>,
    refs: Vec<u32>,
    mailbox: bool,
    density: f64,
    empty_cells: u64,
}

pub fn build(scene: &Scene, opts: &Options) -> Result<Box<dyn DynRsa>> {
    opts.expect_only("grid", &["resolution", "dims", "mailbox"])?;
    let density = opts.positive("resolution", 1.0)?;
    if density > MAX_RESOLUTION {
        return Err(Error::invalid(format!(
            "option resolution={}: expected a number of cells per object in (0, {MAX_RESOLUTION}]",
            opts.get("resolution").unwrap_or_default()
        )));
    }
    let mailbox = opts.flag("mailbox", true)?;
    let dims = opts.get("dims").map(parse_dims).transpose()?;
    Ok(Box::new(Grid::new(scene, density, dims, mailbox)?))
}

fn parse_dims(v: &str) -> Result<UVec3> {
    let parts: Vec<&str> = v.split('x').collect();
    let nums: Option<Vec<u32>> = parts.iter().map(|p| p.trim().parse().ok()).collect();
    match nums {
        Some(n) if n.len() == 3 && n.iter().all(|&x| x >= 1) => {
            let cells = n.iter().map(|&x| x as u64).product::<u64>();
            if cells > MAX_CELLS {
                return Err(Error::invalid(format!(
                    "option dims={v}: {cells} cells exceed the limit of {MAX_CELLS}"
                )));
            }
            Ok(UVec3::new(n[0], n[1], n[2]))
        }
        _ => Err(Error::invalid(format!(
            "option dims={v}: expected XxYxZ with three integers >= 1"
        ))),
    }
}

/// About `density * n` cells over `ext`, cubic as far as the box allows.
fn heuristic_dims(ext: Vec3, n: usize, density: f64) -> UVec3 {
    let target = (density * n.max(1) as f64).min(MAX_CELLS as f64);
    let e = ext.as_dvec3();
    let vol = e.x * e.y * e.z;
    let per = (target / vol).cbrt();
    let mut d = (e * per)
        .round()
        .max(glam::DVec3::ONE)
        .min(glam::DVec3::splat(1024.0));
    // Rounding up, and the axes raised to one cell, can overshoot the
    // limit: the longest axis gives up cells until it holds.
    while d.element_product() > MAX_CELLS as f64 {
        let k = (0..3).fold(0, |k, i| if d[i] > d[k] { i } else { k });
        d[k] = (d[k] * (MAX_CELLS as f64 / d.element_product()))
            .floor()
            .max(1.0);
    }
    UVec3::new(d.x as u32, d.y as u32, d.z as u32)
}

impl Grid {
    pub fn new(scene: &Scene, density: f64, dims: Option<UVec3>, mailbox: bool) -> Result<Grid> {
        let prims = scene.primitives();
        // Zero-area primitives are never hit: in no cell, and not sizing
        // the grid.
        let mut boxes: Vec<Option<Aabb>> = try_vec(prims.len(), "the grid's object boxes")?;
        boxes.extend(prims.iter().map(|p| (!p.never_hit()).then(|| p.bounds())));
        let placed = boxes.iter().flatten().count();
        let mut bounds = boxes.iter().flatten().fold(Aabb::EMPTY, |a, b| a.union(b));
        if bounds.is_empty() {
            bounds = Aabb::new(Vec3::ZERO, Vec3::ONE);
        }
        // Give flat scenes (a single polygon) some thickness, so every axis
        // has cells of positive size. Each side moves outwards by itself:
        // recentring the box in float (centre -+ half extent) would round
        // its sides by an ulp of the far end, which with one object far
        // away is more than the rest of the scene.
        let ext = bounds.extent();
        let pad = (ext.max_element() * 1e-4).max(1e-6);
        let grow = (Vec3::splat(pad * 2.0) - ext).max(Vec3::ZERO) * 0.5;
        let bounds = Aabb::new(bounds.lo - grow, bounds.hi + grow);
        let ext = bounds.extent();
        let dims = dims.unwrap_or_else(|| heuristic_dims(ext, placed, density));
        let cell = ext / dims.as_vec3();
        let ncells = (dims.x * dims.y * dims.z) as usize;
        let (lo64, cell64) = (bounds.lo.as_dvec3(), cell.as_dvec3());

        // Each object goes into every cell its box, widened by a small part
        // of a cell, overlaps: a ray that grazes a cell corner in rounding is
        // then still tested against it. In double precision, as the
        // traversal's cell boundaries, so that both agree to far less than
        // that slack even where the box spans many orders of magnitude.
        let range = |b: &Aabb| -> (UVec3, UVec3) {
            let slack = cell64 * 1e-4;
            let lo = ((b.lo.as_dvec3() - slack - lo64) / cell64).floor();
            let hi = ((b.hi.as_dvec3() + slack - lo64) / cell64).floor();
            let maxc = (dims - UVec3::ONE).as_dvec3();
            (
                lo.clamp(DVec3::ZERO, maxc).as_uvec3(),
                hi.clamp(DVec3::ZERO, maxc).as_uvec3(),
            )
        };
        let index = |c: UVec3| (c.x + dims.x * (c.y + dims.y * c.z)) as usize;
        let zeros = |n: usize, what: &str| -> Result<Vec<u32>> {
            let mut v = try_vec(n, what)?;
            v.resize(n, 0);
            Ok(v)
        };
        // The references are counted from the boxes' ranges before
        // anything of the grid's size is allocated or walked.
        let total: u64 = boxes
            .iter()
            .flatten()
            .map(|b| {
                let (lo, hi) = range(b);
                (hi - lo + UVec3::ONE).as_u64vec3().element_product()
            })
            .sum();
        let bytes = 4 * (ncells as u64 + 1 + total);
        if bytes > MAX_BYTES || total > u32::MAX as u64 {
            return Err(Error::new(
                crate::error::Status::ErrNoMemory,
                format!(
                    "grid {dims} would hold {total} object references in {ncells} cells, \
                     {bytes} bytes (limit {MAX_BYTES}); a lower resolution or smaller dims \
                     would fit"
                ),
            ));
        }
        // One array does for counts, offsets and the fill: cell c's count
        // goes to offsets[c + 1], the running sum turns those into the
        // ends of the cells, and each reference, placed backwards, moves
        // its cell's end down until it is the cell's start.
        let mut offsets = zeros(ncells + 1, "the grid's cell offsets")?;
        for b in boxes.iter().flatten() {
            let (lo, hi) = range(b);
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        offsets[index(UVec3::new(x, y, z)) + 1] += 1;
                    }
                }
            }
        }
        let empty_cells = offsets[1..].iter().filter(|&&n| n == 0).count() as u64;
        for c in 0..ncells {
            offsets[c + 1] += offsets[c];
        }
        let mut refs = zeros(total as usize, "the grid's object references")?;
        // Backwards, so that each cell's objects end up in id order.
        for (id, b) in boxes.iter().enumerate().rev() {
            let Some(b) = b else { continue };
            let (lo, hi) = range(b);
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        let end = &mut offsets[index(UVec3::new(x, y, z)) + 1];
                        *end -= 1;
                        refs[*end as usize] = id as u32;
                    }
                }
            }
        }
        // offsets[c + 1] now holds cell c's start: shift them into place.
        offsets.copy_within(1..=ncells, 0);
        offsets[ncells] = total as u32;
        Ok(Grid {
            bounds,
            dims,
            cell,
            offsets,
            refs,
            mailbox,
            density,
            empty_cells,
        })
    }

    fn objects(&self, c: IVec3) -> &[u32] {
        let d = self.dims.as_ivec3();
        let i = (c.x + d.x * (c.y + d.y * c.z)) as usize;
        &self.refs[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Walk the cells the ray crosses, in order, calling `visit(objects,
    /// t_exit)`; stop when it returns true.
    #[inline]
    fn walk(&self, ray: &Ray, mut visit: impl FnMut(&[u32], f32) -> bool) {
        let Some((t0, t1)) = self.bounds.clip(ray) else {
            return;
        };
        let d = self.dims.as_ivec3();
        // The cell of the entry point and the boundaries in double
        // precision: in float, a boundary's coordinate is rounded to an
        // ulp of its magnitude, which in a box stretched far from the
        // objects is a good part of a cell (or several).
        let (org, dir) = (ray.org.as_dvec3(), ray.dir.as_dvec3());
        let (lo, cell) = (self.bounds.lo.as_dvec3(), self.cell.as_dvec3());
        let p = org + dir * t0 as f64;
        let mut c = ((p - lo) / cell)
            .floor()
            .as_ivec3()
            .clamp(IVec3::ZERO, d - IVec3::ONE);
        let step = IVec3::new(
            if ray.dir.x >= 0.0 { 1 } else { -1 },
            if ray.dir.y >= 0.0 { 1 } else { -1 },
            if ray.dir.z >= 0.0 { 1 } else { -1 },
        );
        let inv = dir.recip();
        let ahead = step.max(IVec3::ZERO);
        // Distance to the next boundary on each axis, recomputed from the
        // cell index every time so that no error accumulates.
        let next = |c: IVec3, axis: usize| -> f32 {
            if ray.dir[axis] == 0.0 {
                return f32::INFINITY;
            }
            let b = lo[axis] + (c[axis] + ahead[axis]) as f64 * cell[axis];
            ((b - org[axis]) * inv[axis]) as f32
        };
        loop {
            let tx = next(c, 0);
            let ty = next(c, 1);
            let tz = next(c, 2);
            let (axis, t_exit) = if tx <= ty && tx <= tz {
                (0, tx)
            } else if ty <= tz {
                (1, ty)
            } else {
                (2, tz)
            };
            if visit(self.objects(c), t_exit) || t_exit >= t1 {
                return;
            }
            c[axis] += step[axis];
            if c[axis] < 0 || c[axis] >= d[axis] {
                return;
            }
        }
    }
}

/// Objects already tested by this query: a small direct-mapped cache (a
/// collision only costs a repeated test, never a wrong answer).
struct Mailbox {
    slots: [u32; 64],
}

impl Mailbox {
    fn new() -> Self {
        Mailbox {
            slots: [NO_HIT; 64],
        }
    }
    /// True when `id` was seen; records it otherwise.
    #[inline]
    fn seen(&mut self, id: u32) -> bool {
        let s = &mut self.slots[(id & 63) as usize];
        if *s == id {
            true
        } else {
            *s = id;
            false
        }
    }
}

fn node(objs: &[u32]) -> NodeKind {
    if objs.is_empty() {
        NodeKind::Empty
    } else {
        NodeKind::Elementary
    }
}

impl Rsa for Grid {
    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit> {
        ctx.step(NodeKind::Generic);
        let mut r = *ray;
        let mut best: Option<Hit> = None;
        let mut mb = Mailbox::new();
        self.walk(ray, |objs, t_exit| {
            ctx.step(node(objs));
            for &id in objs {
                if self.mailbox && mb.seen(id) {
                    continue;
                }
                if let Some(h) = ctx.test(id, &r) {
                    r.tmax = h.t;
                    best = Some(h);
                }
            }
            best.is_some_and(|h| h.t <= t_exit)
        });
        best
    }

    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool {
        ctx.step(NodeKind::Generic);
        let mut mb = Mailbox::new();
        let mut hit = false;
        self.walk(ray, |objs, _| {
            ctx.step(node(objs));
            for &id in objs {
                if self.mailbox && mb.seen(id) {
                    continue;
                }
                if ctx.test(id, ray).is_some() {
                    hit = true;
                    return true;
                }
            }
            false
        });
        hit
    }

    fn sigma(&self) -> Sigma {
        Sigma {
            n_g: 1,
            n_e: (self.offsets.len() - 1) as u64,
            n_ee: self.empty_cells,
            n_er: self.refs.len() as u64,
        }
    }

    fn describe(&self) -> String {
        format!(
            "grid:resolution={},dims={}x{}x{},mailbox={}",
            self.density,
            self.dims.x,
            self.dims.y,
            self.dims.z,
            if self.mailbox { "on" } else { "off" }
        )
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(std::mem::size_of_val(&self.offsets[..]) + std::mem::size_of_val(&self.refs[..]))
    }

    fn details(&self) -> serde_json::Value {
        serde_json::json!({
            "dims": [self.dims.x, self.dims.y, self.dims.z],
            "mailbox": self.mailbox,
            "cells_per_object": self.density,
        })
    }
}
