//! Debian's Embree 3 as a reference RSA, loaded at run time
//! ([`crate::embree`]); without Embree installed, building it fails
//! with `Status::ErrUnavailable` and says how to install it.
//!
//! What goes to Embree (`geometry=native`, the default): triangles as
//! triangles, and polygons cut into triangles by ear clipping in their
//! plane ([`crate::geometry::triangulate`]) (the concave 144-gons of gears4 included), all in one Embree
//! triangle geometry with a table from Embree's primID to the scene id;
//! spheres, cones, user primitives and self-intersecting polygons (which
//! no triangulation of their outline covers as the even-odd rule does) in
//! one Embree user geometry whose callbacks run the library's own
//! intersection tests. Zero-area triangles and polygons go nowhere: they
//! keep their ids and are never hit, as in every RSA. With
//! `geometry=user` every primitive, triangles and polygons included, goes
//! to the user geometry: Embree then only traverses, and every test is the
//! library's.
//!
//! Mapping onto the computation model: Embree does not expose its data
//! structure (a BVH8 here) or its traversal, so
//! - Sigma is unknown: `N_G`, `N_E`, `N_EE`, `N_ER` are reported as 0, and
//!   [`Rsa::details`] says that they are unknown, not zero;
//! - traversal steps are not counted (`N_TS`, `N_ETS`, `N_EETS` are 0);
//!   METHOD.md's eq. 12 still gives the product `N_TS * C_TS`;
//! - intersection tests are counted where they go through the library:
//!   every test of a user-geometry primitive is one call of Embree's
//!   intersect or occluded callback, made through the counted
//!   [`Ctx::test`] (and so repeated K times). Embree's own triangle tests
//!   are neither counted nor repeated: with `geometry=native` a triangle
//!   scene shows 0 tests. Use `geometry=user` when the tests must be
//!   counted and the K-times runs must repeat them.
//!
//! Options: `geometry=native|user`, `quality=low|medium|high` (Embree's
//! build quality, default medium), `robust=on|off` (`RTC_SCENE_FLAG_ROBUST`,
//! default on: no accuracy-losing traversal shortcuts), `threads=N` (Embree's
//! build threads, default 1, like every other RSA's build here; at most
//! [`MAX_THREADS`](super::spec::MAX_THREADS)).

use crate::embree::{Config, EmbreeScene, Layout, Quality};
use crate::error::{Error, Result};
use crate::geometry::{Hit, Primitive, Ray};
use crate::scene::Scene;
use crate::stats::{Ctx, Instrument, Sigma};

use super::options::{Options, MAX_THREADS};
use super::{DynRsa, Rsa};

/// Where triangles and polygons go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Geometry {
    /// Embree triangles (polygons triangulated); the rest as user geometry.
    Native,
    /// Everything as user geometry, tested by the library.
    User,
}

impl Geometry {
    pub fn name(self) -> &'static str {
        match self {
            Geometry::Native => "native",
            Geometry::User => "user",
        }
    }
}

pub struct Embree {
    scene: EmbreeScene,
    geometry: Geometry,
    config: Config,
    polygons: usize,
}

pub fn build(scene: &Scene, opts: &Options) -> Result<Box<dyn DynRsa>> {
    opts.expect_only("embree", &["geometry", "quality", "robust", "threads"])?;
    let geometry = match opts.get("geometry") {
        None | Some("native") => Geometry::Native,
        Some("user") => Geometry::User,
        Some(v) => {
            return Err(Error::invalid(format!(
                "option geometry={v}: expected native or user"
            )))
        }
    };
    let quality = match opts.get("quality") {
        None => Quality::Medium,
        Some(v) => Quality::parse(v).ok_or_else(|| {
            Error::invalid(format!("option quality={v}: expected low, medium or high"))
        })?,
    };
    let threads = match opts.get("threads") {
        None => 1,
        Some(v) => match v.parse::<u32>() {
            Ok(n) if (1..=MAX_THREADS).contains(&n) => n,
            _ => {
                return Err(Error::invalid(format!(
                    "option threads={v}: expected an integer from 1 to {MAX_THREADS}"
                )))
            }
        },
    };
    let config = Config {
        threads,
        quality,
        robust: opts.flag("robust", true)?,
    };
    Ok(Box::new(Embree::new(scene, geometry, &config)?))
}

