//! The objects an RSA is built over, with their ids. Every `add_*` checks
//! all its input before it changes anything, so a failed call leaves the
//! scene as it was (API.md, "Conventions").

use std::sync::Arc;

use glam::Vec3;
use xxhash_rust::xxh3::Xxh3;

use crate::error::{try_reserve, try_vec, Error, Result};
use crate::geometry::cone::Cone;
use crate::geometry::polygon::Polygon;
use crate::geometry::sphere::Sphere;
use crate::geometry::triangle::Triangle;
use crate::geometry::user::UserGeometry;
use crate::geometry::{Aabb, Primitive};

/// Which test a triangle gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TriangleTest {
    /// The library's own, watertight (API.md).
    #[default]
    Watertight,
    /// Embree 3's, bit for bit ([`crate::geometry::moeller`]): the Embree 3
    /// shim's, so that programs see Embree's answers at shared edges.
    Embree,
}

/// Primitives in the order they were added; the index is the id.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    prims: Vec<Primitive>,
}

impl Scene {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.prims.len()
    }

    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    pub fn primitives(&self) -> &[Primitive] {
        &self.prims
    }

    pub fn bounds(&self) -> Aabb {
        self.prims
            .iter()
            .fold(Aabb::EMPTY, |b, p| b.union(&p.bounds()))
    }

    fn next_id(&self, adding: usize) -> Result<u32> {
        let total = self.prims.len() as u64 + adding as u64;
        if total > u32::MAX as u64 {
            return Err(Error::invalid(format!(
                "scene would hold {total} primitives; ids are 32-bit (at most {})",
                u32::MAX
            )));
        }
        Ok(self.prims.len() as u32)
    }

    /// Indexed triangles; returns the id of the first. A triangle that
    /// single precision cannot answer is refused
    /// ([`Triangle::float_range_problem`]).
    pub fn add_triangles(&mut self, xyz: &[[f32; 3]], indices: &[[u32; 3]]) -> Result<u32> {
        self.add_triangles_tested(xyz, indices, TriangleTest::Watertight)
    }

    /// As [`Scene::add_triangles`], with the intersection test of the
    /// triangles chosen.
    pub fn add_triangles_tested(
        &mut self,
        xyz: &[[f32; 3]],
        indices: &[[u32; 3]],
        test: TriangleTest,
    ) -> Result<u32> {
        let first = self.next_id(indices.len())?;
        if let Some(i) = xyz.iter().position(|p| !Vec3::from(*p).is_finite()) {
            return Err(Error::invalid(format!(
                "vertex {i} is NaN or infinite ({:?})",
                xyz[i]
            )));
        }
        let mut new = try_vec(indices.len(), "the triangles")?;
        for (t, idx) in indices.iter().enumerate() {
            if let Some(&bad) = idx.iter().find(|&&i| i as usize >= xyz.len()) {
                return Err(Error::invalid(format!(
                    "triangle {t} has vertex index {bad} out of range (vertex_count {})",
                    xyz.len()
                )));
            }
            let tri = Triangle {
                v: idx.map(|i| Vec3::from(xyz[i as usize])),
            };
            // Embree's test is the shim's, whose answers follow Embree's
            // arithmetic wherever it leads.
            if test == TriangleTest::Watertight {
                if let Some(why) = tri.float_range_problem() {
                    return Err(Error::invalid(format!("triangle {t} {why}")));
                }
            }
            new.push(match test {
                // Kept for its id, never hit (Embree keeps such triangles).
                _ if tri.is_degenerate() => Primitive::ZeroArea(Arc::from(tri.v)),
                TriangleTest::Watertight => Primitive::Triangle(tri),
                TriangleTest::Embree => Primitive::Moeller(tri),
            });
        }
        try_reserve(&mut self.prims, new.len(), "the scene's primitives")?;
        self.prims.extend(new);
        Ok(first)
    }

    /// Spheres as (centre, radius); returns the id of the first.
    pub fn add_spheres(&mut self, spheres: &[[f32; 4]]) -> Result<u32> {
        let first = self.next_id(spheres.len())?;
        let mut new = try_vec(spheres.len(), "the spheres")?;
        for (i, s) in spheres.iter().enumerate() {
            if !s.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid(format!(
                    "sphere {i} has a NaN or infinite value ({s:?})"
                )));
            }
            if s[3] <= 0.0 {
                return Err(Error::invalid(format!(
                    "sphere {i} has radius {} (must be > 0)",
                    s[3]
                )));
            }
            new.push(Primitive::Sphere(Sphere {
                center: Vec3::new(s[0], s[1], s[2]),
                radius: s[3],
            }));
        }
        try_reserve(&mut self.prims, new.len(), "the scene's primitives")?;
        self.prims.extend(new);
        Ok(first)
    }

    /// One planar polygon. Three vertices become a triangle (the same
    /// surface, with the watertight test of the meshes). A polygon of zero
    /// area (collinear or coincident vertices: the SPD's own teapot at
    /// size 1 has four) keeps its id and is never hit, as a zero-area
    /// triangle is, so that a scene file's object numbering survives.
    pub fn add_polygon(&mut self, xyz: &[[f32; 3]]) -> Result<u32> {
        let id = self.next_id(1)?;
        let verts: Vec<Vec3> = xyz.iter().map(|p| Vec3::from(*p)).collect();
        let poly =
            Polygon::new(verts.clone()).map_err(|e| Error::invalid(format!("polygon {e}")))?;
        let prim = match poly {
            None => Primitive::ZeroArea(verts.into()),
            Some(_) if verts.len() == 3 => {
                let tri = Triangle {
                    v: [verts[0], verts[1], verts[2]],
                };
                if let Some(why) = tri.float_range_problem() {
                    return Err(Error::invalid(format!("polygon {why}")));
                }
                if tri.is_degenerate() {
                    Primitive::ZeroArea(verts.into())
                } else {
                    Primitive::Triangle(tri)
                }
            }
            Some(poly) => Primitive::Polygon(Arc::new(poly)),
        };
        self.prims.push(prim);
        Ok(id)
    }

    /// How many primitives are of zero area (kept for their ids, never
    /// hit): the report's `n_degenerate`.
    pub fn degenerate_count(&self) -> u64 {
        self.prims.iter().filter(|p| p.never_hit()).count() as u64
    }

    /// Open cones as (base xyz, base radius, apex xyz, apex radius).
    pub fn add_cones(&mut self, cones: &[[f32; 8]]) -> Result<u32> {
        let first = self.next_id(cones.len())?;
        let mut new = try_vec(cones.len(), "the cones")?;
        for (i, c) in cones.iter().enumerate() {
            let cone = Cone {
                base: Vec3::new(c[0], c[1], c[2]),
                base_radius: c[3],
                apex: Vec3::new(c[4], c[5], c[6]),
                apex_radius: c[7],
            };
            if let Some(why) = cone.invalid_reason() {
                return Err(Error::invalid(format!("cone {i} {why}")));
            }
            new.push(Primitive::Cone(cone));
        }
        try_reserve(&mut self.prims, new.len(), "the scene's primitives")?;
        self.prims.extend(new);
        Ok(first)
    }

    /// The application's own objects; their bounds are read now and must be
    /// finite and not empty.
    pub fn add_user(&mut self, geom: Arc<dyn UserGeometry>) -> Result<u32> {
        let count = geom.count();
        let first = self.next_id(count as usize)?;
        for i in 0..count {
            let b = geom.bounds(i);
            if !(b.lo.is_finite() && b.hi.is_finite()) || b.is_empty() {
                return Err(Error::invalid(format!(
                    "user object {i} has invalid bounds (lower {:?}, upper {:?})",
                    b.lo.to_array(),
                    b.hi.to_array()
                )));
            }
        }
        try_reserve(&mut self.prims, count as usize, "the scene's primitives")?;
        self.prims
            .extend((0..count).map(|i| Primitive::User(geom.clone(), i)));
        Ok(first)
    }

    /// Append `other`'s primitives after these, ids following on; returns
    /// the id of the first. Nothing changes on failure.
    pub fn append(&mut self, other: Scene) -> Result<u32> {
        let first = self.next_id(other.prims.len())?;
        try_reserve(&mut self.prims, other.prims.len(), "the scene's primitives")?;
        self.prims.extend(other.prims);
        Ok(first)
    }

    /// A hash of the geometry (kinds, coordinates, ids), naming the scene in
    /// trace files: a trace recorded on another scene is refused.
    pub fn hash(&self) -> u64 {
        let mut h = Xxh3::new();
        let mut put = |xs: &[f32]| {
            for x in xs {
                h.update(&x.to_bits().to_le_bytes());
            }
        };
        for p in &self.prims {
            match p {
                Primitive::Triangle(t) | Primitive::Moeller(t) => {
                    put(&[if matches!(p, Primitive::Triangle(_)) {
                        1.0
                    } else {
                        6.0
                    }]);
                    for v in t.v {
                        put(&v.to_array());
                    }
                }
                Primitive::Sphere(s) => {
                    put(&[2.0, s.center.x, s.center.y, s.center.z, s.radius]);
                }
                Primitive::Polygon(poly) => {
                    put(&[3.0, poly.vertices().len() as f32]);
                    for v in poly.vertices() {
                        put(&v.to_array());
                    }
                }
                Primitive::Cone(c) => put(&[
                    4.0,
                    c.base.x,
                    c.base.y,
                    c.base.z,
                    c.base_radius,
                    c.apex.x,
                    c.apex.y,
                    c.apex.z,
                    c.apex_radius,
                ]),
                Primitive::User(g, i) => {
                    let b = g.bounds(*i);
                    put(&[5.0, *i as f32]);
                    put(&b.lo.to_array());
                    put(&b.hi.to_array());
                }
                Primitive::ZeroArea(v) => {
                    put(&[7.0, v.len() as f32]);
                    for p in v.iter() {
                        put(&p.to_array());
                    }
                }
            }
        }
        h.digest()
    }
}
