//! Mesh files: OBJ (via tobj), PLY (ASCII and binary little-endian), OFF, STL (ASCII and binary).
//! (Being written.)
