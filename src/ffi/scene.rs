//! `rsa_scene`: building the set of primitives an accel is built over.

use std::ffi::CStr;
use std::os::raw::{c_char, c_void};
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::scene::Scene;

use super::boundary::entry;
use super::handle::{self, Opaque, SCENE_TAG};
use super::types::{rsa_bounds_fn, rsa_intersect_fn, rsa_scene, rsa_status};
use super::user::CallbackGeometry;

impl Opaque for rsa_scene {
    type Inner = Scene;
    const MAGIC: u64 = SCENE_TAG;
    const NAME: &'static str = "rsa_scene";
}

/// A new, empty scene; free it with `rsa_scene_free`.
#[no_mangle]
pub extern "C" fn rsa_scene_new() -> *mut rsa_scene {
    entry!("rsa_scene_new", {
        Ok(handle::into_raw::<rsa_scene>(Scene::new()))
    })
}

/// Free a scene (NULL is a no-op). Accels built from it stay valid.
///
/// # Safety
/// `scene` is NULL or a scene from `rsa_scene_new`, not in use by another
/// call.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_free(scene: *mut rsa_scene) {
    entry!("rsa_scene_free", {
        // SAFETY: the caller passes NULL or a scene handle it no longer uses.
        drop(unsafe { handle::take(scene, "scene") }?);
        Ok(())
    })
}

/// The number of primitives added so far (0, with an error, for a bad
/// handle).
///
/// # Safety
/// `scene` is NULL or a scene from `rsa_scene_new`.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_size(scene: *const rsa_scene) -> usize {
    entry!("rsa_scene_size", {
        // SAFETY: the caller passes NULL or a scene handle.
        Ok(unsafe { handle::borrow(scene, "scene") }?.len())
    })
}

/// Indexed triangles: `xyz` holds 3 floats per vertex, `indices` 3 per
/// triangle. `*first_id` (when not NULL) gets the id of the first triangle.
/// A triangle of zero area (two or three equal vertices, or collinear
/// ones, as at the poles of a UV sphere) is accepted, as Embree accepts
/// it: it keeps its id, is never hit and is counted in the report's
/// `n_degenerate`. A NaN or infinite coordinate (of any vertex, used or
/// not), an index >= `vertex_count`, or a triangle whose intersection
/// test's products leave float's normal range (its edges' cross product,
/// or that times its largest coordinate, outside 1.2e-38..3.4e38) is
/// RSA_ERR_INVALID_ARGUMENT, naming the vertex or triangle, and adds
/// nothing.
///
/// # Safety
/// `scene` is NULL or a scene handle; `xyz` holds `3 * vertex_count`
/// floats, `indices` `3 * triangle_count` integers; `first_id` is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_add_triangles(
    scene: *mut rsa_scene,
    xyz: *const f32,
    vertex_count: usize,
    indices: *const u32,
    triangle_count: usize,
    first_id: *mut u32,
) -> rsa_status {
    entry!("rsa_scene_add_triangles", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        // SAFETY: the caller guarantees the array lengths; `[f32; 3]` and
        // `[u32; 3]` have the alignment of their elements.
        let xyz =
            unsafe { handle::slice(xyz.cast::<[f32; 3]>(), vertex_count, "xyz", "vertex_count") }?;
        // SAFETY: as above.
        let indices = unsafe {
            handle::slice(
                indices.cast::<[u32; 3]>(),
                triangle_count,
                "indices",
                "triangle_count",
            )
        }?;
        let id = scene.add_triangles(xyz, indices)?;
        // SAFETY: the caller passes NULL or a writable `uint32_t`.
        unsafe { handle::write_opt(first_id, id) };
        Ok(rsa_status::RSA_OK)
    })
}

/// Spheres: 4 floats each (cx cy cz radius), radius > 0.
///
/// # Safety
/// `scene` is NULL or a scene handle; `spheres` holds `4 * count` floats;
/// `first_id` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_add_spheres(
    scene: *mut rsa_scene,
    spheres: *const f32,
    count: usize,
    first_id: *mut u32,
) -> rsa_status {
    entry!("rsa_scene_add_spheres", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        // SAFETY: the caller guarantees `4 * count` floats.
        let spheres =
            unsafe { handle::slice(spheres.cast::<[f32; 4]>(), count, "spheres", "count") }?;
        let id = scene.add_spheres(spheres)?;
        // SAFETY: the caller passes NULL or a writable `uint32_t`.
        unsafe { handle::write_opt(first_id, id) };
        Ok(rsa_status::RSA_OK)
    })
}

