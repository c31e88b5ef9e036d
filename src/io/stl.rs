//! STL (stereolithography), ASCII and binary.
//!
//! STL stores each triangle with its own three corners. Reading welds corners whose positions are
//! exactly equal (`-0.0` and `0.0` count as equal) into one vertex, numbered in order of first
//! appearance, so the result is connected. The stored facet normals are ignored; a facet's
//! orientation is its corner order. A facet whose corners weld together is passed to
//! [`TriMesh::new`], which reports the repeated vertex.
//!
//! Binary or ASCII is told by content: a file whose size is exactly `84 + 50·count` is binary, as is
//! one that does not start with `solid` or has NUL or non-ASCII bytes early on (binary headers
//! often start with "solid" too).

use std::collections::HashMap;
use std::io::{Read, Write};

use super::{at_byte, at_line, buffered, fan, read_all, text, Encoding};
use crate::error::{Error, Result};
use crate::mesh::TriMesh;

const FORMAT: &str = "STL";

/// Reads an STL mesh (ASCII or binary, told apart by content), welding equal corners.
///
/// # Errors
/// [`Error::Parse`] naming the line (ASCII) or byte (binary), [`Error::Io`] when reading fails,
/// and the errors of [`TriMesh::new`].
pub fn read_stl(reader: impl Read) -> Result<TriMesh> {
    parse(&read_all(reader)?)
}

pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh> {
    if is_binary(bytes) {
        parse_binary(bytes)
    } else {
        parse_ascii(bytes)
    }
}

fn is_binary(bytes: &[u8]) -> bool {
    if let Some(count) = bytes.get(80..84) {
        let count = u32::from_le_bytes([count[0], count[1], count[2], count[3]]);
        if 84 + 50 * u64::from(count) == bytes.len() as u64 {
            return true;
        }
    }
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    if !bytes[start..].starts_with(b"solid") {
        return true;
    }
    bytes[..bytes.len().min(512)]
        .iter()
        .any(|&b| b == 0 || b > 127)
}

/// Joins corners with bit-identical positions.
struct Welder {
    index: HashMap<[u64; 3], u32>,
    positions: Vec<[f64; 3]>,
}

impl Welder {
    fn with_capacity(corners: usize) -> Self {
        Self {
            index: HashMap::with_capacity(corners / 2),
            positions: Vec::with_capacity(corners / 2),
        }
    }

    fn vertex(&mut self, p: [f64; 3]) -> u32 {
        // Adding 0.0 turns -0.0 into 0.0, the one pair of equal floats with different bits.
        let key = p.map(|x| (x + 0.0).to_bits());
        let next = self.positions.len() as u32;
        *self.index.entry(key).or_insert_with(|| {
            self.positions.push(p);
            next
        })
    }
}

fn parse_binary(bytes: &[u8]) -> Result<TriMesh> {
    let Some(count) = bytes.get(80..84) else {
        return Err(at_byte(
            FORMAT,
            bytes.len(),
            "the file ends inside the 84-byte binary header",
        ));
    };
    let count = u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as usize;
    let available = (bytes.len() - 84) / 50;
    if available < count {
        return Err(at_byte(
            FORMAT,
            84 + 50 * available,
            format!("the file ends inside triangle {available} of {count}"),
        ));
    }
    let mut welder = Welder::with_capacity(3 * count);
    let mut faces = Vec::with_capacity(count);
    for record in bytes[84..84 + 50 * count].chunks_exact(50) {
        let float = |k: usize| {
            let b = &record[4 * k..4 * k + 4];
            f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        };
        // Floats 0..3 are the normal, 3..12 the corners, then a 2-byte attribute.
        let corner = |c: usize| [float(3 + 3 * c), float(4 + 3 * c), float(5 + 3 * c)];
        faces.push([0, 1, 2].map(|c| welder.vertex(corner(c))));
    }
    TriMesh::new(welder.positions, faces)
}

fn parse_ascii(bytes: &[u8]) -> Result<TriMesh> {
    let mut tokens = text::Tokens::new(bytes, 1);
    let mut welder = Welder::with_capacity(bytes.len() / 40);
    let mut faces = Vec::new();
    let mut polygon = Vec::new();
    let mut in_solid = false;
    let mut solids = 0;
    loop {
        let Some((token, line)) = tokens.next_token() else {
            if in_solid || solids == 0 {
                return Err(unexpected(tokens.line(), None, "\"endsolid\""));
            }
            break;
        };
        match (token, in_solid) {
            (b"solid", false) => {
                // The rest of the line is the solid's name.
                tokens.skip_line();
                in_solid = true;
                solids += 1;
            }
            (b"endsolid", true) => {
                tokens.skip_line();
                in_solid = false;
            }
            (b"facet", true) => {
                parse_facet(&mut tokens, &mut welder, &mut polygon, faces.len())?;
                fan(&polygon, &mut faces);
            }
            (t, true) => return Err(unexpected(line, Some(t), "\"facet\" or \"endsolid\"")),
            (t, false) => return Err(unexpected(line, Some(t), "\"solid\"")),
        }
    }
    TriMesh::new(welder.positions, faces)
}

