//! The application's own primitives. The C callbacks of API.md are wrapped
//! in `ffi/`; Rust users implement the trait directly.

use super::{Aabb, Hit, Ray};

/// A set of `count()` objects owned by the application. `intersect` is one
/// intersection test: it is called only through the counted choke point, so
/// every call is counted (and repeated K times when asked).
pub trait UserGeometry: Send + Sync {
    fn count(&self) -> u32;
    fn bounds(&self, index: u32) -> Aabb;
    /// A hit inside `(ray.tmin, ray.tmax)` with `t`, `u`, `v`, `normal`
    /// filled (the id is set by the library), or `None`.
    fn intersect(&self, index: u32, ray: &Ray) -> Option<Hit>;
}
