//! What the shim's tests of C programs share: gcc, `libembree-dev`,
//! binutils and `embree-tools` (for `embree_verify`; installed with
//! `apt-get install -y` when missing and root, else the test prints
//! `SKIPPED:`, and fails in CI), the built `librsa_embree3.so`, compiling a program of `tests/c` against the real
//! header and running it under stock Embree or under the shim.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[path = "../../../tests/common/apt.rs"]
pub mod apt;

/// The librsa accelerators every swap-mode answer is checked with.
pub const ACCELS: [&str; 4] = ["bvh", "kdtree", "grid", "naive"];

fn have() -> bool {
    Path::new("/usr/include/embree3/rtcore.h").exists()
        && Path::new("/usr/bin/embree_verify").exists()
        && Command::new("gcc").arg("--version").output().is_ok()
        && Command::new("nm").arg("--version").output().is_ok()
}

/// The Debian packages these tests need.
const PACKAGES: &str = "gcc libembree-dev binutils embree-tools";

fn ensure() -> Result<(), String> {
    static STATE: OnceLock<Result<(), String>> = OnceLock::new();
    STATE
        .get_or_init(|| apt::ensure_files(have, PACKAGES))
        .clone()
}

/// Whether the test can run; `SKIPPED:` (outside CI) when not.
pub fn require(test: &str) -> bool {
    match ensure() {
        Ok(()) => true,
        Err(e) if std::env::var_os("CI").is_some() => panic!("{test}: required in CI: {e}"),
        Err(e) => {
            eprintln!("SKIPPED: {test}: {e}");
            false
        }
    }
}

/// This profile's `librsa_embree3.so` (cargo builds the cdylib with the
/// tests, into `deps/` beside the test executable).
pub fn shim() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for d in [deps, deps.parent().unwrap()] {
        let so = d.join("librsa_embree3.so");
        if so.is_file() {
            return so;
        }
    }
    panic!("librsa_embree3.so not found beside {}", exe.display());
}

pub fn work(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("embree3-shim")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `program` in `dir`, under the shim with `accel` when given; it must
/// succeed.
pub fn run(dir: &Path, program: &Path, accel: Option<&str>, env: &[(&str, &str)]) -> Output {
    run_program(dir, program, &[], accel, env)
}

/// As [`run`], with arguments, for a program found on the `PATH` too (the
/// Embree tutorials).
pub fn run_program(
    dir: &Path,
    program: impl AsRef<std::ffi::OsStr>,
    args: &[&str],
    accel: Option<&str>,
    env: &[(&str, &str)],
) -> Output {
    let program = program.as_ref();
    let mut c = Command::new(program);
    c.args(args)
        .current_dir(dir)
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .env_remove("RSA_EMBREE_MASKS")
        .env_remove("RSA_EMBREE_TRIANGLES");
    if let Some(a) = accel {
        c.env("LD_PRELOAD", shim()).env("RSA_ACCEL", a);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    let name = program.to_string_lossy();
    let out = c.output().unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        out.status.success(),
        "{name} {args:?} under {accel:?} failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Compile `tests/c/SOURCE` against the real header and libembree3.
pub fn compile(dir: &Path, source: &str) -> PathBuf {
    compile_with(dir, source, &[], source.trim_end_matches(".c"))
}

/// As [`compile`], with more gcc flags, into `dir/exe`.
pub fn compile_with(dir: &Path, source: &str, flags: &[&str], exe: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/c")
        .join(source);
    let out = dir.join(exe);
    let st = Command::new("gcc")
        .args(["-O1", "-std=gnu11"])
        .args(flags)
        .arg(&src)
        .arg("-o")
        .arg(&out)
        .args(["-lembree3", "-lm"])
        .status()
        .unwrap();
    assert!(st.success(), "gcc {}", src.display());
    out
}

pub fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// (% of pixels equal, % off by more than 2/255) of two binary PPMs.
pub fn compare_ppm(a: &Path, b: &Path) -> (f64, f64) {
    let read = |p: &Path| {
        let d = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let mut parts = d.splitn(4, |&c| c == b'\n');
        assert_eq!(parts.next(), Some(&b"P6"[..]), "{}", p.display());
        let size = parts.next().unwrap().to_vec();
        parts.next();
        (size, parts.next().unwrap().to_vec())
    };
    let ((sa, pa), (sb, pb)) = (read(a), read(b));
    assert_eq!(sa, sb, "image sizes");
    let n = pa.len() / 3;
    let (mut equal, mut far) = (0, 0);
    for (x, y) in pa.chunks(3).zip(pb.chunks(3)) {
        if x == y {
            equal += 1;
        } else if x.iter().zip(y).any(|(p, q)| p.abs_diff(*q) > 2) {
            far += 1;
        }
    }
    (
        100.0 * equal as f64 / n as f64,
        100.0 * far as f64 / n as f64,
    )
}
