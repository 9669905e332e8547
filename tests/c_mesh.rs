//! The mesh entry points of the C ABI driven from Rust, as a C program
//! would call them: `rsa_scene_load_mesh` on OBJ and PLY files good and
//! bad, and `rsa_scene_triangles` / `rsa_scene_spheres` with NULL
//! pointers, small capacities and the round trip of the counts.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use rsa::ffi::*;
use rsa::mesh::{file, generate};

fn last_error() -> String {
    // SAFETY: a NUL-terminated string valid until the next failing call.
    unsafe { CStr::from_ptr(rsa_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[track_caller]
fn assert_error(function: &str, words: &[&str]) {
    let e = last_error();
    assert!(e.starts_with(&format!("{function}: ")), "{e:?}");
    for w in words {
        assert!(e.contains(w), "message {e:?} does not mention {w:?}");
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("c_mesh");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// `rsa_scene_load_mesh(scene, path, &first)`.
fn load(scene: *mut rsa_scene, path: &Path) -> Result<u32, rsa_status> {
    let c = CString::new(path.to_str().unwrap()).unwrap();
    let mut first = 12345;
    // SAFETY: a live scene, a C string, a writable id.
    let st = unsafe { rsa_scene_load_mesh(scene, c.as_ptr(), &mut first) };
    if st == rsa_status::RSA_OK {
        Ok(first)
    } else {
        assert_eq!(first, 12345, "a failed load writes no id");
        Err(st)
    }
}

fn size(scene: *const rsa_scene) -> usize {
    // SAFETY: a live scene.
    unsafe { rsa_scene_size(scene) }
}

/// All the scene's triangles and their ids, through a sizing call first.
fn triangles(scene: *const rsa_scene) -> (Vec<[f32; 9]>, Vec<u32>) {
    let mut n = usize::MAX;
    // SAFETY: a live scene; capacity 0 with NULL arrays; a writable count.
    let st = unsafe { rsa_scene_triangles(scene, null_mut(), null_mut(), 0, &mut n) };
    assert_eq!(st, rsa_status::RSA_OK);
    let mut xyz = vec![[0f32; 9]; n];
    let mut ids = vec![0u32; n];
    let mut again = 0;
    // SAFETY: arrays of `n` triangles and ids.
    let st = unsafe {
        rsa_scene_triangles(
            scene,
            xyz.as_mut_ptr().cast(),
            ids.as_mut_ptr(),
            n,
            &mut again,
        )
    };
    assert_eq!(st, rsa_status::RSA_OK);
    assert_eq!(again, n);
    (xyz, ids)
}

const QUAD_OBJ: &str = "# a quad, then a triangle by relative indices\n\
    v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ng quad\n\
    f 1/1/1 2/1/1 3/1/1 4/1/1\nv 0 0 1\nf -1 -5 -4\n";

#[test]
fn an_obj_quad_and_a_negative_index_load_in_file_order() {
    let p = write("quad.obj", QUAD_OBJ.as_bytes());
    let scene = rsa_scene_new();
    let sphere = [5.0f32, 5.0, 5.0, 1.0];
    // SAFETY: a live scene and one sphere.
    unsafe { rsa_scene_add_spheres(scene, sphere.as_ptr(), 1, null_mut()) };
    assert_eq!(load(scene, &p), Ok(1));
    assert_eq!(size(scene), 4);
    let (xyz, ids) = triangles(scene);
    assert_eq!(ids, [1, 2, 3]);
    assert_eq!(xyz[0], [0., 0., 0., 1., 0., 0., 1., 1., 0.]);
    assert_eq!(xyz[1], [0., 0., 0., 1., 1., 0., 0., 1., 0.]);
    assert_eq!(xyz[2], [0., 0., 1., 0., 0., 0., 1., 0., 0.]);
    // `first` may be NULL; ids go on.
    let c = CString::new(p.to_str().unwrap()).unwrap();
    // SAFETY: a live scene and a C string.
    let st = unsafe { rsa_scene_load_mesh(scene, c.as_ptr(), null_mut()) };
    assert_eq!(st, rsa_status::RSA_OK);
    assert_eq!(size(scene), 7);
    // SAFETY: a live scene.
    unsafe { rsa_scene_free(scene) };
}

#[test]
fn a_binary_ply_loads_and_is_shot() {
    let m = generate::generate("sphere", 5_000, 3).unwrap();
    let p = tmp("sphere.ply");
    file::write(&m, &p).unwrap();
    let scene = rsa_scene_new();
    assert_eq!(load(scene, &p), Ok(0));
    assert_eq!(size(scene), m.triangles.len());
    let (xyz, ids) = triangles(scene);
    assert_eq!(ids, (0..m.triangles.len() as u32).collect::<Vec<_>>());
    for (got, t) in xyz.iter().zip(&m.triangles) {
        let want: Vec<f32> = t.iter().flat_map(|&i| m.vertices[i as usize]).collect();
        assert_eq!(&got[..], &want[..]);
    }
    let mut accel = null_mut();
    // SAFETY: a live scene, a writable out pointer.
    assert_eq!(
        unsafe { rsa_build(scene, null(), &mut accel) },
        rsa_status::RSA_OK
    );
    let ray = rsa_ray {
        org: [0.0, 0.0, -5.0],
        tmin: 0.0,
        dir: [0.0, 0.0, 1.0],
        tmax: f32::INFINITY,
    };
    let mut hit = rsa_hit {
        t: 0.0,
        id: 0,
        u: 0.0,
        v: 0.0,
        normal: [0.0; 3],
    };
    // SAFETY: a live accel, a ray and a writable hit.
    assert!(unsafe { rsa_shoot(accel, &ray, &mut hit) });
    assert!((hit.id as usize) < m.triangles.len());
    assert!(hit.t > 3.5 && hit.t < 4.5, "{}", hit.t);
    // SAFETY: live handles, each freed once.
    unsafe {
        rsa_free(accel);
        rsa_scene_free(scene);
    }
}

#[test]
fn bad_files_add_nothing_and_name_the_file_and_the_problem() {
    let good = {
        let mut out = Vec::new();
        let m = generate::generate("soup", 100, 1).unwrap();
        rsa::mesh::ply::write(&m, &mut out).unwrap();
        out
    };
    let cases: Vec<(PathBuf, rsa_status, Vec<&str>)> = vec![
        (
            write("truncated.ply", &good[..good.len() - 5]),
            rsa_status::RSA_ERR_PARSE,
            vec!["truncated.ply", "face 99 (of 100)", "truncated"],
        ),
        (
            write(
                "range.obj",
                b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
            ),
            rsa_status::RSA_ERR_PARSE,
            vec!["range.obj:5:", "vertex index 4 out of range"],
        ),
        (
            write("nan.obj", b"v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n"),
            rsa_status::RSA_ERR_INVALID_ARGUMENT,
            vec!["nan.obj", "vertex 1 is NaN or infinite"],
        ),
        (
            write("mesh.stl", b"solid x\n"),
            rsa_status::RSA_ERR_PARSE,
            vec!["mesh.stl", "not a PLY file"],
        ),
        (
            tmp("missing.ply"),
            rsa_status::RSA_ERR_IO,
            vec!["missing.ply", "cannot read"],
        ),
    ];
    let scene = rsa_scene_new();
    let tri = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.];
    // SAFETY: a live scene, 3 vertices and one triangle.
    unsafe {
        rsa_scene_add_triangles(scene, tri.as_ptr(), 3, [0u32, 1, 2].as_ptr(), 1, null_mut())
    };
    for (path, status, words) in &cases {
        assert_eq!(load(scene, path), Err(*status), "{}", path.display());
        assert_error("rsa_scene_load_mesh", words);
        assert_eq!(size(scene), 1, "{}", path.display());
    }
    // The next load's ids follow on from what is there.
    let p = write("one.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert_eq!(load(scene, &p), Ok(1));
    // SAFETY: NULL handles and paths are refused.
    unsafe {
        let c = CString::new(p.to_str().unwrap()).unwrap();
        assert_eq!(
            rsa_scene_load_mesh(null_mut(), c.as_ptr(), null_mut()),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_load_mesh", &["scene is NULL"]);
        assert_eq!(
            rsa_scene_load_mesh(scene, null(), null_mut()),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_load_mesh", &["path is NULL"]);
        rsa_scene_free(scene);
    }
}

/// A scene of a triangle (0), a sphere (1), a square polygon (2, two
/// triangles), a sphere (3) and a zero-area triangle (4).
fn mixed() -> *mut rsa_scene {
    let scene = rsa_scene_new();
    let v = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.];
    let square = [0f32, 0., 2., 2., 0., 2., 2., 2., 2., 0., 2., 2.];
    // SAFETY: a live scene and arrays of the lengths given.
    unsafe {
        rsa_scene_add_triangles(scene, v.as_ptr(), 3, [0u32, 1, 2].as_ptr(), 1, null_mut());
        rsa_scene_add_spheres(scene, [1f32, 2., 3., 0.5].as_ptr(), 1, null_mut());
        rsa_scene_add_polygon(scene, square.as_ptr(), 4, null_mut());
        rsa_scene_add_spheres(scene, [4f32, 5., 6., 0.25].as_ptr(), 1, null_mut());
        rsa_scene_add_triangles(scene, v.as_ptr(), 3, [0u32, 1, 1].as_ptr(), 1, null_mut());
    }
    scene
}

#[test]
fn triangles_and_spheres_come_out_in_id_order_within_capacity() {
    let scene = mixed();
    let (xyz, ids) = triangles(scene);
    assert_eq!(ids, [0, 2, 2, 4]);
    assert_eq!(
        xyz[3],
        [0., 0., 0., 1., 0., 0., 1., 0., 0.],
        "zero area kept"
    );
    // A capacity of 1 writes one and counts them all; the rest is untouched.
    let mut some = [[-1f32; 9]; 2];
    let mut some_ids = [99u32; 2];
    let mut n = 0;
    // SAFETY: arrays of 2, capacity 1.
    let st = unsafe {
        rsa_scene_triangles(
            scene,
            some.as_mut_ptr().cast(),
            some_ids.as_mut_ptr(),
            1,
            &mut n,
        )
    };
    assert_eq!((st, n), (rsa_status::RSA_OK, 4));
    assert_eq!((some[0], some_ids[0]), (xyz[0], 0));
    assert_eq!((some[1], some_ids[1]), ([-1.0; 9], 99));
    // ids may be NULL.
    // SAFETY: an array of 2 triangles.
    let st = unsafe { rsa_scene_triangles(scene, some.as_mut_ptr().cast(), null_mut(), 2, &mut n) };
    assert_eq!((st, n), (rsa_status::RSA_OK, 4));
    assert_eq!(some[1], xyz[1]);

    let mut s = [[0f32; 4]; 2];
    let mut s_ids = [0u32; 2];
    // SAFETY: arrays of 2 spheres.
    let st =
        unsafe { rsa_scene_spheres(scene, s.as_mut_ptr().cast(), s_ids.as_mut_ptr(), 2, &mut n) };
    assert_eq!((st, n), (rsa_status::RSA_OK, 2));
    assert_eq!(s, [[1., 2., 3., 0.5], [4., 5., 6., 0.25]]);
    assert_eq!(s_ids, [1, 3]);
    // SAFETY: capacity 0, NULL arrays.
    let st = unsafe { rsa_scene_spheres(scene, null_mut(), null_mut(), 0, &mut n) };
    assert_eq!((st, n), (rsa_status::RSA_OK, 2));
    // SAFETY: a live scene.
    unsafe { rsa_scene_free(scene) };
}

#[test]
fn null_arguments_of_the_exports_are_errors() {
    let scene = mixed();
    let mut n = 7usize;
    let mut buf = [0f32; 9];
    // SAFETY: every pointer is NULL or valid for what it is given as.
    unsafe {
        assert_eq!(
            rsa_scene_triangles(null(), null_mut(), null_mut(), 0, &mut n),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_triangles", &["scene is NULL"]);
        assert_eq!(
            rsa_scene_triangles(scene, null_mut(), null_mut(), 3, &mut n),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_triangles", &["xyz is NULL", "capacity 3"]);
        assert_eq!(
            rsa_scene_triangles(scene, buf.as_mut_ptr(), null_mut(), 1, null_mut()),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_triangles", &["count is NULL"]);
        assert_eq!(
            rsa_scene_spheres(scene, null_mut(), null_mut(), 2, &mut n),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_spheres", &["cxyzr is NULL"]);
        assert_eq!(
            rsa_scene_spheres(scene, null_mut(), null_mut(), 0, null_mut()),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_spheres", &["count is NULL"]);
        let misaligned = (buf.as_mut_ptr() as *mut u8).add(1).cast::<f32>();
        assert_eq!(
            rsa_scene_triangles(scene, misaligned, null_mut(), 1, &mut n),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        assert_error("rsa_scene_triangles", &["not aligned"]);
        assert_eq!(n, 7, "a failed call writes no count");
        rsa_scene_free(scene);
    }
}
