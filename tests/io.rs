//! Mesh file IO: round trips of built-in shapes through every format, hand-written files for each
//! reader, and sweeps of truncated and corrupted files that must fail with a located error.
#![cfg(feature = "io")]

use std::collections::HashMap;
use std::io::Write;

use beltrami::io::{self, Encoding, Format};
use beltrami::{shapes, Error, TriMesh};

fn catalogue() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("icosphere", shapes::icosphere(1.0, 2)),
        ("torus", shapes::torus(2.0, 0.7, 24, 12)),
        ("open grid", shapes::jittered_grid(6, 5, 0.2, 7)),
    ]
}

fn tri(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> TriMesh {
    TriMesh::new(positions.to_vec(), faces.to_vec()).unwrap()
}

/// Checks that `read` is `original` with vertices renumbered by welding: every read vertex maps to
/// one original vertex through its position (quantised by `key`), all are used, and face k of
/// `read` is face k of `original` after the mapping. Returns the mapping.
fn assert_welded_equal(
    original: &TriMesh,
    read: &TriMesh,
    key: impl Fn([f64; 3]) -> [u64; 3],
) -> Vec<usize> {
    let by_key: HashMap<[u64; 3], usize> = original
        .positions()
        .iter()
        .enumerate()
        .map(|(i, &p)| (key(p), i))
        .collect();
    assert_eq!(
        by_key.len(),
        original.vertex_count(),
        "test shape must have distinct positions"
    );
    let map: Vec<usize> = read
        .positions()
        .iter()
        .map(|&p| {
            *by_key
                .get(&key(p))
                .expect("read vertex matches an original one")
        })
        .collect();
    assert_eq!(read.vertex_count(), original.vertex_count());
    assert_eq!(read.face_count(), original.face_count());
    for (k, (f, g)) in read.faces().iter().zip(original.faces()).enumerate() {
        let mapped = f.map(|v| map[v as usize] as u32);
        assert_eq!(&mapped, g, "face {k}");
    }
    map
}

fn f32_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|x| u64::from((x as f32).to_bits()))
}

fn f64_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|x| (x + 0.0).to_bits())
}

// ---- round trips -------------------------------------------------------------------------------

#[test]
fn ply_round_trips_exactly_in_both_encodings() {
    for (name, mesh) in catalogue() {
        for encoding in [Encoding::Ascii, Encoding::BinaryLittleEndian] {
            let mut bytes = Vec::new();
            io::write_ply(&mut bytes, &mesh, &[], None, encoding).unwrap();
            let back = io::read_ply(&bytes[..]).unwrap();
            assert_eq!(back, mesh, "{name} {encoding:?}");
        }
    }
}

#[test]
fn obj_round_trips_exactly() {
    for (name, mesh) in catalogue() {
        let mut bytes = Vec::new();
        io::write_obj(&mut bytes, &mesh).unwrap();
        assert_eq!(io::read_obj(&bytes[..]).unwrap(), mesh, "{name}");
    }
}

#[test]
fn off_round_trips_exactly() {
    for (name, mesh) in catalogue() {
        let mut bytes = Vec::new();
        io::write_off(&mut bytes, &mesh).unwrap();
        assert_eq!(io::read_off(&bytes[..]).unwrap(), mesh, "{name}");
    }
}

#[test]
fn binary_stl_round_trips_to_f32_and_welds_to_the_same_connectivity() {
    for (name, mesh) in catalogue() {
        let mut bytes = Vec::new();
        io::write_stl(&mut bytes, &mesh, Encoding::BinaryLittleEndian).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * mesh.face_count(), "{name}");
        let back = io::read_stl(&bytes[..]).unwrap();
        let map = assert_welded_equal(&mesh, &back, f32_key);
        for (p, &i) in back.positions().iter().zip(&map) {
            let q = mesh.positions()[i];
            for k in 0..3 {
                // f32 rounding: half an ulp, at most |x|·2⁻²⁴.
                assert!(
                    (p[k] - q[k]).abs() <= q[k].abs() * 2f64.powi(-24),
                    "{name}: {p:?} vs {q:?}"
                );
            }
        }
    }
}

