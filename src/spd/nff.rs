//! NFF, the Neutral File Format of the SPD: the scene model, its reader and
//! its writer.
//!
//! Values are kept in `f64` because the generators compute in double and the
//! files carry six significant digits; the geometry becomes `f32` only when it
//! is handed to a [`crate::scene::Scene`].
//!
//! # Reader
//!
//! [`parse`] works on tokens, not lines: tokens are separated by any white
//! space, and `#` starts a comment that runs to the end of the line. This is
//! what makes both layouts of `c` readable (the SPD writes all eight numbers
//! on the `c` line; the format description puts them on the two following
//! lines). Every entity of the format is read: `b`, `v` (its six keywords are
//! checked, in order), `l` (with an optional colour), `f`, `c`, `s`, `p` and
//! `pp`. A later `v` or `b` replaces an earlier one. Errors name the line,
//! what was expected and what was found ([`NffError`]); no input makes the
//! reader panic, and a vertex count larger than the rest of the text could
//! hold allocates nothing in advance.
//!
//! Materials are deduplicated and numbered in the order in which objects
//! first use them: an `f` line only selects a surface, which joins
//! [`NffScene::materials`] when the first object after it is read (so
//! lattice12's 8281 `f` lines give four materials, and an `f` that no object
//! uses is not kept). Objects that come before any `f` get
//! [`Material::DEFAULT`].
//!
//! # Writer
//!
//! [`write()`] lays a scene out the way the SPD does (`b`, the `v` block, the
//! `l` lines, then `f` lines and objects, `c` with its eight numbers on one
//! line) and formats numbers like C's `%g` ([`format_g`]). An `f` line is
//! written before the first object and whenever the material changes, so for
//! a scene whose materials are deduplicated and numbered in first-use order
//! (what [`parse`] and the generators produce), `parse(&write(&s))` gives `s`
//! back up to the six significant digits of `%g`.

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// A point or direction in NFF's world coordinates.
pub type P3 = [f64; 3];

/// The `v` entity: the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    pub from: P3,
    pub at: P3,
    pub up: P3,
    /// Full field of view in degrees.
    pub angle: f64,
    pub hither: f64,
    pub resolution: [u32; 2],
}

/// The `f` entity: the surface of the objects that follow it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub color: P3,
    pub kd: f64,
    pub ks: f64,
    pub shine: f64,
    /// Transmittance: the weight of the refracted ray.
    pub t: f64,
    pub ior: f64,
}

impl Material {
    /// The surface of objects that precede every `f`: matte white, Kd 1,
    /// no highlight (the SPD's 100000), opaque.
    pub const DEFAULT: Material = Material {
        color: [1.0, 1.0, 1.0],
        kd: 1.0,
        ks: 0.0,
        shine: 100000.0,
        t: 0.0,
        ior: 1.0,
    };

    /// The eight numbers of the `f` line, in file order.
    pub fn to_array(&self) -> [f64; 8] {
        [
            self.color[0],
            self.color[1],
            self.color[2],
            self.kd,
            self.ks,
            self.shine,
            self.t,
            self.ior,
        ]
    }

    /// A material from the eight numbers of an `f` line.
    pub fn from_array(a: [f64; 8]) -> Material {
        Material {
            color: [a[0], a[1], a[2]],
            kd: a[3],
            ks: a[4],
            shine: a[5],
            t: a[6],
            ior: a[7],
        }
    }

    /// A key that identifies the material bit for bit (for deduplication).
    pub(crate) fn key(&self) -> [u64; 8] {
        let a = self.to_array();
        let mut k = [0u64; 8];
        for (k, v) in k.iter_mut().zip(a) {
            // +0 and -0 are the same surface
            *k = if v == 0.0 { 0 } else { v.to_bits() };
        }
        k
    }
}

impl Default for Material {
    fn default() -> Self {
        Material::DEFAULT
    }
}

/// The `l` entity: a point light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub pos: P3,
    pub color: Option<P3>,
}

