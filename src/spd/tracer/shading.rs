//! Colour: the SPD's suggestion of a plain Phong model with an ambient term
//! on every object and an intensity of sqrt(L) / (2L) for each of the L
//! lights and for the ambient light; smooth shading of `pp` patches with
//! their interpolated vertex normals. Shading never decides which rays are
//! cast (that is the tracer's job, with the geometric normal).

use glam::DVec3;

use crate::spd::nff::{Material, Shape};

/// The light levels of one scene.
#[derive(Debug, Clone, Copy)]
pub struct Lighting {
    /// Intensity of each point light and of the ambient light.
    pub intensity: f64,
}

impl Lighting {
    /// sqrt(L) / (2L) for L lights (1/2 when there are none, which only
    /// the ambient term then uses).
    pub fn new(lights: usize) -> Lighting {
        let l = lights.max(1) as f64;
        Lighting {
            intensity: l.sqrt() / (2.0 * l),
        }
    }

    /// The ambient term of a surface.
    pub fn ambient(&self, m: &Material) -> DVec3 {
        DVec3::from(m.color) * (m.kd * self.intensity)
    }

    /// The diffuse and highlight terms of one unblocked light: `n` the
    /// shading normal turned towards the viewer, `to_light` and `to_eye`
    /// unit vectors from the surface point.
    pub fn direct(&self, m: &Material, n: DVec3, to_light: DVec3, to_eye: DVec3) -> DVec3 {
        let cos = n.dot(to_light);
        if cos <= 0.0 {
            return DVec3::ZERO;
        }
        let diffuse = DVec3::from(m.color) * (m.kd * cos);
        let mut c = diffuse;
        if m.ks > 0.0 {
            let r = n * (2.0 * cos) - to_light;
            let rv = r.dot(to_eye);
            if rv > 0.0 {
                c += DVec3::splat(m.ks * rv.powf(m.shine.max(0.0)));
            }
        }
        c * self.intensity
    }
}

/// The shading normal of `shape` at `p` (unit length): the interpolated
/// vertex normal of a patch (barycentric over its first three vertices,
/// the SPD's patches being triangles), else `geometric`. Oriented like
/// `geometric`.
pub fn shading_normal(shape: &Shape, p: DVec3, geometric: DVec3) -> DVec3 {
    let Shape::Patch { verts, normals } = shape else {
        return geometric;
    };
    if verts.len() < 3 || normals.len() < 3 {
        return geometric;
    }
    let [a, b, c] = [0, 1, 2].map(|i| DVec3::from(verts[i]));
    let (e1, e2, ep) = (b - a, c - a, p - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (dp1, dp2) = (ep.dot(e1), ep.dot(e2));
    let den = d11 * d22 - d12 * d12;
    if den.is_nan() || den <= 0.0 {
        return geometric;
    }
    let v = (d22 * dp1 - d12 * dp2) / den;
    let w = (d11 * dp2 - d12 * dp1) / den;
    let u = 1.0 - v - w;
    let n = DVec3::from(normals[0]) * u + DVec3::from(normals[1]) * v + DVec3::from(normals[2]) * w;
    let len = n.length();
    if !(len > 0.0 && len.is_finite()) {
        return geometric;
    }
    let n = n / len;
    if n.dot(geometric) < 0.0 {
        -n
    } else {
        n
    }
}

/// A colour as 8 bits per channel: clamped to [0, 1], rounded.
pub fn to_rgb8(c: DVec3) -> [u8; 3] {
    c.to_array()
        .map(|x| (x.clamp(0.0, 1.0) * 255.0 + 0.5).floor() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intensity_per_light() {
        assert!((Lighting::new(1).intensity - 0.5).abs() < 1e-15);
        assert!((Lighting::new(4).intensity - 0.25).abs() < 1e-15);
        assert!((Lighting::new(0).intensity - 0.5).abs() < 1e-15);
    }

    #[test]
    fn patch_normals_interpolate() {
        let shape = Shape::Patch {
            verts: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            normals: vec![[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        };
        let g = DVec3::Z;
        let n = shading_normal(&shape, DVec3::new(0.0, 0.0, 0.0), g);
        assert!((n - DVec3::Z).length() < 1e-15);
        let n = shading_normal(&shape, DVec3::new(0.5, 0.0, 0.0), g);
        assert!((n - DVec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-15);
        // a sphere keeps the geometric normal
        let s = Shape::Sphere {
            center: [0.0; 3],
            radius: 1.0,
        };
        assert_eq!(shading_normal(&s, DVec3::ZERO, g), g);
    }

    #[test]
    fn bytes() {
        assert_eq!(to_rgb8(DVec3::new(-1.0, 0.5, 2.0)), [0, 128, 255]);
    }
}