impl Embree {
    pub fn new(scene: &Scene, geometry: Geometry, config: &Config) -> Result<Embree> {
        let (layout, polygons) = layout(scene.primitives(), geometry);
        let scene = EmbreeScene::new(scene.primitives().into(), layout, config)?;
        Ok(Embree {
            scene,
            geometry,
            config: config.clone(),
            polygons,
        })
    }

    pub fn embree_scene(&self) -> &EmbreeScene {
        &self.scene
    }

    /// The library's `u`, `v` and normal for a hit on an Embree triangle
    /// (Embree's barycentrics are the library's for triangles; a polygon's
    /// are its plane coordinates, as in [`crate::geometry::polygon`]).
    fn finish(&self, ray: &Ray, mut h: Hit) -> Hit {
        match &self.scene.primitives()[h.id as usize] {
            Primitive::Triangle(t) => h.normal = t.normal(),
            // Embree's own test, whose normal is the one Embree gives.
            Primitive::Moeller(_) => {}
            Primitive::Polygon(p) => {
                h = Hit {
                    id: h.id,
                    ..p.hit_at(ray, h.t)
                }
            }
            _ => {}
        }
        h
    }
}

/// What goes to Embree for `geometry`, and how many polygons were
/// triangulated.
pub fn layout(prims: &[Primitive], geometry: Geometry) -> (Layout, usize) {
    let mut out = Layout::default();
    let mut polygons = 0;
    for (id, p) in prims.iter().enumerate() {
        let id = id as u32;
        match (geometry, p) {
            (Geometry::Native, Primitive::Triangle(t) | Primitive::Moeller(t)) => {
                out.triangles.push(t.v);
                out.triangle_ids.push(id);
            }
            // Never hit: Embree gets nothing that its rounding could hit.
            (_, Primitive::ZeroArea(_)) => {}
            (Geometry::Native, Primitive::Polygon(poly)) => match poly.triangles() {
                Some(tris) => {
                    polygons += 1;
                    for tri in tris {
                        out.triangles.push(*tri);
                        out.triangle_ids.push(id);
                    }
                }
                // Not simple: its even-odd inside is not what the pieces
                // cover.
                None => out.user_ids.push(id),
            },
            _ => out.user_ids.push(id),
        }
    }
    (out, polygons)
}

impl Rsa for Embree {
    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit> {
        let mut test = |id: u32, r: &Ray| ctx.test(id, r);
        let h = self.scene.closest_with(ray, Some(&mut test))?;
        Some(self.finish(ray, h))
    }

    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool {
        let mut test = |id: u32, r: &Ray| ctx.test(id, r);
        self.scene.occluded_with(ray, Some(&mut test))
    }

    /// Unknown: Embree does not expose its structure (see `details`).
    fn sigma(&self) -> Sigma {
        Sigma::default()
    }

    fn describe(&self) -> String {
        format!(
            "embree:geometry={},quality={},robust={},threads={}",
            self.geometry.name(),
            self.config.quality.name(),
            if self.config.robust { "on" } else { "off" },
            self.config.threads
        )
    }

    /// What Embree's commit allocated (its BVH and leaves), by the
    /// device's memory monitor; the copies of the triangles Embree was
    /// handed as geometry buffers are in `details` beside it.
    fn memory_bytes(&self) -> Option<usize> {
        Some(self.scene.memory().structure)
    }

    fn details(&self) -> serde_json::Value {
        let memory = self.scene.memory();
        serde_json::json!({
            "library": crate::embree::LIBRARY,
            "bytes": memory.structure,
            "buffer_bytes": memory.buffers,
            "embree_version": self.scene.version_string(),
            "tasking_system": self.scene.tasking_system(),
            "ray_masks": self.scene.ray_masks(),
            "sigma": "unknown: Embree does not expose its data structure; n_g, n_e, n_ee and n_er are reported as 0",
            "traversal_steps": "not counted: Embree does not expose its traversal; n_ts, n_ets and n_eets are reported as 0",
            "tests_counted": match self.geometry {
                Geometry::Native => "user-geometry primitives only (spheres, cones, user objects); Embree's triangle tests are neither counted nor repeated K times",
                Geometry::User => "all: every primitive is tested by the library through Embree's user-geometry callbacks",
            },
            "embree_triangles": self.scene.triangle_count(),
            "polygons_triangulated": self.polygons,
            "user_primitives": self.scene.user_count(),
        })
    }
}
