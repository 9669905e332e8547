//! Debian's Embree for the tests that compare against it: load it, and when
//! it is missing install `libembree-dev` (only as root, where `apt-get`
//! exists; `apt-get update` first if the plain install fails), then load it
//! again. A test that still cannot have it fails in CI (`CI` set) and is
//! skipped elsewhere, with a `SKIPPED:` line saying why.
#![allow(dead_code)]

use std::sync::OnceLock;

#[path = "apt.rs"]
mod apt;

const PACKAGE: &str = "libembree-dev";

/// Load Embree, installing it first when needed; the first caller does the
/// work, concurrent callers wait for its answer.
pub fn ensure() -> Result<(), String> {
    static STATE: OnceLock<Result<(), String>> = OnceLock::new();
    STATE
        .get_or_init(|| {
            if rsa::embree::available().is_ok() {
                return Ok(());
            }
            let installed = apt::install(PACKAGE);
            rsa::embree::available().map_err(|e| match installed {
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
