//! NFF, the Neutral File Format of the SPD: the scene model, its reader and
//! its writer.
//!
//! Values are kept in `f64` because the generators compute in double and the
//! files carry six significant digits; the geometry becomes `f32` only when it
//! is handed to a [`crate::scene::Scene`].

/// A point or direction in NFF's world coordinates.
pub type P3 = [f64; 3];

/// The `v` entity: the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub from: P3,
    pub at: P3,
    pub up: P3,
    /// Full field of view in degrees.
    pub angle: f64,
    pub hither: f64,
    pub resolution: [u32; 2],
}

/// The `f` entity: the surface of the objects that follow it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub color: P3,
    pub kd: f64,
    pub ks: f64,
    pub shine: f64,
    /// Transmittance: the weight of the refracted ray.
    pub t: f64,
    pub ior: f64,
}

/// The `l` entity: a point light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub pos: P3,
    pub color: Option<P3>,
}

/// One NFF primitive.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `s`: centre and radius.
    Sphere { center: P3, radius: f64 },
    /// `c`: open cone or cylinder from base to apex.
    Cone {
        base: P3,
        base_radius: f64,
        apex: P3,
        apex_radius: f64,
    },
    /// `p`: planar polygon, convex or not.
    Polygon { verts: Vec<P3> },
    /// `pp`: polygon with a normal per vertex.
    Patch { verts: Vec<P3>, normals: Vec<P3> },
}

/// A primitive with the index of its material in [`NffScene::materials`].
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub shape: Shape,
    pub material: usize,
}

/// A whole NFF file. Object `i` becomes primitive id `i` of the scene built
/// from it, so ids in hits index [`NffScene::objects`] directly.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NffScene {
    pub background: P3,
    pub view: Option<View>,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
}
