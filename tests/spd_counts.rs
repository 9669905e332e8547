//! The SPD generators at every size factor from 1 up to the Table 1 size
//! of each scene type: the objects of each NFF type (`s`, `c`, `p`, `pp`)
//! follow the count formulas of the SPD folder's README (section 4,
//! "count by size n", restated here on their own rather than taken from
//! `generate::expected_count`), the file reads back with those counts,
//! and `rsa_scene_load_nff` through the C ABI loads exactly that many
//! primitives.
//!
//! The SPD's teapot at size 1 writes triangles whose three vertices are
//! collinear (zero area). The scene keeps them, as every zero-area
//! triangle or polygon, so they keep the file's numbering, and no ray
//! hits them: the test finds them on its own and checks both.

mod common;

use std::ffi::{CStr, CString};

use rsa::ffi::*;
use rsa::spd::generate::{self, KINDS};
use rsa::spd::nff::{self, NffScene, Shape, ShapeCounts};

/// The README's formulas: objects of each type at size n.
fn formula(kind: &str, n: u64) -> ShapeCounts {
    let c = |spheres, cones, polygons, patches| ShapeCounts {
        spheres,
        cones,
        polygons,
        patches,
    };
    match kind {
        // spheres (9^(n+1) - 1) / 8, plus 1 square
        "balls" => c((9u64.pow(n as u32 + 1) - 1) / 8, 0, 1, 0),
        // n^3 gears x (2 faces + 144 quads) + 1
        "gears" => c(0, 0, 146 * n.pow(3) + 1, 0),
        // (8^n - 1) / 7 jacks, each 3 cylinders + 6 spheres
        "jacks" => {
            let j = (8u64.pow(n as u32) - 1) / 7;
            c(6 * j, 3 * j, 0, 0)
        }
        // (n+1)^3 spheres + 3 n (n+1)^2 cylinders
        "lattice" => c((n + 1).pow(3), 3 * n * (n + 1).pow(2), 0, 0),
        // 2 x 4^n triangles + 4 spheres
        "mount" => c(4, 0, 2 * 4u64.pow(n as u32), 0),
        // n(n+1)(2n+1)/6 ring objects x (30 spheres + 30 cylinders) + 1
        "rings" => {
            let r = n * (n + 1) * (2 * n + 1) / 6;
            c(30 * r, 30 * r, 1, 0)
        }
        // a w x w sample grid, w = 2^(n+4); 2 (w-1)^2 triangles
        "sombrero" => {
            let w = 2u64.pow(n as u32 + 4);
            c(0, 0, 2 * (w - 1).pow(2), 0)
        }
        // 64 n^2 - 8 n triangles + n^2 squares
        "teapot" => c(0, 0, n * n, 64 * n * n - 8 * n),
        // 4^n triangles
        "tetra" => c(0, 0, 4u64.pow(n as u32), 0),
        // 2^(n+1) - 1 cones and as many spheres, plus 1 square
        "tree" => {
            let b = 2u64.pow(n as u32 + 1) - 1;
            c(b, b, 1, 0)
        }
        _ => panic!("unknown kind {kind}"),
    }
}

/// The README's table of the Table 1 scenes: s, c, p, pp.
const TABLE1_COUNTS: [(&str, [u64; 4]); 10] = [
    ("balls4", [7381, 0, 1, 0]),
    ("gears4", [0, 0, 9345, 0]),
    ("jacks4", [3510, 1755, 0, 0]),
    ("lattice12", [2197, 6084, 0, 0]),
    ("mount6", [4, 0, 8192, 0]),
    ("rings7", [4200, 4200, 1, 0]),
    ("sombrero2", [0, 0, 7938, 0]),
    ("teapot12", [0, 0, 144, 9120]),
    ("tetra6", [0, 0, 4096, 0]),
    ("tree11", [4095, 4095, 1, 0]),
];

#[test]
fn the_formulas_give_the_readme_table_at_the_table1_sizes() {
    for (name, [s, c, p, pp]) in TABLE1_COUNTS {
        let (kind, n) = generate::parse_name(name).unwrap();
        let f = formula(kind, n.unwrap() as u64);
        assert_eq!(
            [f.spheres, f.cones, f.polygons, f.patches],
            [s, c, p, pp],
            "{name}"
        );
    }
}

