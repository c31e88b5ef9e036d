//! PLY (Stanford polygon format): ASCII, binary little-endian and binary big-endian.
//!
//! Reading needs an element `vertex` with scalar properties `x`, `y`, `z` (any numeric type) and,
//! for a mesh, an element `face` with a list property `vertex_indices` (or `vertex_index`) of any
//! integer count and index types. Every other element and property, lists included, is read past
//! by its declared type; other scalar vertex properties are returned by
//! [`read_ply_with_properties`], `uchar` `red`/`green`/`blue` as colours.

use std::io::{Read, Write};
use std::path::Path;

use super::Encoding;
use super::{at_byte, at_line, buffered, capped, fan, read_all, text, write_file};
use crate::error::{Error, Result};
use crate::mesh::TriMesh;

const FORMAT: &str = "PLY";

/// A mesh read from PLY with its extra per-vertex data.
#[derive(Debug, Clone, PartialEq)]
pub struct PlyMesh {
    /// The triangle mesh.
    pub mesh: TriMesh,
    /// Scalar vertex properties other than `x`, `y`, `z` (and the colour channels), by name, in the
    /// file's order, converted to `f64`.
    pub scalars: Vec<(String, Vec<f64>)>,
    /// Vertex colours, when the vertex element has `uchar` properties `red`, `green` and `blue`.
    pub colors: Option<Vec<[u8; 3]>>,
}

impl PlyMesh {
    /// The values of the scalar vertex property `name`, if the file had one.
    pub fn scalar(&self, name: &str) -> Option<&[f64]> {
        self.scalars
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| &v[..])
    }
}

/// Reads a PLY mesh (ASCII or binary); polygons are fan-triangulated, extra data skipped.
///
/// # Errors
/// [`Error::Parse`] naming the line (header, ASCII body) or byte (binary body), [`Error::Io`] when
/// reading fails, and the errors of [`TriMesh::new`].
pub fn read_ply(reader: impl Read) -> Result<TriMesh> {
    parse(&read_all(reader)?).map(|p| p.mesh)
}

/// Reads a PLY mesh together with its scalar vertex properties and vertex colours.
///
/// # Errors
/// As [`read_ply`].
pub fn read_ply_with_properties(reader: impl Read) -> Result<PlyMesh> {
    parse(&read_all(reader)?)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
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
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    line: usize,
}

impl Element {
    /// Fewest bytes one record can take (binary), or tokens (ASCII).
    fn min_size(&self, binary: bool) -> usize {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) | Kind::List { count: s, .. } if binary => s.size(),
                _ => 1,
            })
            .sum()
    }

    fn scalar(&self, name: &str) -> Option<usize> {
        self.properties
            .iter()
            .position(|p| p.name == name && matches!(p.kind, Kind::Scalar(_)))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layout {
    Ascii,
    Little,
    Big,
}

struct Header {
    layout: Layout,
    elements: Vec<Element>,
    /// Offset of the first body byte.
    body: usize,
    /// Line on which the body starts.
    body_line: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header> {
    let mut layout = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut offset = 0;
    let mut line_no = 0;
    for (raw, n) in bytes.split_inclusive(|&b| b == b'\n').zip(1..) {
        line_no = n;
        offset += raw.len();
        let line =
            std::str::from_utf8(raw).map_err(|_| at_line(FORMAT, n, "header line is not text"))?;
        let mut words = line.split_ascii_whitespace();
        let keyword = words.next();
        if n == 1 {
            if keyword != Some("ply") || words.next().is_some() {
                return Err(at_line(FORMAT, n, "the file does not start with \"ply\""));
            }
            continue;
        }
        match keyword {
            Some("format") => layout = Some(parse_format(words, n, line)?),
            Some("comment" | "obj_info") | None => {}
            Some("element") => elements.push(parse_element(words, n)?),
            Some("property") => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| at_line(FORMAT, n, "property before any element"))?;
                element.properties.push(parse_property(words, n, line)?);
            }
            Some("end_header") => {
                let layout =
                    layout.ok_or_else(|| at_line(FORMAT, n, "no format line in the header"))?;
                return Ok(Header {
                    layout,
                    elements,
                    body: offset,
                    body_line: n + 1,
                });
            }
            Some(other) => {
                return Err(at_line(
                    FORMAT,
                    n,
                    format!("unknown header keyword {:?}", text::show(other.as_bytes())),
                ))
            }
        }
    }
    if line_no == 0 {
        return Err(at_line(FORMAT, 1, "the file is empty"));
    }
    Err(at_line(FORMAT, line_no, "the header has no end_header"))
}

