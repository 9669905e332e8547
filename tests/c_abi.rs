//! The C ABI driven from Rust, as a C program would call it: every entry
//! point with bad handles and pointers, invalid queries, failed adds, the
//! report's size rules, the report file, and the right ids across kinds.

use std::ffi::{c_void, CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::PathBuf;
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicUsize, Ordering};

use rsa::ffi::*;

mod common;
#[path = "common/schema.rs"]
mod schema;

const INF: f32 = f32::INFINITY;

fn last_error() -> String {
    let p = rsa_last_error();
    assert!(!p.is_null(), "rsa_last_error never returns NULL");
    // SAFETY: a NUL-terminated string valid until the next failing call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// Assert the last error starts with `function: ` and mentions every one of
/// `words`.
#[track_caller]
fn assert_error(function: &str, words: &[&str]) {
    let e = last_error();
    assert!(
        e.starts_with(&format!("{function}: ")),
        "message {e:?} does not start with {function}"
    );
    for w in words {
        assert!(e.contains(w), "message {e:?} does not mention {w:?}");
    }
}

fn ray(org: [f32; 3], dir: [f32; 3]) -> rsa_ray {
    rsa_ray {
        org,
        tmin: 0.0,
        dir,
        tmax: INF,
    }
}

fn blank_hit() -> rsa_hit {
    rsa_hit {
        t: -1.0,
        id: 12345,
        u: 0.0,
        v: 0.0,
        normal: [0.0; 3],
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("c_abi");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn build(scene: *const rsa_scene, accel: &str) -> Result<*mut rsa_accel, rsa_status> {
    let name = CString::new(accel).unwrap();
    let mut out: *mut rsa_accel = null_mut();
    // SAFETY: a live scene, a C string and a writable out pointer.
    let s = unsafe { rsa_build(scene, name.as_ptr(), &mut out) };
    if s == rsa_status::RSA_OK {
        assert!(!out.is_null());
        Ok(out)
    } else {
        assert!(out.is_null(), "a failed rsa_build leaves *out NULL");
        Err(s)
    }
}

/// A live scene of one sphere (id 0) of radius 1 at x = 5.
fn one_sphere() -> *mut rsa_scene {
    let s = rsa_scene_new();
    let sph = [5.0f32, 0.0, 0.0, 1.0];
    // SAFETY: a live scene and a sphere.
    unsafe {
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, null_mut()),
            rsa_status::RSA_OK
        )
    };
    s
}

/// Run test `name` of this executable alone in a child process, with
/// `var` set to `value` (which tells it it is the child): what the library
/// does at the process's exit is seen by the parent.
fn in_child(name: &str, var: &str, value: &std::path::Path) {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", name, "--test-threads=1"])
        .env(var, value)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

fn shoot(accel: *mut rsa_accel, r: &rsa_ray) -> Option<rsa_hit> {
    let mut h = blank_hit();
    // SAFETY: a live accel, a readable ray and a writable hit.
    let hit = unsafe { rsa_shoot(accel, r, &mut h) };
    if hit {
        Some(h)
    } else {
        assert_eq!(h.id, RSA_NO_HIT, "a miss sets hit->id to RSA_NO_HIT");
        None
    }
}

fn report(accel: *mut rsa_accel) -> rsa_output {
    // SAFETY: all-zero is a valid rsa_output.
    let mut out: rsa_output = unsafe { std::mem::zeroed() };
    out.size = std::mem::size_of::<rsa_output>() as u32;
    assert_eq!(
        // SAFETY: a live accel and a whole, writable struct.
        unsafe { rsa_report(accel, &mut out) },
        rsa_status::RSA_OK,
        "{}",
        last_error()
    );
    out
}

fn accel_name(out: &rsa_output) -> String {
    // SAFETY: rsa_report NUL-terminates `accel`.
    unsafe { CStr::from_ptr(out.accel.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn names() -> Vec<String> {
    // SAFETY: NULL with capacity 0 only counts.
    let n = unsafe { rsa_accel_names(null_mut(), 0) };
    let mut v = vec![null::<c_char>(); n];
    // SAFETY: `n` writable slots.
    assert_eq!(unsafe { rsa_accel_names(v.as_mut_ptr(), n) }, n);
    v.iter()
        // SAFETY: static NUL-terminated strings.
        .map(|p| unsafe { CStr::from_ptr(*p) }.to_string_lossy().into_owned())
        .collect()
}

// ---------------------------------------------------------------- user geometry

/// Spheres given by the application: centre and radius in `objs`.
struct UserSpheres {
    objs: Vec<[f32; 4]>,
    bounds_calls: AtomicUsize,
    intersect_calls: AtomicUsize,
}

unsafe extern "C" fn user_bounds(user: *mut c_void, index: u32, lower: *mut f32, upper: *mut f32) {
    // SAFETY: `user` is the `UserSpheres` the test passed, alive for the test.
    let u = unsafe { &*(user as *const UserSpheres) };
    u.bounds_calls.fetch_add(1, Ordering::Relaxed);
    let s = u.objs[index as usize];
    for a in 0..3 {
        // SAFETY: the library passes two arrays of 3 floats.
        unsafe {
            *lower.add(a) = s[a] - s[3];
            *upper.add(a) = s[a] + s[3];
        }
    }
}

unsafe extern "C" fn user_intersect(
    user: *mut c_void,
    index: u32,
    ray: *const rsa_ray,
    hit: *mut rsa_hit,
) -> c_int {
    // SAFETY: as in `user_bounds`; the library passes a readable ray and a
    // writable hit.
    let (u, r) = unsafe { (&*(user as *const UserSpheres), &*ray) };
    u.intersect_calls.fetch_add(1, Ordering::Relaxed);
    let s = u.objs[index as usize];
    let oc = [r.org[0] - s[0], r.org[1] - s[1], r.org[2] - s[2]];
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (a, b, c) = (dot(r.dir, r.dir), dot(oc, r.dir), dot(oc, oc) - s[3] * s[3]);
    let disc = b * b - a * c;
    if disc < 0.0 {
        return 0;
    }
    for t in [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a] {
        if t > r.tmin && t < r.tmax {
            let p = [
                r.org[0] + t * r.dir[0],
                r.org[1] + t * r.dir[1],
                r.org[2] + t * r.dir[2],
            ];
            // SAFETY: see above.
            unsafe {
                (*hit).t = t;
                (*hit).u = 0.25;
                (*hit).v = 0.75;
                (*hit).normal = [p[0] - s[0], p[1] - s[1], p[2] - s[2]];
            }
            return 1;
        }
    }
    0
}

unsafe extern "C" fn bad_bounds(_: *mut c_void, _: u32, lower: *mut f32, upper: *mut f32) {
    // SAFETY: two arrays of 3 floats.
    unsafe {
        *lower = f32::NAN;
        *upper = 1.0;
    }
}

/// One primitive of each kind on the x axis at x = 0, 10, 20, ..., in
/// this order of ids: triangles 0 and 1 (a square in the plane x = 0), a
/// sphere (2) at x = 10, a quad polygon (3) at x = 20, a cone (4) around
/// the x axis from x = 29 to 31, user spheres (5, 6) at x = 40 and 50.
fn kinds_scene(user: &UserSpheres) -> *mut rsa_scene {
    let s = rsa_scene_new();
    let mut id = 999;
    let xyz = [
        0.0f32, -1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0,
    ];
    let idx = [0u32, 1, 2, 0, 2, 3];
    // SAFETY: arrays of the lengths given, a writable id.
    unsafe {
        assert_eq!(
            rsa_scene_add_triangles(s, xyz.as_ptr(), 4, idx.as_ptr(), 2, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 0);
        let sph = [10.0f32, 0.0, 0.0, 1.0];
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 2);
        let quad = [
            20.0f32, -1.0, -1.0, 20.0, 1.0, -1.0, 20.0, 1.0, 1.0, 20.0, -1.0, 1.0,
        ];
        assert_eq!(
            rsa_scene_add_polygon(s, quad.as_ptr(), 4, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 3);
        // A cylinder around the y axis at x = 30: rays along x hit its side.
        let cone = [30.0f32, -1.0, 0.0, 1.0, 30.0, 1.0, 0.0, 1.0];
        assert_eq!(
            rsa_scene_add_cones(s, cone.as_ptr(), 1, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 4);
        let u = user as *const UserSpheres as *mut c_void;
        assert_eq!(
            rsa_scene_add_user(
                s,
                user.objs.len(),
                Some(user_bounds),
                Some(user_intersect),
                u,
                &mut id
            ),
            rsa_status::RSA_OK,
            "{}",
            last_error()
        );
        assert_eq!(id, 5);
        assert_eq!(rsa_scene_size(s), 7);
    }
    s
}

fn user_spheres() -> UserSpheres {
    UserSpheres {
        objs: vec![[40.0, 0.0, 0.0, 1.0], [50.0, 0.0, 0.0, 1.0]],
        bounds_calls: AtomicUsize::new(0),
        intersect_calls: AtomicUsize::new(0),
    }
}

// ---------------------------------------------------------------- tests

#[test]
fn version_is_the_crate_version() {
    let v = rsa_version();
    let want: Vec<u32> = env!("CARGO_PKG_VERSION")
        .split('.')
        .map(|p| p.parse().unwrap())
        .collect();
    assert_eq!(v, (want[0] << 16) | (want[1] << 8) | want[2]);
}

#[test]
fn last_error_is_per_thread_and_empty_at_first() {
    std::thread::spawn(|| {
        assert_eq!(last_error(), "");
        // SAFETY: NULL is allowed.
        assert_eq!(unsafe { rsa_scene_size(null()) }, 0);
        assert_error("rsa_scene_size", &["scene is NULL"]);
        std::thread::spawn(|| assert_eq!(last_error(), ""))
            .join()
            .unwrap();
        // A successful call does not clear it.
        let s = rsa_scene_new();
        // SAFETY: a live scene, then freed once.
        unsafe {
            assert_eq!(rsa_scene_size(s), 0);
            rsa_scene_free(s);
        }
        assert_error("rsa_scene_size", &["scene is NULL"]);
    })
    .join()
    .unwrap();
}

#[test]
fn null_handles_are_errors_and_free_null_is_a_no_op() {
    let f = [0.0f32; 8];
    let i = [0u32; 3];
    let r = ray([0.0; 3], [1.0, 0.0, 0.0]);
    let mut h = blank_hit();
    let mut id = 7u32;
    // SAFETY: every handle is NULL; every other pointer is valid.
    unsafe {
        rsa_scene_free(null_mut());
        rsa_free(null_mut());
        assert_eq!(rsa_scene_size(null()), 0);
        assert_error("rsa_scene_size", &["scene is NULL"]);
        let st = rsa_scene_add_triangles(null_mut(), f.as_ptr(), 1, i.as_ptr(), 1, &mut id);
        assert_eq!(st, rsa_status::RSA_ERR_NULL);
        assert_error("rsa_scene_add_triangles", &["scene is NULL"]);
        assert_eq!(
            rsa_scene_add_spheres(null_mut(), f.as_ptr(), 1, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_add_spheres", &["scene is NULL"]);
        assert_eq!(
            rsa_scene_add_polygon(null_mut(), f.as_ptr(), 1, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_add_polygon", &["scene is NULL"]);
        assert_eq!(
            rsa_scene_add_cones(null_mut(), f.as_ptr(), 1, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_add_cones", &["scene is NULL"]);
        let st = rsa_scene_add_user(
            null_mut(),
            1,
            Some(user_bounds),
            Some(user_intersect),
            null_mut(),
            &mut id,
        );
        assert_eq!(st, rsa_status::RSA_ERR_NULL);
        assert_error("rsa_scene_add_user", &["scene is NULL"]);
        assert_eq!(
            rsa_scene_load_nff(null_mut(), c"x.nff".as_ptr()),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_load_nff", &["scene is NULL"]);
        assert_eq!(id, 7, "a failed call writes no id");

        let mut out: *mut rsa_accel = std::ptr::dangling_mut::<rsa_accel>();
        assert_eq!(
            rsa_build(null(), c"naive".as_ptr(), &mut out),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_build", &["scene is NULL"]);
        assert!(out.is_null());

        assert!(!rsa_shoot(null_mut(), &r, &mut h));
        assert_eq!(h.id, RSA_NO_HIT);
        assert_error("rsa_shoot", &["accel is NULL"]);
        assert!(!rsa_occluded(null_mut(), &r));
        assert_error("rsa_occluded", &["accel is NULL"]);
        assert_eq!(
            rsa_shoot_n(null_mut(), &r, &mut h, 1),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_shoot_n", &["accel is NULL"]);
        assert_eq!(rsa_report(null_mut(), null_mut()), rsa_status::RSA_ERR_NULL);
        assert_error("rsa_report", &["accel is NULL"]);
        let mut buf = [0 as c_char; 16];
        let mut written = 0usize;
        assert_eq!(
            rsa_report_json(null_mut(), buf.as_mut_ptr(), 16, &mut written),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_report_json", &["accel is NULL"]);
        rsa_tp_begin(null_mut());
        assert_error("rsa_tp_begin", &["accel is NULL"]);
        rsa_tp_end(null_mut());
        assert_error("rsa_tp_end", &["accel is NULL"]);
    }
}

#[test]
fn null_arrays_and_callbacks_are_errors() {
    let s = rsa_scene_new();
    let mut id = 0;
    // SAFETY: a live scene; NULL arrays with the counts given.
    unsafe {
        let i = [0u32, 1, 2];
        assert_eq!(
            rsa_scene_add_triangles(s, null(), 3, i.as_ptr(), 1, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error(
            "rsa_scene_add_triangles",
            &["xyz is NULL", "vertex_count 3"],
        );
        let xyz = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        assert_eq!(
            rsa_scene_add_triangles(s, xyz.as_ptr(), 3, null(), 2, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error(
            "rsa_scene_add_triangles",
            &["indices is NULL", "triangle_count 2"],
        );
        assert_eq!(
            rsa_scene_add_spheres(s, null(), 1, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_add_spheres", &["spheres is NULL", "count 1"]);
        assert_eq!(
            rsa_scene_add_polygon(s, null(), 4, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_add_polygon", &["xyz is NULL", "vertex_count 4"]);
        assert_eq!(
            rsa_scene_add_cones(s, null(), 2, &mut id),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_scene_add_cones", &["cones is NULL", "count 2"]);
        let st = rsa_scene_add_user(s, 1, None, Some(user_intersect), null_mut(), &mut id);
        assert_eq!(st, rsa_status::RSA_ERR_NULL);
        assert_error("rsa_scene_add_user", &["bounds is NULL"]);
        let st = rsa_scene_add_user(s, 1, Some(user_bounds), None, null_mut(), &mut id);
        assert_eq!(st, rsa_status::RSA_ERR_NULL);
        assert_error("rsa_scene_add_user", &["intersect is NULL"]);
        assert_eq!(rsa_scene_load_nff(s, null()), rsa_status::RSA_ERR_NULL);
        assert_error("rsa_scene_load_nff", &["path is NULL"]);
        assert_eq!(rsa_scene_size(s), 0);

        // NULL arrays of no elements are empty arrays; NULL ids are allowed.
        assert_eq!(
            rsa_scene_add_triangles(s, null(), 0, null(), 0, null_mut()),
            rsa_status::RSA_OK
        );
        assert_eq!(
            rsa_scene_add_spheres(s, null(), 0, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 0);
        let sph = [0.0f32, 0.0, 0.0, 1.0];
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, null_mut()),
            rsa_status::RSA_OK
        );
        assert_eq!(rsa_scene_size(s), 1);

        let mut out: *mut rsa_accel = null_mut();
        assert_eq!(
            rsa_build(s, c"naive".as_ptr(), null_mut()),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_build", &["out is NULL"]);
        assert_eq!(
            rsa_build(s, null(), &mut out),
            rsa_status::RSA_OK,
            "NULL accel means the default"
        );
        rsa_free(out);
        assert_eq!(
            rsa_build(s, c"".as_ptr(), &mut out),
            rsa_status::RSA_OK,
            "\"\" means the default"
        );
        rsa_free(out);
        rsa_scene_free(s);
    }
}

#[test]
fn invalid_queries_are_counted_misses_with_messages() {
    let s = one_sphere();
    for name in ["naive", "grid"] {
        let a = build(s, name).unwrap();
        let good = ray([0.0; 3], [1.0, 0.0, 0.0]);
        let cases: Vec<(rsa_ray, &[&str])> = vec![
            (
                rsa_ray {
                    org: [f32::NAN, 0.0, 0.0],
                    ..good
                },
                &["NaN"],
            ),
            (
                rsa_ray {
                    dir: [INF, 0.0, 0.0],
                    ..good
                },
                &["inf"],
            ),
            (
                rsa_ray {
                    tmin: f32::NAN,
                    ..good
                },
                &["tmin NaN"],
            ),
            (
                rsa_ray {
                    tmax: f32::NAN,
                    ..good
                },
                &["tmax NaN"],
            ),
            (
                rsa_ray {
                    tmin: 2.0,
                    tmax: 1.0,
                    ..good
                },
                &["tmin > tmax", "tmin 2", "tmax 1"],
            ),
            (
                rsa_ray {
                    dir: [0.0; 3],
                    ..good
                },
                &["zero direction"],
            ),
        ];
        for (r, words) in &cases {
            assert!(shoot(a, r).is_none(), "{r:?} is invalid");
            assert_error("rsa_shoot", words);
            // SAFETY: a live accel and a readable ray.
            assert!(!unsafe { rsa_occluded(a, r) });
            assert_error("rsa_occluded", words);
        }
        // NULL ray or hit: also invalid queries.
        let mut h = blank_hit();
        // SAFETY: a live accel; NULL ray or hit.
        unsafe {
            assert!(!rsa_shoot(a, null(), &mut h));
            assert_eq!(h.id, RSA_NO_HIT);
            assert_error("rsa_shoot", &["ray is NULL"]);
            assert!(!rsa_shoot(a, &good, null_mut()));
            assert_error("rsa_shoot", &["hit is NULL"]);
            assert!(!rsa_occluded(a, null()));
            assert_error("rsa_occluded", &["ray is NULL"]);
        }
        // An infinite tmax is valid; so is tmin == tmax (an empty segment).
        assert_eq!(shoot(a, &good).map(|h| h.id), Some(0));
        assert!(shoot(
            a,
            &rsa_ray {
                tmin: 1.0,
                tmax: 1.0,
                ..good
            }
        )
        .is_none());
        let out = report(a);
        assert_eq!(out.n_invalid, 2 * cases.len() as u64 + 3, "{name}");
        assert_eq!(out.n_rays, 2, "{name}: n_rays counts valid queries only");
        assert_eq!(out.n_hits, 1);
        // SAFETY: freed once.
        unsafe { rsa_free(a) };
    }
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

#[test]
fn shoot_n_answers_every_ray_and_names_the_first_invalid() {
    let s = rsa_scene_new();
    let sph = [5.0f32, 0.0, 0.0, 1.0, -5.0, 0.0, 0.0, 1.0];
    // SAFETY: a live scene and two spheres.
    unsafe {
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 2, null_mut()),
            rsa_status::RSA_OK
        )
    };
    let a = build(s, "grid").unwrap();
    let rays = [
        ray([0.0; 3], [1.0, 0.0, 0.0]),
        ray([0.0; 3], [0.0, 0.0, 0.0]),
        ray([0.0; 3], [-1.0, 0.0, 0.0]),
        ray([f32::NAN; 3], [1.0, 0.0, 0.0]),
        ray([0.0; 3], [0.0, 1.0, 0.0]),
    ];
    let mut hits = [blank_hit(); 5];
    // SAFETY: 5 rays and 5 hits.
    let st = unsafe { rsa_shoot_n(a, rays.as_ptr(), hits.as_mut_ptr(), 5) };
    assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
    assert_error("rsa_shoot_n", &["ray 1 of 5", "zero direction"]);
    let ids: Vec<u32> = hits.iter().map(|h| h.id).collect();
    assert_eq!(ids, [0, RSA_NO_HIT, 1, RSA_NO_HIT, RSA_NO_HIT]);
    assert!((hits[0].t - 4.0).abs() < 1e-4 && (hits[2].t - 4.0).abs() < 1e-4);

    // SAFETY: 2 rays and hits; then NULL arrays.
    unsafe {
        assert_eq!(
            rsa_shoot_n(a, rays.as_ptr(), hits.as_mut_ptr(), 1),
            rsa_status::RSA_OK
        );
        assert_eq!(rsa_shoot_n(a, null(), null_mut(), 0), rsa_status::RSA_OK);
        assert_eq!(
            rsa_shoot_n(a, null(), hits.as_mut_ptr(), 2),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_shoot_n", &["rays is NULL", "n 2"]);
        assert_eq!(
            hits[0].id, RSA_NO_HIT,
            "hits of a call without rays are misses"
        );
        assert_eq!(
            rsa_shoot_n(a, rays.as_ptr(), null_mut(), 3),
            rsa_status::RSA_ERR_NULL
        );
        assert_error("rsa_shoot_n", &["hits is NULL", "n 3"]);
    }
    let out = report(a);
    assert_eq!(out.n_rays, 3 + 1);
    assert_eq!(out.n_invalid, 2 + 2 + 3);
    // SAFETY: freed once.
    unsafe {
        rsa_free(a);
        rsa_scene_free(s);
    }
}

/// The accelerators a batch is checked with: counted, and each kind of
/// uncounted batch (the bvh's packets, the others' loops).
const BATCH_ACCELS: [&str; 4] = [
    "bvh",
    "bvh;count=off",
    "kdtree;count=off",
    "naive;count=off",
];

/// Ray `i` of a batch longer than one part, with its invalid rays in a
/// later part: a zero direction at 150, a NaN origin at 170.
fn invalid_at_150_and_170(i: usize, r: rsa_ray) -> rsa_ray {
    match i {
        150 => ray([0.0; 3], [0.0; 3]),
        170 => ray([f32::NAN; 3], [1.0, 0.0, 0.0]),
        _ => r,
    }
}

/// The batch's report, the same as the single calls' in rays, hits and
/// invalid rays, with `valid` rays and two invalid ones.
fn same_reports(
    batch: *mut rsa_accel,
    single: *mut rsa_accel,
    valid: usize,
    name: &str,
) -> rsa_output {
    let (b, o) = (report(batch), report(single));
    assert_eq!(
        (b.n_rays, b.n_hits, b.n_invalid),
        (o.n_rays, o.n_hits, o.n_invalid),
        "{name}"
    );
    assert_eq!((b.n_rays, b.n_invalid), (valid as u64, 2), "{name}");
    b
}

#[test]
fn a_batch_of_many_parts_answers_as_single_calls_and_counts_alike() {
    let s = rsa_scene_new();
    let sph = [
        5.0f32, 0.0, 0.0, 1.0, -5.0, 0.0, 0.0, 1.0, 0.0, 5.0, 0.0, 2.0,
    ];
    // SAFETY: a live scene and three spheres.
    unsafe {
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 3, null_mut()),
            rsa_status::RSA_OK
        )
    };
    // More rays than one part of the batch holds, with invalid ones in a
    // later part.
    let n = 200;
    let rays: Vec<rsa_ray> = (0..n)
        .map(|i| {
            let a = i as f32 * 0.1;
            invalid_at_150_and_170(i, ray([0.0; 3], [a.cos(), a.sin(), 0.0]))
        })
        .collect();
    for name in BATCH_ACCELS {
        let batch = build(s, name).unwrap();
        let single = build(s, name).unwrap();
        let mut hits = vec![blank_hit(); n];
        // SAFETY: n rays and n hits.
        let st = unsafe { rsa_shoot_n(batch, rays.as_ptr(), hits.as_mut_ptr(), n) };
        assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT, "{name}");
        assert_error("rsa_shoot_n", &["ray 150 of 200", "zero direction"]);
        for (i, (r, h)) in rays.iter().zip(&hits).enumerate() {
            let mut one = blank_hit();
            // SAFETY: a live accel, one ray and one hit.
            let found = unsafe { rsa_shoot(single, r, &mut one) };
            assert_eq!(found, h.id != RSA_NO_HIT, "{name}: ray {i}");
            assert_eq!(
                (h.id, h.t.to_bits()),
                (one.id, one.t.to_bits()),
                "{name}: ray {i}"
            );
        }
        let b = same_reports(batch, single, n - 2, name);
        if !name.contains("count=off") {
            assert!(b.n_it_succ > 0 && b.n_it_fail > 0, "{name}: counted");
        }
        // SAFETY: freed once.
        unsafe {
            rsa_free(batch);
            rsa_free(single);
        }
    }
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

#[test]
fn a_batch_of_occlusion_queries_answers_as_single_calls() {
    // A tilted grid of triangles (packets of coherent rays, with counting
    // off) and a sphere beside it (no packets).
    let k = 12u32;
    let mut xyz = Vec::new();
    for j in 0..=k {
        for i in 0..=k {
            let (x, y) = (i as f32 * 0.2 - 1.2, j as f32 * 0.2 - 1.2);
            xyz.extend([x, y, 0.1 * x + 0.05 * y]);
        }
    }
    let mut idx = Vec::new();
    for j in 0..k {
        for i in 0..k {
            let a = j * (k + 1) + i;
            idx.extend([a, a + 1, a + k + 2, a, a + k + 2, a + k + 1]);
        }
    }
    for with_sphere in [false, true] {
        let s = rsa_scene_new();
        // SAFETY: a live scene, the vertices and indices above.
        unsafe {
            assert_eq!(
                rsa_scene_add_triangles(
                    s,
                    xyz.as_ptr(),
                    xyz.len() / 3,
                    idx.as_ptr(),
                    idx.len() / 3,
                    null_mut()
                ),
                rsa_status::RSA_OK
            );
            if with_sphere {
                let sph = [3.0f32, 0.0, 0.0, 0.5];
                assert_eq!(
                    rsa_scene_add_spheres(s, sph.as_ptr(), 1, null_mut()),
                    rsa_status::RSA_OK
                );
            }
        }
        // Rays from above towards the grid and past it, some short of it,
        // and two invalid ones in a later part of the batch.
        let n = 300;
        let rays: Vec<rsa_ray> = (0..n)
            .map(|i| {
                let (x, y) = ((i % 20) as f32 * 0.15 - 1.5, (i / 20) as f32 * 0.15 - 1.1);
                let mut r = ray([0.2, 0.1, 3.0], [x - 0.2, y - 0.1, -3.0]);
                if i % 7 == 0 {
                    r.tmax = 0.5;
                }
                invalid_at_150_and_170(i, r)
            })
            .collect();
        for name in BATCH_ACCELS {
            let batch = build(s, name).unwrap();
            let single = build(s, name).unwrap();
            let mut out = vec![true; n];
            // SAFETY: n rays and n bools.
            let st = unsafe { rsa_occluded_n(batch, rays.as_ptr(), out.as_mut_ptr(), n) };
            assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT, "{name}");
            assert_error("rsa_occluded_n", &["ray 150 of 300", "zero direction"]);
            let mut blocked = 0;
            for (i, (r, &o)) in rays.iter().zip(&out).enumerate() {
                // SAFETY: a live accel and one ray.
                let one = unsafe { rsa_occluded(single, r) };
                assert_eq!(o, one, "{name}: ray {i}");
                blocked += o as usize;
            }
            assert!(
                blocked > 100 && blocked < n - 50,
                "{name}: {blocked} blocked"
            );
            same_reports(batch, single, n - 2, name);
            // SAFETY: NULL answers for a non-empty batch, and an empty one.
            unsafe {
                assert_eq!(
                    rsa_occluded_n(batch, rays.as_ptr(), null_mut(), 3),
                    rsa_status::RSA_ERR_NULL
                );
                assert_eq!(
                    rsa_occluded_n(batch, null(), null_mut(), 0),
                    rsa_status::RSA_OK
                );
            }
            // SAFETY: freed once.
            unsafe {
                rsa_free(batch);
                rsa_free(single);
            }
        }
        // SAFETY: freed once.
        unsafe { rsa_scene_free(s) };
    }
}

#[test]
fn failed_adds_change_nothing_and_ids_continue() {
    let s = rsa_scene_new();
    let mut id = 0u32;
    let xyz = [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0,
    ];
    let size = || {
        // SAFETY: the live scene of this test.
        unsafe { rsa_scene_size(s) }
    };
    // SAFETY: a live scene; arrays of the lengths given.
    unsafe {
        assert_eq!(
            rsa_scene_add_triangles(s, xyz.as_ptr(), 4, [0u32, 1, 2].as_ptr(), 1, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 0);

        // Out-of-range index in the second triangle: neither is added.
        let st = rsa_scene_add_triangles(
            s,
            xyz.as_ptr(),
            3,
            [0u32, 1, 2, 0, 1, 7].as_ptr(),
            2,
            &mut id,
        );
        assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
        assert_error(
            "rsa_scene_add_triangles",
            &["triangle 1", "index 7", "vertex_count 3"],
        );
        // A NaN vertex.
        let nan = [0.0f32, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0, 1.0, 0.0];
        let st = rsa_scene_add_triangles(s, nan.as_ptr(), 3, [0u32, 1, 2].as_ptr(), 1, &mut id);
        assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
        assert_error("rsa_scene_add_triangles", &["vertex 1", "NaN"]);
        assert_eq!(size(), 1);

        // Zero-radius and negative-radius spheres, after a good one in the batch.
        let sph = [0.0f32, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0];
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 2, &mut id),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        assert_error("rsa_scene_add_spheres", &["sphere 1", "radius 0"]);
        let sph = [0.0f32, 0.0, 0.0, -2.5];
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, &mut id),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        assert_error("rsa_scene_add_spheres", &["sphere 0", "radius -2.5"]);
        assert_eq!(size(), 1);

        // Polygons of fewer than 3 vertices.
        for n in 0..3 {
            assert_eq!(
                rsa_scene_add_polygon(s, xyz.as_ptr(), n, &mut id),
                rsa_status::RSA_ERR_INVALID_ARGUMENT
            );
            assert_error("rsa_scene_add_polygon", &[&format!("has {n} vertices")]);
        }
        assert_eq!(size(), 1);

        // Bad cones: coincident ends, a negative radius, two zero radii,
        // an axis of 1e-30 under radii of 1 and 2 (float arithmetic cannot
        // answer it: it gave hits 5 from the axis).
        let bad: [([f32; 8], &str); 4] = [
            ([1.0, 2.0, 3.0, 1.0, 1.0, 2.0, 3.0, 0.5], "coincident"),
            ([0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.5], "negative radius"),
            ([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0], "zero radius"),
            (
                [0.0, 0.0, 0.0, 1.0, 1e-30, 0.0, 0.0, 2.0],
                "axis of length 1e-30",
            ),
        ];
        for (c, word) in &bad {
            assert_eq!(
                rsa_scene_add_cones(s, c.as_ptr(), 1, &mut id),
                rsa_status::RSA_ERR_INVALID_ARGUMENT
            );
            assert_error("rsa_scene_add_cones", &["cone 0", word]);
        }
        assert_eq!(size(), 1);

        // User geometry whose bounds are NaN.
        let st = rsa_scene_add_user(
            s,
            2,
            Some(bad_bounds),
            Some(user_intersect),
            null_mut(),
            &mut id,
        );
        assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
        assert_error("rsa_scene_add_user", &["user object 0", "invalid bounds"]);
        assert_eq!(size(), 1);
        assert_eq!(id, 0, "failed adds wrote no id");

        // The next adds get the next ids.
        let sph = [0.0f32, 0.0, 5.0, 1.0, 0.0, 0.0, 9.0, 1.0];
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 2, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 1);
        assert_eq!(
            rsa_scene_add_polygon(s, xyz.as_ptr(), 3, &mut id),
            rsa_status::RSA_OK
        );
        assert_eq!(id, 3);
        assert_eq!(size(), 4);
        rsa_scene_free(s);
    }
}

#[test]
fn empty_scene_builds_and_misses() {
    let s = rsa_scene_new();
    for name in names() {
        let Ok(a) = build(s, &name) else {
            // An RSA that needs something missing here (Embree) says so.
            assert_error("rsa_build", &[&name]);
            continue;
        };
        assert!(
            shoot(a, &ray([0.0; 3], [1.0, 1.0, 1.0])).is_none(),
            "{name}"
        );
        // SAFETY: a live accel and a ray.
        assert!(!unsafe { rsa_occluded(a, &ray([0.0; 3], [1.0, 0.0, 0.0])) });
        let out = report(a);
        assert_eq!(out.n_obj, 0);
        assert_eq!(out.n_rays, 2);
        assert_eq!(out.n_hits, 0);
        // SAFETY: freed once.
        unsafe { rsa_free(a) };
    }
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

#[test]
fn unknown_accels_and_options_list_what_is_known() {
    let known = names();
    assert!(
        known.iter().any(|n| n == "naive") && known.iter().any(|n| n == "grid"),
        "{known:?}"
    );
    let s = rsa_scene_new();
    assert_eq!(build(s, "kdtre"), Err(rsa_status::RSA_ERR_UNKNOWN_ACCEL));
    let list = known.join(", ");
    assert_error(
        "rsa_build",
        &["unknown accelerator 'kdtre'", &format!("(known: {list})")],
    );

    assert_eq!(
        build(s, "grid:bogus=1"),
        Err(rsa_status::RSA_ERR_INVALID_ARGUMENT)
    );
    assert_error("rsa_build", &["bogus", "grid", "known: ", "resolution"]);
    assert_eq!(
        build(s, "naive:x=2"),
        Err(rsa_status::RSA_ERR_INVALID_ARGUMENT)
    );
    assert_error("rsa_build", &["'x'", "naive"]);
    assert_eq!(
        build(s, "grid:resolution=-1"),
        Err(rsa_status::RSA_ERR_INVALID_ARGUMENT)
    );
    assert_error("rsa_build", &["resolution=-1"]);
    assert_eq!(
        build(s, "grid:resolution"),
        Err(rsa_status::RSA_ERR_INVALID_ARGUMENT)
    );
    assert_error("rsa_build", &["resolution", "key=value"]);
    assert_eq!(
        build(s, "naive;bogus=1"),
        Err(rsa_status::RSA_ERR_INVALID_ARGUMENT)
    );
    assert_error("rsa_build", &["bogus", "known: ", "mode", "report"]);
    assert_eq!(
        build(s, "naive;k=0"),
        Err(rsa_status::RSA_ERR_INVALID_ARGUMENT)
    );
    assert_error("rsa_build", &["k=0"]);

    // A string that is not UTF-8.
    let mut out: *mut rsa_accel = null_mut();
    let bytes = b"gr\xffid\0";
    // SAFETY: a live scene, a NUL-terminated string, a writable out.
    let st = unsafe { rsa_build(s, bytes.as_ptr().cast(), &mut out) };
    assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
    assert_error("rsa_build", &["not UTF-8"]);
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

/// Options whose value is a run's length (K), a build's thread pool or a
/// grid's memory are bounded: beyond the bound, an error naming the option
/// and its range, at once, never a hang or a huge allocation.
#[test]
fn options_of_unbounded_cost_are_refused_beyond_their_bounds() {
    let s = one_sphere();
    for (text, words) in [
        ("naive;k=1001", &["k=1001", "from 1 to 1000"][..]),
        ("grid;k=4294967295", &["k=4294967295", "from 1 to 1000"]),
        ("bvh:threads=257", &["threads=257", "from 1 to 256"]),
        ("bvh:threads=1024", &["threads=1024", "from 1 to 256"]),
        ("kdtree:threads=257", &["threads=257", "from 0 to 256"]),
        (
            "embree:threads=4294967295",
            &["threads=4294967295", "from 1 to 256"],
        ),
        ("grid:resolution=1001", &["resolution=1001", "(0, 1000]"]),
        ("grid:resolution=1e9", &["resolution=1e9", "(0, 1000]"]),
    ] {
        let t0 = std::time::Instant::now();
        assert_eq!(
            build(s, text),
            Err(rsa_status::RSA_ERR_INVALID_ARGUMENT),
            "{text}"
        );
        assert_error("rsa_build", words);
        assert!(
            t0.elapsed().as_secs_f64() < 1.0,
            "{text}: {:?}",
            t0.elapsed()
        );
    }
    // At the bounds, built.
    for text in ["naive;k=1000", "grid:resolution=1000"] {
        let a = build(s, text).unwrap_or_else(|e| panic!("{text}: {e:?} {}", last_error()));
        // SAFETY: freed once.
        unsafe { rsa_free(a) };
    }
    // A grid whose references would pass its memory bound: eight spheres,
    // each over most of 2^27 cells, a billion references. Refused before
    // anything of that size is allocated or counted.
    let big = rsa_scene_new();
    let spheres: Vec<f32> = (0..8).flat_map(|i| [i as f32, 0.0, 0.0, 100.0]).collect();
    // SAFETY: a live scene and 8 spheres.
    unsafe {
        assert_eq!(
            rsa_scene_add_spheres(big, spheres.as_ptr(), 8, null_mut()),
            rsa_status::RSA_OK
        )
    };
    let t0 = std::time::Instant::now();
    assert_eq!(
        build(big, "grid:dims=512x512x512"),
        Err(rsa_status::RSA_ERR_NO_MEMORY)
    );
    assert_error("rsa_build", &["object references", "limit 4294967296"]);
    assert!(t0.elapsed().as_secs_f64() < 1.0, "{:?}", t0.elapsed());
    // SAFETY: freed once each.
    unsafe {
        rsa_scene_free(big);
        rsa_scene_free(s);
    }
}

/// `RSA_K` beyond its bound is refused as `k=` is, naming the variable.
#[test]
fn rsa_k_is_bounded() {
    if std::env::var("RSA_K").as_deref() != Ok("1001") {
        in_child("rsa_k_is_bounded", "RSA_K", std::path::Path::new("1001"));
        return;
    }
    let s = one_sphere();
    assert_eq!(build(s, "naive"), Err(rsa_status::RSA_ERR_INVALID_ARGUMENT));
    assert_error("rsa_build", &["RSA_K", "k=1001", "from 1 to 1000"]);
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

#[test]
fn accel_names_fills_at_most_capacity() {
    let all = names();
    let mut slots = [null::<c_char>(); 2];
    // SAFETY: 1 writable slot announced, 2 present.
    let n = unsafe { rsa_accel_names(slots.as_mut_ptr(), 1) };
    assert_eq!(n, all.len());
    assert!(!slots[0].is_null());
    assert!(slots[1].is_null(), "only `capacity` entries are filled");
    assert_eq!(
        // SAFETY: a static NUL-terminated string.
        unsafe { CStr::from_ptr(slots[0]) }.to_str().unwrap(),
        all[0]
    );
    // SAFETY: NULL with a capacity: counted, with an error.
    assert_eq!(unsafe { rsa_accel_names(null_mut(), 3) }, all.len());
    assert_error("rsa_accel_names", &["names is NULL", "capacity 3"]);
}

#[test]
fn freed_and_wrong_handles_are_caught_by_their_tag() {
    let s = rsa_scene_new();
    let a = build(s, "naive").unwrap();
    // SAFETY: deliberately wrong handles. A handle just freed on this thread
    // is still mapped memory (a small allocation): reading its tag is what
    // the check is for.
    unsafe {
        assert_eq!(rsa_scene_size(a.cast::<rsa_scene>()), 0);
        assert_error(
            "rsa_scene_size",
            &["is not a live rsa_scene", "it is an rsa_accel"],
        );
        assert!(!rsa_shoot(
            s.cast::<rsa_accel>(),
            &ray([0.0; 3], [1.0, 0.0, 0.0]),
            &mut blank_hit()
        ));
        assert_error(
            "rsa_shoot",
            &["is not a live rsa_accel", "it is an rsa_scene"],
        );
        let mut out: *mut rsa_accel = null_mut();
        assert_eq!(
            rsa_build(a.cast::<rsa_scene>(), null(), &mut out),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        assert_error("rsa_build", &["is not a live rsa_scene"]);

        // The scene may be freed once the accel is built.
        rsa_scene_free(s);
        assert_eq!(rsa_scene_size(s), 0);
        assert_error("rsa_scene_size", &["is not a live rsa_scene"]);
        rsa_scene_free(s);
        assert_error("rsa_scene_free", &["is not a live rsa_scene"]);
        let sph = [0.0f32, 0.0, 0.0, 1.0];
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, null_mut()),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        assert_error("rsa_scene_add_spheres", &["is not a live rsa_scene"]);
        assert!(shoot(a, &ray([0.0; 3], [1.0, 0.0, 0.0])).is_none());

        rsa_free(a);
        assert!(!rsa_shoot(
            a,
            &ray([0.0; 3], [1.0, 0.0, 0.0]),
            &mut blank_hit()
        ));
        assert_error("rsa_shoot", &["is not a live rsa_accel"]);
        assert_eq!(
            rsa_report(a, null_mut()),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        assert_error("rsa_report", &["is not a live rsa_accel"]);
        rsa_free(a);
        assert_error("rsa_free", &["is not a live rsa_accel"]);

        // A misaligned pointer is not a handle either.
        let junk = [0u64; 4];
        let odd = (junk.as_ptr() as *const u8).add(1).cast::<rsa_scene>();
        assert_eq!(rsa_scene_size(odd), 0);
        assert_error("rsa_scene_size", &["is not a live rsa_scene"]);
        assert_eq!(rsa_scene_size(junk.as_ptr().cast()), 0);
        assert_error("rsa_scene_size", &["is not a live rsa_scene"]);
    }
}

#[test]
fn report_honours_the_callers_size() {
    let s = one_sphere();
    let a = build(s, "naive").unwrap();
    assert!(shoot(a, &ray([0.0; 3], [1.0, 0.0, 0.0])).is_some());

    const FULL: usize = std::mem::size_of::<rsa_output>();
    let mut buf = [0xABu8; FULL + 64];
    let set_size = |buf: &mut [u8], size: u32| buf[..4].copy_from_slice(&size.to_ne_bytes());

    // size 0 is an error and writes nothing.
    set_size(&mut buf, 0);
    // SAFETY: a live accel and a buffer larger than rsa_output, 8-aligned
    // enough for the unaligned read of `size`.
    let st = unsafe { rsa_report(a, buf.as_mut_ptr().cast()) };
    assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
    assert_error("rsa_report", &["out->size is 0", &FULL.to_string()]);
    assert!(buf[4..].iter().all(|&b| b == 0xAB));

    // An older struct that ends after n_obj: 80 bytes, no more.
    let old = std::mem::offset_of!(rsa_output, n_obj) + 8;
    set_size(&mut buf, old as u32);
    assert_eq!(
        // SAFETY: as above.
        unsafe { rsa_report(a, buf.as_mut_ptr().cast()) },
        rsa_status::RSA_OK
    );
    assert_eq!(
        u32::from_ne_bytes(buf[..4].try_into().unwrap()),
        old as u32,
        "size is kept"
    );
    assert_eq!(&buf[4..9], b"naive");
    let n_obj = std::mem::offset_of!(rsa_output, n_obj);
    assert_eq!(
        u64::from_ne_bytes(buf[n_obj..n_obj + 8].try_into().unwrap()),
        1
    );
    assert!(
        buf[old..].iter().all(|&b| b == 0xAB),
        "nothing past out->size"
    );

    // A size smaller than the size field itself: still no more than that.
    let mut buf2 = [0xABu8; FULL];
    buf2[..4].copy_from_slice(&2u32.to_ne_bytes());
    assert_eq!(
        // SAFETY: as above.
        unsafe { rsa_report(a, buf2.as_mut_ptr().cast()) },
        rsa_status::RSA_OK
    );
    assert_eq!(u32::from_ne_bytes(buf2[..4].try_into().unwrap()), 2);
    assert!(buf2[4..].iter().all(|&b| b == 0xAB));

    // A newer, larger struct: the whole rsa_output, nothing after it.
    set_size(&mut buf, (FULL + 64) as u32);
    assert_eq!(
        // SAFETY: as above.
        unsafe { rsa_report(a, buf.as_mut_ptr().cast()) },
        rsa_status::RSA_OK
    );
    assert!(buf[FULL..].iter().all(|&b| b == 0xAB));

    // The full struct.
    let out = report(a);
    assert_eq!(out.size as usize, FULL);
    assert_eq!(accel_name(&out), "naive");
    assert_eq!(
        (out.n_obj, out.n_rays, out.n_hits, out.n_invalid),
        (1, 1, 1, 0)
    );
    assert_eq!((out.mode, out.k), (RSA_MODE_NORMAL, 1));
    assert!(out.theta_a.is_nan() && out.theta_it.is_nan() && out.theta_ts.is_nan());
    assert!(out.t_b >= 0.0 && out.t_r >= 0.0);
    assert_eq!(out.r_si, 1.0);
    // NULL out is allowed (it only writes the report file, when set).
    // SAFETY: a live accel.
    assert_eq!(unsafe { rsa_report(a, null_mut()) }, rsa_status::RSA_OK);
    // SAFETY: freed once.
    unsafe {
        rsa_tp_begin(a);
        rsa_tp_end(a);
        assert!(report(a).t_r >= 0.0);
        rsa_free(a);
        rsa_scene_free(s);
    }
}

#[test]
fn report_accel_name_is_truncated_to_63_bytes() {
    let s = rsa_scene_new();
    // A long description: options filled in, plus the run options.
    let a = build(
        s,
        "grid:resolution=1.2345678901234567,mailbox=off;k=999;count=off",
    )
    .unwrap();
    let out = report(a);
    let name = accel_name(&out);
    assert!(name.len() <= 63, "{name:?}");
    assert!(name.starts_with("grid"), "{name:?}");
    assert_eq!(out.accel[63], 0);
    assert_eq!(out.k, 999);
    // SAFETY: freed once.
    unsafe {
        rsa_free(a);
        rsa_scene_free(s);
    }
}

#[test]
fn report_json_fits_or_says_how_much_it_needs() {
    let s = rsa_scene_new();
    let a = build(s, "grid").unwrap();
    // With T_R bracketed and no queries the report stays the same length.
    // SAFETY: a live accel.
    unsafe {
        rsa_tp_begin(a);
        rsa_tp_end(a);
    }
    let mut written = 0usize;
    let mut small = [0x55 as c_char; 10];
    // SAFETY: a live accel, 10 writable bytes, a writable size.
    let st = unsafe { rsa_report_json(a, small.as_mut_ptr(), 10, &mut written) };
    assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
    assert_error("rsa_report_json", &["capacity 10", &written.to_string()]);
    assert!(written > 10);
    assert!(
        small.iter().all(|&c| c == 0x55),
        "nothing written when it does not fit"
    );
    let needed = written;

    // NULL with capacity 0 asks for the size.
    // SAFETY: NULL buffer of capacity 0.
    let st = unsafe { rsa_report_json(a, null_mut(), 0, &mut written) };
    assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
    assert_eq!(written, needed);
    // One byte short: the NUL counts.
    let mut buf = vec![0x55 as c_char; needed + 100];
    // SAFETY: `needed - 1` writable bytes announced.
    let st = unsafe { rsa_report_json(a, buf.as_mut_ptr(), needed - 1, &mut written) };
    assert_eq!(st, rsa_status::RSA_ERR_INVALID_ARGUMENT);
    assert_eq!(written, needed);
    assert_eq!(
        // SAFETY: `needed` writable bytes; `written` may be NULL.
        unsafe { rsa_report_json(a, buf.as_mut_ptr(), needed, null_mut()) },
        rsa_status::RSA_OK
    );
    assert_eq!(
        // SAFETY: `needed + 100` writable bytes.
        unsafe { rsa_report_json(a, buf.as_mut_ptr(), needed + 100, &mut written) },
        rsa_status::RSA_OK
    );
    assert_eq!(
        written,
        needed - 1,
        "on success *written is the length without the NUL"
    );
    assert_eq!(buf[written], 0);
    assert_eq!(buf[written + 1], 0x55);
    // SAFETY: NUL-terminated just above.
    let text = unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_owned();
    let json: serde_json::Value = serde_json::from_str(&text).expect("the report is JSON");
    schema::validate("report", &json);
    for key in ["accel"].into_iter().chain(common::PARAMS).chain([
        "n_rays",
        "n_hits",
        "n_it_succ",
        "n_it_fail",
        "n_invalid",
        "r_si",
        "mode",
        "k",
        "t_inside",
        "queries",
    ]) {
        assert!(
            json.get(key).is_some(),
            "the JSON report lacks {key}: {text}"
        );
    }
    assert!(json["queries"].get("closest").is_some() && json["queries"].get("any").is_some());
    // SAFETY: freed once.
    unsafe {
        rsa_free(a);
        rsa_scene_free(s);
    }
}

#[test]
fn report_file_is_written_at_report_and_at_free() {
    let path = tmp("report.json");
    let _ = std::fs::remove_file(&path);
    let s = one_sphere();
    let a = build(s, &format!("naive;report={}", path.display())).unwrap();
    // SAFETY: the scene may go now.
    unsafe { rsa_scene_free(s) };
    assert!(!path.exists(), "nothing is written before the first report");
    assert!(shoot(a, &ray([0.0; 3], [1.0, 0.0, 0.0])).is_some());
    // SAFETY: a live accel.
    assert_eq!(unsafe { rsa_report(a, null_mut()) }, rsa_status::RSA_OK);
    let read = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&path).expect("the report file exists"))
            .unwrap()
    };
    assert_eq!(read()["n_rays"], 1);
    assert!(shoot(a, &ray([0.0; 3], [-1.0, 0.0, 0.0])).is_none());
    // SAFETY: a live accel and a ray.
    assert!(unsafe { rsa_occluded(a, &ray([0.0; 3], [1.0, 0.0, 0.0])) });
    // SAFETY: freed once.
    unsafe { rsa_free(a) };
    let j = read();
    assert_eq!(j["n_rays"], 3, "rewritten when freed");
    assert_eq!(j["n_hits"], 2);
    assert_eq!(j["queries"]["any"]["queries"], 1, "{j}");

    // A report file that cannot be written is an I/O error naming it.
    let s = rsa_scene_new();
    let a = build(s, "naive;report=/nonexistent-dir/r.json").unwrap();
    // SAFETY: a live accel.
    assert_eq!(unsafe { rsa_report(a, null_mut()) }, rsa_status::RSA_ERR_IO);
    assert_error("rsa_report", &["/nonexistent-dir/r.json"]);
    // SAFETY: freed once; the failed write is recorded.
    unsafe { rsa_free(a) };
    assert_error("rsa_free", &["/nonexistent-dir/r.json"]);
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

#[test]
fn hits_have_the_right_ids_across_kinds() {
    let user = user_spheres();
    let s = kinds_scene(&user);
    assert_eq!(
        user.bounds_calls.load(Ordering::Relaxed),
        2,
        "bounds are read once, at add time"
    );
    for name in ["naive", "grid"] {
        let a = build(s, name).unwrap();
        // Along +x from x = -5, starting past each object in turn.
        let expect = [
            (-5.0, 0, 5.0),
            (5.0, 2, 4.0),
            (15.0, 3, 5.0),
            (25.0, 4, 4.0),
            (35.0, 5, 4.0),
            (45.0, 6, 4.0),
        ];
        for (x, id, t) in expect {
            // Through the diagonal that the two triangles share: one of them.
            let r = ray([x, 0.0, 0.0], [1.0, 0.0, 0.0]);
            let h = shoot(a, &r).unwrap_or_else(|| panic!("{name}: ray from x={x} misses"));
            assert!(
                h.id == id || (id == 0 && h.id == 1),
                "{name}: from x={x} hit {} not {id}",
                h.id
            );
            assert!(
                (h.t - t).abs() < 1e-3,
                "{name}: from x={x} t = {} not {t}",
                h.t
            );
            // SAFETY: a live accel and a ray.
            assert!(unsafe { rsa_occluded(a, &r) });
            // Stopping short of the object: no hit.
            let short = rsa_ray { tmax: t - 0.5, ..r };
            assert!(
                shoot(a, &short).is_none(),
                "{name}: from x={x} with tmax {}",
                t - 0.5
            );
            // SAFETY: a live accel and a ray.
            assert!(!unsafe { rsa_occluded(a, &short) });
        }
        // The user primitive's own parameters come through; the id is the library's.
        let h = shoot(a, &ray([35.0, 0.0, 0.0], [1.0, 0.0, 0.0])).unwrap();
        assert_eq!((h.id, h.u, h.v), (5, 0.25, 0.75));
        assert!(h.normal[0] < 0.0);
        // The triangles' barycentrics, and a ray back through the mesh.
        let h = shoot(a, &ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0])).unwrap();
        assert!(h.id <= 1 && (h.t - 5.0).abs() < 1e-4);
        assert!(h.u >= 0.0 && h.v >= 0.0 && h.u + h.v <= 1.0);
        // Past everything.
        assert!(shoot(a, &ray([55.0, 0.0, 0.0], [1.0, 0.0, 0.0])).is_none());
        let out = report(a);
        assert_eq!(out.n_obj, 7);
        assert_eq!(out.n_invalid, 0);
        // SAFETY: freed once.
        unsafe { rsa_free(a) };
    }
    assert!(user.intersect_calls.load(Ordering::Relaxed) > 0);
    assert_eq!(user.bounds_calls.load(Ordering::Relaxed), 2);
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

#[test]
fn an_accel_is_shot_from_many_threads() {
    let user = user_spheres();
    let s = kinds_scene(&user);
    let a = build(s, "grid").unwrap();
    // SAFETY: the scene may go once the accel is built.
    unsafe { rsa_scene_free(s) };
    let addr = a as usize;
    std::thread::scope(|scope| {
        for _ in 0..4 {
            scope.spawn(move || {
                let a = addr as *mut rsa_accel;
                for i in 0..100 {
                    let x = -5.0 + 10.0 * (i % 6) as f32;
                    assert!(shoot(a, &ray([x, 0.0, 0.1], [1.0, 0.0, 0.0])).is_some());
                }
            });
        }
    });
    let out = report(a);
    assert_eq!((out.n_rays, out.n_hits), (400, 400));
    // SAFETY: freed once.
    unsafe { rsa_free(a) };
}

#[test]
fn nff_files_are_appended_whole_or_not_at_all() {
    let good = tmp("two.nff");
    std::fs::write(&good, "s 0 0 5 1\np 3\n-1 -1 9\n1 -1 9\n0 1 9\n").unwrap();
    let bad = tmp("bad.nff");
    std::fs::write(&bad, "s 0 0 5 1\ns 1 2 oops\n").unwrap();
    let s = rsa_scene_new();
    let sph = [0.0f32, 0.0, -5.0, 1.0];
    let path = |p: &PathBuf| CString::new(p.to_str().unwrap()).unwrap();
    // SAFETY: a live scene, arrays and C strings.
    unsafe {
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, null_mut()),
            rsa_status::RSA_OK
        );
        let st = rsa_scene_load_nff(s, path(&good).as_ptr());
        assert_eq!(st, rsa_status::RSA_OK, "{}", last_error());
        assert_eq!(rsa_scene_size(s), 3);

        let st = rsa_scene_load_nff(s, path(&bad).as_ptr());
        assert_eq!(st, rsa_status::RSA_ERR_PARSE);
        assert_error("rsa_scene_load_nff", &["oops"]);
        assert_eq!(rsa_scene_size(s), 3);
        let missing = tmp("missing.nff");
        assert_eq!(
            rsa_scene_load_nff(s, path(&missing).as_ptr()),
            rsa_status::RSA_ERR_IO
        );
        assert_error("rsa_scene_load_nff", &["missing.nff"]);
        assert_eq!(rsa_scene_size(s), 3);

        // The loaded objects carry ids 1 (the sphere) and 2 (the polygon).
        let a = build(s, "grid").unwrap();
        assert_eq!(
            shoot(a, &ray([0.0; 3], [0.0, 0.0, 1.0])).map(|h| h.id),
            Some(1)
        );
        assert_eq!(
            shoot(a, &ray([0.0, 0.0, 7.0], [0.0, 0.0, 1.0])).map(|h| h.id),
            Some(2)
        );
        assert_eq!(
            shoot(a, &ray([0.0; 3], [0.0, 0.0, -1.0])).map(|h| h.id),
            Some(0)
        );
        rsa_free(a);
        rsa_scene_free(s);

        // A built-in SPD scene by name.
        let s = rsa_scene_new();
        assert_eq!(
            rsa_scene_load_nff(s, c"balls1".as_ptr()),
            rsa_status::RSA_OK,
            "{}",
            last_error()
        );
        assert!(rsa_scene_size(s) > 1);
        rsa_scene_free(s);
    }
}

/// An endless source (`/dev/zero`) is an I/O error at the NFF reader's
/// bound, within a couple of seconds, the scene unchanged; a FIFO with a
/// writer, as a program's pipe, is read as a file is.
#[test]
fn nff_is_read_from_pipes_but_not_without_end() {
    let s = one_sphere();
    let t0 = std::time::Instant::now();
    // SAFETY: a live scene and a C string.
    let st = unsafe { rsa_scene_load_nff(s, c"/dev/zero".as_ptr()) };
    let took = t0.elapsed();
    assert_eq!(st, rsa_status::RSA_ERR_IO);
    assert_error(
        "rsa_scene_load_nff",
        &["/dev/zero", "more than 1073741824 bytes"],
    );
    // About a second here under load; far less when the machine is idle.
    assert!(took.as_secs_f64() < 5.0, "{took:?}");
    // SAFETY: a live scene.
    assert_eq!(unsafe { rsa_scene_size(s) }, 1);

    let fifo = tmp("scene.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|st| st.success()), "mkfifo {fifo:?}");
    let writer = {
        let fifo = fifo.clone();
        // The open for writing waits for the reader, as a pipe's writer does.
        std::thread::spawn(move || std::fs::write(fifo, "s 0 0 5 1\ns 0 0 9 1\n"))
    };
    let c = CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a live scene and a C string.
    let st = unsafe { rsa_scene_load_nff(s, c.as_ptr()) };
    assert_eq!(st, rsa_status::RSA_OK, "{}", last_error());
    writer.join().unwrap().unwrap();
    // SAFETY: a live scene, then freed once.
    unsafe {
        assert_eq!(rsa_scene_size(s), 3);
        rsa_scene_free(s);
    }
    let _ = std::fs::remove_file(&fifo);
}

#[test]
fn report_file_is_written_at_exit_for_live_accels() {
    const CHILD: &str = "C_ABI_EXIT_CHILD_REPORT";
    if let Some(path) = std::env::var_os(CHILD) {
        // In the child process: an accel that is never freed.
        let s = one_sphere();
        let a = build(s, &format!("grid;report={}", path.to_str().unwrap())).unwrap();
        for _ in 0..5 {
            assert!(shoot(a, &ray([0.0; 3], [1.0, 0.0, 0.0])).is_some());
        }
        return;
    }
    let path = tmp("at-exit.json");
    let _ = std::fs::remove_file(&path);
    in_child(
        "report_file_is_written_at_exit_for_live_accels",
        CHILD,
        &path,
    );
    let text = std::fs::read_to_string(&path).expect("the report is written at exit");
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(j["n_rays"], 5, "{text}");
    assert!(j["accel"].as_str().unwrap().starts_with("grid"));
}

#[test]
fn traces_of_live_accels_and_probes_are_closed_at_exit() {
    const CHILD: &str = "C_ABI_EXIT_CHILD_TRACE";
    if let Some(dir) = std::env::var_os(CHILD) {
        // In the child process: a recording accel and a recording probe,
        // neither ever freed.
        let dir = PathBuf::from(dir);
        let s = one_sphere();
        let spec = format!(
            "grid;mode=record;trace={}",
            dir.join("accel.trace").display()
        );
        let a = build(s, &spec).unwrap();
        for _ in 0..5 {
            assert!(shoot(a, &ray([0.0; 3], [1.0, 0.0, 0.0])).is_some());
        }
        let name = format!(
            "mine;mode=record;trace={}",
            dir.join("probe.trace").display()
        );
        let name = CString::new(name).unwrap();
        // SAFETY: a NUL-terminated name; the probe lives to the end.
        unsafe {
            let p = rsa_probe_new(name.as_ptr());
            assert!(!p.is_null(), "{}", last_error());
            let r = ray([0.0; 3], [1.0, 0.0, 0.0]);
            for _ in 0..3 {
                rsa_probe_begin(p, &r);
                rsa_probe_step(p, RSA_NODE_ELEMENTARY);
                rsa_probe_test(p, true);
                rsa_probe_answer(p, 0);
            }
        }
        return;
    }
    let dir = tmp("at-exit-traces");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    in_child(
        "traces_of_live_accels_and_probes_are_closed_at_exit",
        CHILD,
        &dir,
    );
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["accel.trace", "probe.trace"], "no temporary left");
    let accel = rsa::ideal::Trace::read(&dir.join("accel.trace")).expect("a whole trace");
    assert_eq!(accel.header.queries, 5);
    let probe = rsa::ideal::Trace::read(&dir.join("probe.trace")).expect("a whole trace");
    assert_eq!(probe.header.queries, 3);
}

/// A UV sphere of radius 1 about the origin, `n` segments around and `n`
/// rings, written as meshers write it: the pole rows repeat the pole
/// vertex, so the first triangle of each pole quad has two equal vertices.
/// Then a point triangle (three equal vertices) at x = 3 and a sliver of
/// three collinear vertices at y = 3. Returns the
/// vertices, the triangles and which of them have zero area.
fn uv_sphere_with_poles(n: u32) -> (Vec<f32>, Vec<u32>, Vec<bool>) {
    let mut xyz = Vec::new();
    for j in 0..=n {
        let th = std::f32::consts::PI * j as f32 / n as f32;
        for i in 0..=n {
            let ph = std::f32::consts::TAU * i as f32 / n as f32;
            // The poles exactly, as a mesher writes them.
            let s = if j == 0 || j == n { 0.0 } else { th.sin() };
            let c = if j == 0 {
                1.0
            } else if j == n {
                -1.0
            } else {
                th.cos()
            };
            xyz.extend_from_slice(&[s * ph.cos(), s * ph.sin(), c]);
        }
    }
    let mut idx = Vec::new();
    let mut zero = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            idx.extend_from_slice(&[a, b, d, a, d, c]);
            zero.extend_from_slice(&[j == 0, j == n - 1]);
        }
    }
    let v = xyz.len() as u32 / 3;
    xyz.extend_from_slice(&[3.0, 0.0, 0.0]);
    idx.extend_from_slice(&[v, v, v]);
    xyz.extend_from_slice(&[0.0, 3.0, 0.0, 1.0, 3.0, 3.0, 3.0, 3.0, 9.0]);
    idx.extend_from_slice(&[v + 1, v + 2, v + 3]);
    zero.extend_from_slice(&[true, true]);
    (xyz, idx, zero)
}

#[test]
fn zero_area_triangles_keep_their_ids_are_never_hit_and_are_counted() {
    let (xyz, idx, zero) = uv_sphere_with_poles(24);
    let n_tri = idx.len() / 3;
    let n_zero = zero.iter().filter(|&&z| z).count() as u64;
    assert_eq!(n_zero, 2 * 24 + 2);
    let s = rsa_scene_new();
    let mut first = 77u32;
    // SAFETY: a live scene; arrays of the lengths given.
    let st = unsafe {
        rsa_scene_add_triangles(
            s,
            xyz.as_ptr(),
            xyz.len() / 3,
            idx.as_ptr(),
            n_tri,
            &mut first,
        )
    };
    assert_eq!(st, rsa_status::RSA_OK, "{}", last_error());
    assert_eq!(first, 0);
    // A sphere after them gets the next id: the zero-area ones kept theirs.
    let sph = [0.0f32, 0.0, 6.0, 0.5];
    let mut sid = 0u32;
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            rsa_scene_add_spheres(s, sph.as_ptr(), 1, &mut sid),
            rsa_status::RSA_OK
        );
        assert_eq!(sid as usize, n_tri);
        assert_eq!(rsa_scene_size(s), n_tri + 1);
    }

    // The rays: an image of the sphere from the side, and rays aimed at
    // what has zero area: down onto each pole, along the pole's axis and
    // through the point and the sliver (where rounding of a test that
    // looked at them could hit).
    let mut rays = Vec::new();
    let m = 48;
    for py in 0..m {
        for px in 0..m {
            let (x, y) = (
                -1.2 + 2.4 * (px as f32 + 0.5) / m as f32,
                -1.2 + 2.4 * (py as f32 + 0.5) / m as f32,
            );
            rays.push(ray([x, -4.0, y], [0.0, 1.0, 0.0]));
        }
    }
    for z in [2.0f32, -2.0] {
        rays.push(ray([0.0, 0.0, z], [0.0, 0.0, -z]));
        rays.push(ray([0.0, 0.0, z * 3.0], [0.0, 0.0, -z]));
        for k in 0..16 {
            let a = k as f32 * 0.39;
            rays.push(ray([0.0, 0.0, z], [1e-3 * a.cos(), 1e-3 * a.sin(), -z]));
        }
    }
    for (org, dir) in [
        ([3.0f32, 0.0, -1.0], [0.0f32, 0.0, 1.0]),
        ([3.0, -1.0, 0.0], [0.0, 1.0, 0.0]),
        ([2.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.05, 3.0, 1.0], [0.0, 0.0, -1.0]),
        ([0.2, 2.0, 0.6], [0.0, 1.0, 0.0]),
        ([0.1, 3.0, 0.3], [-0.3, 0.0, 0.1]),
        ([0.0, 3.0, 0.0], [0.1, 0.0, 0.3]),
    ] {
        rays.push(ray(org, dir));
    }

    let answers =
        |a: *mut rsa_accel| -> Vec<Option<rsa_hit>> { rays.iter().map(|r| shoot(a, r)).collect() };
    let naive = build(s, "naive").unwrap();
    let want = answers(naive);
    // SAFETY: freed once.
    unsafe { rsa_free(naive) };
    let hits = want.iter().flatten().count();
    assert!(hits > 1200, "the image sees the sphere ({hits} hits)");
    for accel in [
        "naive",
        "grid",
        "kdtree",
        "bvh",
        "bvh:width=4",
        "embree",
        "embree:geometry=user",
    ] {
        let a = build(s, accel).unwrap_or_else(|e| panic!("{accel}: {e:?} {}", last_error()));
        let got = answers(a);
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            if let Some(h) = g {
                assert!(
                    !zero.get(h.id as usize).copied().unwrap_or(false),
                    "{accel}: ray {i} hit zero-area triangle {}",
                    h.id
                );
            }
            match (g, w) {
                (None, None) => {}
                (Some(g), Some(w)) => {
                    // A ray through an edge may take either neighbour.
                    assert!(
                        (g.t - w.t).abs() <= 1e-5 * w.t.abs(),
                        "{accel}: ray {i} t {} (id {}), naive {} (id {})",
                        g.t,
                        g.id,
                        w.t,
                        w.id
                    );
                    if !accel.starts_with("embree") {
                        assert!(
                            g.id == w.id || g.t == w.t,
                            "{accel}: ray {i} id {} not {}",
                            g.id,
                            w.id
                        );
                    }
                }
                _ => panic!("{accel}: ray {i} {g:?}, naive {w:?}"),
            }
        }
        let out = report(a);
        assert_eq!(out.n_obj as usize, n_tri + 1, "{accel}");
        assert_eq!(out.n_degenerate, n_zero, "{accel}");
        let mut buf = vec![0 as c_char; 1 << 16];
        let mut written = 0usize;
        // SAFETY: a live accel and a buffer of the capacity given.
        let st = unsafe { rsa_report_json(a, buf.as_mut_ptr(), buf.len(), &mut written) };
        assert_eq!(st, rsa_status::RSA_OK);
        // SAFETY: NUL-terminated by rsa_report_json.
        let json = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["n_degenerate"], n_zero, "{accel}");
        // SAFETY: freed once.
        unsafe { rsa_free(a) };
    }

    // A caller whose struct ends at `k` gets no n_degenerate written.
    let a = build(s, "bvh").unwrap();
    let old = std::mem::offset_of!(rsa_output, n_degenerate);
    let mut buf = [0xABu8; std::mem::size_of::<rsa_output>()];
    buf[..4].copy_from_slice(&(old as u32).to_ne_bytes());
    // SAFETY: a live accel and a buffer of the whole struct.
    assert_eq!(
        unsafe { rsa_report(a, buf.as_mut_ptr().cast()) },
        rsa_status::RSA_OK
    );
    assert!(buf[old..].iter().all(|&b| b == 0xAB));
    // SAFETY: freed once each.
    unsafe {
        rsa_free(a);
        rsa_scene_free(s);
    }
}

#[test]
fn zero_area_polygons_keep_their_ids_and_are_never_hit() {
    let s = rsa_scene_new();
    let line = [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 3.0, 0.0, 0.0,
    ];
    let point = [1.0f32, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let square = [
        0.0f32, -1.0, 2.0, 3.0, -1.0, 2.0, 3.0, 1.0, 2.0, 0.0, 1.0, 2.0,
    ];
    let mut ids = [9u32; 3];
    // SAFETY: a live scene; arrays of the lengths given.
    unsafe {
        for (k, (p, n)) in [(&line[..], 4), (&point[..], 3), (&square[..], 4)]
            .into_iter()
            .enumerate()
        {
            assert_eq!(
                rsa_scene_add_polygon(s, p.as_ptr(), n, &mut ids[k]),
                rsa_status::RSA_OK,
                "{}",
                last_error()
            );
        }
    }
    assert_eq!(ids, [0, 1, 2]);
    for accel in ["naive", "grid", "kdtree", "bvh", "embree"] {
        let a = build(s, accel).unwrap();
        // Along the line and onto it, through the point: only the square.
        for (org, dir) in [
            ([1.5f32, 0.0, -1.0], [0.0f32, 0.0, 1.0]),
            ([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            ([1.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ] {
            let h = shoot(a, &ray(org, dir));
            assert!(h.is_none_or(|h| h.id == 2), "{accel}: {org:?} hit {h:?}");
        }
        let h = shoot(a, &ray([1.5, 0.0, -1.0], [0.0, 0.0, 1.0])).unwrap();
        assert_eq!((h.id, h.t), (2, 3.0), "{accel}");
        assert_eq!(report(a).n_degenerate, 2, "{accel}");
        // SAFETY: freed once.
        unsafe { rsa_free(a) };
    }
    // SAFETY: freed once.
    unsafe { rsa_scene_free(s) };
}

/// A trace that cannot be written (the target a device, a FIFO, a folder)
/// fails `rsa_build` with `RSA_ERR_IO` and a message that says what the
/// path is; nothing is replaced.
#[test]
fn a_trace_or_report_to_a_special_file_is_refused() {
    let s = one_sphere();
    for (target, what) in [("/dev/full", "character device"), ("/tmp", "a directory")] {
        let e = build(s, &format!("grid;mode=record;trace={target}")).unwrap_err();
        assert_eq!(e, rsa_status::RSA_ERR_IO);
        assert_error("rsa_build", &[target, what]);
        let e = build(s, &format!("grid;mode=replay;trace={target}")).unwrap_err();
        assert_eq!(e, rsa_status::RSA_ERR_IO);
        assert_error("rsa_build", &[target, what]);
    }
    let a = build(s, "grid;report=/dev/full").unwrap();
    // SAFETY: a live accel; no struct to fill.
    assert_eq!(unsafe { rsa_report(a, null_mut()) }, rsa_status::RSA_ERR_IO);
    assert_error("rsa_report", &["/dev/full", "character device"]);
    // SAFETY: live handles, freed once.
    unsafe {
        rsa_free(a);
        rsa_scene_free(s);
    }
    use std::os::unix::fs::FileTypeExt;
    let m = std::fs::symlink_metadata("/dev/full").unwrap();
    assert!(m.file_type().is_char_device());
}

/// A trace closed at exit on a full disk leaves neither the trace nor its
/// temporary file.
#[test]
fn a_trace_closed_at_exit_on_a_full_disk_leaves_nothing() {
    const CHILD: &str = "C_ABI_EXIT_CHILD_FULL";
    if let Some(dir) = std::env::var_os(CHILD) {
        // In the child process: a recording accel never freed, with more
        // answers than the file system holds.
        let dir = PathBuf::from(dir);
        let s = one_sphere();
        let spec = format!("grid;mode=record;trace={}", dir.join("t.trace").display());
        let a = build(s, &spec).unwrap();
        for _ in 0..10_000 {
            assert!(shoot(a, &ray([0.0; 3], [1.0, 0.0, 0.0])).is_some());
        }
        return;
    }
    let dir = tmp("at-exit-full");
    let Some(m) = common::Mount::tmpfs(&dir, "64k") else {
        return;
    };
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_trace_closed_at_exit_on_a_full_disk_leaves_nothing",
            "--test-threads=1",
        ])
        .env(CHILD, &dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("librsa: at exit: cannot write trace") && err.contains("No space left"),
        "the failure is told: {err}"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.is_empty(), "left behind: {names:?}");
    drop(m);
}