#[test]
fn ascii_stl_round_trips_exactly_and_welds_to_the_same_connectivity() {
    for (name, mesh) in catalogue() {
        let mut bytes = Vec::new();
        io::write_stl(&mut bytes, &mesh, Encoding::Ascii).unwrap();
        let back = io::read_stl(&bytes[..]).unwrap();
        let map = assert_welded_equal(&mesh, &back, f64_key);
        for (p, &i) in back.positions().iter().zip(&map) {
            assert_eq!(*p, mesh.positions()[i], "{name}");
        }
    }
}

#[test]
fn path_functions_choose_the_format_by_case_insensitive_extension() {
    let dir = std::env::temp_dir().join(format!("beltrami-io-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = shapes::icosphere(1.0, 1);
    for file in ["a.obj", "b.PLY", "c.Off", "d.stl"] {
        let path = dir.join(file);
        io::write(&path, &mesh).unwrap();
        let back = io::read(&path).unwrap();
        if file.ends_with("stl") {
            assert_welded_equal(&mesh, &back, f32_key);
            // Written binary: the size says so.
            let len = std::fs::metadata(&path).unwrap().len();
            assert_eq!(len, 84 + 50 * mesh.face_count() as u64);
        } else {
            assert_eq!(back, mesh, "{file}");
        }
    }
    assert_eq!(Format::from_path("x.Obj").unwrap(), Format::Obj);
    assert!(matches!(
        io::read(dir.join("e.vtk")),
        Err(Error::InvalidOption { .. })
    ));
    match io::read(dir.join("missing.ply")) {
        Err(Error::Io { path, .. }) => assert!(path.ends_with("missing.ply"), "{path}"),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    match io::write(dir.join("no-such-dir").join("x.off"), &mesh) {
        Err(Error::Io { path, .. }) => assert!(path.ends_with("x.off"), "{path}"),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---- PLY properties ----------------------------------------------------------------------------

#[test]
fn ply_scalars_and_colours_read_back_bit_for_bit() {
    let mesh = shapes::icosphere(1.0, 1);
    let n = mesh.vertex_count();
    // Values whose text form is delicate: tiny, huge, negative zero, infinities, thirds.
    let special = [
        1e-300,
        -0.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1.0 / 3.0,
        6.02e23,
    ];
    let a: Vec<f64> = (0..n).map(|i| special[i % special.len()]).collect();
    let b: Vec<f64> = mesh
        .positions()
        .iter()
        .map(|p| p[0] * p[1] - p[2])
        .collect();
    let colors: Vec<[u8; 3]> = (0..n)
        .map(|i| [i as u8, (255 - i) as u8, (i * 7) as u8])
        .collect();
    for encoding in [Encoding::Ascii, Encoding::BinaryLittleEndian] {
        let mut bytes = Vec::new();
        io::write_ply(
            &mut bytes,
            &mesh,
            &[("special", &a), ("saddle", &b)],
            Some(&colors),
            encoding,
        )
        .unwrap();
        let back = io::read_ply_with_properties(&bytes[..]).unwrap();
        assert_eq!(back.mesh, mesh);
        let names: Vec<&str> = back.scalars.iter().map(|(s, _)| s.as_str()).collect();
        assert_eq!(names, ["special", "saddle"]);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(back.scalar("special").unwrap()),
            bits(&a),
            "{encoding:?}"
        );
        assert_eq!(
            bits(back.scalar("saddle").unwrap()),
            bits(&b),
            "{encoding:?}"
        );
        assert_eq!(back.colors.as_deref(), Some(&colors[..]));
    }
}

#[test]
fn ply_writer_rejects_bad_property_arrays() {
    let mesh = shapes::tetrahedron();
    let short = [1.0, 2.0];
    let ok = [0.0; 4];
    let mut sink = Vec::new();
    assert!(matches!(
        io::write_ply(&mut sink, &mesh, &[("s", &short)], None, Encoding::Ascii),
        Err(Error::LengthMismatch {
            expected: 4,
            found: 2,
            ..
        })
    ));
    for bad in ["", "two words", "x"] {
        assert!(matches!(
            io::write_ply(&mut sink, &mesh, &[(bad, &ok)], None, Encoding::Ascii),
            Err(Error::InvalidOption { .. })
        ));
    }
    assert!(matches!(
        io::write_ply(
            &mut sink,
            &mesh,
            &[],
            Some(&[[0, 0, 0]]),
            Encoding::BinaryLittleEndian
        ),
        Err(Error::LengthMismatch { .. })
    ));
}

/// A writer that fails after `left` bytes.
struct Failing {
    left: usize,
}

impl Write for Failing {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.left == 0 {
            return Err(std::io::Error::other("disk full"));
        }
        let n = buf.len().min(self.left);
        self.left -= n;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn writers_report_io_failures() {
    let mesh = shapes::icosphere(1.0, 2);
    let results = [
        io::write_obj(Failing { left: 100 }, &mesh),
        io::write_off(Failing { left: 100 }, &mesh),
        io::write_ply(Failing { left: 100 }, &mesh, &[], None, Encoding::Ascii),
        io::write_ply(
            Failing { left: 100 },
            &mesh,
            &[],
            None,
            Encoding::BinaryLittleEndian,
        ),
        io::write_stl(Failing { left: 100 }, &mesh, Encoding::Ascii),
        io::write_stl(Failing { left: 100 }, &mesh, Encoding::BinaryLittleEndian),
    ];
    for r in results {
        match r {
            Err(Error::Io { message, .. }) => assert!(message.contains("disk full")),
            other => panic!("expected an I/O error, got {other:?}"),
        }
    }
}

// ---- hand-written files ------------------------------------------------------------------------

const SQUARE_AND_ROOF: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.5, 2.0, 0.0],
];
/// The quad 0 1 2 3 fanned from 0, and the triangle 3 2 4.
const SQUARE_AND_ROOF_FACES: [[u32; 3]; 3] = [[0, 1, 2], [0, 2, 3], [3, 2, 4]];

const OBJ_FILE: &str = "\
# a square (a quad) with a roof, in two groups, with texture, normals and a missing material
mtllib does-not-exist.mtl
o house
v 0 0 0
v 1 0 0
v 2 2 0 2
v 0 1 0
v 0.5 2 0 1.0 0.0 0.0
vt 0 0
vn 0 0 1
usemtl red
g walls
f 1/1/1 2/1/1 3/1/1 4/1/1
g roof
s off
f -2//1 3//1 -1//1
l 1 2
";

#[test]
fn obj_hand_written_with_groups_polygons_w_and_missing_material() {
    let mesh = io::read_obj(OBJ_FILE.as_bytes()).unwrap();
    // Vertex 3 is "2 2 0" divided by w = 2.
    assert_eq!(mesh, tri(&SQUARE_AND_ROOF, &SQUARE_AND_ROOF_FACES));
}

#[test]
fn obj_reads_seventeen_digit_coordinates_exactly() {
    // Values of every magnitude written with 17 significant digits (not the shortest form),
    // including subnormals and neighbours of powers of two, must come back bit for bit.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut values: Vec<f64> = (0..3000)
        .map(|_| f64::from_bits(next() & !(0x7ff << 52) | ((next() % 2046 + 1) << 52)))
        .collect();
    values.extend([
        f64::MIN_POSITIVE,
        5e-324,
        f64::from_bits(0x000f_ffff_ffff_ffff), // the largest subnormal
        1.0 - f64::EPSILON / 2.0,
        1.0 + f64::EPSILON,
        9007199254740992.0,
        0.1,
        1.7976931348623157e308,
        8.98846567431158e307,
    ]);
    values.truncate(values.len() / 3 * 3);
    let mut text = String::new();
    for p in values.chunks(3) {
        text += &format!("v {:.16e} {:.16e} {:.16e}\n", p[0], p[1], p[2]);
    }
    let n = values.len() / 3;
    for k in 0..n - 2 {
        text += &format!("f {} {} {}\n", k + 1, k + 2, k + 3);
    }
    let mesh = match io::read_obj(text.as_bytes()) {
        Ok(mesh) => mesh,
        // Random points may make a zero-area face; the positions are what is tested.
        Err(e) => panic!("{e}"),
    };
    let read: Vec<f64> = mesh.positions().iter().flatten().copied().collect();
    let wrong = read
        .iter()
        .zip(&values)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    assert_eq!(wrong, 0, "{wrong} of {} coordinates changed", values.len());
}

#[test]
fn obj_keeps_the_file_vertex_order() {
    // The first face uses the vertices backwards and vertex 4 is never used: numbering stays.
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\nf 3 2 1\n";
    let mesh = io::read_obj(text.as_bytes()).unwrap();
    assert_eq!(
        mesh,
        tri(
            &[
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [9.0, 9.0, 9.0]
            ],
            &[[2, 1, 0]]
        )
    );
}

fn assert_parse_error(result: beltrami::Result<TriMesh>, format: &str, location: &str) {
    match result {
        Err(Error::Parse {
            format: f,
            location: l,
            message,
        }) => {
            assert_eq!((f, l.as_str()), (format, location), "{message}");
        }
        other => panic!("expected a {format} parse error at {location}, got {other:?}"),
    }
}

#[test]
fn obj_errors_name_the_line() {
    let head = "v 0 0 0\nv 1 0 0\n# comment\nv 0 1 0\n";
    let cases = [
        ("f 1 2\n", "line 5"),
        ("f 1 2 4\n", "line 5"),
        ("f 0 1 2\n", "line 5"),
        ("f 1 2 -4\n", "line 5"),
        ("f 1/2 2 3\n", "line 5"),
        ("f 1 2 x\n", "line 5"),
        ("f 1 2 3\nv 1 nope 2\n", "line 6"),
        ("f 1 2 3\nvn 1 2\n", "line 6"),
    ];
    for (tail, location) in cases {
        let text = format!("{head}{tail}");
        assert_parse_error(io::read_obj(text.as_bytes()), "OBJ", location);
    }
    // Mesh-level problems come from TriMesh::new.
    let repeated = format!("{head}f 1 2 2\n");
    assert!(matches!(
        io::read_obj(repeated.as_bytes()),
        Err(Error::RepeatedVertex { face: 0, .. })
    ));
}

const PLY_ASCII: &str = "\
ply
format ascii 1.0
comment a square with a roof; extra properties everywhere
element vertex 5
property float x
property double y
property list uchar float weights
property float z
property int label
element face 2
property uchar flags
property list uchar float texcoord
property list int uint vertex_indices
property float quality
element edge 1
property list uchar int ends
end_header
0 0 2 0.5 0.5 0 10
1 0 0 0 11
1 1 1 7 0 12
0 1 0 0 13
0.5 2 3 1 2 3 0 14
1 4 0 0 1 0 4 0 1 2 3 0.25
0 3 0.5 0.5 0.5 3 3 2 4 1.0
2 0 2
";

#[test]
fn ply_ascii_hand_written_with_lists_before_indices_and_extra_elements() {
    let read = io::read_ply_with_properties(PLY_ASCII.as_bytes()).unwrap();
    assert_eq!(read.mesh, tri(&SQUARE_AND_ROOF, &SQUARE_AND_ROOF_FACES));
    assert_eq!(
        read.scalar("label"),
        Some(&[10.0, 11.0, 12.0, 13.0, 14.0][..])
    );
    assert_eq!(read.scalars.len(), 1);
    assert_eq!(read.colors, None);
}

/// A binary PLY: float positions, `uchar` corner counts, `int` indices, and a `uchar` flag after
/// the index list.
fn binary_ply(big: bool, with_vertex_index_name: bool) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let name = if with_vertex_index_name {
        "vertex_index"
    } else {
        "vertex_indices"
    };
    let mut b = format!(
        "ply\nformat binary_{order}_endian 1.0\nelement vertex 5\nproperty float x\n\
         property float y\nproperty float z\nproperty uchar red\nproperty uchar green\n\
         property uchar blue\nelement face 2\nproperty list uchar int {name}\n\
         property uchar flags\nend_header\n"
    )
    .into_bytes();
    let f32b = |x: f32| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    let i32b = |x: i32| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    for (v, p) in SQUARE_AND_ROOF.iter().enumerate() {
        for x in p {
            b.extend(f32b(*x as f32));
        }
        b.extend([v as u8, 2 * v as u8, 255]);
    }
    for polygon in [&[0, 1, 2, 3][..], &[3, 2, 4]] {
        b.push(polygon.len() as u8);
        for &i in polygon {
            b.extend(i32b(i));
        }
        b.push(0xAA);
    }
    b
}

#[test]
fn ply_binary_hand_written_both_byte_orders() {
    for big in [false, true] {
        for alt_name in [false, true] {
            let bytes = binary_ply(big, alt_name);
            let read = io::read_ply_with_properties(&bytes[..]).unwrap();
            assert_eq!(read.mesh, tri(&SQUARE_AND_ROOF, &SQUARE_AND_ROOF_FACES));
            let colors: Vec<[u8; 3]> = (0..5).map(|v| [v, 2 * v, 255]).collect();
            assert_eq!(read.colors, Some(colors));
        }
    }
}

#[test]
fn ply_errors_name_the_line_or_byte() {
    let replace = |from: &str, to: &str| PLY_ASCII.replacen(from, to, 1);
    let cases = [
        (replace("ply\n", "plx\n"), "line 1"),
        (replace("format ascii", "format text"), "line 2"),
        (replace("property float x", "property floaty x"), "line 5"),
        (replace("element vertex 5", "element vertex -5"), "line 4"),
        (replace("property float z", "property float w"), "line 4"),
        (replace("1 1 1 7 0 12", "1 1 1 7 0 1.5"), "line 20"),
        (replace("1 1 1 7 0 12", "1 1 1 7 zero 12"), "line 20"),
        // Face 1 has two corners.
        (replace("3 3 2 4 1.0", "2 3 2 1.0"), "line 24"),
        (replace("3 3 2 4 1.0", "3 3 -2 4 1.0"), "line 24"),
        // The data ends before the edge's second end.
        (replace("2 0 2\n", "2 0\n"), "line 25"),
        (PLY_ASCII.replace("end_header\n", ""), "line 17"),
    ];
    for (text, location) in cases {
        assert_parse_error(io::read_ply(text.as_bytes()), "PLY", location);
    }
    // Binary: the header is 274 bytes; each vertex 15; face 0's count sits at 274 + 75 = 349.
    let mut bytes = binary_ply(false, false);
    let header = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    bytes[header + 75] = 2;
    let location = format!("byte {}", header + 75);
    assert_parse_error(io::read_ply(&bytes[..]), "PLY", &location);
    // Face 0's first index (an int, just after its count) set to -1.
    let mut bytes = binary_ply(false, false);
    bytes[header + 76..header + 80].copy_from_slice(&(-1i32).to_le_bytes());
    let location = format!("byte {}", header + 76);
    assert_parse_error(io::read_ply(&bytes[..]), "PLY", &location);
    let mut bytes = binary_ply(false, false);
    bytes.truncate(bytes.len() - 3);
    // The last face's last index (4 bytes) starts 4 + 1 bytes before the old end.
    let location = format!("byte {}", bytes.len() + 3 - 5);
    assert_parse_error(io::read_ply(&bytes[..]), "PLY", &location);
}

const OFF_FILE: &str = "\
# a square with a roof
COFF
# counts, then edges
5 2 0 # the edge count is ignored

0 0 0 255 0 0 255
1 0 0 255 0 0 255
1 1 0 0 255 0 255 # comment after a vertex
0 1 0 0 255 0 255
0.5 2 0 0 0 255 255
4 0 1 2 3 0.5 0.5 0.5
3 3 2 4
";

#[test]
fn off_hand_written_with_comments_colours_and_polygons() {
    let expected = tri(&SQUARE_AND_ROOF, &SQUARE_AND_ROOF_FACES);
    assert_eq!(io::read_off(OFF_FILE.as_bytes()).unwrap(), expected);
    // Counts on the header line, no edge count, a NOFF header, CRLF endings.
    let compact = "NOFF 5 2\r\n0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n1 1 0 0 0 1\r\n0 1 0 0 0 1\r\n\
                   0.5 2 0 0 0 1\r\n4 0 1 2 3\r\n3 3 2 4\r\n";
    assert_eq!(io::read_off(compact.as_bytes()).unwrap(), expected);
}

#[test]
fn off_is_a_token_stream_after_the_counts() {
    let expected = tri(&SQUARE_AND_ROOF, &SQUARE_AND_ROOF_FACES);
    // Faces and a vertex over several lines, comments between and inside tokens, face colours.
    let spread = "OFF\n5 2\n0 0 0\n1 0 0\n1\n  1 # the rest of vertex 2 follows\n 0\n0 1 0#x\n\
                  0.5 2 0\n4\n0 1\n2 3 255 0 0\n3 3 # corners go on\n2 4 0.1 0.2 0.3 1\n";
    assert_eq!(io::read_off(spread.as_bytes()).unwrap(), expected);
    // The header variants: colours, normals, texture coordinates, homogeneous coordinates.
    let body = "5 2 0\n0 0 0 A\n1 0 0 A\n1 1 0 A\n0 1 0 A\n0.5 2 0 A\n4 0 1 2 3\n3 3 2 4\n";
    for (keyword, extra) in [
        ("OFF", ""),
        ("COFF", "0.5 0.5 0.5 1"),
        ("NOFF", "0 0 1"),
        ("CNOFF", "0 0 1 255 0 0 255"),
        ("STCNOFF", "0 0 1 255 0 0 255 0.25 0.75"),
        ("STOFF", "0.25 0.75"),
    ] {
        let text = format!("{keyword}\n{}", body.replace('A', extra));
        assert_eq!(
            io::read_off(text.as_bytes()).unwrap(),
            expected,
            "{keyword}"
        );
    }
    let homogeneous = "4OFF 5 2\n0 0 0 2\n2 0 0 2\n2 2 0 2\n0 1 0 1\n1 4 0 2\n4 0 1 2 3\n3 3 2 4\n";
    assert_eq!(io::read_off(homogeneous.as_bytes()).unwrap(), expected);
    for (text, reason) in [
        ("nOFF\n3\n3 1 0\n", "nOFF"),
        ("CNnOFF\n3\n3 1 0\n", "nOFF"),
        ("NCOFF\n3 1 0\n", "order"),
        ("OFF BINARY\n3 1 0\n", "binary"),
        ("PLY\n3 1 0\n", "expected an OFF header"),
    ] {
        match io::read_off(text.as_bytes()) {
            Err(Error::Parse {
                location, message, ..
            }) => {
                assert_eq!(location, "line 1", "{text}");
                assert!(message.contains(reason), "{text}: {message}");
            }
            other => panic!("{text}: {other:?}"),
        }
    }
}

#[test]
fn off_errors_name_the_line() {
    let replace = |from: &str, to: &str| OFF_FILE.replacen(from, to, 1);
    let cases = [
        (replace("COFF", "OFX"), "line 2"),
        (replace("5 2 0 #", "5 #"), "line 4"),
        (replace("5 2 0 #", "5 -2 0 #"), "line 4"),
        (replace("1 1 0 0 255 0 255", "1 1 x"), "line 8"),
        (replace("1 0 0 255", "1 x 0 255"), "line 7"),
        (replace("3 3 2 4", "2 3 2"), "line 12"),
        (replace("3 3 2 4", "3 3 2"), "line 12"),
        (replace("3 3 2 4", "3 3 2 -4"), "line 12"),
        (replace("3 3 2 4\n", ""), "line 11"),
        (replace("COFF", "OFF BINARY"), "line 2"),
    ];
    for (text, location) in cases {
        assert_parse_error(io::read_off(text.as_bytes()), "OFF", location);
    }
    let out_of_range = replace("3 3 2 4", "3 3 2 5");
    assert!(matches!(
        io::read_off(out_of_range.as_bytes()),
        Err(Error::IndexOutOfBounds {
            face: 2,
            vertex: 5,
            ..
        })
    ));
}

const STL_ASCII: &str = "\
solid two facets make a square
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0 0
      vertex 1 1 0
    endloop
  endfacet
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 1 0
      vertex -0.0 1 0
    endloop
  endfacet
endsolid two facets make a square
solid roof
  facet normal 0 0 1
    outer loop
      vertex 0 1 0
      vertex 1 1 0
      vertex 0.5 2 0
    endloop
  endfacet
endsolid
";

/// The square and roof as STL sees it: the fan of the quad then the roof, welded in order.
fn stl_expected() -> TriMesh {
    tri(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-0.0, 1.0, 0.0],
            [0.5, 2.0, 0.0],
        ],
        &[[0, 1, 2], [0, 2, 3], [3, 2, 4]],
    )
}

