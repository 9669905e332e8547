//! The other C and C++ examples: each compiles alone with the system
//! compilers and `-Wall -Wextra -Werror -pedantic` (C99 or C++17) and
//! runs: `user_geometry` (the application's own primitives through the
//! callbacks, every answer checked against its brute force, on every
//! RSA), `cpp_example` (C++17, two threads), and `embree_trace` (the SPD
//! tracer on Debian's Embree directly) beside `spdtrace`.

#[path = "common/apt.rs"]
mod apt;
#[path = "common/cbuild.rs"]
mod cbuild;
mod common;

use std::path::{Path, PathBuf};

use cbuild::{command, compile, root, spd_sources, spdtrace, text, work_dir, CXX_FLAGS, C_FLAGS};

fn exe(name: &str) -> PathBuf {
    work_dir("examples").join(format!("{name}-{}", std::process::id()))
}

#[test]
fn user_geometry_answers_right_on_every_rsa() {
    let bin = exe("user_geometry");
    compile(
        "cc",
        &C_FLAGS,
        &[root().join("c-examples/user_geometry.c")],
        &bin,
        &["-lrsa", "-lm"],
    );
    for accel in ["naive", "grid", "kdtree", "bvh"] {
        let out = command(&bin).arg(accel).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "user_geometry {accel}:\n{}",
            text(&out)
        );
        assert!(
            stdout.contains(&format!("accel: {accel}"))
                && stdout.contains("every answer agrees with the brute force"),
            "{}",
            text(&out)
        );
    }
}

#[test]
fn the_cpp17_example_compiles_clean_and_runs_on_two_threads() {
    let bin = exe("cpp_example");
    let mut flags = CXX_FLAGS.to_vec();
    flags.push("-pthread");
    compile(
        "c++",
        &flags,
        &[root().join("c-examples/cpp_example.cpp")],
        &bin,
        &["-lrsa"],
    );
    for accel in ["grid", "bvh"] {
        let out = command(&bin).arg(accel).output().unwrap();
        assert!(out.status.success(), "cpp_example {accel}:\n{}", text(&out));
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("all answers right on two threads"),
            "{}",
            text(&out)
        );
    }
}

#[test]
fn every_c_example_compiles_with_werror() {
    for name in ["minimal", "probe_grid", "user_geometry"] {
        let bin = exe(&format!("{name}-werror"));
        compile(
            "cc",
            &C_FLAGS,
            &[root().join(format!("c-examples/{name}.c"))],
            &bin,
            &["-lrsa", "-lm"],
        );
    }
    spdtrace();
}

/// Embree 3's headers, installed (libembree-dev) when missing and root.
fn embree_headers() -> Result<(), String> {
    apt::ensure_files(
        || Path::new("/usr/include/embree3/rtcore.h").is_file(),
        "libembree-dev",
    )
}

fn stats(json: &Path) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap();
    v["ray_stats"].clone()
}

/// The same tracer on Embree: the eye rays of the two must agree almost
/// everywhere (Embree's triangle test decides edge cases its own way).
#[test]
fn embree_trace_agrees_with_spdtrace() {
    if let Err(e) = embree_headers() {
        if std::env::var_os("CI").is_some() {
            panic!("embree_trace: Embree 3's headers are required in CI: {e}");
        }
        eprintln!("SKIPPED: embree_trace: no /usr/include/embree3/rtcore.h ({e})");
        return;
    }
    let bin = exe("embree_trace");
    let mut sources = vec![root().join("c-examples/embree_trace.c")];
    sources.extend(spd_sources());
    let mut flags = C_FLAGS.to_vec();
    flags.extend(["-ffp-contract=off", "-pthread"]);
    compile("cc", &flags, &sources, &bin, &["-lembree3", "-lm"]);
    let dir = work_dir("examples");
    for name in ["balls4", "gears4", "tree11", "teapot12"] {
        let scene = dir.join(format!("{name}.nff"));
        let s = rsa::spd::generate::builtin(name).unwrap().unwrap();
        std::fs::write(&scene, rsa::spd::nff::write(&s)).unwrap();
        let run = |exe: &Path, tag: &str| {
            let json = dir.join(format!("{name}-{tag}.json"));
            let ppm = dir.join(format!("{name}-{tag}.ppm"));
            let out = command(exe)
                .arg(&scene)
                .args(["--size", "65", "--threads", "2", "--json"])
                .arg(&json)
                .arg("-o")
                .arg(&ppm)
                .output()
                .unwrap();
            assert!(out.status.success(), "{tag} {name}:\n{}", text(&out));
            (stats(&json), std::fs::read(&ppm).unwrap())
        };
        let (e, e_img) = run(&bin, "embree");
        let (r, r_img) = run(spdtrace(), "rsa");
        let mut line = format!("{name}:");
        for key in [
            "UsedIntPrimRay",
            "ShadowRay",
            "UsedIntShadRay",
            "ReflectionRay",
            "RefractionRay",
        ] {
            let (a, b) = (e[key].as_u64().unwrap(), r[key].as_u64().unwrap());
            assert!(
                a.abs_diff(b) as f64 <= 2.0 + 1e-3 * b as f64,
                "{name} {key}: Embree {a}, librsa {b}"
            );
            line.push_str(&format!(" {key} {a}/{b}"));
        }
        assert_eq!(e_img.len(), r_img.len());
        let off = e_img
            .iter()
            .zip(&r_img)
            .filter(|(a, b)| a.abs_diff(**b) > 1)
            .count();
        assert!(
            off as f64 <= 0.005 * e_img.len() as f64,
            "{name}: {off} of {} channels differ by more than 1/255",
            e_img.len()
        );
        println!("{line}; {off} channels differ by more than 1/255");
    }
}
