//! Debian's Embree 3 as a reference RSA, loaded at run time
//! ([`crate::embree`]); without Embree installed, building it fails
//! with `Status::ErrUnavailable` and says how to install it.
//!
//! What goes to Embree (`geometry=native`, the default): triangles as
//! triangles, and polygons cut into triangles by ear clipping in their
//! plane (the concave 144-gons of gears4 included), all in one Embree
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

use glam::{DVec2, DVec3, Vec3};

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
                let v = p.vertices();
                let n = p.normal().as_dvec3().normalize();
                let e1 = (v[1] - v[0]).as_dvec3().normalize();
                let e2 = n.cross(e1);
                let at = ray.org.as_dvec3() + ray.dir.as_dvec3() * h.t as f64;
                let r = at - v[0].as_dvec3();
                h.u = r.dot(e1) as f32;
                h.v = r.dot(e2) as f32;
                h.normal = p.normal();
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
            (Geometry::Native, Primitive::Polygon(poly)) if poly.is_simple() => {
                polygons += 1;
                let v = poly.vertices();
                for [a, b, c] in triangulate(v, poly.normal()) {
                    let tri = [v[a as usize], v[b as usize], v[c as usize]];
                    let area = (tri[1] - tri[0])
                        .as_dvec3()
                        .cross((tri[2] - tri[0]).as_dvec3());
                    if area != DVec3::ZERO {
                        out.triangles.push(tri);
                        out.triangle_ids.push(id);
                    }
                }
            }
            _ => out.user_ids.push(id),
        }
    }
    (out, polygons)
}

