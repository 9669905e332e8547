//! The eye rays of the SPD testing procedure: one ray through every pixel
//! corner of an N x N image, (N + 1) x (N + 1) rays in all (513 x 513 for
//! the standard 512 x 512), with the reading s = 1 of the NFF `angle`
//! (README section 2): the outermost corner rays lie exactly at +-angle/2.
//! That reading reproduces Havran's UsedIntPrimRay.

use glam::DVec3;

use crate::error::{Error, Result};
use crate::geometry::Ray;
use crate::spd::nff::View;

/// A right-handed camera frame: D = normalize(at - from),
/// R = normalize(D x up), U = R x D.
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    pub eye: DVec3,
    pub dir: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    /// tan(angle / 2), with s = 1.
    pub half_width: f64,
    /// Pixels per side (N); there are N + 1 corner rays per side.
    pub size: u32,
}

impl Camera {
    /// The camera of `view` for an N x N image, or why there is none.
    pub fn new(view: &View, size: u32) -> Result<Camera> {
        if size == 0 {
            return Err(Error::invalid("image size must be at least 1 pixel"));
        }
        let eye = DVec3::from(view.from);
        let d = DVec3::from(view.at) - eye;
        if !(d.length() > 0.0 && d.is_finite()) {
            return Err(Error::invalid(format!(
                "view: 'from' {:?} and 'at' {:?} coincide",
                view.from, view.at
            )));
        }
        let dir = d.normalize();
        let r = dir.cross(DVec3::from(view.up));
        if !(r.length() > 0.0 && r.is_finite()) {
            return Err(Error::invalid(format!(
                "view: 'up' {:?} is parallel to the viewing direction",
                view.up
            )));
        }
        let right = r.normalize();
        let up = right.cross(dir);
        if !(view.angle > 0.0 && view.angle < 180.0) {
            return Err(Error::invalid(format!(
                "view: angle {} is not between 0 and 180 degrees",
                view.angle
            )));
        }
        let half_width = (view.angle.to_radians() / 2.0).tan();
        Ok(Camera {
            eye,
            dir,
            right,
            up,
            half_width,
            size,
        })
    }

    /// Corner rays per side: N + 1.
    pub fn corners(&self) -> u32 {
        self.size + 1
    }

    /// The direction (unit length) through corner `(i, j)`, `j = 0` at the
    /// top: D + t((2i/N) - 1) R + t(1 - 2j/N) U.
    pub fn direction(&self, i: u32, j: u32) -> DVec3 {
        let n = self.size as f64;
        let x = self.half_width * (2.0 * i as f64 / n - 1.0);
        let y = self.half_width * (1.0 - 2.0 * j as f64 / n);
        (self.dir + self.right * x + self.up * y).normalize()
    }

    /// The eye ray through corner `(i, j)`: from the eye, unbounded.
    pub fn ray(&self, i: u32, j: u32) -> Ray {
        Ray::new(
            self.eye.as_vec3(),
            self.direction(i, j).as_vec3(),
            0.0,
            f32::INFINITY,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(angle: f64) -> View {
        View {
            from: [0.0, -5.0, 0.0],
            at: [0.0, 0.0, 0.0],
            up: [0.0, 0.3, 1.0],
            angle,
            hither: 1.0,
            resolution: [512, 512],
        }
    }

    #[test]
    fn frame_is_orthonormal_and_right_handed() {
        let c = Camera::new(&view(45.0), 512).unwrap();
        assert!((c.dir - DVec3::Y).length() < 1e-15);
        assert!((c.right - DVec3::X).length() < 1e-15);
        assert!((c.up - DVec3::Z).length() < 1e-15);
        assert_eq!(c.corners(), 513);
    }

    #[test]
    fn outermost_corners_lie_at_half_the_angle() {
        let c = Camera::new(&view(60.0), 512).unwrap();
        let d = c.direction(0, 0);
        // top left: -R, +U, each at 30 degrees in its plane
        let x = d.dot(c.right) / d.dot(c.dir);
        let y = d.dot(c.up) / d.dot(c.dir);
        assert!((x + 30f64.to_radians().tan()).abs() < 1e-14, "{x}");
        assert!((y - 30f64.to_radians().tan()).abs() < 1e-14, "{y}");
        let centre = c.direction(256, 256);
        assert!((centre - c.dir).length() < 1e-15);
    }

    #[test]
    fn bad_views_are_errors() {
        let mut v = view(45.0);
        v.up = [0.0, 1.0, 0.0];
        assert!(Camera::new(&v, 512).is_err());
        assert!(Camera::new(&view(0.0), 512).is_err());
        assert!(Camera::new(&view(45.0), 0).is_err());
        let mut v = view(45.0);
        v.at = v.from;
        assert!(Camera::new(&v, 512).is_err());
    }
}
