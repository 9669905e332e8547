//! What the generators share: the SPD library's matrix conventions and a
//! scene builder that applies the SPD's output rules.
//!
//! The SPD multiplies row vectors by matrices (`p' = p M`, translation in
//! the last row), and its rotation matrices turn counter-clockwise about the
//! axis for a positive angle. The functions here keep that convention and
//! the SPD's order of floating-point operations where it is cheap to do so,
//! so that the generated numbers agree with the SPD's to the last bits and
//! print identically with six significant digits in all but rare cases.

use std::collections::HashMap;

use crate::spd::nff::{
    push_g as format_g_into, Light, Material, NffScene, Object, Shape, View, P3,
};

/// A 4x4 matrix, row major, applied to row vectors.
pub type M4 = [[f64; 4]; 4];

/// The SPD's PI (3.141592653589793, the same double as Rust's).
pub const PI: f64 = std::f64::consts::PI;

/// Index of an axis for [`rotate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

pub fn identity() -> M4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

/// Rotation by `angle` radians about a coordinate axis.
pub fn rotate(axis: Axis, angle: f64) -> M4 {
    let mut m = [[0.0; 4]; 4];
    let (c, s) = (angle.cos(), angle.sin());
    match axis {
        Axis::X => {
            m[0][0] = 1.0;
            m[1][1] = c;
            m[2][2] = c;
            m[1][2] = s;
            m[2][1] = -s;
        }
        Axis::Y => {
            m[1][1] = 1.0;
            m[0][0] = c;
            m[2][2] = c;
            m[2][0] = s;
            m[0][2] = -s;
        }
        Axis::Z => {
            m[2][2] = 1.0;
            m[0][0] = c;
            m[1][1] = c;
            m[0][1] = s;
            m[1][0] = -s;
        }
    }
    m[3][3] = 1.0;
    m
}

/// Rotation by `angle` radians about the unit vector `axis`.
pub fn axis_rotate(axis: P3, angle: f64) -> M4 {
    let (c, s) = (angle.cos(), angle.sin());
    let omc = 1.0 - c;
    let [x, y, z] = axis;
    [
        [
            x * x + (1.0 - x * x) * c,
            x * y * omc + z * s,
            x * z * omc - y * s,
            0.0,
        ],
        [
            x * y * omc - z * s,
            y * y + (1.0 - y * y) * c,
            y * z * omc + x * s,
            0.0,
        ],
        [
            x * z * omc + y * s,
            y * z * omc - x * s,
            z * z + (1.0 - z * z) * c,
            0.0,
        ],
        [0.0, 0.0, 0.0, 1.0],
    ]
}

pub fn translate(v: P3) -> M4 {
    let mut m = identity();
    m[3][0] = v[0];
    m[3][1] = v[1];
    m[3][2] = v[2];
    m
}

pub fn scale(v: P3) -> M4 {
    let mut m = [[0.0; 4]; 4];
    m[0][0] = v[0];
    m[1][1] = v[1];
    m[2][2] = v[2];
    m[3][3] = 1.0;
    m
}

/// `a b`: apply `a` first, then `b` (row vectors).
pub fn mul(a: &M4, b: &M4) -> M4 {
    let mut r = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] + a[i][3] * b[3][j];
        }
    }
    r
}

pub fn transpose(a: &M4) -> M4 {
    let mut r = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            r[j][i] = a[i][j];
        }
    }
    r
}

/// A point through the matrix (translation applied).
pub fn transform_point(v: P3, m: &M4) -> P3 {
    [
        v[0] * m[0][0] + v[1] * m[1][0] + v[2] * m[2][0] + m[3][0],
        v[0] * m[0][1] + v[1] * m[1][1] + v[2] * m[2][1] + m[3][1],
        v[0] * m[0][2] + v[1] * m[1][2] + v[2] * m[2][2] + m[3][2],
    ]
}

/// A direction through the matrix (no translation).
pub fn transform_vector(v: P3, m: &M4) -> P3 {
    [
        v[0] * m[0][0] + v[1] * m[1][0] + v[2] * m[2][0],
        v[0] * m[0][1] + v[1] * m[1][1] + v[2] * m[2][1],
        v[0] * m[0][2] + v[1] * m[1][2] + v[2] * m[2][2],
    ]
}

/// A homogeneous 4-vector through the matrix.
pub fn transform_coord(v: [f64; 4], m: &M4) -> [f64; 4] {
    let mut r = [0.0; 4];
    for (j, r) in r.iter_mut().enumerate() {
        *r = v[0] * m[0][j] + v[1] * m[1][j] + v[2] * m[2][j] + v[3] * m[3][j];
    }
    r
}

pub fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn add(a: P3, b: P3) -> P3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross(a: P3, b: P3) -> P3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Normalises in place like the SPD: divides by the length unless it is
/// zero, and returns the length.
pub fn normalize(v: &mut P3) -> f64 {
    let d = dot(*v, *v).sqrt();
    if d > 0.0 {
        v[0] /= d;
        v[1] /= d;
        v[2] /= d;
    }
    d
}

