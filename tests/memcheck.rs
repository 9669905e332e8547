//! Every C and C++ example under valgrind's memcheck, and built with
//! `-fsanitize=address,undefined` against librsa: no error, and no leak
//! that the program can cause (memcheck's definite and indirect leaks,
//! LeakSanitizer's reports).
//!
//! What the library keeps to the end of the process on purpose (the
//! registry of live handles, per-thread counters, the clock's
//! calibration) is still reachable at exit, which neither tool counts as
//! a leak. Needs valgrind and gcc's sanitizer runtimes: installed with
//! `apt-get install -y` when missing and root, else the test prints
//! `SKIPPED:` (and fails in CI).

#[path = "common/apt.rs"]
mod apt;
#[path = "common/cbuild.rs"]
mod cbuild;
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use cbuild::{command, compile, root, spd_sources, text, work_dir, CXX_FLAGS, C_FLAGS};
use rsa::spd::{generate, nff};

fn have_valgrind() -> bool {
    Command::new("valgrind").arg("--version").output().is_ok()
}

fn require(test: &str, have: fn() -> bool, packages: &str) -> bool {
    match apt::ensure_files(have, packages) {
        Ok(()) => true,
        Err(e) if std::env::var_os("CI").is_some() => panic!("{test}: required in CI: {e}"),
        Err(e) => {
            eprintln!("SKIPPED: {test}: {e}");
            false
        }
    }
}

/// An example program and the arguments it runs with here: small enough
/// for valgrind, every kind of call the example makes.
struct Example {
    name: &'static str,
    sources: Vec<PathBuf>,
    cxx: bool,
    runs: Vec<Vec<String>>,
}

fn balls1() -> PathBuf {
    let path = work_dir("memcheck").join("balls1.nff");
    if !path.is_file() {
        let scene = generate::builtin("balls1").unwrap().unwrap();
        let tmp = path.with_extension(format!("nff.{}", std::process::id()));
        std::fs::write(&tmp, nff::write(&scene)).unwrap();
        std::fs::rename(&tmp, &path).unwrap();
    }
    path
}

fn examples() -> Vec<Example> {
    let c = |f: &str| root().join("c-examples").join(f);
    let scene = balls1().display().to_string();
    let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let mut spd = vec![c("spdtrace.c")];
    spd.extend(spd_sources());
    vec![
        Example {
            name: "minimal",
            sources: vec![c("minimal.c")],
            cxx: false,
            runs: vec![args(&["bvh"]), args(&["kdtree"]), args(&["grid"])],
        },
        Example {
            name: "user_geometry",
            sources: vec![c("user_geometry.c")],
            cxx: false,
            runs: vec![args(&["bvh"]), args(&["naive"])],
        },
        Example {
            name: "probe_grid",
            sources: vec![c("probe_grid.c")],
            cxx: false,
            runs: vec![args(&[&scene, "16"])],
        },
        Example {
            name: "spdtrace",
            sources: spd,
            cxx: false,
            runs: vec![
                args(&[&scene, "--size", "16", "--accel", "bvh"]),
                args(&[
                    &scene,
                    "--size",
                    "16",
                    "--accel",
                    "kdtree",
                    "--threads",
                    "2",
                ]),
            ],
        },
        Example {
            name: "cpp_example",
            sources: vec![c("cpp_example.cpp")],
            cxx: true,
            runs: vec![args(&["grid"])],
        },
    ]
}

fn build(e: &Example, extra_flags: &[&str], tag: &str) -> PathBuf {
    let exe = work_dir("memcheck").join(format!("{}-{tag}-{}", e.name, std::process::id()));
    let mut flags: Vec<&str> = if e.cxx {
        CXX_FLAGS.to_vec()
    } else {
        C_FLAGS.to_vec()
    };
    flags.extend(["-g", "-pthread", "-ffp-contract=off"]);
    flags.extend(extra_flags);
    let (compiler, libs): (&str, &[&str]) = if e.cxx {
        ("c++", &["-lrsa"])
    } else {
        ("cc", &["-lrsa", "-lm"])
    };
    compile(compiler, &flags, &e.sources, &exe, libs);
    exe
}

fn run_in(dir: &Path, cmd: &mut Command) -> std::process::Output {
    cmd.current_dir(dir).output().unwrap()
}

#[test]
fn every_example_is_clean_under_valgrind_memcheck() {
    let test = "every_example_is_clean_under_valgrind_memcheck";
    if !require(test, have_valgrind, "valgrind") {
        return;
    }
    let dir = work_dir("memcheck");
    for e in examples() {
        let exe = build(&e, &[], "plain");
        for args in &e.runs {
            let mut cmd = command(Path::new("valgrind"));
            cmd.args([
                "--error-exitcode=99",
                "--leak-check=full",
                "--errors-for-leak-kinds=definite,indirect",
                "--show-leak-kinds=definite,indirect",
                "-q",
            ])
            .arg(&exe)
            .args(args);
            let out = run_in(&dir, &mut cmd);
            assert!(
                out.status.success(),
                "{} {args:?} under memcheck:\n{}",
                e.name,
                text(&out)
            );
            println!("{test}: {} {args:?}: no error, no leak", e.name);
        }
    }
}

/// gcc's sanitizer runtimes (libasan, libubsan) come with gcc's own
/// development package.
fn have_sanitizers() -> bool {
    let dir = work_dir("memcheck");
    let src = dir.join("probe.c");
    std::fs::write(&src, "int main(void) { return 0; }\n").unwrap();
    Command::new("cc")
        .args(["-fsanitize=address,undefined", "-o"])
        .arg(dir.join("probe"))
        .arg(&src)
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn every_example_is_clean_under_address_and_undefined_behaviour_sanitizers() {
    let test = "every_example_is_clean_under_address_and_undefined_behaviour_sanitizers";
    if !require(test, have_sanitizers, "gcc g++") {
        return;
    }
    let dir = work_dir("memcheck");
    for e in examples() {
        let exe = build(
            &e,
            &[
                "-fsanitize=address,undefined",
                "-fno-sanitize-recover=all",
                "-fno-omit-frame-pointer",
            ],
            "asan",
        );
        for args in &e.runs {
            let mut cmd = command(&exe);
            cmd.args(args)
                .env(
                    "ASAN_OPTIONS",
                    "detect_leaks=1:abort_on_error=0:exitcode=99",
                )
                .env("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1");
            let out = run_in(&dir, &mut cmd);
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                out.status.success()
                    && !err.contains("Sanitizer")
                    && !err.contains("runtime error"),
                "{} {args:?} with the sanitizers:\n{}",
                e.name,
                text(&out)
            );
            println!("{test}: {} {args:?}: no error, no leak", e.name);
        }
    }
}
