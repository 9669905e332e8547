//! The C side: the shared library's soname, and `c-examples/minimal.c`
//! built with the system C compiler against `include/rsa.h` and the
//! `librsa.so` cargo built for this profile, then run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[path = "common/cbuild.rs"]
mod cbuild;
use cbuild::{lib_dir, librsa_so, root, text};

fn work_dir() -> PathBuf {
    cbuild::work_dir("c_examples")
}

/// The dynamic section of an ELF file, as `readelf -d` (or `objdump -p`)
/// prints it.
fn dynamic_section(file: &Path) -> String {
    let tries: [(&str, &[&str]); 2] = [("readelf", &["-d"]), ("objdump", &["-p"])];
    for (tool, args) in tries {
        if let Ok(out) = Command::new(tool).args(args).arg(file).output() {
            if out.status.success() {
                return String::from_utf8_lossy(&out.stdout).into_owned();
            }
        }
    }
    panic!(
        "neither readelf nor objdump could read {} (install binutils)",
        file.display()
    );
}

#[test]
fn the_shared_library_has_soname_librsa_so_0() {
    let d = dynamic_section(&librsa_so());
    let soname = d
        .lines()
        .find(|l| l.contains("SONAME"))
        .unwrap_or_else(|| panic!("librsa.so has no SONAME:\n{d}"));
    assert!(soname.contains("librsa.so.0"), "{soname}");
}

/// `minimal` built once for all tests, and the folder holding the
/// `librsa.so.0` it needs (a link to this profile's `librsa.so`).
fn minimal() -> &'static (PathBuf, PathBuf) {
    static BUILT: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    BUILT.get_or_init(|| {
        let so = librsa_so();
        let dir = work_dir();
        let lib = dir.join("lib");
        std::fs::create_dir_all(&lib).unwrap();
        let link = lib.join("librsa.so.0");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&so, &link).unwrap();
        let exe = dir.join("minimal");
        let out = Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
            .arg(root().join("include"))
            .arg(root().join("c-examples/minimal.c"))
            .arg("-o")
            .arg(&exe)
            .arg("-L")
            .arg(lib_dir())
            .args(["-lrsa", "-lm"])
            .output()
            .expect("run the system C compiler cc");
        assert!(
            out.status.success(),
            "minimal.c does not build:\n{}",
            text(&out)
        );
        (exe, lib)
    })
}

/// Run `minimal` with `args`, the environment's RSA_* variables removed
/// and `env` set.
fn run_minimal(args: &[&str], env: &[(&str, &str)]) -> (Output, String) {
    let (exe, lib) = minimal();
    let mut cmd = Command::new(exe);
    cmd.args(args).env("LD_LIBRARY_PATH", lib);
    for (k, _) in std::env::vars() {
        if k.starts_with("RSA_") {
            cmd.env_remove(k);
        }
    }
    cmd.envs(env.iter().copied());
    let out = cmd.output().expect("run minimal");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    (out, stdout)
}

#[track_caller]
fn assert_passes(args: &[&str], env: &[(&str, &str)], accel: &str) {
    let (out, stdout) = run_minimal(args, env);
    assert!(
        out.status.success(),
        "minimal {args:?} failed:\n{}",
        text(&out)
    );
    for want in [
        &format!("accel: {accel}") as &str,
        "ray from x=5: id 2 at t=4",
        "ray from x=55: no hit",
        "unknown accelerator 'kdtre' (known: naive, grid",
        "rsa_shoot_n: ray 0 of 7",
        "n_obj 7, n_rays 39, n_hits 29, n_invalid 2",
        "\"n_rays\": 39",
        "\"t_inside\"",
        "minimal: all ",
    ] {
        assert!(
            stdout.contains(want),
            "minimal {args:?} does not print {want:?}:\n{}",
            text(&out)
        );
    }
}

#[test]
fn the_program_records_the_soname() {
    let (exe, _) = minimal();
    let d = dynamic_section(exe);
    assert!(
        d.lines()
            .any(|l| l.contains("NEEDED") && l.contains("librsa.so.0")),
        "minimal does not need librsa.so.0:\n{d}"
    );
}

#[test]
fn minimal_runs_with_naive() {
    assert_passes(&["naive"], &[], "naive");
}

#[test]
fn minimal_runs_with_grid() {
    assert_passes(&["grid"], &[], "grid:");
}

#[test]
fn minimal_runs_with_null_meaning_the_default() {
    let expected = format!("{}:", rsa::accel::DEFAULT);
    assert_passes(&[], &[], &expected);
}

#[test]
fn minimal_runs_with_null_meaning_rsa_accel() {
    assert_passes(&[], &[("RSA_ACCEL", "naive")], "naive");
}

#[test]
fn minimal_fails_on_an_accel_it_cannot_build() {
    let (out, _) = run_minimal(&["kdtre"], &[]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("rsa_build: unknown accelerator 'kdtre'"),
        "{}",
        text(&out)
    );
}

#[test]
fn the_makefile_builds_and_runs_minimal() {
    if Command::new("make").arg("--version").output().is_err() {
        eprintln!("SKIPPED: make is not installed");
        return;
    }
    librsa_so();
    let build = work_dir().join("make");
    let out = Command::new("make")
        .arg("-C")
        .arg(root().join("c-examples"))
        .arg(format!("LIBDIR={}", lib_dir().display()))
        .arg(format!("BUILD={}", build.display()))
        .arg("run")
        .arg("ARGS=grid")
        .env_remove("LD_LIBRARY_PATH")
        .env_remove("RSA_ACCEL")
        .output()
        .expect("run make");
    assert!(out.status.success(), "make run failed:\n{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("accel: grid:") && stdout.contains("minimal: all "),
        "{}",
        text(&out)
    );
}