/// One NFF primitive.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `s`: centre and radius.
    Sphere { center: P3, radius: f64 },
    /// `c`: open cone or cylinder from base to apex.
    Cone {
        base: P3,
        base_radius: f64,
        apex: P3,
        apex_radius: f64,
    },
    /// `p`: planar polygon, convex or not.
    Polygon { verts: Vec<P3> },
    /// `pp`: polygon with a normal per vertex.
    Patch { verts: Vec<P3>, normals: Vec<P3> },
}

impl Shape {
    /// The NFF keyword of the shape: `s`, `c`, `p` or `pp`.
    pub fn keyword(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "s",
            Shape::Cone { .. } => "c",
            Shape::Polygon { .. } => "p",
            Shape::Patch { .. } => "pp",
        }
    }
}

/// A primitive with the index of its material in [`NffScene::materials`].
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub shape: Shape,
    pub material: usize,
}

/// A whole NFF file. Object `i` becomes primitive id `i` of the scene built
/// from it, so ids in hits index [`NffScene::objects`] directly.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NffScene {
    pub background: P3,
    pub view: Option<View>,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
}

/// How many objects of each NFF type a scene has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ShapeCounts {
    /// `s`
    pub spheres: u64,
    /// `c`
    pub cones: u64,
    /// `p`
    pub polygons: u64,
    /// `pp`
    pub patches: u64,
}

impl ShapeCounts {
    /// All objects, every polygon or patch counting as one.
    pub fn total(&self) -> u64 {
        self.spheres + self.cones + self.polygons + self.patches
    }
}

impl NffScene {
    /// Objects by type.
    pub fn counts(&self) -> ShapeCounts {
        let mut c = ShapeCounts::default();
        for o in &self.objects {
            match o.shape {
                Shape::Sphere { .. } => c.spheres += 1,
                Shape::Cone { .. } => c.cones += 1,
                Shape::Polygon { .. } => c.polygons += 1,
                Shape::Patch { .. } => c.patches += 1,
            }
        }
        c
    }

    /// The material of object `i` (the default one if the index is out of
    /// range, which a scene from [`parse`] never has).
    pub fn material_of(&self, i: usize) -> &Material {
        self.objects
            .get(i)
            .and_then(|o| self.materials.get(o.material))
            .unwrap_or(&Material::DEFAULT)
    }
}

// ---------------------------------------------------------------------------
// Errors

/// Why an NFF text could not be read. Every variant but `Io` carries the
/// 1-based line number where the problem is.
#[derive(Debug)]
pub enum NffError {
    /// A token that is not what the format allows at this point.
    Syntax {
        line: usize,
        /// What was expected, e.g. "a number for the sphere radius".
        expected: String,
        /// The offending token (shortened if very long).
        found: String,
    },
    /// A token where an entity keyword should start.
    UnknownEntity { line: usize, found: String },
    /// The text ended inside an entity.
    UnexpectedEof {
        line: usize,
        /// The entity being read, e.g. "polygon".
        entity: &'static str,
        /// What was still missing, e.g. "3 more vertices".
        expected: String,
    },
    /// Well-formed tokens with an impossible value (a polygon with fewer
    /// than three vertices, a negative vertex count).
    Invalid { line: usize, message: String },
    /// The file could not be read.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl NffError {
    /// The line of the problem (none for `Io`).
    pub fn line(&self) -> Option<usize> {
        match self {
            NffError::Syntax { line, .. }
            | NffError::UnknownEntity { line, .. }
            | NffError::UnexpectedEof { line, .. }
            | NffError::Invalid { line, .. } => Some(*line),
            NffError::Io { .. } => None,
        }
    }
}

