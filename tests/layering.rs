//! The one-way rule of `src/` (docs/architecture.md): each room of the
//! library and the rooms it may import. A room added to `src/` is one line
//! here; a room missing from the table, a circle in it, or an import the
//! table does not allow fails the test, naming the file and the line.

#[path = "common/layering.rs"]
mod layering;

use std::path::Path;

use layering::Room;

/// Bottom to top: a room imports only rooms above it in this list.
#[rustfmt::skip]
const ROOMS: &[Room] = &[
    ("error",    &[]),
    ("isa",      &[]),
    ("files",    &["error"]),
    ("geometry", &["error", "isa"]),
    ("scene",    &["error", "geometry"]),
    ("mesh",     &["error", "files", "geometry", "scene"]),
    ("stats",    &["error", "geometry", "isa"]),
    ("embree",   &["error", "geometry", "scene", "stats"]),
    ("ideal",    &["error", "files", "geometry", "scene", "stats"]),
    ("accel",    &["error", "isa", "geometry", "scene", "stats", "embree", "ideal"]),
    ("report",   &["error", "files", "isa", "geometry", "scene", "stats"]),
    ("run",      &["error", "files", "isa", "geometry", "scene", "stats", "ideal", "accel", "report"]),
    ("spd",      &["error", "files", "geometry", "scene", "mesh", "stats", "accel", "report", "run"]),
    ("profile",  &["error", "files", "isa", "geometry", "scene", "stats", "ideal", "accel", "report", "run", "spd"]),
    ("bench",    &["error", "files", "isa", "geometry", "scene", "stats", "embree", "accel", "report", "run", "spd"]),
    ("compare",  &["error", "files", "report"]),
    ("ffi",      &["error", "files", "isa", "geometry", "scene", "mesh", "stats", "ideal", "accel", "report", "run", "spd"]),
];

fn src() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn every_import_in_src_runs_down_the_table() {
    layering::check(&src(), ROOMS);
}

#[test]
fn an_import_up_the_table_is_found() {
    // The check itself, on a room that imports one above it.
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir_all(src.join("low")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod low;\npub mod high;\n").unwrap();
    std::fs::write(
        src.join("low/mod.rs"),
        "//! Names crate::high in a comment only.\nuse crate::{\n    error::E,\n    high::Up,\n};\n",
    )
    .unwrap();
    std::fs::write(src.join("high.rs"), "use crate::low::Down;\n").unwrap();
    std::fs::write(src.join("error.rs"), "").unwrap();
    let table: &[Room] = &[("error", &[]), ("low", &["error"]), ("high", &["low"])];
    let wrong = layering::wrong_imports(src, table);
    assert_eq!(wrong.len(), 1, "{wrong:?}");
    assert_eq!(
        (wrong[0].from.as_str(), wrong[0].to.as_str(), wrong[0].line),
        ("low", "high", 4)
    );
    assert!(layering::table_problems(src, table).is_empty());
    let circle: &[Room] = &[("error", &[]), ("low", &["high"]), ("high", &["low"])];
    assert!(layering::table_problems(src, circle)
        .iter()
        .any(|p| p.contains("circle")));
    let missing: &[Room] = &[("low", &[]), ("high", &["low"])];
    assert!(layering::table_problems(src, missing)
        .iter()
        .any(|p| p.contains("'error'")));
}

#[test]
fn groups_paths_and_strings_are_read_as_code() {
    let code = "use crate::{a::X, b::{Y, Z}};\nfn f() { crate::c::g(); $crate::d::h(); }\nlet s = \"not // a comment\"; crate::e::k();";
    let rooms: Vec<String> = layering::rooms_named(code)
        .into_iter()
        .map(|(_, r)| r)
        .collect();
    assert_eq!(rooms, ["a", "b", "c", "d", "e"]);
    assert_eq!(layering::code_of("x // crate::f"), "x ");
}
