//! Wavefront OBJ: the vertices (`v`) and faces (`f`) of a file, every
//! other statement of a polygonal model (texture coordinates, normals,
//! groups, materials, lines, points) read past.
//!
//! Hand-written rather than taken from a crate: the readers at hand report
//! a bad index or number without the line it is on, and the subset read
//! here is a few dozen lines. A face refers to its vertices in any of the
//! forms `v`, `v/vt`, `v//vn` and `v/vt/vn`, by position from 1 or
//! relative to the vertices so far (-1 the last); a face of more than
//! three vertices becomes a fan of triangles from its first vertex, in
//! order. A positive index may point past the vertices so far (some
//! writers put the vertices last), so it is checked against the whole
//! file's count, and the first face with the largest such index is the
//! one named.

use std::io::{self, Write};

use crate::error::{try_reserve, Result};

use super::{parse_error, Mesh};

/// Statements of a polygonal model that carry nothing a triangle scene
/// needs.
const IGNORED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "o",
    "g",
    "s",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "mg",
    "lod",
    "bevel",
    "c_interp",
    "d_interp",
    "shadow_obj",
    "trace_obj",
    "maplib",
    "usemap",
];

/// Statements of free-form geometry (curves and surfaces), which would
/// have to be tessellated: refused, rather than read as an empty mesh.
const FREE_FORM: &[&str] = &[
    "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp",
    "end", "con",
];

/// The mesh of OBJ text; `name` (the file) starts every message.
pub fn parse(text: &[u8], name: &str) -> Result<Mesh> {
    let mut mesh = Mesh::default();
    // The largest positive index seen, with its line, checked at the end.
    let mut largest: Option<(u64, usize)> = None;
    let mut face: Vec<u32> = Vec::new();
    for (n, raw) in text.split(|&b| b == b'\n').enumerate() {
        let line_no = n + 1;
        let at = |message: String| parse_error(format!("{name}:{line_no}: {message}"));
        let line = String::from_utf8_lossy(raw);
        let code = line.split('#').next().unwrap_or("");
        let mut words = code.split_ascii_whitespace();
        let Some(key) = words.next() else {
            continue;
        };
        match key {
            "v" => {
                let mut xyz = [0f32; 3];
                let mut count = 0;
                for w in words {
                    let x: f32 = w
                        .parse()
                        .map_err(|_| at(format!("vertex coordinate '{w}' is not a number")))?;
                    if count < 3 {
                        xyz[count] = x;
                    }
                    count += 1;
                }
                if count < 3 {
                    return Err(at(format!(
                        "vertex with {count} coordinates (x y z needed)"
                    )));
                }
                try_reserve(&mut mesh.vertices, 1, "the vertices")?;
                mesh.vertices.push(xyz);
            }
            "f" => {
                face.clear();
                let so_far = mesh.vertices.len() as i64;
                for w in words {
                    let index = vertex_index(w, so_far).map_err(&at)?;
                    if index as i64 >= so_far && largest.is_none_or(|(l, _)| index > l) {
                        largest = Some((index, line_no));
                    }
                    let index = u32::try_from(index)
                        .map_err(|_| at(format!("vertex index {w} is beyond 32-bit indices")))?;
                    try_reserve(&mut face, 1, "a face")?;
                    face.push(index);
                }
                if face.len() < 3 {
                    return Err(at(format!(
                        "face with {} vertices (at least 3 needed)",
                        face.len()
                    )));
                }
                try_reserve(&mut mesh.triangles, face.len() - 2, "the triangles")?;
                for i in 1..face.len() - 1 {
                    mesh.triangles.push([face[0], face[i], face[i + 1]]);
                }
            }
            k if IGNORED.contains(&k) => {}
            k if FREE_FORM.contains(&k) => {
                return Err(at(format!(
                    "free-form geometry ('{k}') is not read: only polygons are"
                )))
            }
            k => return Err(at(format!("unknown OBJ statement '{k}'"))),
        }
    }
    if let Some((index, line)) = largest {
        if index >= mesh.vertices.len() as u64 {
            return Err(parse_error(format!(
                "{name}:{line}: vertex index {} out of range (the file has {} vertices)",
                index + 1,
                mesh.vertices.len()
            )));
        }
    }
    Ok(mesh)
}

/// The 0-based vertex of one word of a face (`v`, `v/vt`, `v//vn`,
/// `v/vt/vn`), `so_far` vertices having been read.
fn vertex_index(word: &str, so_far: i64) -> std::result::Result<u64, String> {
    let parts: Vec<&str> = word.split('/').collect();
    let bad = || format!("face vertex '{word}' is not v, v/vt, v//vn or v/vt/vn");
    if parts.len() > 3
        || parts[1..]
            .iter()
            .any(|p| !p.is_empty() && p.parse::<i64>().is_err())
    {
        return Err(bad());
    }
    let v: i64 = parts[0].parse().map_err(|_| bad())?;
    match v {
        0 => Err(format!(
            "vertex index 0 in '{word}' (OBJ counts vertices from 1)"
        )),
        v if v > 0 => Ok(v as u64 - 1),
        v => {
            let abs = so_far + v;
            if abs < 0 {
                Err(format!(
                    "relative vertex index {v} out of range ({so_far} vertices so far)"
                ))
            } else {
                Ok(abs as u64)
            }
        }
    }
}

/// `mesh` as OBJ text, indices from 1, every coordinate in the fewest
/// digits that read back to the same float.
pub fn write(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    writeln!(
        out,
        "# {} vertices, {} triangles",
        mesh.vertices.len(),
        mesh.triangles.len()
    )?;
    for [x, y, z] in &mesh.vertices {
        writeln!(out, "v {x} {y} {z}")?;
    }
    for [a, b, c] in &mesh.triangles {
        writeln!(
            out,
            "f {} {} {}",
            *a as u64 + 1,
            *b as u64 + 1,
            *c as u64 + 1
        )?;
    }
    Ok(())
}