impl fmt::Display for NffError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NffError::Syntax {
                line,
                expected,
                found,
            } => write!(f, "line {line}: expected {expected}, found '{found}'"),
            NffError::UnknownEntity { line, found } => {
                write!(f, "line {line}: unknown entity '{found}'")
            }
            NffError::UnexpectedEof {
                line,
                entity,
                expected,
            } => write!(
                f,
                "line {line}: unexpected end of file in {entity} (expected {expected})"
            ),
            NffError::Invalid { line, message } => write!(f, "line {line}: {message}"),
            NffError::Io { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for NffError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            NffError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<NffError> for crate::error::Error {
    fn from(e: NffError) -> Self {
        let status = match e {
            NffError::Io { .. } => crate::error::Status::ErrIo,
            _ => crate::error::Status::ErrParse,
        };
        crate::error::Error::new(status, e.to_string())
    }
}

/// A token as it is shown in an error message.
fn show(tok: &[u8]) -> String {
    const MAX: usize = 40;
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > MAX {
        let mut t: String = s.chars().take(MAX).collect();
        t.push_str("...");
        t
    } else {
        s.into_owned()
    }
}

// ---------------------------------------------------------------------------
// Reader

/// Reads an NFF text.
pub fn parse(text: &str) -> Result<NffScene, NffError> {
    parse_bytes(text.as_bytes())
}

/// The longest NFF text read from a file: the SPD's largest scenes at
/// the sizes anyone renders are tens of megabytes, and a path such as
/// `/dev/zero` never ends.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Reads an NFF file, or what a pipe or device sends, up to
/// [`MAX_FILE_BYTES`].
pub fn read_file(path: &Path) -> Result<NffScene, NffError> {
    let bytes =
        crate::files::read_bounded(path, MAX_FILE_BYTES).map_err(|source| NffError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    parse_bytes(&bytes)
}

/// Reads NFF from bytes; tokens that are not UTF-8 are reported as found.
pub fn parse_bytes(text: &[u8]) -> Result<NffScene, NffError> {
    Parser::new(text).run()
}

struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
    /// Line of the next unread byte.
    line: usize,
    /// Line of the last token returned (for end-of-file messages).
    last_line: usize,
}

impl<'a> Lexer<'a> {
    fn new(src: &'a [u8]) -> Self {
        Lexer {
            src,
            pos: 0,
            line: 1,
            last_line: 1,
        }
    }

    /// The next token and its line.
    #[inline]
    fn next(&mut self) -> Option<(&'a [u8], usize)> {
        let src = self.src;
        let mut i = self.pos;
        // skip blanks and comments
        loop {
            match src.get(i) {
                None => {
                    self.pos = i;
                    return None;
                }
                Some(b'\n') => {
                    self.line += 1;
                    i += 1;
                }
                Some(b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c') => i += 1,
                Some(b'#') => {
                    while i < src.len() && src[i] != b'\n' {
                        i += 1;
                    }
                }
                Some(_) => break,
            }
        }
        let start = i;
        while i < src.len() {
            match src[i] {
                b' ' | b'\t' | b'\r' | b'\n' | b'\x0b' | b'\x0c' | b'#' => break,
                _ => i += 1,
            }
        }
        self.pos = i;
        self.last_line = self.line;
        Some((&src[start..i], self.line))
    }

    /// The next token without consuming it.
    fn peek(&mut self) -> Option<&'a [u8]> {
        let (pos, line, last) = (self.pos, self.line, self.last_line);
        let t = self.next().map(|(t, _)| t);
        self.pos = pos;
        self.line = line;
        self.last_line = last;
        t
    }

    fn remaining(&self) -> usize {
        self.src.len() - self.pos
    }
}

/// Parses a token as a number (no finiteness check).
#[inline]
fn to_f64(tok: &[u8]) -> Option<f64> {
    std::str::from_utf8(tok).ok()?.parse::<f64>().ok()
}

struct Parser<'a> {
    lex: Lexer<'a>,
    scene: NffScene,
    /// The surface selected by the last `f`, not yet used by an object.
    pending: Option<Material>,
    /// The index of the surface in use, once an object has used it.
    current: Option<usize>,
    index: HashMap<[u64; 8], usize>,
}

impl<'a> Parser<'a> {
    fn new(src: &'a [u8]) -> Self {
        Parser {
            lex: Lexer::new(src),
            scene: NffScene::default(),
            pending: None,
            current: None,
            index: HashMap::new(),
        }
    }