#[test]
fn stl_ascii_hand_written_welds_equal_corners_across_solids() {
    let mesh = io::read_stl(STL_ASCII.as_bytes()).unwrap();
    assert_eq!(mesh.faces(), stl_expected().faces());
    assert_eq!(mesh.vertex_count(), 5);
    assert_eq!(mesh.positions()[4], [0.5, 2.0, 0.0]);
}

fn binary_stl(header: &[u8]) -> Vec<u8> {
    let mut b = header.to_vec();
    b.resize(80, b' ');
    let m = stl_expected();
    b.extend((m.face_count() as u32).to_le_bytes());
    for f in m.faces() {
        b.extend([0f32, 0.0, 1.0].iter().flat_map(|x| x.to_le_bytes()));
        for &v in f {
            let p = m.positions()[v as usize];
            b.extend(p.iter().flat_map(|&x| (x as f32).to_le_bytes()));
        }
        b.extend([0, 0]);
    }
    b
}

#[test]
fn stl_binary_is_told_by_content_even_when_it_starts_with_solid() {
    for header in [&b"solid but binary"[..], b"plain header"] {
        let mesh = io::read_stl(&binary_stl(header)[..]).unwrap();
        assert_eq!(mesh.faces(), stl_expected().faces());
        assert_eq!(mesh.vertex_count(), 5);
    }
}

