//! The OBJ reader never panics, and what it reads is written and read back to the same mesh.
#![no_main]

use beltrami::io;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(mesh) = io::read_obj(data) else {
        return;
    };
    let mut bytes = Vec::new();
    io::write_obj(&mut bytes, &mesh).expect("writing to memory");
    let back = io::read_obj(&bytes[..]).expect("the writer's output reads back");
    assert_eq!(back, mesh, "OBJ round trip");
});
