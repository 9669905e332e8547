//! Debian's Embree for the tests that compare against it: load it, and when
//! it is missing install `libembree-dev` (only as root, where `apt-get`
//! exists; `apt-get update` first if the plain install fails), then load it
//! again. A test that still cannot have it fails in CI (`CI` set) and is
//! skipped elsewhere, with a `SKIPPED:` line saying why.
#![allow(dead_code)]

use std::process::Command;
use std::sync::OnceLock;

const PACKAGE: &str = "libembree-dev";

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

fn apt_get(args: &[&str]) -> Result<(), String> {
    let out = Command::new("apt-get")
        .args(args)
        .env("DEBIAN_FRONTEND", "noninteractive")
        .output()
        .map_err(|e| format!("apt-get {}: {e}", args.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = err.lines().rev().take(3).collect();
        Err(format!(
            "apt-get {} failed ({}): {}",
            args.join(" "),
            out.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        ))
    }
}

fn install() -> Result<(), String> {
    if !is_root() {
        return Err(format!("not root, so {PACKAGE} was not installed"));
    }
    if Command::new("apt-get").arg("--version").output().is_err() {
        return Err(format!("no apt-get here to install {PACKAGE} with"));
    }
    eprintln!("Embree not found: running apt-get install -y {PACKAGE}");
    if apt_get(&["install", "-y", PACKAGE]).is_ok() {
        return Ok(());
    }
    eprintln!("apt-get install failed: running apt-get update and trying again");
    apt_get(&["update"])?;
    apt_get(&["install", "-y", PACKAGE])
}

/// Load Embree, installing it first when needed; the first caller does the
/// work, concurrent callers wait for its answer.
pub fn ensure() -> Result<(), String> {
    static STATE: OnceLock<Result<(), String>> = OnceLock::new();
    STATE
        .get_or_init(|| {
            if rsa::ffi::embree::available().is_ok() {
                return Ok(());
            }
            let installed = install();
            rsa::ffi::embree::available().map_err(|e| match installed {
                Ok(()) => format!("{e} (even after installing {PACKAGE})"),
                Err(why) => format!("{e} ({why})"),
            })
        })
        .clone()
}

/// Whether `test` can go on with Embree. Without it: panics in CI, else
/// prints `SKIPPED: ...` and returns false.
pub fn require(test: &str) -> bool {
    match ensure() {
        Ok(()) => true,
        Err(e) if std::env::var_os("CI").is_some() => {
            panic!("{test}: Debian's Embree is required in CI: {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED: {test}: {e}");
            false
        }
    }
}