#[test]
fn stl_errors_name_the_line_or_byte() {
    let replace = |from: &str, to: &str| STL_ASCII.replacen(from, to, 1);
    let cases = [
        (replace("vertex 1 0 0", "vertex 1 zero 0"), "line 5"),
        (
            replace("    endloop\n  endfacet\n  facet", "  facet"),
            "line 7",
        ),
        (
            replace("      vertex 1 1 0\n    endloop", "    endloop"),
            "line 6",
        ),
        (replace("outer loop", "outer lop"), "line 3"),
        (STL_ASCII.replace("endsolid\n", ""), "line 24"),
    ];
    for (text, location) in cases {
        assert_parse_error(io::read_stl(text.as_bytes()), "STL", location);
    }
    let mut bytes = binary_stl(b"header");
    bytes.truncate(84 + 50 + 20);
    assert_parse_error(io::read_stl(&bytes[..]), "STL", "byte 134");
    assert_parse_error(io::read_stl(&bytes[..40]), "STL", "byte 40");
}

// ---- hostile input -----------------------------------------------------------------------------

/// The small valid file of each format used for the sweeps.
fn sweep_files() -> Vec<(Format, Vec<u8>)> {
    let mesh = shapes::icosahedron(1.0);
    let mut files = vec![
        (Format::Obj, OBJ_FILE.as_bytes().to_vec()),
        (Format::Ply, PLY_ASCII.as_bytes().to_vec()),
        (Format::Ply, binary_ply(false, false)),
        (Format::Ply, binary_ply(true, false)),
        (Format::Off, OFF_FILE.as_bytes().to_vec()),
        (Format::Stl, STL_ASCII.as_bytes().to_vec()),
        (Format::Stl, binary_stl(b"solid name")),
    ];
    let mut ply = Vec::new();
    let values: Vec<f64> = (0..12).map(f64::from).collect();
    io::write_ply(
        &mut ply,
        &mesh,
        &[("v", &values)],
        Some(&[[1, 2, 3]; 12]),
        Encoding::BinaryLittleEndian,
    )
    .unwrap();
    files.push((Format::Ply, ply));
    let mut stl = Vec::new();
    io::write_stl(&mut stl, &mesh, Encoding::BinaryLittleEndian).unwrap();
    files.push((Format::Stl, stl));
    files
}