/// The rest of a `format` line `n`.
fn parse_format(mut words: std::str::SplitAsciiWhitespace, n: usize, line: &str) -> Result<Layout> {
    Ok(match (words.next(), words.next()) {
        (Some("ascii"), Some(_)) => Layout::Ascii,
        (Some("binary_little_endian"), Some(_)) => Layout::Little,
        (Some("binary_big_endian"), Some(_)) => Layout::Big,
        _ => return Err(at_line(FORMAT, n, format!("unknown format {line:?}"))),
    })
}

/// The rest of an `element` line `n`: the element, with no properties yet.
fn parse_element(mut words: std::str::SplitAsciiWhitespace, n: usize) -> Result<Element> {
    let (Some(name), Some(count), None) = (words.next(), words.next(), words.next()) else {
        return Err(at_line(FORMAT, n, "expected \"element <name> <count>\""));
    };
    let count = count
        .parse()
        .map_err(|_| at_line(FORMAT, n, format!("bad element count {count:?}")))?;
    Ok(Element {
        name: name.to_string(),
        count,
        properties: Vec::new(),
        line: n,
    })
}

/// The rest of a `property` line `n`: a scalar, or a list with an integer count.
fn parse_property(words: std::str::SplitAsciiWhitespace, n: usize, line: &str) -> Result<Property> {
    let words: Vec<&str> = words.collect();
    let ty = |name: &str| {
        Scalar::from_name(name).ok_or_else(|| at_line(FORMAT, n, format!("unknown type {name:?}")))
    };
    let (kind, name) = match words[..] {
        ["list", count, item, name] => {
            let count = ty(count)?;
            if !count.is_integer() {
                return Err(at_line(FORMAT, n, "a list count must be an integer"));
            }
            (
                Kind::List {
                    count,
                    item: ty(item)?,
                },
                name,
            )
        }
        [scalar, name] if scalar != "list" => (Kind::Scalar(ty(scalar)?), name),
        _ => return Err(at_line(FORMAT, n, format!("bad property {line:?}"))),
    };
    Ok(Property {
        name: name.to_string(),
        kind,
    })
}

/// The body's values, one at a time, whatever the encoding.
enum Body<'a> {
    Text(text::Tokens<'a>),
    Binary {
        data: &'a [u8],
        pos: usize,
        /// File offset of `data[0]`, for error locations.
        base: usize,
        big: bool,
    },
}

impl Body<'_> {
    fn is_binary(&self) -> bool {
        matches!(self, Self::Binary { .. })
    }

    fn remaining(&self) -> usize {
        match self {
            Self::Text(t) => t.remaining(),
            Self::Binary { data, pos, .. } => data.len() - pos,
        }
    }

    /// The next value, read as type `ty`; `what` names it for errors.
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64> {
        match self {
            Self::Text(tokens) => {
                let Some((token, line)) = tokens.next_token() else {
                    return Err(at_line(
                        FORMAT,
                        tokens.line(),
                        format!("the data ends before {}", what()),
                    ));
                };
                let value = if ty.is_integer() {
                    text::parse_i64(token).map(|v| v as f64)
                } else {
                    text::parse_f64(token)
                };
                value.ok_or_else(|| {
                    at_line(
                        FORMAT,
                        line,
                        format!("bad number {:?} for {}", text::show(token), what()),
                    )
                })
            }
            Self::Binary {
                data,
                pos,
                base,
                big,
            } => {
                let size = ty.size();
                let Some(raw) = data.get(*pos..*pos + size) else {
                    return Err(at_byte(
                        FORMAT,
                        *base + *pos,
                        format!("the data ends inside {}", what()),
                    ));
                };
                *pos += size;
                let mut b = [0u8; 8];
                b[..size].copy_from_slice(raw);
                if *big {
                    b[..size].reverse();
                }
                Ok(match ty {
                    Scalar::I8 => f64::from(b[0] as i8),
                    Scalar::U8 => f64::from(b[0]),
                    Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                    Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
                    Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                    Scalar::F64 => f64::from_le_bytes(b),
                })
            }
        }
    }

    /// An error about the value just read, of type `ty`: at its line, or at its first byte.
    fn error_at_last(&self, ty: Scalar, message: String) -> Error {
        match self {
            Self::Text(t) => at_line(FORMAT, t.line(), message),
            Self::Binary { pos, base, .. } => at_byte(FORMAT, base + pos - ty.size(), message),
        }
    }
}