    fn run(mut self) -> Result<NffScene, NffError> {
        while let Some((tok, line)) = self.lex.next() {
            match tok {
                b"b" => {
                    self.scene.background = self.p3("background", "the background colour")?;
                }
                b"v" => self.view()?,
                b"l" => self.light()?,
                b"f" => {
                    let mut a = [0.0; 8];
                    const WHAT: [&str; 8] = [
                        "the surface colour (red)",
                        "the surface colour (green)",
                        "the surface colour (blue)",
                        "the diffuse weight Kd",
                        "the specular weight Ks",
                        "the Phong exponent",
                        "the transmittance",
                        "the index of refraction",
                    ];
                    for (v, what) in a.iter_mut().zip(WHAT) {
                        *v = self.num("surface", what)?;
                    }
                    self.pending = Some(Material::from_array(a));
                }
                b"s" => {
                    let center = self.p3("sphere", "the sphere centre")?;
                    let radius = self.num("sphere", "the sphere radius")?;
                    self.push(Shape::Sphere { center, radius });
                }
                b"c" => {
                    let base = self.p3("cone", "the cone base centre")?;
                    let base_radius = self.num("cone", "the cone base radius")?;
                    let apex = self.p3("cone", "the cone apex centre")?;
                    let apex_radius = self.num("cone", "the cone apex radius")?;
                    self.push(Shape::Cone {
                        base,
                        base_radius,
                        apex,
                        apex_radius,
                    });
                }
                b"p" => {
                    let n = self.count("polygon", line)?;
                    let mut verts = Vec::with_capacity(n.min(self.lex.remaining() / 6 + 1));
                    for k in 0..n {
                        verts.push(self.vertex("polygon", "a polygon vertex", n - k)?);
                    }
                    self.push(Shape::Polygon { verts });
                }
                b"pp" => {
                    let n = self.count("patch", line)?;
                    let cap = n.min(self.lex.remaining() / 12 + 1);
                    let mut verts = Vec::with_capacity(cap);
                    let mut normals = Vec::with_capacity(cap);
                    for k in 0..n {
                        verts.push(self.vertex("patch", "a patch vertex", n - k)?);
                        normals.push(self.vertex("patch", "a patch vertex normal", n - k)?);
                    }
                    self.push(Shape::Patch { verts, normals });
                }
                _ => {
                    return Err(NffError::UnknownEntity {
                        line,
                        found: show(tok),
                    })
                }
            }
        }
        Ok(self.scene)
    }

    /// Adds an object with the current surface.
    fn push(&mut self, shape: Shape) {
        let material = match (self.pending.take(), self.current) {
            (Some(m), _) => self.intern(m),
            (None, Some(i)) => i,
            (None, None) => self.intern(Material::DEFAULT),
        };
        self.current = Some(material);
        self.scene.objects.push(Object { shape, material });
    }

    fn intern(&mut self, m: Material) -> usize {
        let materials = &mut self.scene.materials;
        *self.index.entry(m.key()).or_insert_with(|| {
            materials.push(m);
            materials.len() - 1
        })
    }

    fn eof(&self, entity: &'static str, expected: String) -> NffError {
        NffError::UnexpectedEof {
            line: self.lex.last_line,
            entity,
            expected,
        }
    }

    /// One finite number.
    #[inline]
    fn num(&mut self, entity: &'static str, what: &str) -> Result<f64, NffError> {
        let Some((tok, line)) = self.lex.next() else {
            return Err(self.eof(entity, what.to_string()));
        };
        match to_f64(tok) {
            Some(v) if v.is_finite() => Ok(v),
            Some(_) => Err(NffError::Syntax {
                line,
                expected: format!("a finite number for {what}"),
                found: show(tok),
            }),
            None => Err(NffError::Syntax {
                line,
                expected: format!("a number for {what}"),
                found: show(tok),
            }),
        }
    }

    fn p3(&mut self, entity: &'static str, what: &str) -> Result<P3, NffError> {
        Ok([
            self.num(entity, what)?,
            self.num(entity, what)?,
            self.num(entity, what)?,
        ])
    }

    /// A polygon vertex: at end of file, says how many vertices are missing.
    fn vertex(&mut self, entity: &'static str, what: &str, missing: usize) -> Result<P3, NffError> {
        self.p3(entity, what).map_err(|e| match e {
            NffError::UnexpectedEof { line, entity, .. } => NffError::UnexpectedEof {
                line,
                entity,
                expected: if missing == 1 {
                    "1 more vertex".to_string()
                } else {
                    format!("{missing} more vertices")
                },
            },
            e => e,
        })
    }

