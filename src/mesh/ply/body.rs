//! The body of a PLY file: every element's records in header order, in
//! ASCII or binary of either byte order, the vertex positions and the face
//! index lists kept and everything else read past by its declared types.
//!
//! Every read is bounded by the file: an element count that the bytes
//! left cannot hold is refused before anything is allocated for it, and a
//! file that ends early is "truncated", naming the element and record.

use crate::error::{try_reserve, try_vec, Result};

use super::super::{parse_error, Mesh};
use super::header::{self, Element, Encoding, Property, Role, Scalar};

/// Where the values of the body come from.
trait Source {
    /// The next value, of type `ty`; `None` at the end of the file, else
    /// `Err` with why the text is not a value of that type.
    fn next(&mut self, ty: Scalar) -> Option<std::result::Result<f64, String>>;
    /// `what` in the file `name` where the reader is, for messages
    /// ("f.ply:12: what", "f.ply: what at byte 400").
    fn place(&self, name: &str, what: &str) -> String;
    /// The bytes not read yet.
    fn left(&self) -> usize;
    /// The fewest bytes a value of type `ty` takes.
    fn min_size(&self, ty: Scalar) -> usize;
    /// Whatever follows the last element, when it is more than white space.
    fn rest(&self) -> Option<String>;
}

/// Binary values in one byte order.
struct Binary<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
}

impl Source for Binary<'_> {
    fn next(&mut self, ty: Scalar) -> Option<std::result::Result<f64, String>> {
        let n = ty.size();
        let b = self.bytes.get(self.pos..self.pos + n)?;
        self.pos += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.big {
            a[..n].reverse();
        }
        Some(Ok(match ty {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        }))
    }
    fn place(&self, name: &str, what: &str) -> String {
        format!("{name}: {what} at byte {}", self.pos)
    }
    fn left(&self) -> usize {
        self.bytes.len() - self.pos
    }
    fn min_size(&self, ty: Scalar) -> usize {
        ty.size()
    }
    fn rest(&self) -> Option<String> {
        let rest = &self.bytes[self.pos..];
        (!rest.iter().all(u8::is_ascii_whitespace)).then(|| {
            format!(
                "{} bytes after the last element (the header's counts or types do not match the data)",
                rest.len()
            )
        })
    }
}

/// White-space separated numbers, the line counted.
struct Ascii<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl Ascii<'_> {
    fn word(&mut self) -> Option<&[u8]> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.bytes[start..self.pos])
    }
}

impl Source for Ascii<'_> {
    fn next(&mut self, ty: Scalar) -> Option<std::result::Result<f64, String>> {
        let w = String::from_utf8_lossy(self.word()?).into_owned();
        let value = match ty {
            Scalar::F32 => w.parse::<f32>().map(f64::from).ok(),
            Scalar::F64 => w.parse::<f64>().ok(),
            _ => w.parse::<i64>().ok().map(|i| i as f64),
        };
        Some(value.ok_or_else(|| format!("'{w}' is not a value of type {}", ty.name())))
    }
    fn place(&self, name: &str, what: &str) -> String {
        format!("{name}:{}: {what}", self.line)
    }
    fn left(&self) -> usize {
        self.bytes.len() - self.pos
    }
    /// A digit and a separator.
    fn min_size(&self, _: Scalar) -> usize {
        2
    }
    fn rest(&self) -> Option<String> {
        let mut probe = Ascii {
            bytes: self.bytes,
            pos: self.pos,
            line: self.line,
        };
        probe
            .word()
            .is_some()
            .then(|| format!("text after the last element (line {})", probe.line))
    }
}

/// The mesh of the PLY file `bytes`; `name` (the file) starts every
/// message.
pub fn parse(bytes: &[u8], name: &str) -> Result<Mesh> {
    let h = header::parse(bytes, name)?;
    let body = &bytes[h.body..];
    match h.encoding {
        Encoding::Ascii => read(
            &h,
            &mut Ascii {
                bytes: body,
                pos: 0,
                line: h.lines + 1,
            },
            name,
        ),
        e => read(
            &h,
            &mut Binary {
                bytes: body,
                pos: 0,
                big: e == Encoding::BigEndian,
            },
            name,
        ),
    }
}

