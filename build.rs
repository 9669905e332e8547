//! The shared library's soname, and the facts of the build that every
//! saved measurement records (the compiler, its flags, the commit).

use std::process::Command;

fn output(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // C programs link against `librsa.so` and record `librsa.so.0`, the
    // ABI's major version (API.md).
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,librsa.so.0");
    }
    // A measurement is comparable with another only on the same compiler
    // and code (the paper's COMP and IMPL), so both are recorded.
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = output(Command::new(&rustc).arg("-V")).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=RSA_RUSTC_VERSION={version}");
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    println!("cargo:rustc-env=RSA_TARGET_FEATURES={features}");
    let opt = std::env::var("OPT_LEVEL").unwrap_or_default();
    let profile = std::env::var("PROFILE").unwrap_or_default();
    println!("cargo:rustc-env=RSA_BUILD_PROFILE={profile}, opt-level {opt}");
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let git = |args: &[&str]| output(Command::new("git").arg("-C").arg(&dir).args(args));
    // Outside a checkout (a packaged crate) there is no commit to name.
    // The commit checked out when the build script last ran: a new commit
    // runs it again, an edit since the last commit does not show.
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_default();
    println!("cargo:rustc-env=RSA_GIT_COMMIT={commit}");
    for path in ["HEAD", "logs/HEAD"] {
        if let Some(p) = git(&["rev-parse", "--git-path", path]) {
            let p = std::path::Path::new(&dir).join(p);
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
}
