//! Wavefront OBJ: vertex positions and faces, read by a direct `v`/`f` parser.
//!
//! One statement per line. `v x y z` (a fourth value `w` divides them; three more, a colour, are
//! ignored), `vt` and `vn` (counted, so that corners naming them can be checked), and
//! `f c_1 … c_n` with corners `v`, `v/vt`, `v/vt/vn` or `v//vn`: 1-based indices, or negative ones
//! counting back from the last vertex so far. Polygons are fan-triangulated. Everything else
//! (`o`, `g`, `s`, `usemtl`, `mtllib`, lines `l`, points `p`, comments) is ignored, so a missing
//! `.mtl` file cannot fail. Vertices keep the file's order and numbering, unused ones included.
//!
//! Numbers are parsed by the standard library, which rounds correctly: coordinates are exact to
//! the last digit.

use std::io::{Read, Write};

use super::{at_line, buffered, read_all, text};
use crate::error::Result;
use crate::mesh::TriMesh;

const FORMAT: &str = "OBJ";

/// Reads an OBJ mesh: vertex positions and faces (polygons fan-triangulated); normals, texture
/// coordinates, groups and materials are ignored.
///
/// # Errors
/// [`crate::Error::Parse`] naming the line, [`crate::Error::Io`] when reading fails, the errors of [`TriMesh::new`].
pub fn read_obj(reader: impl Read) -> Result<TriMesh> {
    parse(&read_all(reader)?)
}

/// The whitespace-separated words of a line.
fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
}

pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh> {
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let (mut texcoords, mut normals) = (0usize, 0usize);
    let mut polygon = Vec::new();
    for (raw, n) in bytes.split(|&b| b == b'\n').zip(1..) {
        let line = raw.split(|&b| b == b'#').next().unwrap_or_default();
        let mut words = words(line);
        match words.next() {
            Some(b"v") => positions.push(vertex(n, words)?),
            Some(b"vt") => {
                numbers(n, words, 1..=3, "a texture coordinate needs 1 to 3 numbers")?;
                texcoords += 1;
            }
            Some(b"vn") => {
                numbers(n, words, 3..=3, "a normal needs 3 numbers")?;
                normals += 1;
            }
            Some(b"f") => {
                polygon.clear();
                for word in words {
                    polygon.push(corner(n, word, positions.len(), texcoords, normals)?);
                }
                if polygon.len() < 3 {
                    return Err(at_line(
                        FORMAT,
                        n,
                        format!(
                            "a face needs at least 3 corners, this one has {}",
                            polygon.len()
                        ),
                    ));
                }
                super::fan(&polygon, &mut faces);
            }
            _ => {}
        }
    }
    TriMesh::new(positions, faces)
}

/// `x y z`, `x y z w` or `x y z r g b`.
fn vertex<'a>(line: usize, words: impl Iterator<Item = &'a [u8]>) -> Result<[f64; 3]> {
    let mut values = [0.0; 4];
    let mut count = 0;
    for word in words {
        if count < 4 {
            values[count] = text::parse_f64(word).ok_or_else(|| {
                at_line(
                    FORMAT,
                    line,
                    format!("bad vertex coordinate {:?}", text::show(word)),
                )
            })?;
        }
        count += 1;
    }
    match count {
        3 | 6 | 7 => Ok([values[0], values[1], values[2]]),
        4 if values[3] != 0.0 => Ok([0, 1, 2].map(|k| values[k] / values[3])),
        4 => Err(at_line(FORMAT, line, "a vertex with weight w = 0")),
        _ => Err(at_line(
            FORMAT,
            line,
            format!(
                "a vertex needs \"x y z\", \"x y z w\" or \"x y z r g b\", found {count} numbers"
            ),
        )),
    }
}

/// Checks that a statement has a number of numbers in `allowed`.
fn numbers<'a>(
    line: usize,
    words: impl Iterator<Item = &'a [u8]>,
    allowed: std::ops::RangeInclusive<usize>,
    message: &str,
) -> Result<()> {
    let mut count = 0;
    for word in words {
        if text::parse_f64(word).is_none() {
            return Err(at_line(
                FORMAT,
                line,
                format!("bad number {:?}", text::show(word)),
            ));
        }
        count += 1;
    }
    if allowed.contains(&count) {
        Ok(())
    } else {
        Err(at_line(FORMAT, line, message))
    }
}

/// One face corner `v[/vt[/vn]]`: checks every index against what the file has defined so far
/// and returns the 0-based vertex.
fn corner(
    line: usize,
    word: &[u8],
    positions: usize,
    texcoords: usize,
    normals: usize,
) -> Result<u32> {
    // The common corner, a plain positive vertex index, without the general path.
    if word.len() < 10 && word.iter().all(u8::is_ascii_digit) {
        let index = word
            .iter()
            .fold(0usize, |n, &d| n * 10 + usize::from(d - b'0'));
        if (1..=positions).contains(&index) {
            return Ok((index - 1) as u32);
        }
    }
    let bad = || {
        at_line(
            FORMAT,
            line,
            format!("bad face corner {:?}", text::show(word)),
        )
    };
    let counts = [
        ("vertex", positions),
        ("texture", texcoords),
        ("normal", normals),
    ];
    let mut vertex = 0;
    let mut parts = word.split(|&b| b == b'/');
    for (k, part) in (0..).zip(parts.by_ref()) {
        let Some(&(what, count)) = counts.get(k) else {
            return Err(bad());
        };
        if part.is_empty() && k > 0 {
            continue;
        }
        let index = text::parse_i64(part).ok_or_else(bad)?;
        let resolved = if index > 0 {
            index - 1
        } else {
            (count as i64).saturating_add(index)
        };
        if index == 0 || resolved < 0 || resolved >= count as i64 {
            return Err(at_line(
                FORMAT,
                line,
                format!("{what} index {index} out of range (there are {count} so far)"),
            ));
        }
        if k == 0 {
            vertex = u32::try_from(resolved).map_err(|_| bad())?;
        }
    }
    Ok(vertex)
}

/// Writes an OBJ file: `v x y z` lines in the shortest form that reads back exactly, then 1-based
/// `f a b c` lines.
///
/// # Errors
/// [`crate::Error::Io`] when writing fails.
pub fn write_obj(writer: impl Write, mesh: &TriMesh) -> Result<()> {
    buffered(writer, |w| {
        writeln!(w, "# written by beltrami")?;
        for p in mesh.positions() {
            writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        for f in mesh.faces() {
            writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
        }
        Ok(())
    })
}

/// [`write_obj`] with a colour per vertex, as the widely read extension `v x y z r g b` (channels
/// from 0 to 1). Readers that do not know it, and [`read_obj`], take the positions only.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] unless there is one colour per vertex, [`crate::Error::Io`]
/// when writing fails.
pub fn write_obj_with_colors(writer: impl Write, mesh: &TriMesh, colors: &[[u8; 3]]) -> Result<()> {
    super::check_colors(mesh, colors)?;
    buffered(writer, |w| {
        writeln!(w, "# written by beltrami")?;
        for (p, c) in mesh.positions().iter().zip(colors) {
            let [r, g, b] = c.map(|x| f64::from(x) / 255.0);
            writeln!(w, "v {:?} {:?} {:?} {r:.4} {g:.4} {b:.4}", p[0], p[1], p[2])?;
        }
        for f in mesh.faces() {
            writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1)?;
        }
        Ok(())
    })
}
