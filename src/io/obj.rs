//! Wavefront OBJ, parsed by `tobj`.
//!
//! `tobj` alone would change the mesh: it splits the file into models at every `o`, `g` and `usemtl`
//! (duplicating the vertices two groups share), renumbers vertices in order of first use (dropping
//! unused ones), turns two-corner faces into zero-area triangles and reports errors without a line.
//! So a first pass over the lines checks every face statement (corner count, index range, with its
//! line number), drops the statements that only split models or name materials (`o`, `g`,
//! `usemtl`, `mtllib`; materials are ignored, so a missing `.mtl` cannot fail) and polylines (`l`),
//! and follows each `v` with a one-corner face `f -1`: `tobj` then meets every vertex first through
//! that point face, in file order, and the output keeps the file's vertex numbering. The point faces
//! are dropped from its triangulated output again. Texture and normal indices are ignored.

use std::io::{BufRead, Read, Write};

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

/// One face statement as `tobj` will see it.
enum Statement {
    /// The injected `f -1` after a vertex.
    Point,
    /// A face with this many corners.
    Polygon(usize),
}

pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh> {
    let mut filtered = Vec::with_capacity(bytes.len() + bytes.len() / 4);
    // origin[k] is the source line of filtered line k + 1.
    let mut origin: Vec<usize> = Vec::new();
    let mut statements = Vec::new();
    let (mut positions, mut texcoords, mut normals) = (0usize, 0usize, 0usize);
    let mut last_line = 0;

    for (n, raw) in text::lines(bytes) {
        last_line = n;
        let line = String::from_utf8_lossy(raw);
        let mut words = line.split_whitespace();
        let first = words.next();
        // None: drop the line; Some(None): keep it as it is; Some(Some(text)): rewrite it.
        let keep: Option<Option<String>> = match first {
            Some("v") => {
                positions += 1;
                // A colour after x y z is ignored; dropping it here also spares tobj's colour array
                // from going out of step when only some vertices have one.
                let coords: Vec<&str> = words.collect();
                Some(
                    (coords.len() == 6)
                        .then(|| format!("v {} {} {}", coords[0], coords[1], coords[2])),
                )
            }
            Some("vt") => {
                texcoords += 1;
                Some(None)
            }
            Some("vn") => {
                normals += 1;
                Some(None)
            }
            Some("f") => {
                let corners = check_face(n, words, positions, texcoords, normals)?;
                statements.push(Statement::Polygon(corners));
                Some(None)
            }
            Some("o" | "g" | "usemtl" | "mtllib" | "l") => None,
            _ => Some(None),
        };
        if let Some(rewritten) = keep {
            filtered.extend_from_slice(rewritten.as_deref().unwrap_or(&line).as_bytes());
            filtered.push(b'\n');
            origin.push(n);
            if first == Some("v") {
                filtered.extend_from_slice(b"f -1\n");
                origin.push(n);
                statements.push(Statement::Point);
            }
        }
    }

    // The update covers fields that exist only under tobj's optional features.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: false,
        ignore_lines: false,
        ..Default::default()
    };
    let mut reader = Counting {
        data: &filtered,
        pos: 0,
    };
    // tobj is third-party code fed with arbitrary input: a panic in it becomes a parse error.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let result = tobj::load_obj_buf(&mut reader, &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        });
        (result, reader.lines_consumed())
    }));
    let models = match loaded {
        Ok((Ok((models, _materials)), _)) => models,
        Ok((Err(e), consumed)) => {
            let line = consumed
                .checked_sub(1)
                .and_then(|k| origin.get(k))
                .copied()
                .unwrap_or(last_line.max(1));
            return Err(at_line(FORMAT, line, e.to_string()));
        }
        Err(_) => {
            return Err(at_line(
                FORMAT,
                last_line.max(1),
                "the OBJ parser failed on this input",
            ))
        }
    };
    if models.is_empty() {
        // tobj emits no model when there are no face statements, not even the injected points.
        return TriMesh::new(Vec::new(), Vec::new());
    }
    if models.len() != 1 {
        return Err(at_line(
            FORMAT,
            last_line.max(1),
            format!("expected one model, the parser made {}", models.len()),
        ));
    }
    let mesh = &models[0].mesh;
    let positions: Vec<[f64; 3]> = mesh
        .positions
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let mut faces = Vec::with_capacity(mesh.indices.len() / 3);
    let mut corners = mesh.indices.chunks_exact(3);
    for statement in &statements {
        match *statement {
            Statement::Point => {
                corners.next();
            }
            Statement::Polygon(k) => {
                for _ in 0..k - 2 {
                    if let Some(c) = corners.next() {
                        faces.push([c[0], c[1], c[2]]);
                    }
                }
            }
        }
    }
    TriMesh::new(positions, faces)
}

/// Checks a face statement's corners and returns how many there are.
fn check_face<'a>(
    line: usize,
    words: impl Iterator<Item = &'a str>,
    positions: usize,
    texcoords: usize,
    normals: usize,
) -> Result<usize> {
    let mut corners = 0;
    for word in words {
        corners += 1;
        let mut parts = word.split('/');
        let counts = [
            ("vertex", positions),
            ("texture", texcoords),
            ("normal", normals),
        ];
        for (k, part) in (0..).zip(parts.by_ref()) {
            let Some(&(what, count)) = counts.get(k) else {
                return Err(at_line(FORMAT, line, format!("bad face corner {word:?}")));
            };
            if part.is_empty() && k > 0 {
                continue;
            }
            let index: i64 = part
                .parse()
                .map_err(|_| at_line(FORMAT, line, format!("bad face corner {word:?}")))?;
            let resolved = if index > 0 {
                index - 1
            } else {
                count as i64 + index
            };
            if index == 0 || resolved < 0 || resolved >= count as i64 {
                return Err(at_line(
                    FORMAT,
                    line,
                    format!("{what} index {index} out of range (there are {count} so far)"),
                ));
            }
        }
    }
    if corners < 3 {
        return Err(at_line(
            FORMAT,
            line,
            format!("a face needs at least 3 corners, this one has {corners}"),
        ));
    }
    Ok(corners)
}

/// A reader over the filtered text that knows how far the parser got when it stopped.
struct Counting<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Counting<'_> {
    /// Lines handed out so far, the last possibly without its newline.
    fn lines_consumed(&self) -> usize {
        text::line_count(&self.data[..self.pos])
    }
}

impl Read for Counting<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

impl BufRead for Counting<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }
    fn consume(&mut self, amount: usize) {
        self.pos = (self.pos + amount).min(self.data.len());
    }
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