/// One planar polygon, convex or not, of 3 or more vertices (3 floats
/// each); one id. Inside is by the even-odd rule, so a self-intersecting
/// polygon (a bow tie) is answered as drawn. One of zero area (all
/// vertices collinear or equal) keeps its id, is never hit and is counted
/// in `n_degenerate`. Fewer than 3 vertices, a NaN or infinite coordinate,
/// vertices off one plane, or three vertices beyond a triangle's float
/// range (as in `rsa_scene_add_triangles`) are RSA_ERR_INVALID_ARGUMENT.
///
/// # Safety
/// `scene` is NULL or a scene handle; `xyz` holds `3 * vertex_count`
/// floats; `id` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_add_polygon(
    scene: *mut rsa_scene,
    xyz: *const f32,
    vertex_count: usize,
    id: *mut u32,
) -> rsa_status {
    entry!("rsa_scene_add_polygon", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        // SAFETY: the caller guarantees `3 * vertex_count` floats.
        let xyz =
            unsafe { handle::slice(xyz.cast::<[f32; 3]>(), vertex_count, "xyz", "vertex_count") }?;
        let new = scene.add_polygon(xyz)?;
        // SAFETY: the caller passes NULL or a writable `uint32_t`.
        unsafe { handle::write_opt(id, new) };
        Ok(rsa_status::RSA_OK)
    })
}

/// Open cones (no caps), 8 floats each: base xyz, base radius, apex xyz,
/// apex radius; equal radii give a cylinder. RSA_ERR_INVALID_ARGUMENT,
/// naming the cone: a NaN or infinite value, coincident ends, a negative
/// radius, both radii zero, or an axis shorter than 1e-5 of the cone's
/// largest coordinate or radius (float arithmetic cannot answer such a
/// cone; it is refused rather than answered wrong).
///
/// # Safety
/// `scene` is NULL or a scene handle; `cones` holds `8 * count` floats;
/// `first_id` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_add_cones(
    scene: *mut rsa_scene,
    cones: *const f32,
    count: usize,
    first_id: *mut u32,
) -> rsa_status {
    entry!("rsa_scene_add_cones", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        // SAFETY: the caller guarantees `8 * count` floats.
        let cones = unsafe { handle::slice(cones.cast::<[f32; 8]>(), count, "cones", "count") }?;
        let id = scene.add_cones(cones)?;
        // SAFETY: the caller passes NULL or a writable `uint32_t`.
        unsafe { handle::write_opt(first_id, id) };
        Ok(rsa_status::RSA_OK)
    })
}

/// `count` objects of the application: `bounds` is called once per object
/// now; `intersect` once per intersection test, from any shooting thread.
/// Object `index` (0 .. count-1) gets the id `first_id + index`. The
/// callbacks and `user` must outlive every accel built with them.
///
/// # Safety
/// `scene` is NULL or a scene handle; the callbacks are valid for `user`
/// and safe to call concurrently; `first_id` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_add_user(
    scene: *mut rsa_scene,
    count: usize,
    bounds: rsa_bounds_fn,
    intersect: rsa_intersect_fn,
    user: *mut c_void,
    first_id: *mut u32,
) -> rsa_status {
    entry!("rsa_scene_add_user", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        // SAFETY: the caller guarantees valid callbacks for `user`.
        let geom = unsafe { CallbackGeometry::new(count, bounds, intersect, user) }?;
        let id = scene.add_user(Arc::new(geom))?;
        // SAFETY: the caller passes NULL or a writable `uint32_t`.
        unsafe { handle::write_opt(first_id, id) };
        Ok(rsa_status::RSA_OK)
    })
}

/// Append all the geometry of an NFF file (SPD's format), or of a built-in
/// SPD scene such as "balls4", in the file's order; nothing on failure.
/// The path may name a pipe (a FIFO, `/dev/stdin`); more than 1 GiB of
/// text (`/dev/zero` never ends) is RSA_ERR_IO.
///
/// # Safety
/// `scene` is NULL or a scene handle; `path` is NULL or a NUL-terminated
/// string.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_load_nff(
    scene: *mut rsa_scene,
    path: *const c_char,
) -> rsa_status {
    entry!("rsa_scene_load_nff", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        if path.is_null() {
            return Err(Error::null("path is NULL"));
        }
        // SAFETY: non-NULL, and the caller guarantees a NUL-terminated string.
        let path = unsafe { CStr::from_ptr(path) };
        let path = path
            .to_str()
            .map_err(|_| Error::invalid(format!("path {path:?} is not UTF-8")))?;
        let loaded = load_nff(path)?;
        scene.append(loaded)?;
        Ok(rsa_status::RSA_OK)
    })
}

/// The geometry of an NFF file, or of a built-in SPD scene, by name.
fn load_nff(path: &str) -> Result<Scene> {
    let nff = crate::spd::load::load(path)?;
    crate::spd::load::to_scene(&nff)
}