/// An integer from a value read as a list count or an index.
fn whole(value: f64, max: f64) -> Option<u32> {
    (value.fract() == 0.0 && (0.0..=max).contains(&value)).then_some(value as u32)
}

pub(crate) fn parse(bytes: &[u8]) -> Result<PlyMesh> {
    let header = parse_header(bytes)?;
    let data = &bytes[header.body..];
    let mut body = match header.layout {
        Layout::Ascii => Body::Text(text::Tokens::new(data, header.body_line)),
        Layout::Little | Layout::Big => Body::Binary {
            data,
            pos: 0,
            base: header.body,
            big: header.layout == Layout::Big,
        },
    };
    let vertex_element = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| at_line(FORMAT, header.body_line - 1, "no vertex element"))?;

    let mut positions = Vec::new();
    let mut scalars: Vec<(String, Vec<f64>)> = Vec::new();
    let mut colors = None;
    let mut faces = Vec::new();
    let mut seen_vertices = false;
    let mut seen_faces = false;
    for (e, element) in header.elements.iter().enumerate() {
        let cap = capped(
            element.count,
            element.min_size(body.is_binary()),
            body.remaining(),
        );
        if e == vertex_element && !seen_vertices {
            seen_vertices = true;
            let (p, s, c) = read_vertices(&mut body, element, cap)?;
            positions = p;
            scalars = s;
            colors = c;
        } else if element.name == "face" && !seen_faces {
            seen_faces = true;
            faces = read_faces(&mut body, element, cap)?;
        } else {
            skip_element(&mut body, element)?;
        }
    }
    let mesh = TriMesh::new(positions, faces)?;
    Ok(PlyMesh {
        mesh,
        scalars,
        colors,
    })
}

type Vertices = (Vec<[f64; 3]>, Vec<(String, Vec<f64>)>, Option<Vec<[u8; 3]>>);

fn read_vertices(body: &mut Body, element: &Element, cap: usize) -> Result<Vertices> {
    let axis = |name: &str| {
        element.scalar(name).ok_or_else(|| {
            at_line(
                FORMAT,
                element.line,
                format!("the vertex element has no scalar property {name:?}"),
            )
        })
    };
    let xyz = [axis("x")?, axis("y")?, axis("z")?];
    let rgb: Option<[usize; 3]> = (|| {
        let channel = |name: &str| {
            let k = element.scalar(name)?;
            matches!(element.properties[k].kind, Kind::Scalar(Scalar::U8)).then_some(k)
        };
        Some([channel("red")?, channel("green")?, channel("blue")?])
    })();
    // Column of each property in the extra scalars, or None.
    let mut column = vec![None; element.properties.len()];
    let mut scalars: Vec<(String, Vec<f64>)> = Vec::new();
    for (k, p) in element.properties.iter().enumerate() {
        let is_color = rgb.is_some_and(|c| c.contains(&k));
        if matches!(p.kind, Kind::Scalar(_)) && !xyz.contains(&k) && !is_color {
            column[k] = Some(scalars.len());
            scalars.push((p.name.clone(), Vec::with_capacity(cap)));
        }
    }
    let mut positions = Vec::with_capacity(cap);
    let mut colors = rgb.map(|_| Vec::with_capacity(cap));
    let mut row = vec![0.0; element.properties.len()];
    for v in 0..element.count {
        for (k, p) in element.properties.iter().enumerate() {
            match p.kind {
                Kind::Scalar(ty) => {
                    row[k] = body.value(ty, &|| format!("property {} of vertex {v}", p.name))?;
                }
                Kind::List { count, item } => skip_list(body, count, item, &p.name, v)?,
            }
        }
        positions.push(xyz.map(|k| row[k]));
        for (k, c) in column.iter().enumerate() {
            if let Some(c) = c {
                scalars[*c].1.push(row[k]);
            }
        }
        if let (Some(colors), Some(rgb)) = (colors.as_mut(), rgb) {
            colors.push(rgb.map(|k| row[k] as u8));
        }
    }
    Ok((positions, scalars, colors))
}