/// Checks an outcome of reading hostile bytes: a mesh, a parse error at a line or at a byte
/// inside the data, or one of the mesh's own errors. Returns whether it was a parse error.
fn check_outcome(result: beltrami::Result<TriMesh>, len: usize, what: &str) -> bool {
    match result {
        Ok(_) => false,
        Err(Error::Parse { location, .. }) => {
            let (kind, number) = location
                .split_once(' ')
                .unwrap_or_else(|| panic!("{what}: bad location {location:?}"));
            let number: usize = number
                .parse()
                .unwrap_or_else(|_| panic!("{what}: bad location {location:?}"));
            match kind {
                "line" => assert!(number >= 1 && number <= len + 1, "{what}: {location}"),
                "byte" => assert!(number <= len, "{what}: {location}"),
                _ => panic!("{what}: bad location {location:?}"),
            }
            true
        }
        Err(
            Error::EmptyMesh { .. }
            | Error::IndexOutOfBounds { .. }
            | Error::RepeatedVertex { .. }
            | Error::NonFiniteCoordinate { .. },
        ) => false,
        Err(other) => panic!("{what}: unexpected error {other:?}"),
    }
}

/// Whether a prefix of a text file may legitimately read as a mesh: OBJ has neither counts nor a
/// terminator, so a cut between statements is a valid file; PLY and OFF announce their counts, so
/// only trailing whitespace may go; STL may stop after any complete solid.
fn prefix_may_be_valid(format: Format, prefix: &[u8], whole: &[u8]) -> bool {
    match format {
        Format::Obj => true,
        Format::Ply | Format::Off => prefix.trim_ascii_end() == whole.trim_ascii_end(),
        Format::Stl => String::from_utf8_lossy(prefix)
            .lines()
            .rev()
            .find(|l| !l.trim().is_empty())
            .is_some_and(|l| l.trim_start().starts_with("endsolid")),
    }
}

