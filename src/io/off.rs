//! OFF (Object File Format), text only.
//!
//! Layout: a header keyword, the counts `vertices faces [edges]` (on the header line or the next),
//! then the vertices and the faces. After the counts the file is a stream of whitespace-separated
//! tokens, so a record may run over several lines. A vertex is `x y z` (`x y z w` under `4OFF`,
//! divided by `w`), a face `n i_1 … i_n` (0-based). Whatever follows a record on the line its
//! last number is on (normals, colours, texture coordinates of a vertex; a face's colour) is
//! ignored: OFF's trailing values have no fixed count, so only the line tells where they end.
//! `#` starts a comment anywhere, even inside a token.
//!
//! The keyword is `OFF` with any of the prefixes `ST`, `C`, `N`, `4` (`COFF`, `NOFF`, `STCNOFF`,
//! `4OFF`, …). `nOFF` (vertices of any dimension) and binary OFF are refused with that reason.

use std::io::{Read, Write};

use super::{at_line, buffered, capped, fan, read_all, text};
use crate::error::Result;
use crate::mesh::TriMesh;

const FORMAT: &str = "OFF";

/// Reads an OFF mesh; polygons are fan-triangulated.
///
/// # Errors
/// [`crate::Error::Parse`] naming the line, [`crate::Error::Io`] when reading fails, and the errors
/// of [`TriMesh::new`].
pub fn read_off(reader: impl Read) -> Result<TriMesh> {
    parse(&read_all(reader)?)
}

/// What the header keyword says about the vertices, or why it cannot be read.
fn header(word: &[u8]) -> std::result::Result<Homogeneous, String> {
    let prefix = word.strip_suffix(b"OFF").ok_or_else(|| {
        format!(
            "expected an OFF header (OFF, COFF, NOFF, STCNOFF, 4OFF, …), found {:?}",
            text::show(word)
        )
    })?;
    let mut rest = prefix.strip_prefix(b"ST").unwrap_or(prefix);
    for marker in [b'C', b'N', b'4', b'n'] {
        if let Some(r) = rest.strip_prefix(&[marker]) {
            if marker == b'n' {
                return Err(format!(
                    "{:?}: nOFF (vertices of a dimension given in the file) is not supported",
                    text::show(word)
                ));
            }
            rest = r;
        }
    }
    if !rest.is_empty() {
        return Err(format!(
            "{:?} is not an OFF header: the keyword is OFF with the prefixes ST, C, N, 4 in that \
             order",
            text::show(word)
        ));
    }
    Ok(Homogeneous(prefix.contains(&b'4')))
}

/// Whether vertices carry a fourth, homogeneous coordinate (`4OFF`).
struct Homogeneous(bool);

/// The error for data that ends before `what`.
fn ends_before(tokens: &text::Tokens, what: &str) -> crate::Error {
    at_line(
        FORMAT,
        tokens.line(),
        format!("the file ends before {what}"),
    )
}

/// The header keyword and the counts `[vertices, faces, edges]` after it (on its line or the next).
fn header_and_counts(tokens: &mut text::Tokens) -> Result<(Homogeneous, [usize; 3])> {
    let (keyword, n) = tokens
        .next_token()
        .ok_or_else(|| ends_before(tokens, "the OFF header"))?;
    let homogeneous = header(keyword).map_err(|m| at_line(FORMAT, n, m))?;
    let mut counts_words = tokens.rest_of_line();
    let mut counts_line = n;
    if counts_words.first() == Some(&&b"BINARY"[..]) {
        return Err(at_line(FORMAT, n, "binary OFF is not supported"));
    }
    if counts_words.is_empty() {
        let (first, n) = tokens
            .next_token()
            .ok_or_else(|| ends_before(tokens, "the element counts"))?;
        counts_words = vec![first];
        counts_words.extend(tokens.rest_of_line());
        counts_line = n;
    }
    if !(2..=3).contains(&counts_words.len()) {
        return Err(at_line(
            FORMAT,
            counts_line,
            "expected the counts \"vertices faces [edges]\"",
        ));
    }
    let mut counts = [0usize; 3];
    for (slot, word) in counts.iter_mut().zip(&counts_words) {
        *slot = text::parse_i64(word)
            .and_then(|v| usize::try_from(v).ok())
            .ok_or_else(|| {
                at_line(
                    FORMAT,
                    counts_line,
                    format!("bad count {:?}", text::show(word)),
                )
            })?;
    }
    Ok((homogeneous, counts))
}

pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh> {
    let mut tokens = text::Tokens::with_comments(bytes, 1, b'#');
    let (Homogeneous(homogeneous), counts) = header_and_counts(&mut tokens)?;
    let [vertex_count, face_count, _edges] = counts;

    // A vertex takes at least six bytes ("0 0 0\n"), a face at least eight.
    let mut positions = Vec::with_capacity(capped(vertex_count, 6, bytes.len()));
    let dimension = if homogeneous { 4 } else { 3 };
    for v in 0..vertex_count {
        let mut p = [0.0; 4];
        for x in &mut p[..dimension] {
            let (word, n) = tokens
                .next_token()
                .ok_or_else(|| ends_before(&tokens, &format!("the end of vertex {v}")))?;
            *x = text::parse_f64(word).ok_or_else(|| {
                at_line(
                    FORMAT,
                    n,
                    format!("bad coordinate {:?} of vertex {v}", text::show(word)),
                )
            })?;
        }
        tokens.skip_line();
        positions.push(if homogeneous {
            [p[0] / p[3], p[1] / p[3], p[2] / p[3]]
        } else {
            [p[0], p[1], p[2]]
        });
    }
    let mut faces = Vec::with_capacity(capped(face_count, 8, bytes.len()));
    let mut polygon = Vec::new();
    for f in 0..face_count {
        let (word, n) = tokens
            .next_token()
            .ok_or_else(|| ends_before(&tokens, &format!("face {f}")))?;
        let corners = text::parse_i64(word)
            .and_then(|c| usize::try_from(c).ok())
            .ok_or_else(|| {
                at_line(
                    FORMAT,
                    n,
                    format!("bad corner count {:?} of face {f}", text::show(word)),
                )
            })?;
        if corners < 3 {
            return Err(at_line(
                FORMAT,
                n,
                format!("face {f} has {corners} corners, at least 3 are needed"),
            ));
        }
        polygon.clear();
        for c in 0..corners {
            let (word, n) = tokens.next_token().ok_or_else(|| {
                ends_before(
                    &tokens,
                    &format!("the end of face {f} ({corners} corners announced, {c} given)"),
                )
            })?;
            let index = text::parse_i64(word)
                .and_then(|i| u32::try_from(i).ok())
                .filter(|&i| i < u32::MAX)
                .ok_or_else(|| {
                    at_line(
                        FORMAT,
                        n,
                        format!("bad vertex index {:?} in face {f}", text::show(word)),
                    )
                })?;
            polygon.push(index);
        }
        tokens.skip_line();
        fan(&polygon, &mut faces);
    }
    TriMesh::new(positions, faces)
}

/// Writes an OFF file (`OFF`, counts, then vertices in the shortest form that reads back exactly,
/// then triangles).
///
/// # Errors
/// [`crate::Error::Io`] when writing fails.
pub fn write_off(writer: impl Write, mesh: &TriMesh) -> Result<()> {
    buffered(writer, |w| {
        writeln!(w, "OFF")?;
        writeln!(w, "{} {} 0", mesh.vertex_count(), mesh.face_count())?;
        for p in mesh.positions() {
            writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        for f in mesh.faces() {
            writeln!(w, "3 {} {} {}", f[0], f[1], f[2])?;
        }
        Ok(())
    })
}

/// [`write_off`] with a colour per vertex: a `COFF` file whose vertices end in `r g b 255`.
///
/// # Errors
/// [`crate::Error::LengthMismatch`] unless there is one colour per vertex, [`crate::Error::Io`]
/// when writing fails.
pub fn write_off_with_colors(writer: impl Write, mesh: &TriMesh, colors: &[[u8; 3]]) -> Result<()> {
    super::check_colors(mesh, colors)?;
    buffered(writer, |w| {
        writeln!(w, "COFF")?;
        writeln!(w, "{} {} 0", mesh.vertex_count(), mesh.face_count())?;
        for (p, c) in mesh.positions().iter().zip(colors) {
            writeln!(
                w,
                "{:?} {:?} {:?} {} {} {} 255",
                p[0], p[1], p[2], c[0], c[1], c[2]
            )?;
        }
        for f in mesh.faces() {
            writeln!(w, "3 {} {} {}", f[0], f[1], f[2])?;
        }
        Ok(())
    })
}
