//! From an NFF description to the geometry an RSA is built over, and the
//! lookup of a scene by path or by built-in name.

use std::path::Path;

use crate::error::{Error, Result, Status};
use crate::scene::Scene;

use super::nff::{NffScene, Shape};

/// The geometry of `nff`, object `i` becoming primitive id `i` (a polygon
/// of zero area keeps its id and is never hit, [`Scene::add_polygon`]).
pub fn to_scene(nff: &NffScene) -> Result<Scene> {
    let mut scene = Scene::new();
    let f = |p: &[f64; 3]| p.map(|x| x as f32);
    for (i, obj) in nff.objects.iter().enumerate() {
        let r = match &obj.shape {
            Shape::Sphere { center, radius } => {
                let c = f(center);
                scene.add_spheres(&[[c[0], c[1], c[2], *radius as f32]])
            }
            Shape::Cone {
                base,
                base_radius,
                apex,
                apex_radius,
            } => {
                let (b, a) = (f(base), f(apex));
                scene.add_cones(&[[
                    b[0],
                    b[1],
                    b[2],
                    *base_radius as f32,
                    a[0],
                    a[1],
                    a[2],
                    *apex_radius as f32,
                ]])
            }
            Shape::Polygon { verts } | Shape::Patch { verts, .. } => {
                let v: Vec<[f32; 3]> = verts.iter().map(f).collect();
                scene.add_polygon(&v)
            }
        };
        r.map_err(|e| Error::new(e.status, format!("NFF object {i}: {}", e.message)))?;
    }
    Ok(scene)
}

/// A scene by file path, or by built-in name (`balls4`, `teapot12`, ...)
/// when no such file exists. A built-in scene goes through NFF text first,
/// so it has the six significant digits of the SPD's files and gives the
/// same answers as the file would. A file named `.obj` or `.ply` is a mesh,
/// with the view and light of [`super::from_mesh`].
pub fn load(name_or_path: &str) -> Result<NffScene> {
    let path = Path::new(name_or_path);
    if path.exists() && crate::mesh::file::is_mesh_name(path) {
        return super::from_mesh::scene(&crate::mesh::file::read(path)?);
    }
    if path.exists() {
        return super::nff::read_file(path).map_err(|e| {
            let status = match e {
                super::nff::NffError::Io { .. } => Status::ErrIo,
                _ => Status::ErrParse,
            };
            Error::new(status, e.to_string())
        });
    }
    match super::generate::builtin(name_or_path) {
        Some(Ok(scene)) => super::nff::parse(&super::nff::write(&scene)).map_err(|e| {
            Error::new(
                Status::ErrInternal,
                format!("built-in scene '{name_or_path}' does not read back: {e}"),
            )
        }),
        Some(Err(e)) => Err(Error::invalid(e)),
        None => Err(Error::new(
            Status::ErrIo,
            format!(
                "no file '{name_or_path}', and it is not a built-in scene (a kind of {} with a size factor, e.g. balls4)",
                super::generate::KINDS.join(", ")
            ),
        )),
    }
}