/// The error for `found` (or the end of the file) on `line` where `expected` should be.
fn unexpected(line: usize, found: Option<&[u8]>, expected: &str) -> Error {
    match found {
        Some(token) => at_line(
            FORMAT,
            line,
            format!("expected {expected}, found {:?}", text::show(token)),
        ),
        None => at_line(FORMAT, line, format!("the file ends before {expected}")),
    }
}

/// The next token, which must be `word` (`what` in the error otherwise).
fn expect(tokens: &mut text::Tokens, word: &[u8], what: &str) -> Result<()> {
    match tokens.next_token() {
        Some((t, _)) if t == word => Ok(()),
        Some((t, l)) => Err(unexpected(l, Some(t), what)),
        None => Err(unexpected(tokens.line(), None, what)),
    }
}

/// The rest of facet number `facet` after its `facet` keyword: its corners, welded, into
/// `polygon`.
fn parse_facet(
    tokens: &mut text::Tokens,
    welder: &mut Welder,
    polygon: &mut Vec<u32>,
    facet: usize,
) -> Result<()> {
    expect(tokens, b"normal", "\"normal\"")?;
    for _ in 0..3 {
        number(tokens, "a normal component")?;
    }
    expect(tokens, b"outer", "\"outer loop\"")?;
    expect(tokens, b"loop", "\"outer loop\"")?;
    polygon.clear();
    loop {
        match tokens.next_token() {
            Some((b"vertex", _)) => {
                let mut p = [0.0; 3];
                for x in &mut p {
                    *x = number(tokens, "a vertex coordinate")?;
                }
                polygon.push(welder.vertex(p));
            }
            Some((b"endloop", _)) if polygon.len() >= 3 => break,
            Some((b"endloop", l)) => {
                let message = format!(
                    "facet {facet} has {} corners, at least 3 are needed",
                    polygon.len()
                );
                return Err(at_line(FORMAT, l, message));
            }
            Some((t, l)) => return Err(unexpected(l, Some(t), "\"vertex\" or \"endloop\"")),
            None => return Err(unexpected(tokens.line(), None, "\"endloop\"")),
        }
    }
    expect(tokens, b"endfacet", "\"endfacet\"")
}

fn number(tokens: &mut text::Tokens, what: &str) -> Result<f64> {
    match tokens.next_token() {
        Some((t, l)) => text::parse_f64(t).ok_or_else(|| {
            at_line(
                FORMAT,
                l,
                format!("bad number {:?} for {what}", text::show(t)),
            )
        }),
        None => Err(at_line(
            FORMAT,
            tokens.line(),
            format!("the file ends before {what}"),
        )),
    }
}

/// Unit normal of a triangle by the right-hand rule, zero when it has no area.
fn normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len > 0.0 && len.is_finite() {
        n.map(|x| x / len)
    } else {
        [0.0; 3]
    }
}

/// Writes an STL file with one facet per triangle and its unit normal. Binary stores `float`s (the
/// format has no other choice); ASCII prints the `f64` coordinates in the shortest form that reads
/// back exactly.
///
/// # Errors
/// [`Error::InvalidOption`] when binary STL cannot count the faces (more than 2³²−1),
/// [`Error::Io`] when writing fails.
pub fn write_stl(writer: impl Write, mesh: &TriMesh, encoding: Encoding) -> Result<()> {
    let corners = |f: &[u32; 3]| f.map(|v| mesh.positions()[v as usize]);
    match encoding {
        Encoding::Ascii => buffered(writer, |w| {
            writeln!(w, "solid beltrami")?;
            for f in mesh.faces() {
                let [a, b, c] = corners(f);
                let n = normal(a, b, c);
                writeln!(w, "  facet normal {:?} {:?} {:?}", n[0], n[1], n[2])?;
                writeln!(w, "    outer loop")?;
                for p in [a, b, c] {
                    writeln!(w, "      vertex {:?} {:?} {:?}", p[0], p[1], p[2])?;
                }
                writeln!(w, "    endloop")?;
                writeln!(w, "  endfacet")?;
            }
            writeln!(w, "endsolid beltrami")
        }),
        Encoding::BinaryLittleEndian => {
            let count = u32::try_from(mesh.face_count()).map_err(|_| Error::InvalidOption {
                name: "STL face count",
                message: format!("{} faces do not fit binary STL", mesh.face_count()),
            })?;
            buffered(writer, |w| {
                // Not starting with "solid", so no reader mistakes the file for ASCII.
                let mut header = [0u8; 80];
                let title = b"binary STL written by beltrami";
                header[..title.len()].copy_from_slice(title);
                w.write_all(&header)?;
                w.write_all(&count.to_le_bytes())?;
                for f in mesh.faces() {
                    let [a, b, c] = corners(f);
                    for p in [normal(a, b, c), a, b, c] {
                        for x in p {
                            w.write_all(&(x as f32).to_le_bytes())?;
                        }
                    }
                    w.write_all(&[0, 0])?;
                }
                Ok(())
            })
        }
    }
}
