//! `c-examples/rsa_vs_embree.c` built with the system C compiler against
//! `include/rsa.h`, this profile's librsa and Debian's Embree, then run on
//! a small mesh and on built-in scenes: every answer checked, every table
//! printed, scenes Embree cannot get refused with the way out. Its timings
//! are not checked (a benchmark, not a timed test).

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

#[path = "common/cbuild.rs"]
mod cbuild;
use cbuild::{lib_dir, librsa_so, root, soname_dir, text};

fn embree_headers() -> bool {
    std::path::Path::new("/usr/include/embree3/rtcore.h").exists()
}

/// The program, built once.
fn program() -> &'static PathBuf {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        librsa_so();
        let exe = cbuild::work_dir("rsa_vs_embree").join("rsa_vs_embree");
        let out = Command::new("cc")
            .args(cbuild::C_FLAGS)
            .arg("-I")
            .arg(root().join("include"))
            .arg(root().join("c-examples/rsa_vs_embree.c"))
            .arg("-o")
            .arg(&exe)
            .arg("-L")
            .arg(lib_dir())
            .args(["-lrsa", "-lembree3", "-lm"])
            .output()
            .expect("run the system C compiler cc");
        assert!(
            out.status.success(),
            "rsa_vs_embree.c does not build:\n{}",
            text(&out)
        );
        exe
    })
}

fn run(args: &[&str]) -> (Output, String) {
    let out = Command::new(program())
        .args(args)
        .env("LD_LIBRARY_PATH", soname_dir())
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .output()
        .expect("run rsa_vs_embree");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    (out, stdout)
}

/// A small closed mesh: an octahedron subdivided into a sphere-like ball
/// of 8 * 4^3 triangles with shared vertices, written as OBJ.
fn ball_obj() -> PathBuf {
    let mut v: Vec<[f32; 3]> = vec![
        [1., 0., 0.],
        [-1., 0., 0.],
        [0., 1., 0.],
        [0., -1., 0.],
        [0., 0., 1.],
        [0., 0., -1.],
    ];
    let mut f: Vec<[usize; 3]> = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    for _ in 0..3 {
        let mut next = Vec::new();
        for t in &f {
            let m: Vec<usize> = (0..3)
                .map(|k| {
                    let (a, b) = (v[t[k]], v[t[(k + 1) % 3]]);
                    let p = [(a[0] + b[0]) / 2., (a[1] + b[1]) / 2., (a[2] + b[2]) / 2.];
                    let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                    v.push([p[0] / l, p[1] / l, p[2] / l]);
                    v.len() - 1
                })
                .collect();
            next.push([t[0], m[0], m[2]]);
            next.push([m[0], t[1], m[1]]);
            next.push([m[2], m[1], t[2]]);
            next.push([m[0], m[1], m[2]]);
        }
        f = next;
    }
    let mut s = String::new();
    for p in &v {
        s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in &f {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    let path = cbuild::work_dir("rsa_vs_embree").join("ball.obj");
    std::fs::write(&path, s).unwrap();
    path
}

#[track_caller]
fn assert_all_checked(out: &Output, stdout: &str, kinds: &[&str]) {
    assert!(out.status.success(), "{}", text(out));
    for kind in kinds {
        for who in ["bvh ", "kdtree "] {
            assert!(
                stdout
                    .lines()
                    .any(|l| l.starts_with(kind) && l.contains(who) && l.ends_with(" ok")),
                "no checked {kind} line for {who}:\n{stdout}"
            );
            assert!(
                stdout
                    .lines()
                    .any(|l| l.starts_with(kind) && l.contains(who) && l.contains('(')),
                "no timed {kind} line for {who}:\n{stdout}"
            );
        }
    }
    for row in ["embree ", "bvh ", "kdtree "] {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(row) && l.contains('.')),
            "no build row for {row}:\n{stdout}"
        );
    }
}

#[test]
fn a_mesh_is_shot_by_both_libraries_with_every_ray_kind() {
    if !embree_headers() {
        eprintln!("SKIPPED: no <embree3/rtcore.h> (apt-get install libembree-dev)");
        return;
    }
    let mesh = ball_obj();
    let (out, stdout) = run(&[
        mesh.to_str().unwrap(),
        "--n",
        "3000",
        "--rounds",
        "2",
        "--rays",
        "camera,random,shadow,diffuse,miss",
    ]);
    assert_all_checked(
        &out,
        &stdout,
        &["camera", "random", "shadow", "diffuse", "miss"],
    );
    assert!(stdout.contains("512 triangles"), "{stdout}");
}

#[test]
fn spheres_go_to_embree_as_sphere_points() {
    if !embree_headers() {
        eprintln!("SKIPPED: no <embree3/rtcore.h> (apt-get install libembree-dev)");
        return;
    }
    // balls: spheres and one polygon, split into triangles for Embree.
    let (out, stdout) = run(&["balls1", "--n", "3000", "--rounds", "1"]);
    assert_all_checked(&out, &stdout, &["camera", "random", "shadow", "diffuse"]);
    assert!(stdout.contains("spheres)"), "{stdout}");
}

#[test]
fn a_scene_with_cones_is_refused_with_the_way_out() {
    if !embree_headers() {
        eprintln!("SKIPPED: no <embree3/rtcore.h> (apt-get install libembree-dev)");
        return;
    }
    let (out, _) = run(&["rings1", "--n", "100", "--rounds", "1"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cones") && err.contains("rayshoot bench"),
        "{err}"
    );
}

#[test]
fn a_missing_file_is_an_error_naming_it() {
    if !embree_headers() {
        eprintln!("SKIPPED: no <embree3/rtcore.h> (apt-get install libembree-dev)");
        return;
    }
    let (out, _) = run(&["/nonexistent/mesh.obj"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/mesh.obj"), "{err}");
}
