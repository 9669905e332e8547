//! The header of a PLY file: its encoding, and its elements with their
//! properties and types, up to `end_header`. The vertex positions and the
//! face index list are found here, so that a file without them is refused
//! before its body is read.

use crate::error::Result;

use super::super::parse_error;

/// How the body is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

/// The scalar types of PLY, under either of their names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(word: &str) -> Option<Scalar> {
        Some(match word {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// The name in the header (the older of the two).
    pub fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    /// Bytes in the binary encodings.
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    pub fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

/// One property of an element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Property {
    Scalar {
        name: String,
        ty: Scalar,
    },
    /// A count of type `count`, then that many values of type `item`.
    List {
        name: String,
        count: Scalar,
        item: Scalar,
    },
}

impl Property {
    pub fn name(&self) -> &str {
        match self {
            Property::Scalar { name, .. } | Property::List { name, .. } => name,
        }
    }
}

/// An element: `count` records of its properties, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Element {
    pub name: String,
    pub count: u64,
    pub props: Vec<Property>,
}

/// What an element is to the reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The positions, with the indices of x, y and z among the properties.
    Vertex([usize; 3]),
    /// The faces, with the index of the vertex index list.
    Face(usize),
    /// Anything else, read past.
    Other,
}

/// A whole header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    pub encoding: Encoding,
    pub elements: Vec<Element>,
    /// The role of each element.
    pub roles: Vec<Role>,
    /// The vertex count.
    pub vertices: u64,
    /// Where the body starts: the byte after `end_header`'s newline.
    pub body: usize,
    /// The number of the last line of the header (`end_header`).
    pub lines: usize,
}

/// The header of the PLY file `bytes`; `name` (the file) starts every
/// message.
pub fn parse(bytes: &[u8], name: &str) -> Result<Header> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(parse_error(format!(
                "{name}: truncated header: the file ends at line {} before 'end_header'",
                line_no + 1
            )));
        };
        let raw = &bytes[pos..pos + len];
        pos += len + 1;
        line_no += 1;
        let at = |message: String| parse_error(format!("{name}:{line_no}: {message}"));
        let line = String::from_utf8_lossy(raw);
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        if line_no == 1 {
            if words != ["ply"] {
                return Err(at("not a PLY file: the first line is not 'ply'".into()));
            }
            continue;
        }
        match words.first().copied() {
            Some("comment") | Some("obj_info") | None => {}
            Some("format") => {
                if encoding.is_some() {
                    return Err(at("a second 'format' line".into()));
                }
                encoding = Some(match words[1..] {
                    ["ascii", "1.0"] => Encoding::Ascii,
                    ["binary_little_endian", "1.0"] => Encoding::LittleEndian,
                    ["binary_big_endian", "1.0"] => Encoding::BigEndian,
                    _ => return Err(at(format!(
                        "format '{}': expected ascii, binary_little_endian or binary_big_endian, version 1.0",
                        words[1..].join(" ")
                    ))),
                });
            }
            Some("element") => {
                let [_, el, count] = words[..] else {
                    return Err(at("expected 'element NAME COUNT'".into()));
                };
                let count = count.parse().map_err(|_| {
                    at(format!(
                        "element {el}: count '{count}' is not a whole number"
                    ))
                })?;
                elements.push(Element {
                    name: el.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(at("a property before any element".into()));
                };
                let ty = |w: &str| {
                    Scalar::parse(w).ok_or_else(|| at(format!("unknown property type '{w}'")))
                };
                let prop = match words[1..] {
                    ["list", count, item, prop] => {
                        let count = ty(count)?;
                        if !count.is_integer() {
                            return Err(at(format!("list {prop}: its count has a float type")));
                        }
                        Property::List {
                            name: prop.to_string(),
                            count,
                            item: ty(item)?,
                        }
                    }
                    [t, prop] if t != "list" => Property::Scalar {
                        name: prop.to_string(),
                        ty: ty(t)?,
                    },
                    _ => {
                        return Err(at(
                            "expected 'property TYPE NAME' or 'property list COUNT_TYPE ITEM_TYPE NAME'"
                                .into(),
                        ))
                    }
                };
                el.props.push(prop);
            }
            Some("end_header") => break,
            Some(k) => return Err(at(format!("unknown header line '{k}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| parse_error(format!("{name}: no 'format' line")))?;
    let roles = elements
        .iter()
        .map(|e| role(e).map_err(|m| parse_error(format!("{name}: element {}: {m}", e.name))))
        .collect::<Result<Vec<Role>>>()?;
    for n in ["vertex", "face"] {
        if elements.iter().filter(|e| e.name == n).count() > 1 {
            return Err(parse_error(format!("{name}: a second element {n}")));
        }
    }
    let vertex = roles.iter().position(|r| matches!(r, Role::Vertex(_)));
    let Some(vertex) = vertex else {
        return Err(parse_error(format!("{name}: no element vertex")));
    };
    if !roles.iter().any(|r| matches!(r, Role::Face(_))) {
        return Err(parse_error(format!(
            "{name}: no element face (a point cloud has no triangles)"
        )));
    }
    let vertices = elements[vertex].count;
    if vertices > u32::MAX as u64 {
        return Err(parse_error(format!(
            "{name}: {vertices} vertices, more than 32-bit indices reach"
        )));
    }
    Ok(Header {
        encoding,
        elements,
        roles,
        vertices,
        body: pos,
        lines: line_no,
    })
}

/// The role of `e`, or why an element named `vertex` or `face` lacks
/// what it needs.
fn role(e: &Element) -> std::result::Result<Role, String> {
    let find = |n: &str| e.props.iter().position(|p| p.name() == n);
    match e.name.as_str() {
        "vertex" => {
            let mut xyz = [0; 3];
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let i = find(axis).ok_or_else(|| format!("no property {axis}"))?;
                if matches!(e.props[i], Property::List { .. }) {
                    return Err(format!("property {axis} is a list"));
                }
                xyz[k] = i;
            }
            Ok(Role::Vertex(xyz))
        }
        "face" => {
            let i = find("vertex_indices")
                .or_else(|| find("vertex_index"))
                .ok_or("no property vertex_indices (or vertex_index)")?;
            match e.props[i] {
                Property::List { item, .. } if item.is_integer() => Ok(Role::Face(i)),
                Property::List { .. } => Err(format!("{} has a float type", e.props[i].name())),
                Property::Scalar { .. } => Err(format!("{} is not a list", e.props[i].name())),
            }
        }
        _ => Ok(Role::Other),
    }
}