/// Which record is being read, for messages.
struct Record<'a> {
    name: &'a str,
    el: &'a Element,
    index: u64,
}

impl Record<'_> {
    fn error(&self, src: &impl Source, message: impl std::fmt::Display) -> crate::error::Error {
        let what = format!("{} {} (of {})", self.el.name, self.index, self.el.count);
        parse_error(format!("{}: {message}", src.place(self.name, &what)))
    }

    /// The next value, or the error of a file that ends here or of text
    /// that is not a number of the type.
    fn value(&self, src: &mut impl Source, ty: Scalar) -> Result<f64> {
        match src.next(ty) {
            Some(Ok(v)) => Ok(v),
            Some(Err(why)) => Err(self.error(src, why)),
            None => Err(self.error(src, "truncated: the file ends inside this record")),
        }
    }
}

fn read(h: &header::Header, src: &mut impl Source, name: &str) -> Result<Mesh> {
    let mut mesh = Mesh::default();
    let mut list: Vec<u32> = Vec::new();
    for (el, role) in h.elements.iter().zip(&h.roles) {
        if el.props.is_empty() {
            continue;
        }
        // A count of records that the bytes left cannot hold is refused
        // before anything is allocated for it.
        let min: u64 = el
            .props
            .iter()
            .map(|p| match p {
                Property::Scalar { ty, .. } => src.min_size(*ty),
                Property::List { count, .. } => src.min_size(*count),
            } as u64)
            .sum();
        let fits = el
            .count
            .checked_mul(min)
            .is_some_and(|b| b <= src.left() as u64 + 1);
        if !fits {
            return Err(parse_error(format!(
                "{name}: truncated: element {} declares {} records, more than the {} bytes left hold",
                el.name,
                el.count,
                src.left()
            )));
        }
        match role {
            Role::Vertex(_) => mesh.vertices = try_vec(el.count as usize, "the vertices")?,
            Role::Face(_) => mesh.triangles = try_vec(el.count as usize, "the triangles")?,
            Role::Other => {}
        }
        for index in 0..el.count {
            let rec = Record { name, el, index };
            let mut xyz = [0f64; 3];
            for (k, prop) in el.props.iter().enumerate() {
                match prop {
                    Property::Scalar { ty, .. } => {
                        let v = rec.value(src, *ty)?;
                        if let Role::Vertex(axes) = role {
                            for (a, &i) in axes.iter().enumerate() {
                                if i == k {
                                    xyz[a] = v;
                                }
                            }
                        }
                    }
                    Property::List { count, item, .. } => {
                        let n = rec.value(src, *count)?;
                        if n < 0.0 {
                            return Err(
                                rec.error(src, format!("list {} has count {n}", prop.name()))
                            );
                        }
                        let keep = *role == Role::Face(k);
                        list.clear();
                        for _ in 0..n as u64 {
                            let v = rec.value(src, *item)?;
                            if keep {
                                if !(0.0..h.vertices as f64).contains(&v) {
                                    return Err(rec.error(
                                        src,
                                        format!(
                                            "vertex index {v} out of range ({} vertices)",
                                            h.vertices
                                        ),
                                    ));
                                }
                                try_reserve(&mut list, 1, "a face")?;
                                list.push(v as u32);
                            }
                        }
                        if keep {
                            if list.len() < 3 {
                                return Err(rec.error(
                                    src,
                                    format!(
                                        "a face of {} vertices (at least 3 needed)",
                                        list.len()
                                    ),
                                ));
                            }
                            try_reserve(&mut mesh.triangles, list.len() - 2, "the triangles")?;
                            for i in 1..list.len() - 1 {
                                mesh.triangles.push([list[0], list[i], list[i + 1]]);
                            }
                        }
                    }
                }
            }
            if let Role::Vertex(_) = role {
                mesh.vertices.push(xyz.map(|x| x as f32));
            }
        }
    }
    if let Some(rest) = src.rest() {
        return Err(parse_error(format!("{name}: {rest}")));
    }
    Ok(mesh)
}
