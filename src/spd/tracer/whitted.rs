//! The recursive (Whitted) tracer of the SPD testing procedure, README
//! section 3, with the conventions that reproduce Havran's invariants
//! (section 6):
//!
//! - maximum depth 5, counting the eye ray as depth 1 (Havran's "depth of
//!   recursion 4"); a ray at the maximum depth still gets its shadow rays;
//! - a ray that hits a reflective (Ks > 0) or transmitting (T > 0) surface
//!   spawns a reflection ray below the maximum depth; a transmitting one
//!   also a refraction ray (Snell's law), except at total internal
//!   reflection, which is counted and leaves only the reflection ray;
//! - one shadow ray per light that the *outward* normal faces: the
//!   geometric normal as the primitive stores it, not turned towards the
//!   incoming ray (the "outward" rule, the one that reproduces Havran's
//!   mount6); the shadow ray is an any-hit query ending at the light;
//! - reflection and refraction about the geometric normal (the `pp` vertex
//!   normals only shade);
//! - a spawned ray starts `eps` (by default 1e-7 of the scene diagonal, as
//!   the independent reproduction of section 6) off the surface, on the
//!   side it leaves from, with `tmin` = 0; the surface point is first made
//!   accurate in double precision ([`super::optics::refine`]), since the
//!   accel's single-precision distance alone puts it up to a few ulps off
//!   the surface, more than `eps`, and triangle scenes then shadow
//!   themselves (tetra6 had 5814 shadow hits instead of 5557);
//! - background hits spawn nothing.
//!
//! Every query goes through [`Accel`]: `closest` for eye, reflection and
//! refraction rays, `occluded` for shadow rays.

use glam::DVec3;

use crate::error::{Error, Result};
use crate::geometry::{Aabb, Ray};
use crate::run::Accel;
use crate::spd::nff::NffScene;

use super::optics::{offset, refine, reflect, refract};
use super::shading::{shading_normal, Lighting};
use super::stats::RayStats;

/// The kinds of query of the testing procedure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RayKind {
    Eye,
    Shadow,
    Reflection,
    Refraction,
}

impl RayKind {
    /// Shadow rays are any-hit queries; the others closest-hit.
    pub fn is_any_hit(self) -> bool {
        self == RayKind::Shadow
    }

    pub fn name(self) -> &'static str {
        match self {
            RayKind::Eye => "eye",
            RayKind::Shadow => "shadow",
            RayKind::Reflection => "reflection",
            RayKind::Refraction => "refraction",
        }
    }
}

/// One query of the testing procedure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracedRay {
    pub ray: Ray,
    pub kind: RayKind,
}

/// What one thread collects while tracing: the counts and, when asked,
/// every query in order.
#[derive(Default)]
pub struct Sink {
    pub stats: RayStats,
    pub log: Option<Vec<TracedRay>>,
}

impl Sink {
    /// A sink that also lists the queries.
    pub fn logging() -> Sink {
        Sink {
            stats: RayStats::default(),
            log: Some(Vec::new()),
        }
    }

    #[inline]
    fn note(&mut self, ray: &Ray, kind: RayKind) {
        if let Some(log) = &mut self.log {
            log.push(TracedRay { ray: *ray, kind });
        }
    }
}

/// The default maximum depth of the ray tree, the eye ray being depth 1.
pub const MAX_DEPTH: u32 = 5;

/// The default offset of spawned rays, relative to the scene diagonal.
pub const EPSILON: f64 = 1e-7;

/// A scene and an accel ready to trace rays through.
pub struct Tracer<'a> {
    scene: &'a NffScene,
    accel: &'a Accel,
    lights: Vec<DVec3>,
    lighting: Lighting,
    background: DVec3,
    eps: f64,
    max_depth: u32,
}

impl<'a> Tracer<'a> {
    /// `eps_rel` is the offset of spawned rays relative to the diagonal of
    /// the box of the accel's primitives. The accel must have been built
    /// over `scene` (object i = primitive id i).
    pub fn new(
        scene: &'a NffScene,
        accel: &'a Accel,
        max_depth: u32,
        eps_rel: f64,
    ) -> Result<Self> {
        if accel.primitives().len() != scene.objects.len() {
            return Err(Error::invalid(format!(
                "the accel holds {} primitives but the scene has {} objects",
                accel.primitives().len(),
                scene.objects.len()
            )));
        }
        if !(eps_rel >= 0.0 && eps_rel.is_finite()) {
            return Err(Error::invalid(format!(
                "epsilon {eps_rel} is not a finite number >= 0"
            )));
        }
        if max_depth == 0 {
            return Err(Error::invalid(
                "maximum depth must be at least 1 (the eye ray)",
            ));
        }
        let bounds = accel
            .primitives()
            .iter()
            .fold(Aabb::EMPTY, |b, p| b.union(&p.bounds()));
        let diagonal = bounds.extent().as_dvec3().length();
        Ok(Tracer {
            scene,
            accel,
            lights: scene.lights.iter().map(|l| DVec3::from(l.pos)).collect(),
            lighting: Lighting::new(scene.lights.len()),
            background: DVec3::from(scene.background),
            eps: eps_rel * diagonal,
            max_depth,
        })
    }

