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

    /// Whether a query with this ray is valid: [`Ray::invalid_reason`]
    /// without building its message, every component tested without a
    /// branch, since every query of every mode asks it.
    #[inline(always)]
    pub fn is_valid(&self) -> bool {
        let finite = self.org.x.is_finite()
            & self.org.y.is_finite()
            & self.org.z.is_finite()
            & self.dir.x.is_finite()
            & self.dir.y.is_finite()
            & self.dir.z.is_finite();
        // `tmin <= tmax` is false when either is NaN.
        let nonzero = (self.dir.x != 0.0) | (self.dir.y != 0.0) | (self.dir.z != 0.0);
        finite & (self.tmin <= self.tmax) & nonzero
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_valid_says_what_invalid_reason_says() {
        let vals = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            1e-38,
        ];
        let mut n = 0;
        for &a in &vals {
            for &b in &vals {
                for &t0 in &vals {
                    for &t1 in &vals {
                        let r = Ray::new(Vec3::new(a, 1.0, b), Vec3::new(b, 0.0, a), t0, t1);
                        assert_eq!(r.is_valid(), r.invalid_reason().is_none(), "{r:?}");
                        n += r.is_valid() as u32;
                    }
                }
            }
        }
        assert!(n > 0);
    }
}
