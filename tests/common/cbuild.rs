//! Building the C and C++ examples from tests: where this profile's
//! `librsa.so` is, a folder with the `librsa.so.0` link that programs
//! record, and running the system compiler with the examples' flags.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Where cargo put this profile's `librsa.so`: `cargo test` builds the
/// cdylib into `target/<profile>/deps/` beside the test executable (the
/// copy one level up is refreshed only by `cargo build`), so `deps/`
/// comes first.
pub fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable's path");
    let deps = exe.parent().expect("the test executable has a folder");
    if deps.join("librsa.so").is_file() {
        return deps.to_path_buf();
    }
    deps.parent()
        .expect("the test executable lives in target/<profile>/deps")
        .to_path_buf()
}

pub fn librsa_so() -> PathBuf {
    let so = lib_dir().join("librsa.so");
    assert!(
        so.is_file(),
        "{} is missing: cargo builds it with the tests (crate-type cdylib)",
        so.display()
    );
    so
}

/// A scratch folder of this test binary.
pub fn work_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A folder holding only `librsa.so.0`, a link to this profile's library:
/// put it on `LD_LIBRARY_PATH` to run a program built with `-lrsa`.
pub fn soname_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let so = librsa_so();
        let lib = work_dir("soname").join(format!("lib-{}", std::process::id()));
        std::fs::create_dir_all(&lib).unwrap();
        let link = lib.join("librsa.so.0");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&so, &link).unwrap();
        lib
    })
}

pub fn text(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The examples' warning flags: the examples must compile clean with
/// them (C99 and C++17).
pub const C_FLAGS: [&str; 6] = [
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-O2",
];
pub const CXX_FLAGS: [&str; 6] = [
    "-std=c++17",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-O2",
];

/// The SPD helper sources of `c-examples/spd/`.
pub fn spd_sources() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("c-examples/spd"))
        .expect("c-examples/spd")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "c"))
        .collect();
    v.sort();
    v
}

/// Compiles `sources` into `exe` with `compiler` and `flags`, against
/// the header and this profile's library (plus `extra` at the end);
/// panics with the compiler's output when it fails.
pub fn compile(compiler: &str, flags: &[&str], sources: &[PathBuf], exe: &Path, extra: &[&str]) {
    let out = Command::new(compiler)
        .args(flags)
        .arg("-I")
        .arg(root().join("include"))
        .args(sources)
        .arg("-o")
        .arg(exe)
        .arg("-L")
        .arg(lib_dir())
        .args(extra)
        .output()
        .unwrap_or_else(|e| panic!("run the system compiler {compiler}: {e}"));
    assert!(
        out.status.success(),
        "{} does not build:\n{}",
        exe.display(),
        text(&out)
    );
}

/// `spdtrace` built once per test binary.
pub fn spdtrace() -> &'static Path {
    static EXE: OnceLock<PathBuf> = OnceLock::new();
    EXE.get_or_init(|| {
        let exe = work_dir("spdtrace").join(format!("spdtrace-{}", std::process::id()));
        let mut sources = vec![root().join("c-examples/spdtrace.c")];
        sources.extend(spd_sources());
        let mut flags = C_FLAGS.to_vec();
        flags.extend(["-g", "-ffp-contract=off", "-pthread"]);
        compile("cc", &flags, &sources, &exe, &["-lrsa", "-lm"]);
        exe
    })
}

/// A command for `exe` that finds `librsa.so.0` and sees none of the
/// caller's `RSA_*` variables.
pub fn command(exe: &Path) -> Command {
    let mut cmd = Command::new(exe);
    cmd.env("LD_LIBRARY_PATH", soname_dir());
    for (k, _) in std::env::vars() {
        if k.starts_with("RSA_") {
            cmd.env_remove(k);
        }
    }
    cmd
}
