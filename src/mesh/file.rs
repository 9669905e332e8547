//! A mesh file read or written whole: the format told from the content or
//! the name, the file read with a bound, and written under a temporary
//! name and renamed when complete (or not at all).

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{Error, Result, Status};
use crate::files::{self, Staged};

use super::{obj, ply, Mesh};

/// The most bytes read from a mesh file (a pipe would otherwise never end).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// The formats read and written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Obj,
    Ply,
}

impl Format {
    /// The format a file's name says (`.obj`, `.ply`, in any case).
    pub fn of_name(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            _ => None,
        }
    }

    /// The format of `bytes` read from `path`: PLY when its first line is
    /// `ply`, else what the name says.
    pub fn of_content(bytes: &[u8], path: &Path) -> Result<Format> {
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            return Ok(Format::Ply);
        }
        Format::of_name(path).ok_or_else(|| {
            Error::new(
                Status::ErrParse,
                format!(
                    "{}: not a PLY file (its first line is not 'ply') and not named .obj",
                    path.display()
                ),
            )
        })
    }
}

/// Whether `path` is named as a mesh file (`.obj`, `.ply`).
pub fn is_mesh_name(path: &Path) -> bool {
    Format::of_name(path).is_some()
}

/// The mesh in the file at `path` (a regular file or a pipe).
pub fn read(path: &Path) -> Result<Mesh> {
    let name = path.display().to_string();
    let bytes = files::read_bounded(path, MAX_FILE_BYTES)
        .map_err(|e| Error::new(Status::ErrIo, format!("{name}: cannot read it: {e}")))?;
    parse(&bytes, path)
}

/// The mesh in `bytes`, read from `path` (which names it in messages and
/// says its format when its content does not).
pub fn parse(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let name = path.display().to_string();
    match Format::of_content(bytes, path)? {
        Format::Ply => ply::parse(bytes, &name),
        Format::Obj => obj::parse(bytes, &name),
    }
}

/// Write `mesh` to `path` whole or not at all, in the format its name
/// says (binary little-endian PLY or OBJ).
pub fn write(mesh: &Mesh, path: &Path) -> Result<()> {
    let format = Format::of_name(path).ok_or_else(|| {
        Error::invalid(format!(
            "{}: a mesh file is named .ply or .obj",
            path.display()
        ))
    })?;
    let io = |e: std::io::Error| {
        Error::new(
            Status::ErrIo,
            format!("cannot write '{}': {e}", path.display()),
        )
    };
    let mut staged = Staged::create(path).map_err(io)?;
    {
        let mut out = BufWriter::new(&mut staged);
        match format {
            Format::Ply => ply::write(mesh, &mut out),
            Format::Obj => obj::write(mesh, &mut out),
        }
        .and_then(|()| out.flush())
        .map_err(io)?;
    }
    staged.commit().map_err(io)
}