/// The SPD's conversion of a highlight half-angle (degrees) into the Phong
/// exponent written in `f` lines: 100000 for "no highlight".
pub fn phong_power(angle_deg: f64) -> f64 {
    let a = PI * angle_deg / 180.0;
    if a <= 0.0 {
        100000.0
    } else if a >= PI / 2.0 {
        1.0
    } else {
        0.5f64.ln() / a.cos().ln()
    }
}

/// Collects a generator's output into an [`NffScene`], with the SPD's
/// rules: materials are deduplicated (by their `f` line as printed with
/// six significant digits) and numbered in first-use order, which is what
/// [`crate::spd::nff::parse`] makes of the SPD's file; polygons lose
/// repeated consecutive vertices and vanish below three vertices.
pub struct Builder {
    scene: NffScene,
    pending: Option<Material>,
    current: Option<usize>,
    /// Materials by their `f` line as the SPD prints it.
    index: HashMap<String, usize>,
    /// The same by exact value, to skip printing for repeated surfaces.
    exact: HashMap<[u64; 8], usize>,
}

/// The `f` line of a material, which identifies it the way the SPD's files
/// do: two surfaces that print the same are the same (gears has colours
/// that differ only in the last bits).
fn material_key(m: &Material) -> String {
    let mut k = String::with_capacity(64);
    for v in m.to_array() {
        // +0 and -0 print differently but are the same surface
        format_g_into(&mut k, if v == 0.0 { 0.0 } else { v });
        k.push(' ');
    }
    k
}

impl Builder {
    pub fn new(capacity: usize) -> Self {
        Builder {
            scene: NffScene {
                objects: Vec::with_capacity(capacity),
                ..NffScene::default()
            },
            pending: None,
            current: None,
            index: HashMap::new(),
            exact: HashMap::new(),
        }
    }

    pub fn background(&mut self, c: P3) {
        self.scene.background = c;
    }

    /// The view; the SPD's aspect ratio is always 1 and not part of NFF.
    pub fn view(&mut self, from: P3, at: P3, up: P3, angle: f64, hither: f64, res: [u32; 2]) {
        self.scene.view = Some(View {
            from,
            at,
            up,
            angle,
            hither,
            resolution: res,
        });
    }

    pub fn light(&mut self, pos: P3) {
        self.scene.lights.push(Light { pos, color: None });
    }

    /// The SPD's `lib_output_color` reduced to what NFF keeps: colour,
    /// diffuse and specular (reflection) weights, the highlight half-angle
    /// in degrees (turned into the Phong exponent), transmittance and index
    /// of refraction.
    pub fn surface(&mut self, color: P3, kd: f64, ks: f64, highlight_deg: f64, t: f64, ior: f64) {
        self.pending = Some(Material {
            color,
            kd,
            ks,
            shine: phong_power(highlight_deg),
            t,
            ior,
        });
    }

    fn material(&mut self) -> usize {
        let m = match (self.pending.take(), self.current) {
            (Some(m), _) => m,
            (None, Some(i)) => return i,
            (None, None) => Material::DEFAULT,
        };
        let i = match self.exact.get(&m.key()) {
            Some(&i) => i,
            None => {
                let materials = &mut self.scene.materials;
                let i = *self.index.entry(material_key(&m)).or_insert_with(|| {
                    materials.push(m);
                    materials.len() - 1
                });
                self.exact.insert(m.key(), i);
                i
            }
        };
        self.current = Some(i);
        i
    }

    fn push(&mut self, shape: Shape) {
        let material = self.material();
        self.scene.objects.push(Object { shape, material });
    }

    pub fn sphere(&mut self, center: P3, radius: f64) {
        self.push(Shape::Sphere { center, radius });
    }

    pub fn cone(&mut self, base: P3, base_radius: f64, apex: P3, apex_radius: f64) {
        self.push(Shape::Cone {
            base,
            base_radius,
            apex,
            apex_radius,
        });
    }

    /// A polygon after the SPD's clean-up: a vertex closer than 1e-6 to the
    /// next one (cyclically) is dropped; fewer than three vertices left and
    /// nothing is written.
    pub fn polygon(&mut self, verts: &[P3]) {
        let mut v = verts.to_vec();
        let mut i = 0;
        while i < v.len() {
            let mut d = sub(v[i], v[(i + 1) % v.len()]);
            if normalize(&mut d) < 1.0e-6 {
                v.remove(i);
            } else {
                i += 1;
            }
        }
        if v.len() >= 3 {
            self.push(Shape::Polygon { verts: v });
        }
    }

    /// A triangle with vertex normals, written as it is (the SPD does not
    /// clean patches up).
    pub fn patch(&mut self, verts: &[P3], normals: &[P3]) {
        self.push(Shape::Patch {
            verts: verts.to_vec(),
            normals: normals.to_vec(),
        });
    }

    pub fn finish(self) -> NffScene {
        self.scene
    }
}

/// The UNC sky blue that nine of the ten scenes use as background.
pub const SKY_BLUE: P3 = [0.078, 0.361, 0.753];