fn read_faces(body: &mut Body, element: &Element, cap: usize) -> Result<Vec<[u32; 3]>> {
    let indices = element
        .properties
        .iter()
        .position(|p| {
            (p.name == "vertex_indices" || p.name == "vertex_index")
                && matches!(p.kind, Kind::List { .. })
        })
        .ok_or_else(|| {
            at_line(
                FORMAT,
                element.line,
                "the face element has no list property vertex_indices",
            )
        })?;
    let mut faces = Vec::with_capacity(cap);
    let mut polygon = Vec::new();
    for f in 0..element.count {
        for (k, p) in element.properties.iter().enumerate() {
            match p.kind {
                Kind::Scalar(ty) => {
                    body.value(ty, &|| format!("property {} of face {f}", p.name))?;
                }
                Kind::List { count, item } if k == indices => {
                    let raw = body.value(count, &|| format!("the corner count of face {f}"))?;
                    let n = whole(raw, f64::from(u32::MAX)).ok_or_else(|| {
                        body.error_at_last(count, format!("bad corner count {raw} of face {f}"))
                    })? as usize;
                    if n < 3 {
                        return Err(body.error_at_last(
                            count,
                            format!("face {f} has {n} corners, at least 3 are needed"),
                        ));
                    }
                    polygon.clear();
                    for c in 0..n {
                        let raw = body.value(item, &|| format!("corner {c} of face {f}"))?;
                        let index = whole(raw, f64::from(u32::MAX - 1)).ok_or_else(|| {
                            body.error_at_last(item, format!("bad vertex index {raw} in face {f}"))
                        })?;
                        polygon.push(index);
                    }
                    fan(&polygon, &mut faces);
                }
                Kind::List { count, item } => skip_list(body, count, item, &p.name, f)?,
            }
        }
    }
    Ok(faces)
}

fn skip_list(
    body: &mut Body,
    count: Scalar,
    item: Scalar,
    name: &str,
    record: usize,
) -> Result<()> {
    let raw = body.value(count, &|| {
        format!("the length of list {name} of record {record}")
    })?;
    let n = whole(raw, f64::from(u32::MAX))
        .ok_or_else(|| body.error_at_last(count, format!("bad length {raw} of list {name}")))?;
    for _ in 0..n {
        body.value(item, &|| {
            format!("an item of list {name} of record {record}")
        })?;
    }
    Ok(())
}

/// Reads past an element's records; returns how many it walked. A record without properties takes
/// no data, so an element of them is skipped without walking its announced count.
fn skip_element(body: &mut Body, element: &Element) -> Result<usize> {
    if element.properties.is_empty() {
        return Ok(0);
    }
    for r in 0..element.count {
        for p in &element.properties {
            match p.kind {
                Kind::Scalar(ty) => {
                    body.value(ty, &|| {
                        format!("property {} of {} {r}", p.name, element.name)
                    })?;
                }
                Kind::List { count, item } => skip_list(body, count, item, &p.name, r)?,
            }
        }
    }
    Ok(element.count)
}

/// Writes a PLY file: positions as `double` x, y, z, then one `double` property per entry of
/// `scalars` (name, one value per vertex), then `uchar` red, green, blue if `colors` is given;
/// faces as `list uchar int vertex_indices` (`uint` past 2³¹ vertices). ASCII numbers read back exactly.
///
/// # Errors
/// [`Error::LengthMismatch`] when a scalar array or the colours do not have one entry per vertex,
/// [`Error::InvalidOption`] for a property name that is empty, contains whitespace or repeats
/// another, [`Error::Io`] when writing fails.
pub fn write_ply(
    writer: impl Write,
    mesh: &TriMesh,
    scalars: &[(&str, &[f64])],
    colors: Option<&[[u8; 3]]>,
    encoding: Encoding,
) -> Result<()> {
    check_vertex_data(mesh.vertex_count(), scalars, colors)?;
    buffered(writer, |w| {
        write_header(w, mesh, scalars, colors.is_some(), encoding)?;
        for (v, p) in mesh.positions().iter().enumerate() {
            write_vertex(w, v, p, scalars, colors, encoding)?;
        }
        for f in mesh.faces() {
            match encoding {
                Encoding::Ascii => writeln!(w, "3 {} {} {}", f[0], f[1], f[2])?,
                Encoding::BinaryLittleEndian => {
                    w.write_all(&[3])?;
                    for &i in f {
                        // The same bytes as `int` for indices up to i32::MAX.
                        w.write_all(&i.to_le_bytes())?;
                    }
                }
            }
        }
        Ok(())
    })
}

