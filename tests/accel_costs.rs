//! What an accel costs beside its answers: `rsa_accel_memory`, the bytes
//! of every RSA's structure (Embree's by its device's memory monitor),
//! checked against what each structure must at least hold for the mesh it
//! was built over; and `clock=off`, the run option that spares a call the
//! in-library clock's reads.

use std::ffi::CString;
use std::ptr::null_mut;

use rsa::ffi::*;

/// A grid of `n` x `n` quads in the plane z = 0, as 2 n^2 triangles.
fn sheet(n: u32) -> *mut rsa_scene {
    let mut xyz = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            xyz.extend_from_slice(&[i as f32, j as f32, ((i * 7 + j * 3) % 5) as f32 * 0.1]);
        }
    }
    let mut idx = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            idx.extend_from_slice(&[a, a + 1, a + n + 2, a, a + n + 2, a + n + 1]);
        }
    }
    let s = rsa_scene_new();
    // SAFETY: a live scene, `xyz` of (n+1)^2 vertices and `idx` of 2 n^2
    // triangles.
    let st = unsafe {
        rsa_scene_add_triangles(
            s,
            xyz.as_ptr(),
            xyz.len() / 3,
            idx.as_ptr(),
            idx.len() / 3,
            null_mut(),
        )
    };
    assert_eq!(st, rsa_status::RSA_OK);
    s
}

fn bytes_of(scene: *const rsa_scene, accel: &str) -> Option<usize> {
    let name = CString::new(accel).unwrap();
    let mut a: *mut rsa_accel = null_mut();
    // SAFETY: a live scene, a C string and a writable out pointer.
    let st = unsafe { rsa_build(scene, name.as_ptr(), &mut a) };
    if st == rsa_status::RSA_ERR_UNAVAILABLE && accel.starts_with("embree") {
        return None;
    }
    assert_eq!(st, rsa_status::RSA_OK, "{accel}");
    let mut bytes = usize::MAX;
    // SAFETY: a live accel and a writable size.
    assert_eq!(
        unsafe { rsa_accel_memory(a, &mut bytes) },
        rsa_status::RSA_OK
    );
    // SAFETY: the accel from rsa_build, freed once.
    unsafe { rsa_free(a) };
    Some(bytes)
}

#[test]
fn every_structure_holds_at_least_what_its_mesh_needs() {
    let scene = sheet(40);
    let n = 2 * 40 * 40;
    // The bvh's leaf blocks copy the triangles' vertices (36 bytes each);
    // the kd-tree and the grid hold at least one 4-byte reference per
    // triangle; Embree's leaves hold at least three indices (12 bytes).
    for (accel, least) in [
        ("bvh", 36 * n),
        ("kdtree", 4 * n),
        ("grid", 4 * n),
        ("embree", 12 * n),
    ] {
        let Some(b) = bytes_of(scene, accel) else {
            eprintln!("skipped embree: libembree3 is not installed");
            continue;
        };
        assert!(b >= least, "{accel}: {b} bytes for {n} triangles");
        assert!(b < 2_000 * n, "{accel}: {b} bytes for {n} triangles");
    }
    assert_eq!(bytes_of(scene, "naive"), Some(0));
    // SAFETY: the scene from rsa_scene_new, freed once.
    unsafe { rsa_scene_free(scene) };
}

#[test]
fn a_bigger_mesh_takes_more_bytes() {
    let (small, big) = (sheet(10), sheet(40));
    for accel in ["bvh", "kdtree", "embree"] {
        if let (Some(a), Some(b)) = (bytes_of(small, accel), bytes_of(big, accel)) {
            assert!(
                b > 4 * a,
                "{accel}: {a} bytes for 200 triangles, {b} for 3200"
            );
        }
    }
    // SAFETY: the scenes from rsa_scene_new, each freed once.
    unsafe {
        rsa_scene_free(small);
        rsa_scene_free(big);
    }
}

#[test]
fn null_arguments_are_errors() {
    let mut bytes = 7usize;
    // SAFETY: NULL handles are allowed and refused.
    unsafe {
        assert_eq!(
            rsa_accel_memory(null_mut(), &mut bytes),
            rsa_status::RSA_ERR_NULL
        );
        assert_eq!(bytes, 0, "*bytes is 0 on failure");
        assert_eq!(
            rsa_accel_memory(null_mut(), null_mut()),
            rsa_status::RSA_ERR_NULL
        );
    }
}

/// The in-library clock's `t_inside`, and the accel string, of a run of
/// `n` queries with `accel`.
fn timed_run(accel: &str, n: usize) -> (f64, String) {
    let scene = sheet(10);
    let name = CString::new(accel).unwrap();
    let mut a: *mut rsa_accel = null_mut();
    // SAFETY: a live scene, a C string and a writable out pointer.
    assert_eq!(
        unsafe { rsa_build(scene, name.as_ptr(), &mut a) },
        rsa_status::RSA_OK
    );
    let ray = rsa_ray {
        org: [5.3, 5.1, 4.0],
        tmin: 0.0,
        dir: [0.0, 0.0, -1.0],
        tmax: f32::INFINITY,
    };
    let mut hit = std::mem::MaybeUninit::<rsa_hit>::uninit();
    for _ in 0..n {
        // SAFETY: a live accel, a ray and a writable hit.
        assert!(unsafe { rsa_shoot(a, &ray, hit.as_mut_ptr()) });
    }
    let mut buf = vec![0u8; 1 << 16];
    let mut written = 0usize;
    // SAFETY: a live accel and a buffer of `buf.len()` bytes.
    let st = unsafe { rsa_report_json(a, buf.as_mut_ptr().cast(), buf.len(), &mut written) };
    assert_eq!(st, rsa_status::RSA_OK);
    let json: serde_json::Value = serde_json::from_slice(&buf[..written]).unwrap();
    // SAFETY: the accel and scene made above, each freed once.
    unsafe {
        rsa_free(a);
        rsa_scene_free(scene);
    }
    (
        json["t_inside"].as_f64().unwrap(),
        json["accel"].as_str().unwrap().to_string(),
    )
}

#[test]
fn clock_off_times_nothing_and_says_so() {
    let (on, on_name) = timed_run("bvh", 2000);
    assert!(on > 0.0, "t_inside {on} with the clock on");
    assert!(!on_name.contains("clock"), "{on_name}");
    let (off, off_name) = timed_run("bvh;clock=off", 2000);
    assert_eq!(off, 0.0);
    assert!(off_name.ends_with(";clock=off"), "{off_name}");
}