/// The ids of the polygons and patches whose vertices, rounded to float
/// as the library stores them, span no area.
fn zero_area_objects(scene: &NffScene) -> Vec<usize> {
    let mut ids = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        let verts = match &o.shape {
            Shape::Polygon { verts } | Shape::Patch { verts, .. } => verts,
            _ => continue,
        };
        let v: Vec<[f64; 3]> = verts.iter().map(|p| p.map(|x| x as f32 as f64)).collect();
        let mut n = [0.0f64; 3];
        for k in 0..v.len() {
            let (a, b) = (v[k], v[(k + 1) % v.len()]);
            n[0] += (a[1] - b[1]) * (a[2] + b[2]);
            n[1] += (a[2] - b[2]) * (a[0] + b[0]);
            n[2] += (a[0] - b[0]) * (a[1] + b[1]);
        }
        if n == [0.0; 3] {
            ids.push(i);
        }
    }
    ids
}

/// Loads `path` through the C ABI: the primitive count, or the message.
/// Each zero-area object of `zero` must be hit by no ray: rays through the
/// middle of the segment its vertices lie on, along the three axes.
fn load_through_the_c_abi(path: &std::path::Path, zero: &[usize]) -> Result<usize, String> {
    let c_path = CString::new(path.to_str().unwrap()).unwrap();
    let back = nff::read_file(path).unwrap();
    // SAFETY: a fresh scene handle, a NUL-terminated path, the accels and
    // the scene freed once; rsa_last_error is read before any other call.
    unsafe {
        let scene = rsa_scene_new();
        assert!(!scene.is_null());
        let st = rsa_scene_load_nff(scene, c_path.as_ptr());
        let r = if st == rsa_status::RSA_OK {
            Ok(rsa_scene_size(scene))
        } else {
            Err(CStr::from_ptr(rsa_last_error())
                .to_string_lossy()
                .into_owned())
        };
        if r.is_ok() && !zero.is_empty() {
            for accel in ["naive", "grid", "kdtree", "bvh"] {
                let name = CString::new(accel).unwrap();
                let mut a = std::ptr::null_mut();
                assert_eq!(rsa_build(scene, name.as_ptr(), &mut a), rsa_status::RSA_OK);
                for &i in zero {
                    let (Shape::Polygon { verts } | Shape::Patch { verts, .. }) =
                        &back.objects[i].shape
                    else {
                        unreachable!("zero-area objects are polygons")
                    };
                    let n = verts.len() as f64;
                    let mid =
                        [0, 1, 2].map(|k| (verts.iter().map(|v| v[k]).sum::<f64>() / n) as f32);
                    for axis in 0..3 {
                        for sign in [-1.0f32, 1.0] {
                            let mut dir = [0.0f32; 3];
                            dir[axis] = sign;
                            let mut org = mid;
                            org[axis] -= sign;
                            let ray = rsa_ray {
                                org,
                                tmin: 0.0,
                                dir,
                                tmax: 2.0,
                            };
                            let mut hit = std::mem::zeroed::<rsa_hit>();
                            if rsa_shoot(a, &ray, &mut hit) {
                                assert_ne!(hit.id as usize, i, "{accel} hit placeholder {i}");
                            }
                        }
                    }
                }
                rsa_free(a);
            }
        }
        rsa_scene_free(scene);
        r
    }
}

#[test]
fn every_size_follows_the_formulas_and_loads_through_the_c_abi() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("spd_counts");
    std::fs::create_dir_all(&dir).unwrap();
    let mut checked = 0;
    let mut placeholders = Vec::new();
    for kind in KINDS {
        for n in 1..=generate::table1_size(kind) {
            let name = format!("{kind}{n}");
            let want = formula(kind, n as u64);
            let scene = generate::generate(kind, n).unwrap();
            assert_eq!(scene.counts(), want, "{name}: generated");
            let text = nff::write(&scene);
            let path = dir.join(format!("{name}.nff"));
            std::fs::write(&path, &text).unwrap();
            let back = nff::read_file(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(back.counts(), want, "{name}: read back");

            let zero = zero_area_objects(&back);
            match load_through_the_c_abi(&path, &zero) {
                Ok(size) => assert_eq!(size as u64, want.total(), "{name}: rsa_scene_size"),
                Err(e) => panic!("{name}: rsa_scene_load_nff failed: {e}"),
            }
            if !zero.is_empty() {
                placeholders.push(format!("{name} (objects {zero:?})"));
            }
            checked += 1;
        }
    }
    let sizes: u32 = KINDS.iter().map(|k| generate::table1_size(k)).sum();
    assert_eq!(checked, sizes);
    println!(
        "{checked} scenes: counts follow the formulas and load through rsa_scene_load_nff; zero-area placeholders in {placeholders:?}"
    );
}