/// The checks of [`write_ply`] on the per-vertex data: one entry per vertex, and property names
/// that are nonempty, without whitespace and unique.
fn check_vertex_data(
    n: usize,
    scalars: &[(&str, &[f64])],
    colors: Option<&[[u8; 3]]>,
) -> Result<()> {
    let mut names = vec!["x", "y", "z"];
    if colors.is_some() {
        names.extend(["red", "green", "blue"]);
    }
    for (name, values) in scalars {
        crate::error::check_len("PLY scalar property", n, values.len())?;
        if name.is_empty() || name.chars().any(char::is_whitespace) || names.contains(name) {
            return Err(Error::InvalidOption {
                name: "PLY property name",
                message: format!("{name:?} is empty, contains whitespace or is already used"),
            });
        }
        names.push(name);
    }
    if let Some(c) = colors {
        if c.len() != n {
            return Err(Error::LengthMismatch {
                what: "PLY vertex colours",
                expected: n,
                found: c.len(),
            });
        }
    }
    Ok(())
}

fn write_header(
    w: &mut impl Write,
    mesh: &TriMesh,
    scalars: &[(&str, &[f64])],
    has_colors: bool,
    encoding: Encoding,
) -> std::io::Result<()> {
    let n = mesh.vertex_count();
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::BinaryLittleEndian => "binary_little_endian",
    };
    write!(
        w,
        "ply\nformat {format} 1.0\ncomment written by beltrami\nelement vertex {n}\n\
         property double x\nproperty double y\nproperty double z\n"
    )?;
    for (name, _) in scalars {
        writeln!(w, "property double {name}")?;
    }
    if has_colors {
        write!(
            w,
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        )?;
    }
    // `int` is what most readers expect; indices past its range need `uint`.
    let index_type = if n <= i32::MAX as usize {
        "int"
    } else {
        "uint"
    };
    write!(
        w,
        "element face {}\nproperty list uchar {index_type} vertex_indices\nend_header\n",
        mesh.face_count()
    )
}

/// One vertex record: position `p` of vertex `v`, its scalars, its colour.
fn write_vertex(
    w: &mut impl Write,
    v: usize,
    p: &[f64; 3],
    scalars: &[(&str, &[f64])],
    colors: Option<&[[u8; 3]]>,
    encoding: Encoding,
) -> std::io::Result<()> {
    match encoding {
        Encoding::Ascii => {
            write!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
            for (_, values) in scalars {
                write!(w, " {:?}", values[v])?;
            }
            if let Some(c) = colors {
                write!(w, " {} {} {}", c[v][0], c[v][1], c[v][2])?;
            }
            writeln!(w)
        }
        Encoding::BinaryLittleEndian => {
            for x in p {
                w.write_all(&x.to_le_bytes())?;
            }
            for (_, values) in scalars {
                w.write_all(&values[v].to_le_bytes())?;
            }
            if let Some(c) = colors {
                w.write_all(&c[v])?;
            }
            Ok(())
        }
    }
}

/// [`write_ply`] to a file.
///
/// # Errors
/// As [`write_ply`], with the file's path in [`Error::Io`]. Written all or nothing, as
/// [`super::write_file`] says.
pub fn write_ply_file(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    scalars: &[(&str, &[f64])],
    colors: Option<&[[u8; 3]]>,
    encoding: Encoding,
) -> Result<()> {
    write_file(path, |file| {
        write_ply(file, mesh, scalars, colors, encoding)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An element with no properties announcing 10¹¹ records (issue: the reader walked them all).
    const ZERO_PROPERTY: &[u8] = b"ply\nformat ascii 1.0\nelement junk 100000000000\n\
        element vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

    #[test]
    fn records_without_data_are_not_walked() {
        let header = parse_header(ZERO_PROPERTY).unwrap();
        let junk = &header.elements[0];
        assert_eq!((junk.name.as_str(), junk.count), ("junk", 100_000_000_000));
        // A million records, few enough to walk if the reader still did, are not walked.
        let million = Element {
            count: 1_000_000,
            name: junk.name.clone(),
            properties: Vec::new(),
            line: junk.line,
        };
        let mut body = Body::Text(text::Tokens::new(&ZERO_PROPERTY[header.body..], 1));
        assert_eq!(skip_element(&mut body, &million).unwrap(), 0);
        // And the whole file reads as its one triangle.
        assert_eq!(parse(ZERO_PROPERTY).unwrap().mesh.face_count(), 1);
    }
}
