//! The shim's layers (the table of `src/lib.rs`): a base, the two wings
//! over it that never import each other, and the exports on top. Every
//! `crate::ROOM` path in `src/` must be one its room may import, no room
//! may be missing from the table, and the table has no circle; the check
//! is librsa's own (`tests/common/layering.rs`). A new room is one line.

#[path = "../../tests/common/layering.rs"]
mod layering;

use std::path::Path;

use layering::Room;

/// Bottom to top: a room imports only rooms above it in this list.
#[rustfmt::skip]
const ROOMS: &[Room] = &[
    ("base",        &[]),
    ("swap",        &["base"]),
    ("passthrough", &["base"]),
    ("exports",     &["base", "swap", "passthrough"]),
];

#[test]
fn every_import_of_the_shim_runs_down_the_table() {
    layering::check(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), ROOMS);
}

#[test]
fn a_wing_that_imports_the_other_is_found() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let crossed: &[Room] = &[
        ("base", &[]),
        ("swap", &["base"]),
        ("passthrough", &[]),
        ("exports", &["base", "swap", "passthrough"]),
    ];
    // passthrough imports base, which this table forbids it.
    let wrong = layering::wrong_imports(&src, crossed);
    assert!(!wrong.is_empty());
    assert!(wrong
        .iter()
        .all(|w| w.from == "passthrough" && w.to == "base"));
}