#[test]
fn every_truncated_prefix_fails_with_a_location_or_reads_a_mesh() {
    for (format, bytes) in sweep_files() {
        let binary = bytes.iter().any(|&b| b == 0 || b > 127);
        let mut parse_errors = 0;
        for k in 0..bytes.len() {
            let what = format!("{format:?} prefix of {k}/{} bytes", bytes.len());
            let result = io::read_from(&bytes[..k], format);
            if binary {
                // A binary file cut anywhere is malformed: it must be a located parse error.
                assert!(
                    matches!(result, Err(Error::Parse { .. })),
                    "{what}: {result:?}"
                );
            }
            if result.is_ok() {
                assert!(
                    prefix_may_be_valid(format, &bytes[..k], &bytes),
                    "{what} read as a mesh"
                );
            }
            parse_errors += usize::from(check_outcome(result, k, &what));
        }
        assert!(parse_errors > 0, "{format:?}: no prefix gave a parse error");
    }
}

#[test]
fn corrupted_bytes_never_panic() {
    for (format, bytes) in sweep_files() {
        for k in 0..bytes.len() {
            for replacement in [b'x', b'-', b'9', b'\n', 0, 0xFF] {
                let mut corrupt = bytes.clone();
                corrupt[k] = replacement;
                let what = format!("{format:?} byte {k} set to {replacement}");
                check_outcome(io::read_from(&corrupt[..], format), corrupt.len(), &what);
            }
        }
    }
}