    /// The absolute offset of spawned rays (relative offset times the scene
    /// diagonal; points with very large coordinates use at least one ulp).
    pub fn epsilon(&self) -> f64 {
        self.eps
    }

    /// The colour seen along an eye ray, its whole ray tree traced.
    pub fn eye(&self, ray: &Ray, sink: &mut Sink) -> Result<DVec3> {
        self.trace(ray, RayKind::Eye, 1, sink)
    }

    fn trace(&self, ray: &Ray, kind: RayKind, depth: u32, sink: &mut Sink) -> Result<DVec3> {
        sink.note(ray, kind);
        let hit = self.accel.closest(ray)?;
        let st = &mut sink.stats;
        let hit_something = hit.is_some() as u64;
        match kind {
            RayKind::Eye => {
                st.primary_ray += 1;
                st.used_int_prim_ray += hit_something;
            }
            RayKind::Reflection => {
                st.reflection_ray += 1;
                st.used_int_refl_ray += hit_something;
            }
            RayKind::Refraction => {
                st.refraction_ray += 1;
                st.used_int_refr_ray += hit_something;
            }
            RayKind::Shadow => unreachable!("shadow rays are any-hit queries"),
        }
        let Some(h) = hit else {
            return Ok(self.background);
        };
        let id = h.id as usize;
        let obj = self.scene.objects.get(id).ok_or_else(|| {
            Error::new(
                crate::error::Status::ErrInternal,
                format!(
                    "the accel returned object {id}, beyond the scene's {}",
                    self.scene.objects.len()
                ),
            )
        })?;
        let m = *self.scene.material_of(id);
        let d = ray.dir.as_dvec3().normalize();
        let (o, dir) = (ray.org.as_dvec3(), ray.dir.as_dvec3());
        let t = refine(&self.accel.primitives()[id], o, dir, h.t as f64);
        let p = o + dir * t;
        let ng = {
            let n = h.normal.as_dvec3();
            let len = n.length();
            if len > 0.0 && len.is_finite() {
                n / len
            } else {
                -d
            }
        };
        // Shading: the shading normal turned towards the viewer.
        let mut ns = shading_normal(&obj.shape, p, ng);
        if ng.dot(d) > 0.0 {
            ns = -ns;
        }
        // The offset, never below one single-precision ulp of the point's
        // largest coordinate, so that rounding the start point to `f32`
        // cannot put it back on (or through) the surface. (In the SPD
        // scenes the relative offset is always the larger.)
        let eps = self.eps.max(f32::EPSILON as f64 * p.abs().max_element());
        let mut colour = self.lighting.ambient(&m);

        for &light in &self.lights {
            // Rule 10 with the outward normal as stored.
            if ng.dot(light - p) <= 0.0 {
                continue;
            }
            let o = p + ng * eps;
            let to = light - o;
            let dist = to.length();
            if dist.is_nan() || dist <= 0.0 {
                continue; // a light on the surface itself lights nothing
            }
            let dir = to / dist;
            let shadow = Ray::new(o.as_vec3(), dir.as_vec3(), 0.0, dist as f32);
            sink.note(&shadow, RayKind::Shadow);
            let blocked = self.accel.occluded(&shadow)?;
            sink.stats.shadow_ray += 1;
            sink.stats.used_int_shad_ray += blocked as u64;
            if !blocked {
                colour += self.lighting.direct(&m, ns, dir, -d);
            }
        }

        let reflective = m.ks > 0.0 || m.t > 0.0;
        if depth < self.max_depth && reflective {
            let r = reflect(d, ng);
            let o = offset(p, ng, r, eps);
            let refl = Ray::new(o.as_vec3(), r.as_vec3(), 0.0, f32::INFINITY);
            let c = self.trace(&refl, RayKind::Reflection, depth + 1, sink)?;
            colour += c * m.ks;
            if m.t > 0.0 {
                match refract(d, ng, m.ior) {
                    Some(t) => {
                        let o = offset(p, ng, t, eps);
                        let refr = Ray::new(o.as_vec3(), t.as_vec3(), 0.0, f32::INFINITY);
                        let c = self.trace(&refr, RayKind::Refraction, depth + 1, sink)?;
                        colour += c * m.t;
                    }
                    None => sink.stats.total_internal_reflections += 1,
                }
            }
        }
        Ok(colour)
    }
}
