//! OFF (Object File Format), text only.
//!
//! Layout: a header keyword (`OFF`, or with the prefixes `ST`, `C`, `N` as in `COFF`, `NOFF`,
//! `STCNOFF`), the counts `vertices faces [edges]` (on the header line or the next), one vertex per
//! line (`x y z`, anything after — normals, colours, texture coordinates — ignored), one face per line
//! (`n i_1 … i_n`, 0-based, a trailing colour ignored). `#` starts a comment; blank lines are skipped.
//! Binary OFF and the `4OFF`/`nOFF` variants are not supported.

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

fn is_header(word: &[u8]) -> bool {
    word.strip_suffix(b"OFF")
        .is_some_and(|prefix| prefix.iter().all(|b| b"STCN".contains(b)))
}

pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh> {
    let total_lines = text::line_count(bytes).max(1);
    // Content lines: comments cut, blank lines dropped.
    let mut lines = text::lines(bytes).filter_map(|(n, raw)| {
        let content = raw.split(|&b| b == b'#').next().unwrap_or_default();
        let words: Vec<&[u8]> = content
            .split(|b| b.is_ascii_whitespace())
            .filter(|w| !w.is_empty())
            .collect();
        (!words.is_empty()).then_some((n, words))
    });
    let end = |what: &str| at_line(FORMAT, total_lines, format!("the file ends before {what}"));

    let (n, header) = lines.next().ok_or_else(|| end("the OFF header"))?;
    if !is_header(header[0]) {
        return Err(at_line(
            FORMAT,
            n,
            format!(
                "expected an OFF header (OFF, COFF, NOFF, …), found {:?}",
                text::show(header[0])
            ),
        ));
    }
    let mut counts_words: Vec<&[u8]> = header[1..].to_vec();
    let mut counts_line = n;
    if counts_words.first() == Some(&&b"BINARY"[..]) {
        return Err(at_line(FORMAT, n, "binary OFF is not supported"));
    }
    if counts_words.is_empty() {
        let (n, words) = lines.next().ok_or_else(|| end("the element counts"))?;
        counts_words = words;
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
    let [vertex_count, face_count, _edges] = counts;

    // A vertex line takes at least six bytes ("0 0 0\n"), a face line at least eight.
    let mut positions = Vec::with_capacity(capped(vertex_count, 6, bytes.len()));
    for v in 0..vertex_count {
        let (n, words) = lines.next().ok_or_else(|| end(&format!("vertex {v}")))?;
        if words.len() < 3 {
            return Err(at_line(
                FORMAT,
                n,
                format!("vertex {v} needs three coordinates"),
            ));
        }
        let mut p = [0.0; 3];
        for (x, word) in p.iter_mut().zip(&words) {
            *x = text::parse_f64(word).ok_or_else(|| {
                at_line(
                    FORMAT,
                    n,
                    format!("bad coordinate {:?} of vertex {v}", text::show(word)),
                )
            })?;
        }
        positions.push(p);
    }
    let mut faces = Vec::with_capacity(capped(face_count, 8, bytes.len()));
    let mut polygon = Vec::new();
    for f in 0..face_count {
        let (n, words) = lines.next().ok_or_else(|| end(&format!("face {f}")))?;
        let corners = text::parse_i64(words[0])
            .and_then(|c| usize::try_from(c).ok())
            .ok_or_else(|| {
                at_line(
                    FORMAT,
                    n,
                    format!("bad corner count {:?} of face {f}", text::show(words[0])),
                )
            })?;
        if corners < 3 {
            return Err(at_line(
                FORMAT,
                n,
                format!("face {f} has {corners} corners, at least 3 are needed"),
            ));
        }
        if words.len() - 1 < corners {
            return Err(at_line(
                FORMAT,
                n,
                format!(
                    "face {f} announces {corners} corners but lists {}",
                    words.len() - 1
                ),
            ));
        }
        polygon.clear();
        for word in &words[1..=corners] {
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