/// Cut a simple planar polygon, convex or concave, into triangles (vertex
/// index triples) by ear clipping in its plane, projected along the
/// dominant axis of `normal`. Collinear and repeated vertices are dropped
/// (they bound no area). A polygon that is not simple has no ear at some
/// point; the most convex corner is cut then, so the result always covers
/// the polygon's outline with `n - 2` or fewer triangles.
pub fn triangulate(verts: &[Vec3], normal: Vec3) -> Vec<[u32; 3]> {
    let a = normal.abs();
    let drop = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let (ax, ay) = ((drop + 1) % 3, (drop + 2) % 3);
    let p: Vec<DVec2> = verts
        .iter()
        .map(|v| DVec2::new(v[ax] as f64, v[ay] as f64))
        .collect();
    let mut idx: Vec<usize> = (0..verts.len()).collect();
    idx.dedup_by(|b, a| p[*a] == p[*b]);
    while idx.len() > 1 && p[idx[0]] == p[idx[idx.len() - 1]] {
        idx.pop();
    }
    if idx.len() < 3 {
        return Vec::new();
    }
    let area2: f64 = (0..idx.len())
        .map(|i| p[idx[i]].perp_dot(p[idx[(i + 1) % idx.len()]]))
        .sum();
    if area2 == 0.0 {
        return Vec::new();
    }
    let o = area2.signum();
    // > 0 at a convex corner a-b-c, < 0 at a reflex one.
    let turn = |a: usize, b: usize, c: usize| (p[b] - p[a]).perp_dot(p[c] - p[b]) * o;
    // q inside or on the boundary of the (convex-oriented) triangle a b c.
    let inside = |q: DVec2, a: usize, b: usize, c: usize| {
        let (pa, pb, pc) = (p[a], p[b], p[c]);
        (pb - pa).perp_dot(q - pa) * o >= 0.0
            && (pc - pb).perp_dot(q - pb) * o >= 0.0
            && (pa - pc).perp_dot(q - pc) * o >= 0.0
    };
    let mut out = Vec::with_capacity(idx.len() - 2);
    let mut k = 0;
    let mut misses = 0;
    while idx.len() > 3 {
        let m = idx.len();
        k %= m;
        let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
        let t = turn(a, b, c);
        let clip = if t == 0.0 {
            // No area: drop the corner without a triangle.
            Some(false)
        } else if t > 0.0
            && !idx.iter().any(|&j| {
                j != a
                    && j != b
                    && j != c
                    && p[j] != p[a]
                    && p[j] != p[b]
                    && p[j] != p[c]
                    && inside(p[j], a, b, c)
            })
        {
            Some(true)
        } else if misses > m {
            // No ear in a whole round: not a simple polygon (or rounding
            // made it look so). Cut the most convex corner.
            let best = (0..m)
                .max_by(|&i, &j| {
                    let ti = turn(idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]);
                    let tj = turn(idx[(j + m - 1) % m], idx[j], idx[(j + 1) % m]);
                    ti.total_cmp(&tj)
                })
                .unwrap_or(0);
            k = best;
            Some(true)
        } else {
            None
        };
        match clip {
            None => {
                k += 1;
                misses += 1;
            }
            Some(emit) => {
                let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
                if emit {
                    out.push([a as u32, b as u32, c as u32]);
                }
                idx.remove(k);
                // Go on from the previous corner, which may have become an ear.
                k = (k + m - 2) % (m - 1);
                misses = 0;
            }
        }
    }
    if turn(idx[0], idx[1], idx[2]) != 0.0 {
        out.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
    }
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    fn area(v: &[Vec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| v[i as usize].as_dvec3());
                (b - a).cross(c - a).length() / 2.0
            })
            .sum()
    }

    #[test]
    fn convex_and_concave_polygons_are_covered_exactly() {
        // A square, and an L (concave), in the plane z = 1.
        let sq = [[0., 0.], [2., 0.], [2., 2.], [0., 2.]];
        let l = [[0., 0.], [3., 0.], [3., 1.], [1., 1.], [1., 3.], [0., 3.]];
        for (pts, want) in [(&sq[..], 4.0), (&l[..], 5.0)] {
            for rev in [false, true] {
                let mut v: Vec<Vec3> = pts.iter().map(|p| Vec3::new(p[0], p[1], 1.0)).collect();
                if rev {
                    v.reverse();
                }
                let tris = triangulate(&v, Vec3::Z);
                assert_eq!(tris.len(), v.len() - 2);
                assert!((area(&v, &tris) - want).abs() < 1e-9, "{pts:?} {tris:?}");
            }
        }
    }

    #[test]
    fn a_star_is_triangulated_inside_its_outline() {
        // A 10-pointed star: every other vertex reflex; total area by shoelace.
        let v: Vec<Vec3> = (0..20)
            .map(|i| {
                let a = i as f32 * std::f32::consts::PI / 10.0;
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                Vec3::new(r * a.cos(), 0.5, r * a.sin())
            })
            .collect();
        let shoelace: f64 = (0..20)
            .map(|i| {
                let (a, b) = (v[i].as_dvec3(), v[(i + 1) % 20].as_dvec3());
                a.x * b.z - b.x * a.z
            })
            .sum::<f64>()
            .abs()
            / 2.0;
        let tris = triangulate(&v, Vec3::Y);
        assert_eq!(tris.len(), 18);
        assert!((area(&v, &tris) - shoelace).abs() < 1e-6);
    }

    #[test]
    fn collinear_and_repeated_vertices_add_no_triangles() {
        let v: Vec<Vec3> = [
            [0., 0.],
            [1., 0.],
            [2., 0.],
            [2., 0.],
            [2., 2.],
            [0., 2.],
            [0., 0.],
        ]
        .iter()
        .map(|p| Vec3::new(p[0], 0.0, p[1]))
        .collect();
        let tris = triangulate(&v, Vec3::Y);
        assert!((area(&v, &tris) - 4.0).abs() < 1e-9);
        assert!(tris.iter().all(|t| {
            let [a, b, c] = t.map(|i| v[i as usize].as_dvec3());
            (b - a).cross(c - a).length() > 0.0
        }));
    }
}
