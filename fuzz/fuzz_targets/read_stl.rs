//! The STL reader never panics, and what it reads is written and read back to the same mesh: as
//! ASCII always (exact), as binary when every coordinate is an `f32` (binary STL stores `float`s).
#![no_main]

use beltrami::io::{self, Encoding};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(mesh) = io::read_stl(data) else {
        return;
    };
    let f32_exact = mesh
        .positions()
        .iter()
        .flatten()
        .all(|&x| f64::from(x as f32) == x);
    for encoding in [Encoding::Ascii, Encoding::BinaryLittleEndian] {
        let mut bytes = Vec::new();
        io::write_stl(&mut bytes, &mesh, encoding).expect("writing to memory");
        let back = io::read_stl(&bytes[..]);
        if encoding == Encoding::Ascii || f32_exact {
            let back = back
                .unwrap_or_else(|e| panic!("{encoding:?}: the writer's output reads back: {e}"));
            assert_eq!(back, mesh, "{encoding:?}: STL round trip");
        }
    }
});
