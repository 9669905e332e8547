use glam::Vec3;

/// The id of "no object" in hits and traces (`RSA_NO_HIT`).
pub const NO_HIT: u32 = u32::MAX;

/// A ray segment: the points `org + t * dir` for `tmin < t < tmax`.
/// `dir` need not be normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub org: Vec3,
    pub dir: Vec3,
    pub tmin: f32,
    pub tmax: f32,
}

impl Ray {
    pub fn new(org: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> Self {
        Ray {
            org,
            dir,
            tmin,
            tmax,
        }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.org + self.dir * t
    }

    /// Why a query with this ray is invalid (API.md, "Invalid queries"), or
    /// `None` when it is a valid query. An infinite `tmax` is valid.
    pub fn invalid_reason(&self) -> Option<String> {
        let finite = self.org.is_finite() && self.dir.is_finite();
        if !finite {
            return Some(format!(
                "ray has a NaN or infinite component (org {:?}, dir {:?})",
                self.org.to_array(),
                self.dir.to_array()
            ));
        }
        if self.tmin.is_nan() || self.tmax.is_nan() {
            return Some(format!(
                "ray has a NaN tmin or tmax (tmin {}, tmax {})",
                self.tmin, self.tmax
            ));
        }
        if self.tmin > self.tmax {
            return Some(format!(
                "ray has tmin > tmax (tmin {}, tmax {})",
                self.tmin, self.tmax
            ));
        }
        if self.dir == Vec3::ZERO {
            return Some("ray has a zero direction".to_string());
        }
        None
    }
}

/// The answer of a closest-hit query: distance in units of `dir`, the
/// primitive id, the primitive's own parameters and its geometric normal
/// (unnormalised, oriented as the primitive defines it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub id: u32,
    pub u: f32,
    pub v: f32,
    pub normal: Vec3,
}

impl Hit {
    /// The record of a miss, as the ABI fills it.
    pub fn none() -> Self {
        Hit {
            t: f32::INFINITY,
            id: NO_HIT,
            u: 0.0,
            v: 0.0,
            normal: Vec3::ZERO,
        }
    }
}