    /// The vertex count of `p` or `pp`.
    fn count(&mut self, entity: &'static str, entity_line: usize) -> Result<usize, NffError> {
        let what = "the vertex count";
        let Some((tok, line)) = self.lex.next() else {
            return Err(NffError::UnexpectedEof {
                line: entity_line,
                entity,
                expected: what.to_string(),
            });
        };
        let text = std::str::from_utf8(tok).ok();
        let n: i64 = match text.and_then(|t| t.parse::<i64>().ok()) {
            Some(n) => n,
            None => {
                let expected = match text.and_then(|t| t.parse::<f64>().ok()) {
                    Some(v) if v.is_finite() && v.fract() == 0.0 && v < 0.0 => {
                        return Err(NffError::Invalid {
                            line,
                            message: format!(
                                "negative vertex count {} for the {entity}",
                                show(tok)
                            ),
                        })
                    }
                    Some(v) if v.is_finite() && v.fract() == 0.0 => {
                        format!("a vertex count for the {entity} small enough to fit in memory")
                    }
                    Some(_) => format!("a whole number for the {entity} vertex count"),
                    None => format!("a vertex count for the {entity}"),
                };
                return Err(NffError::Syntax {
                    line,
                    expected,
                    found: show(tok),
                });
            }
        };
        if n < 0 {
            return Err(NffError::Invalid {
                line,
                message: format!("negative vertex count {n} for the {entity}"),
            });
        }
        if n < 3 {
            return Err(NffError::Invalid {
                line,
                message: format!("{entity} with {n} vertices (at least 3 are needed)"),
            });
        }
        usize::try_from(n).map_err(|_| NffError::Syntax {
            line,
            expected: format!("a vertex count for the {entity} small enough to fit in memory"),
            found: show(tok),
        })
    }

    /// Expects the keyword `kw` of the `v` block.
    fn keyword(&mut self, kw: &'static str) -> Result<(), NffError> {
        match self.lex.next() {
            Some((tok, _)) if tok == kw.as_bytes() => Ok(()),
            Some((tok, line)) => Err(NffError::Syntax {
                line,
                expected: format!("'{kw}' in the view"),
                found: show(tok),
            }),
            None => Err(self.eof("view", format!("'{kw}'"))),
        }
    }

    fn view(&mut self) -> Result<(), NffError> {
        self.keyword("from")?;
        let from = self.p3("view", "the eye position (from)")?;
        self.keyword("at")?;
        let at = self.p3("view", "the look-at point (at)")?;
        self.keyword("up")?;
        let up = self.p3("view", "the up vector (up)")?;
        self.keyword("angle")?;
        let angle = self.num("view", "the field of view (angle)")?;
        self.keyword("hither")?;
        let hither = self.num("view", "the hither distance")?;
        self.keyword("resolution")?;
        let mut resolution = [0u32; 2];
        for r in resolution.iter_mut() {
            let what = "the image resolution";
            let Some((tok, line)) = self.lex.next() else {
                return Err(self.eof("view", what.to_string()));
            };
            *r = std::str::from_utf8(tok)
                .ok()
                .and_then(|t| t.parse::<u32>().ok())
                .ok_or_else(|| NffError::Syntax {
                    line,
                    expected: format!("a whole non-negative number for {what}"),
                    found: show(tok),
                })?;
        }
        self.scene.view = Some(View {
            from,
            at,
            up,
            angle,
            hither,
            resolution,
        });
        Ok(())
    }

