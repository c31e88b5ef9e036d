// The C++ side of opensubdiv-sys's cxx bridge (declared in src/lib.rs): the Loop limit surface of a
// triangle mesh by Far and Bfr, and uniform Loop subdivision. Meshes come as flat arrays (3
// coordinates per vertex, 3 indices per triangle); failures are thrown as std::exception, with
// what Far reported, and reach Rust as `cxx::Exception`.
#pragma once

#include <cstdint>

#include "rust/cxx.h"

namespace opensubdiv_sys {

enum class Boundary : std::uint8_t;
struct Limit;
struct Jets;
struct Level;

Limit limit(rust::Slice<const double> positions, rust::Slice<const uint32_t> faces,
            Boundary boundary, rust::Slice<const double> fields, size_t n_fields);
Jets limit_jets(rust::Slice<const double> positions, rust::Slice<const uint32_t> faces,
                Boundary boundary);
rust::Vec<Level> subdivide(rust::Slice<const double> positions, rust::Slice<const uint32_t> faces,
                           Boundary boundary, uint32_t levels);

}  // namespace opensubdiv_sys
