//! The application's own objects: the C callbacks and their `user` pointer
//! behind [`UserGeometry`].

use std::os::raw::{c_int, c_void};

use crate::error::{Error, Result};
use crate::geometry::user::UserGeometry;
use crate::geometry::{Aabb, Hit, Ray, Vec3};

use super::types::{rsa_bounds_fn, rsa_hit, rsa_intersect_fn, rsa_ray};

type IntersectFn = unsafe extern "C" fn(*mut c_void, u32, *const rsa_ray, *mut rsa_hit) -> c_int;

/// `count` objects of the application, their bounds read once when added.
pub(crate) struct CallbackGeometry {
    bounds: Vec<Aabb>,
    intersect: IntersectFn,
    user: *mut c_void,
}

// SAFETY: API.md makes the application responsible for callbacks (and
// whatever `user` points to) that are safe to call from any thread that
// shoots, concurrently; the library never dereferences `user` itself.
unsafe impl Send for CallbackGeometry {}
// SAFETY: as for `Send`: `intersect` is called through `&self` from any
// number of shooting threads at once, which the API allows.
unsafe impl Sync for CallbackGeometry {}

impl CallbackGeometry {
    /// Wrap the callbacks, calling `bounds` once for each object now.
    ///
    /// # Safety
    /// The callbacks are valid C functions for `user` and `count` objects,
    /// and stay valid as long as any accel built with them.
    pub(crate) unsafe fn new(
        count: usize,
        bounds: rsa_bounds_fn,
        intersect: rsa_intersect_fn,
        user: *mut c_void,
    ) -> Result<CallbackGeometry> {
        let bounds = bounds.ok_or_else(|| Error::null("bounds is NULL"))?;
        let intersect = intersect.ok_or_else(|| Error::null("intersect is NULL"))?;
        let count = u32::try_from(count)
            .map_err(|_| Error::invalid(format!("count {count} is more than 2^32 - 1 objects")))?;
        let boxes = (0..count)
            .map(|i| {
                // An object whose callback fills nothing has NaN bounds,
                // which the scene refuses, naming it.
                let mut lo = [f32::NAN; 3];
                let mut hi = [f32::NAN; 3];
                // SAFETY: the caller guarantees `bounds` is a valid callback
                // for `user`; it gets two arrays of 3 writable floats.
                unsafe { bounds(user, i, lo.as_mut_ptr(), hi.as_mut_ptr()) };
                Aabb::new(Vec3::from(lo), Vec3::from(hi))
            })
            .collect();
        Ok(CallbackGeometry {
            bounds: boxes,
            intersect,
            user,
        })
    }
}

impl UserGeometry for CallbackGeometry {
    fn count(&self) -> u32 {
        self.bounds.len() as u32
    }

    fn bounds(&self, index: u32) -> Aabb {
        self.bounds[index as usize]
    }

    fn intersect(&self, index: u32, ray: &Ray) -> Option<Hit> {
        let cray = rsa_ray::from(ray);
        let mut chit = rsa_hit::miss();
        // SAFETY: the application guaranteed at add time that `intersect`
        // is valid for `user` while the accel lives; it gets a readable ray
        // and a writable hit, both on this stack frame.
        let hit = unsafe { (self.intersect)(self.user, index, &cray, &mut chit) };
        (hit != 0).then(|| Hit {
            t: chit.t,
            id: index,
            u: chit.u,
            v: chit.v,
            normal: Vec3::from(chit.normal),
        })
    }
}