#[test]
fn lying_counts_do_not_allocate_what_the_data_cannot_hold() {
    // Each claims billions of records in a few bytes: a reader that trusted the count would abort
    // on allocation; these must fail at the end of the data.
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
                property double x\nproperty double y\nproperty double z\nelement face 4000000000\n\
                property list uint uint vertex_indices\nend_header\n\0\0\0\0\0\0\0\0";
    let body = ply.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    // Vertex 0's y would start 8 bytes into the body, where the data ends.
    assert_parse_error(io::read_ply(&ply[..]), "PLY", &format!("byte {}", body + 8));
    let mut list = binary_ply(false, false);
    let body = list.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let list_header = String::from_utf8(list[..body].to_vec())
        .unwrap()
        .replace("list uchar int", "list uint int");
    let mut bytes = list_header.into_bytes();
    bytes.extend(&list[body..body + 75]);
    bytes.extend(u32::MAX.to_le_bytes());
    bytes.extend([0; 16]);
    list.clear();
    assert!(matches!(io::read_ply(&bytes[..]), Err(Error::Parse { .. })));
    let off = "OFF\n1000000000000 1000000000000 0\n0 0 0\n";
    assert_parse_error(io::read_off(off.as_bytes()), "OFF", "line 3");
    let mut stl = vec![0u8; 80];
    stl.extend(u32::MAX.to_le_bytes());
    stl.extend([0; 60]);
    assert_parse_error(io::read_stl(&stl[..]), "STL", "byte 134");
}