    fn light(&mut self) -> Result<(), NffError> {
        let pos = self.p3("light", "the light position")?;
        // the colour is optional: it is there if a number follows
        let color = match self.lex.peek() {
            Some(t) if to_f64(t).is_some() => Some(self.p3("light", "the light colour")?),
            _ => None,
        };
        self.scene.lights.push(Light { pos, color });
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Writer

/// Appends `v` formatted like C's `printf("%g")`: six significant digits,
/// exponent form when the decimal exponent is below -4 or at least 6,
/// trailing zeros (and a trailing point) removed.
pub fn push_g(out: &mut String, v: f64) {
    use std::fmt::Write;
    if v.is_nan() {
        out.push_str(if v.is_sign_negative() { "-nan" } else { "nan" });
        return;
    }
    if v.is_infinite() {
        out.push_str(if v < 0.0 { "-inf" } else { "inf" });
        return;
    }
    if v == 0.0 {
        out.push_str(if v.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    let mut sci = String::with_capacity(16);
    let _ = write!(sci, "{v:.5e}");
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let x: i32 = exp.parse().unwrap_or(0);
    if !(-4..6).contains(&x) {
        out.push_str(strip_zeros(mant));
        out.push('e');
        out.push(if x < 0 { '-' } else { '+' });
        let _ = write!(out, "{:02}", x.unsigned_abs());
    } else {
        let mut fixed = String::with_capacity(16);
        let _ = write!(fixed, "{:.*}", (5 - x) as usize, v);
        out.push_str(strip_zeros(&fixed));
    }
}

/// `v` formatted like C's `%g`.
pub fn format_g(v: f64) -> String {
    let mut s = String::new();
    push_g(&mut s, v);
    s
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

fn push_nums(out: &mut String, vals: &[f64]) {
    for (i, &v) in vals.iter().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        push_g(out, v);
    }
}

fn push_line(out: &mut String, keyword: &str, vals: &[f64]) {
    out.push_str(keyword);
    for &v in vals {
        out.push(' ');
        push_g(out, v);
    }
    out.push('\n');
}

/// The scene as NFF text, in the SPD's layout.
pub fn write(scene: &NffScene) -> String {
    let mut out = String::with_capacity(64 + scene.objects.len() * 96);
    let bg = scene.background;
    push_line(&mut out, "b", &bg);
    if let Some(v) = &scene.view {
        out.push_str("v\n");
        push_line(&mut out, "from", &v.from);
        push_line(&mut out, "at", &v.at);
        push_line(&mut out, "up", &v.up);
        push_line(&mut out, "angle", &[v.angle]);
        push_line(&mut out, "hither", &[v.hither]);
        out.push_str(&format!(
            "resolution {} {}\n",
            v.resolution[0], v.resolution[1]
        ));
    }
    for l in &scene.lights {
        match l.color {
            Some(c) => push_line(
                &mut out,
                "l",
                &[l.pos[0], l.pos[1], l.pos[2], c[0], c[1], c[2]],
            ),
            None => push_line(&mut out, "l", &l.pos),
        }
    }
    let mut last: Option<usize> = None;
    for o in &scene.objects {
        if last != Some(o.material) {
            let m = scene
                .materials
                .get(o.material)
                .unwrap_or(&Material::DEFAULT);
            push_line(&mut out, "f", &m.to_array());
            last = Some(o.material);
        }
        match &o.shape {
            Shape::Sphere { center, radius } => {
                push_line(&mut out, "s", &[center[0], center[1], center[2], *radius])
            }
            Shape::Cone {
                base,
                base_radius,
                apex,
                apex_radius,
            } => push_line(
                &mut out,
                "c",
                &[
                    base[0],
                    base[1],
                    base[2],
                    *base_radius,
                    apex[0],
                    apex[1],
                    apex[2],
                    *apex_radius,
                ],
            ),
            Shape::Polygon { verts } => {
                out.push_str(&format!("p {}\n", verts.len()));
                for v in verts {
                    push_nums(&mut out, v);
                    out.push('\n');
                }
            }
            Shape::Patch { verts, normals } => {
                out.push_str(&format!("pp {}\n", verts.len()));
                for (i, v) in verts.iter().enumerate() {
                    let n = normals.get(i).copied().unwrap_or([0.0; 3]);
                    push_nums(&mut out, &[v[0], v[1], v[2], n[0], n[1], n[2]]);
                    out.push('\n');
                }
            }
        }
    }
    out
}

/// Writes the scene to `path` whole or not at all: the text goes to a
/// temporary file next to it, which is then renamed over `path`.
pub fn write_to(scene: &NffScene, path: &Path) -> Result<(), NffError> {
    use std::io::Write;
    let io = |source| NffError::Io {
        path: path.to_path_buf(),
        source,
    };
    let text = write(scene);
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_else(|| "scene.nff".into());
    name.push(format!(".tmp{}", std::process::id()));
    let tmp = path.with_file_name(name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> NffError {
        parse(text).expect_err("should fail")
    }

    #[test]
    fn format_g_matches_c() {
        let cases: &[(f64, &str)] = &[
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (0.5, "0.5"),
            (100000.0, "100000"),
            (1000000.0, "1e+06"),
            (999999.4, "999999"),
            (999999.5, "1e+06"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (0.000099999996, "0.0001"),
            (1.0 / 3.0, "0.333333"),
            (2.0 / 3.0, "0.666667"),
            (-2.55836e-17, "-2.55836e-17"),
            (3.0827, "3.0827"),
            (0.0208333333333, "0.0208333"),
            (12.0, "12"),
            (-12.5, "-12.5"),
            (1.5e300, "1.5e+300"),
            (123456789.0, "1.23457e+08"),
            (0.272165526, "0.272166"),
            (1.02284600, "1.02285"),
        ];
        for &(v, s) in cases {
            assert_eq!(format_g(v), s, "{v:e}");
        }
    }

    #[test]
    fn parses_all_entities() {
        let text = "# a comment\nb 0.1 0.2 0.3\nv\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\n\
            hither 0.01\nresolution 512 256\nl 1 2 3\nl 4 5 6 0.5 0.5 0.5\n\
            s 0 0 0 1 # before any f\nf 1 0 0 0.5 0.5 3 0 1\n\
            c 0 0 0 1 0 0 1 0.5\nc\n1 1 1 1\n2 2 2 0.5\n\
            p 3\n0 0 0\n1 0 0\n0 1 0\npp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n\
            f 1 0 0 0.5 0.5 3 0 1\ns 1 1 1 0.1\n";
        let s = parse(text).unwrap();
        assert_eq!(s.background, [0.1, 0.2, 0.3]);
        let v = s.view.as_ref().unwrap();
        assert_eq!(v.from, [1.0, 2.0, 3.0]);
        assert_eq!(v.resolution, [512, 256]);
        assert_eq!(s.lights.len(), 2);
        assert_eq!(s.lights[0].color, None);
        assert_eq!(s.lights[1].color, Some([0.5; 3]));
        assert_eq!(s.objects.len(), 6);
        assert_eq!(s.materials.len(), 2);
        assert_eq!(s.materials[0], Material::DEFAULT);
        assert_eq!(s.objects[0].material, 0);
        assert!(s.objects[1..].iter().all(|o| o.material == 1));
        assert_eq!(s.objects[1].shape.keyword(), "c");
        assert_eq!(s.objects[2].shape.keyword(), "c");
        let c = s.counts();
        assert_eq!((c.spheres, c.cones, c.polygons, c.patches), (2, 2, 1, 1));
        // and back
        let again = parse(&write(&s)).unwrap();
        assert_eq!(again, s);
    }

    #[test]
    fn error_lines_and_messages() {
        let e = err("b 0 0 0\ns 1 2 3 abc\n");
        assert_eq!(e.line(), Some(2));
        assert_eq!(
            e.to_string(),
            "line 2: expected a number for the sphere radius, found 'abc'"
        );
        let e = err("b 0 0 0\n\nq 1 2\n");
        assert_eq!(e.to_string(), "line 3: unknown entity 'q'");
        let e = err("p 4\n0 0 0\n1 0 0\n");
        assert_eq!(
            e.to_string(),
            "line 3: unexpected end of file in polygon (expected 2 more vertices)"
        );
        let e = err("p 4\n0 0 0\n1 0 0\n1 1");
        assert_eq!(
            e.to_string(),
            "line 4: unexpected end of file in polygon (expected 2 more vertices)"
        );
        let e = err("s 0 0 0 1\np 2\n0 0 0\n1 1 1\n");
        assert_eq!(e.line(), Some(2));
        assert!(e.to_string().contains("at least 3"), "{e}");
        let e = err("\n\np -3\n");
        assert_eq!(e.line(), Some(3));
        assert!(e.to_string().contains("negative vertex count"), "{e}");
        let e = err("s 0 0 0 inf\n");
        assert!(e.to_string().contains("finite"), "{e}");
        let e = err("s 0 0 0 1e999\n");
        assert!(e.to_string().contains("finite"), "{e}");
        let e = err("v\nfrom 0 0 0\nat 0 0 1\nangle 45\n");
        assert_eq!(e.line(), Some(4));
        assert_eq!(
            e.to_string(),
            "line 4: expected 'up' in the view, found 'angle'"
        );
        let e = err("v\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\nangle 45\nhither 1\nresolution 512 -1\n");
        assert_eq!(e.line(), Some(7));
        let e = err("f 1 1 1 1 0 0 0\ns 0 0 0 1\n");
        assert_eq!(e.line(), Some(2));
        assert!(e.to_string().contains("index of refraction"), "{e}");
        let e = err("c 0 0 0 1\n1 1 1");
        assert!(matches!(e, NffError::UnexpectedEof { line: 2, .. }), "{e}");
        let e = err("pp 3\n0 0 0 0 0 1\n0 0 0\n");
        assert_eq!(
            e.to_string(),
            "line 3: unexpected end of file in patch (expected 2 more vertices)"
        );
        let e = err("p 3.5\n");
        assert!(e.to_string().contains("whole number"), "{e}");
        let e = err("p 99999999999999999999999\n");
        assert_eq!(e.line(), Some(1));
    }

    #[test]
    fn huge_vertex_count_does_not_allocate() {
        let e = err("p 999999999999\n0 0 0\n");
        assert!(matches!(e, NffError::UnexpectedEof { .. }), "{e}");
    }

    /// A small xorshift generator, so the test needs no crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
    }

    #[test]
    fn garbage_never_panics() {
        let scene = crate::spd::generate::generate("teapot", 2).unwrap();
        let mut text = write(&scene).into_bytes();
        text.extend_from_slice(
            write(&crate::spd::generate::generate("lattice", 1).unwrap()).as_bytes(),
        );
        let mut rng = Rng(0x9e3779b97f4a7c15);
        // every truncation of the first 3000 bytes, then random ones
        for cut in 0..3000.min(text.len()) {
            let _ = parse_bytes(&text[..cut]);
        }
        for _ in 0..2000 {
            let cut = rng.below(text.len());
            let _ = parse_bytes(&text[..cut]);
        }
        // random byte mutations
        const JUNK: &[u8] = b" \n\t#-+.eE0123456789abcfpsvlnx\xff\x00";
        for _ in 0..3000 {
            let mut t = text.clone();
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(t.len());
                match rng.below(3) {
                    0 => t[i] = JUNK[rng.below(JUNK.len())],
                    1 => {
                        t.remove(i);
                    }
                    _ => t.insert(i, JUNK[rng.below(JUNK.len())]),
                }
            }
            let cut = rng.below(t.len() + 1);
            if let Err(e) = parse_bytes(&t[..cut]) {
                assert!(e.line().is_some());
                let _ = e.to_string();
            }
        }
        // pure noise
        for _ in 0..500 {
            let n = rng.below(400);
            let t: Vec<u8> = (0..n).map(|_| JUNK[rng.below(JUNK.len())]).collect();
            let _ = parse_bytes(&t);
            let t: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            let _ = parse_bytes(&t);
        }
    }

    #[test]
    fn parse_is_fast() {
        let scene = crate::spd::generate::generate("gears", 4).unwrap();
        let text = write(&scene);
        assert!(text.len() > 1_000_000);
        let mut best = std::time::Duration::MAX;
        for _ in 0..3 {
            let t0 = std::time::Instant::now();
            let s = parse(&text).unwrap();
            best = best.min(t0.elapsed());
            assert_eq!(s.objects.len(), scene.objects.len());
        }
        eprintln!("parsing {} bytes took {:?}", text.len(), best);
        assert!(best.as_millis() < 250, "parsing took {best:?}");
    }

    #[test]
    fn write_to_replaces_whole_file() {
        let dir = std::env::temp_dir().join(format!("rsa_nff_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.nff");
        let scene = crate::spd::generate::generate("tetra", 2).unwrap();
        write_to(&scene, &path).unwrap();
        let back = read_file(&path).unwrap();
        assert_eq!(back.objects.len(), 16);
        let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(entries.len(), 1, "temporary file left behind");
        let e = read_file(&dir.join("missing.nff")).unwrap_err();
        assert!(e.to_string().contains("missing.nff"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
