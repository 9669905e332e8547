//! The crate's layers (the table of `src/lib.rs`): every `crate::ROOM`
//! path in `src/` (a room is the first segment under `src/`: `base`,
//! `swap`, `passthrough`, `exports`) must be one that its own room may
//! import, and the table itself must have no circle. A new room is one
//! line of [`ALLOWED`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each room and the rooms it may import (its own is always allowed).
const ALLOWED: &[(&str, &[&str])] = &[
    ("base", &[]),
    ("swap", &["base"]),
    ("passthrough", &["base"]),
    ("exports", &["base", "swap", "passthrough"]),
];

/// The crate root, which declares the rooms and imports none.
const ROOT: &str = "lib";

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            e.unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
                .path()
        })
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The room of a file: the first segment of its path under `src/` (a
/// file's stem at the top).
fn room_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap_or(file);
    let first = rel
        .components()
        .next()
        .map(|c| c.as_os_str().to_string_lossy().into_owned());
    let first = first.unwrap_or_default();
    first.strip_suffix(".rs").unwrap_or(&first).to_string()
}

/// The code of a file without its comments (doc comments name other
/// rooms freely; only code imports).
fn code(text: &str) -> String {
    let mut out = String::new();
    let mut in_block = false;
    for line in text.lines() {
        let mut rest = line;
        let mut kept = String::new();
        loop {
            if in_block {
                match rest.find("*/") {
                    Some(i) => {
                        rest = &rest[i + 2..];
                        in_block = false;
                    }
                    None => break,
                }
            } else {
                let line_comment = rest.find("//");
                let block = rest.find("/*");
                match (line_comment, block) {
                    (Some(l), Some(b)) if b < l => {
                        kept.push_str(&rest[..b]);
                        rest = &rest[b + 2..];
                        in_block = true;
                    }
                    (Some(l), _) => {
                        kept.push_str(&rest[..l]);
                        break;
                    }
                    (None, Some(b)) => {
                        kept.push_str(&rest[..b]);
                        rest = &rest[b + 2..];
                        in_block = true;
                    }
                    (None, None) => {
                        kept.push_str(rest);
                        break;
                    }
                }
            }
        }
        out.push_str(&kept);
        out.push('\n');
    }
    out
}

fn ident_at(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The rooms a piece of code names through `crate::ROOM` or
/// `crate::{ROOM, ...}`, with the line of each.
fn rooms_named(code: &str) -> Vec<(String, usize)> {
    let mut named = Vec::new();
    for (n, line) in code.lines().enumerate() {
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].chars().last();
            rest = &rest[i + "crate::".len()..];
            // `rsa_crate::` or the like is another name.
            if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
                continue;
            }
            if let Some(group) = rest.strip_prefix('{') {
                // A group: each top-level path's first segment (on this
                // line; the crate's groups are formatted on one).
                let mut depth = 0;
                let mut start = true;
                for (j, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => break,
                        '}' => depth -= 1,
                        ',' if depth == 0 => start = true,
                        c if start && (c.is_ascii_alphabetic() || c == '_') => {
                            named.push((ident_at(&group[j..]).to_string(), n + 1));
                            start = false;
                        }
                        _ => {}
                    }
                }
            } else {
                let room = ident_at(rest);
                if !room.is_empty() {
                    named.push((room.to_string(), n + 1));
                }
            }
        }
    }
    named
}

fn table() -> BTreeMap<&'static str, BTreeSet<&'static str>> {
    ALLOWED
        .iter()
        .map(|(room, may)| (*room, may.iter().copied().collect()))
        .collect()
}

/// The edges of the shim's code that the table does not allow, as
/// messages.
fn violations(src: &Path) -> Vec<String> {
    let table = table();
    let mut list = Vec::new();
    files(src, &mut list);
    assert!(!list.is_empty(), "no files under {}", src.display());
    let mut wrong = Vec::new();
    for file in &list {
        let room = room_of(src, file);
        let text =
            std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let may = if room == ROOT {
            Some(BTreeSet::new())
        } else {
            table.get(room.as_str()).cloned()
        };
        let Some(may) = may else {
            wrong.push(format!(
                "{}: room `{room}` is not in the table of tests/layering.rs",
                file.display()
            ));
            continue;
        };
        for (named, line) in rooms_named(&code(&text)) {
            if named == room || may.contains(named.as_str()) {
                continue;
            }
            let why = if table.contains_key(named.as_str()) {
                format!("`{room}` may not import `{named}`")
            } else {
                format!("`crate::{named}` is no room of the table")
            };
            wrong.push(format!("{}:{line}: {why}", file.display()));
        }
    }
    wrong
}

#[test]
fn every_import_is_one_its_room_may_make() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let wrong = violations(&src);
    assert!(
        wrong.is_empty(),
        "imports against the layers:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_table_has_no_circle() {
    let table = table();
    // Peel off the rooms whose allowed rooms are all peeled: a circle is
    // what remains.
    let mut done: BTreeSet<&str> = BTreeSet::new();
    loop {
        let next: Vec<&str> = table
            .iter()
            .filter(|(r, may)| {
                !done.contains(*r) && may.iter().all(|m| done.contains(m) || m == *r)
            })
            .map(|(r, _)| *r)
            .collect();
        if next.is_empty() {
            break;
        }
        done.extend(next);
    }
    let left: Vec<_> = table.keys().filter(|r| !done.contains(*r)).collect();
    assert!(
        left.is_empty(),
        "the rooms {left:?} import each other in a circle"
    );
    for (room, may) in &table {
        for m in may {
            assert!(
                table.contains_key(m),
                "`{room}` may import `{m}`, which is no room"
            );
        }
    }
}

#[test]
fn the_reader_finds_every_form_of_import() {
    let text = "use crate::base::abi::*;\n\
                use crate::{swap, passthrough::run::Pass};\n\
                // crate::exports in a comment\n\
                let x = crate::exports::f(); /* crate::lib */\n\
                let y = rsa_crate::base;\n";
    let named: Vec<_> = rooms_named(&code(text))
        .into_iter()
        .map(|(r, _)| r)
        .collect();
    assert_eq!(named, ["base", "swap", "passthrough", "exports"]);
}
