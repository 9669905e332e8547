//! Triangle meshes into a scene (`rsa_scene_load_mesh`), and a scene's
//! geometry out again as arrays (`rsa_scene_triangles`,
//! `rsa_scene_spheres`), so that another ray tracer can be handed the
//! very triangles an RSA here is built over.

use std::ffi::{CStr, OsStr};
use std::os::raw::c_char;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh;

use super::boundary::entry;
use super::handle;
use super::types::{rsa_scene, rsa_status};

/// Append the triangles of a mesh file, in file order (a face of more
/// than three vertices becomes a fan from its first vertex, its triangles
/// in order); `*first` (when not NULL) gets the id of the first. The
/// format is told by the content: PLY (ASCII, or binary in either byte
/// order) starts with the line "ply"; anything else is Wavefront OBJ when
/// named `.obj`. Only positions and faces are read: OBJ's texture coordinates,
/// normals, groups and materials and PLY's other properties and elements
/// are read past. On any failure nothing is added and `rsa_last_error()`
/// names the file and the problem: RSA_ERR_IO (unreadable, or more than 4
/// GiB), RSA_ERR_PARSE (malformed or truncated, naming the line, or the
/// PLY element and record; an index out of range), or what
/// `rsa_scene_add_triangles` refuses (NaN or infinite coordinates,
/// triangles beyond float's range). Zero-area triangles are kept, as
/// there.
///
/// # Safety
/// `scene` is NULL or a scene handle; `path` is NULL or a NUL-terminated
/// string; `first` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_load_mesh(
    scene: *mut rsa_scene,
    path: *const c_char,
    first: *mut u32,
) -> rsa_status {
    entry!("rsa_scene_load_mesh", {
        // SAFETY: the caller passes NULL or a scene handle, used by no
        // other call meanwhile.
        let scene = unsafe { handle::borrow_mut(scene, "scene") }?;
        if path.is_null() {
            return Err(Error::null("path is NULL"));
        }
        // SAFETY: non-NULL, and the caller guarantees a NUL-terminated string.
        let path = Path::new(OsStr::from_bytes(
            unsafe { CStr::from_ptr(path) }.to_bytes(),
        ));
        let m = mesh::file::read(path)?;
        let id = m.add_to(scene, &path.display().to_string())?;
        // SAFETY: the caller passes NULL or a writable `uint32_t`.
        unsafe { handle::write_opt(first, id) };
        Ok(rsa_status::RSA_OK)
    })
}

/// The scene's triangles and polygons as triangles, in id order: for each,
/// 9 floats (v0 v1 v2, x y z each) in `xyz` and its primitive id in `ids`
/// (which may be NULL). At most `capacity` are written; `*count` (not
/// NULL) gets how many there are in all, so that a call with `capacity` 0
/// (and `xyz` NULL) sizes the arrays. A polygon comes as the triangles Embree is
/// given of it (ear clipping in its plane), each with the polygon's id;
/// zero-area triangles are included (a zero-area polygon as a fan of
/// them). Spheres (see `rsa_scene_spheres`), cones and user objects are
/// not included.
///
/// # Safety
/// `scene` is NULL or a scene handle; `xyz` is NULL or holds `9 *
/// capacity` writable floats, `ids` NULL or `capacity` writable integers,
/// neither overlapping the other; `count` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_triangles(
    scene: *const rsa_scene,
    xyz: *mut f32,
    ids: *mut u32,
    capacity: usize,
    count: *mut usize,
) -> rsa_status {
    entry!("rsa_scene_triangles", {
        // SAFETY: the caller passes NULL or a scene handle.
        let scene = unsafe { handle::borrow(scene, "scene") }?;
        // SAFETY: the caller guarantees `9 * capacity` writable floats, or
        // NULL; `[f32; 9]` has the alignment of `f32`.
        let xyz =
            unsafe { handle::slice_mut(xyz.cast::<[f32; 9]>(), capacity, "xyz", "capacity") }?;
        // SAFETY: the caller guarantees NULL or `capacity` writable integers
        // apart from `xyz`.
        let mut ids = unsafe { optional(ids, capacity, "ids") }?;
        let count = required(count)?;
        let mut n = 0;
        mesh::export::triangles(scene, |id, t| {
            if n < xyz.len() {
                xyz[n] = [
                    t[0].x, t[0].y, t[0].z, t[1].x, t[1].y, t[1].z, t[2].x, t[2].y, t[2].z,
                ];
                if let Some(ids) = ids.as_deref_mut() {
                    ids[n] = id;
                }
            }
            n += 1;
        });
        // SAFETY: checked non-NULL; the caller guarantees it is writable.
        unsafe { count.write(n) };
        Ok(rsa_status::RSA_OK)
    })
}

/// The scene's spheres in id order, as `rsa_scene_triangles` gives its
/// triangles: 4 floats each (cx cy cz radius) in `cxyzr`, the id in `ids`
/// (which may be NULL), at most `capacity` of them, and `*count` the
/// number there are in all.
///
/// # Safety
/// `scene` is NULL or a scene handle; `cxyzr` is NULL or holds `4 *
/// capacity` writable floats, `ids` NULL or `capacity` writable integers,
/// neither overlapping the other; `count` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rsa_scene_spheres(
    scene: *const rsa_scene,
    cxyzr: *mut f32,
    ids: *mut u32,
    capacity: usize,
    count: *mut usize,
) -> rsa_status {
    entry!("rsa_scene_spheres", {
        // SAFETY: the caller passes NULL or a scene handle.
        let scene = unsafe { handle::borrow(scene, "scene") }?;
        // SAFETY: the caller guarantees `4 * capacity` writable floats, or
        // NULL; `[f32; 4]` has the alignment of `f32`.
        let out =
            unsafe { handle::slice_mut(cxyzr.cast::<[f32; 4]>(), capacity, "cxyzr", "capacity") }?;
        // SAFETY: the caller guarantees NULL or `capacity` writable integers
        // apart from `cxyzr`.
        let mut ids = unsafe { optional(ids, capacity, "ids") }?;
        let count = required(count)?;
        let mut n = 0;
        mesh::export::spheres(scene, |id, s| {
            if n < out.len() {
                out[n] = s;
                if let Some(ids) = ids.as_deref_mut() {
                    ids[n] = id;
                }
            }
            n += 1;
        });
        // SAFETY: checked non-NULL; the caller guarantees it is writable.
        unsafe { count.write(n) };
        Ok(rsa_status::RSA_OK)
    })
}

/// `ids[0 .. capacity]`, or `None` for NULL.
///
/// # Safety
/// As [`handle::slice_mut`].
unsafe fn optional<'a>(ids: *mut u32, capacity: usize, arg: &str) -> Result<Option<&'a mut [u32]>> {
    if ids.is_null() {
        return Ok(None);
    }
    // SAFETY: forwarded to the caller.
    unsafe { handle::slice_mut(ids, capacity, arg, "capacity") }.map(Some)
}

/// The out-parameter `count`, which must not be NULL.
fn required(count: *mut usize) -> Result<*mut usize> {
    if count.is_null() {
        return Err(Error::null("count is NULL"));
    }
    Ok(count)
}
