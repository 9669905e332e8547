//! A mesh as binary little-endian PLY: the smallest file, read as it is by
//! the common tools (and by [`super::parse`]).

use std::io::{self, Write};

use super::super::Mesh;

/// `mesh` as PLY: `element vertex` with float x, y, z, and `element face`
/// with a list of `int` indices (`uint` past `i32::MAX` vertices), each
/// face a triangle.
pub fn write(mesh: &Mesh, out: &mut impl Write) -> io::Result<()> {
    let index = if mesh.vertices.len() <= i32::MAX as usize {
        "int"
    } else {
        "uint"
    };
    write!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment rayshoot mesh\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar {index} vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.triangles.len()
    )?;
    let mut buf = Vec::with_capacity(13 * 4096);
    for chunk in mesh.vertices.chunks(4096) {
        buf.clear();
        for v in chunk {
            for x in v {
                buf.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.write_all(&buf)?;
    }
    for chunk in mesh.triangles.chunks(4096) {
        buf.clear();
        for t in chunk {
            buf.push(3);
            for i in t {
                buf.extend_from_slice(&i.to_le_bytes());
            }
        }
        out.write_all(&buf)?;
    }
    Ok(())
}
