//! The PLY reader never panics, and what it reads (mesh, scalar properties, colours) is written in
//! both encodings and read back bit for bit.
#![no_main]

use beltrami::io::{self, Encoding};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(ply) = io::read_ply_with_properties(data) else {
        return;
    };
    let scalars: Vec<(&str, &[f64])> = ply
        .scalars
        .iter()
        .map(|(name, values)| (name.as_str(), &values[..]))
        .collect();
    for encoding in [Encoding::Ascii, Encoding::BinaryLittleEndian] {
        let mut bytes = Vec::new();
        // A property name the writer refuses (it may not be one the file could hold twice) is a
        // typed error, not a round-trip failure; the mesh alone must then still round-trip.
        let with_properties = io::write_ply(
            &mut bytes,
            &ply.mesh,
            &scalars,
            ply.colors.as_deref(),
            encoding,
        )
        .is_ok();
        if !with_properties {
            bytes.clear();
            io::write_ply(&mut bytes, &ply.mesh, &[], None, encoding).expect("writing to memory");
        }
        let back = io::read_ply_with_properties(&bytes[..])
            .unwrap_or_else(|e| panic!("{encoding:?}: the writer's output reads back: {e}"));
        assert_eq!(back.mesh, ply.mesh, "{encoding:?}: mesh round trip");
        if with_properties {
            assert_eq!(back.colors, ply.colors, "{encoding:?}: colours");
            assert_eq!(
                back.scalars.len(),
                ply.scalars.len(),
                "{encoding:?}: scalars"
            );
            for ((name, a), (other, b)) in back.scalars.iter().zip(&ply.scalars) {
                assert_eq!(name, other, "{encoding:?}: scalar names");
                // Bit for bit, except that text keeps no NaN payloads.
                let same =
                    |x: &f64, y: &f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
                assert!(
                    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same(x, y)),
                    "{encoding:?}: scalar {name}"
                );
            }
        }
    }
});
