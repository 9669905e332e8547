//! The one-way rule of a crate's layout, checked over its sources: every
//! room (a top-level module of `src/`, a folder or a file) names the rooms
//! it may import, and a `crate::ROOM` path in the code of another room that
//! is not on its list is a wrong import. Comments are left out, so a doc
//! link to a room above is not an import.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// One room and the rooms it may import.
pub type Room = (&'static str, &'static [&'static str]);

/// An import that the table does not allow: which file, which line, from
/// which room to which.
#[derive(Debug)]
pub struct Wrong {
    pub file: PathBuf,
    pub line: usize,
    pub from: String,
    pub to: String,
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The line without its `//` comment (a `//` inside a string literal is
/// taken as code up to the end of the string).
pub fn code_of(line: &str) -> &str {
    let bytes = line.as_bytes();
    let mut in_str = false;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\\' if in_str => i += 1,
            b'"' => in_str = !in_str,
            b'/' if !in_str && bytes.get(i + 1) == Some(&b'/') => return &line[..i],
            _ => {}
        }
        i += 1;
    }
    line
}

fn ident_at(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

fn line_at(code: &str, pos: usize) -> usize {
    code[..pos].matches('\n').count() + 1
}

/// The rooms named by `crate::` paths in `code` (a whole file without its
/// comments, so that a `use crate::{a::X, b::Y}` group spanning lines is
/// read whole), each with the line it is on.
pub fn rooms_named(code: &str) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    let mut rest = code;
    let mut offset = 0;
    while let Some(i) = rest.find("crate::") {
        let at = offset + i;
        let before = code[..at].chars().next_back();
        let after = &code[at + "crate::".len()..];
        let line = line_at(code, at);
        // A `$crate::` in a macro names the crate the macro is defined in,
        // which is this one.
        if !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            if let Some(group) = after.strip_prefix('{') {
                let base = at + "crate::{".len();
                let item = |start: usize, end: usize| {
                    let text = &group[start..end];
                    let lead = text.len() - text.trim_start().len();
                    (
                        line_at(code, base + start + lead),
                        ident_at(text.trim()).to_string(),
                    )
                };
                let mut depth = 0;
                let mut start = 0;
                for (j, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => {
                            found.push(item(start, j));
                            break;
                        }
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            found.push(item(start, j));
                            start = j + 1;
                        }
                        _ => {}
                    }
                }
            } else {
                found.push((line, ident_at(after).to_string()));
            }
        }
        offset = at + "crate::".len();
        rest = &code[offset..];
    }
    found.retain(|(_, r)| !r.is_empty() && r != "self");
    found
}

/// The room of a file under `src`: its first path component, without
/// `.rs`; `None` for the crate root and for binaries, which sit on top.
fn room_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?;
    if first == "lib.rs" || first == "main.rs" || first == "bin" {
        return None;
    }
    Some(first.trim_end_matches(".rs").to_string())
}

/// Every room of `src` that the table does not list, every name on the
/// table that is no room, and whether the table itself has a circle.
pub fn table_problems(src: &Path, table: &[Room]) -> Vec<String> {
    let mut problems = Vec::new();
    let listed: BTreeMap<&str, &[&str]> = table.iter().copied().collect();
    let mut files = Vec::new();
    rs_files(src, &mut files);
    let rooms: BTreeSet<String> = files.iter().filter_map(|f| room_of(src, f)).collect();
    for r in &rooms {
        if !listed.contains_key(r.as_str()) {
            problems.push(format!("room '{r}' is not in the table"));
        }
    }
    for (room, allowed) in table {
        if !rooms.contains(*room) {
            problems.push(format!(
                "'{room}' is in the table but no room of {}",
                src.display()
            ));
        }
        for a in *allowed {
            if !listed.contains_key(a) {
                problems.push(format!(
                    "'{room}' may import '{a}', which is not in the table"
                ));
            }
        }
    }
    // Depth-first search for a circle in the allowed imports.
    fn visit<'a>(
        r: &'a str,
        listed: &BTreeMap<&'a str, &'a [&'a str]>,
        state: &mut BTreeMap<&'a str, u8>,
        path: &mut Vec<&'a str>,
        problems: &mut Vec<String>,
    ) {
        match state.get(r) {
            Some(2) => return,
            Some(1) => {
                let from = path.iter().position(|x| *x == r).unwrap_or(0);
                problems.push(format!("circle: {} -> {r}", path[from..].join(" -> ")));
                return;
            }
            _ => {}
        }
        state.insert(r, 1);
        path.push(r);
        for a in listed.get(r).copied().unwrap_or(&[]) {
            visit(a, listed, state, path, problems);
        }
        path.pop();
        state.insert(r, 2);
    }
    let mut state = BTreeMap::new();
    for (room, _) in table {
        visit(room, &listed, &mut state, &mut Vec::new(), &mut problems);
    }
    problems
}

/// Every import in `src` that the table does not allow.
pub fn wrong_imports(src: &Path, table: &[Room]) -> Vec<Wrong> {
    let listed: BTreeMap<&str, &[&str]> = table.iter().copied().collect();
    let mut files = Vec::new();
    rs_files(src, &mut files);
    let mut wrong = Vec::new();
    for file in files {
        let Some(from) = room_of(src, &file) else {
            continue;
        };
        let text = fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", file.display()));
        let code: String = text.lines().map(|l| format!("{}\n", code_of(l))).collect();
        for (line, to) in rooms_named(&code) {
            // `crate::Error` and the like: items the crate root re-exports.
            if !listed.contains_key(to.as_str()) {
                continue;
            }
            let allowed = listed.get(from.as_str()).copied().unwrap_or(&[]);
            if to != from && !allowed.contains(&to.as_str()) {
                wrong.push(Wrong {
                    file: file.clone(),
                    line,
                    from: from.clone(),
                    to,
                });
            }
        }
    }
    wrong
}

/// Fails with every problem of the table and every wrong import, one a
/// line, so that one run shows all of them.
pub fn check(src: &Path, table: &[Room]) {
    let mut lines = table_problems(src, table);
    for w in wrong_imports(src, table) {
        lines.push(format!(
            "{}:{}: '{}' imports '{}', which it may not (the table allows {:?})",
            w.file.display(),
            w.line,
            w.from,
            w.to,
            table
                .iter()
                .find(|(r, _)| *r == w.from)
                .map(|(_, a)| *a)
                .unwrap_or(&[]),
        ));
    }
    assert!(
        lines.is_empty(),
        "the layout breaks the one-way rule (docs/architecture.md):\n{}",
        lines.join("\n")
    );
}
