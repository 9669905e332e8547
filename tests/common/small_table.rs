//! `rayshoot table` at its smallest settings, for the tests of what reads
//! its output: three RSAs on three scenes at 16 x 16 pixels, one round,
//! one run of each kind, no extra runs for precision. The figures are
//! noisy; the tests check how they are compared, not what they are.

use std::path::Path;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The arguments after `table`.
pub const ARGS: [&str; 19] = [
    "--accel",
    "grid,kdtree,bvh",
    "--scenes",
    "balls4,mount6,tetra6",
    "--runs",
    "1",
    "--replays",
    "1",
    "--replay-seconds",
    "0",
    "--repeat-seconds",
    "0",
    "--repeats-min",
    "1",
    "--precision",
    "0",
    "--size",
    "16",
    "--no-replay-cost",
];

/// Run the table into `dir/NAME.{json,md,svg}`; the JSON's path.
pub fn run(dir: &Path, name: &str) -> PathBuf {
    let json = dir.join(format!("{name}.json"));
    let md = dir.join(format!("{name}.md"));
    let svg = dir.join(format!("{name}.svg"));
    let out: Output = Command::new(env!("CARGO_BIN_EXE_rayshoot"))
        .arg("table")
        .args(ARGS)
        .arg("--json")
        .arg(&json)
        .arg("-o")
        .arg(&md)
        .arg("--svg")
        .arg(&svg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    json
}
