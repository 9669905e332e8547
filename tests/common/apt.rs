//! Debian packages that a test needs (valgrind, cmake, pkg-config): when
//! the tool is missing and the tests run as root where `apt-get` exists,
//! install the package (`apt-get update` first if the plain install
//! fails), as `.ci/run` does on a fresh machine.
#![allow(dead_code)]

use std::collections::HashMap;
use std::process::Command;
use std::sync::Mutex;

fn works(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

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
        return Ok(());
    }
    let err = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = err.lines().rev().take(3).collect();
    Err(format!(
        "apt-get {} failed ({}): {}",
        args.join(" "),
        out.status,
        tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
    ))
}

/// Install `package` (several, separated by spaces) when root where
/// `apt-get` exists.
pub fn install(package: &str) -> Result<(), String> {
    if !is_root() {
        return Err(format!("not root, so {package} was not installed"));
    }
    if Command::new("apt-get").arg("--version").output().is_err() {
        return Err(format!("no apt-get here to install {package} with"));
    }
    eprintln!("running apt-get install -y {package}");
    // `package` may name several, separated by spaces.
    let args: Vec<&str> = ["install", "-y"]
        .into_iter()
        .chain(package.split_whitespace())
        .collect();
    if apt_get(&args).is_ok() {
        return Ok(());
    }
    apt_get(&["update"])?;
    apt_get(&args)
}

/// Makes `tool` (answering `--version`) available, installing `package`
/// when it is missing. One installation at a time; the answer is kept.
pub fn ensure(tool: &str, package: &str) -> Result<(), String> {
    static DONE: Mutex<Option<HashMap<String, Result<(), String>>>> = Mutex::new(None);
    let mut done = DONE.lock().unwrap_or_else(|e| e.into_inner());
    let map = done.get_or_insert_with(HashMap::new);
    if let Some(r) = map.get(tool) {
        return r.clone();
    }
    let r = if works(tool) {
        Ok(())
    } else {
        install(package).and_then(|()| {
            if works(tool) {
                Ok(())
            } else {
                Err(format!("{tool} still missing after installing {package}"))
            }
        })
    };
    map.insert(tool.to_string(), r.clone());
    r
}

/// Makes `present()` true by installing `package` when it is not (for
/// what is not a command, such as headers).
pub fn ensure_files(present: fn() -> bool, package: &str) -> Result<(), String> {
    if present() {
        return Ok(());
    }
    install(package)?;
    if present() {
        Ok(())
    } else {
        Err(format!("still missing after installing {package}"))
    }
}

/// Whether `test` can go on with `tool`. Without it: panics in CI (`CI`
/// set), else prints `SKIPPED: ...` and returns false.
pub fn require(test: &str, tool: &str, package: &str) -> bool {
    match ensure(tool, package) {
        Ok(()) => true,
        Err(e) if std::env::var_os("CI").is_some() => {
            panic!("{test}: {tool} is required in CI: {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED: {test}: {e}");
            false
        }
    }
}
