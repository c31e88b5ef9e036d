// The C++ side of openmesh-sys's cxx bridge (declared in src/lib.rs): OpenMesh's triangle mesh with
// double-precision points, built from and copied into flat arrays, read and written by OpenMesh's
// IO manager. Failures are thrown as std::exception and reach Rust as `cxx::Exception`.
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <cstdint>
#include <memory>

#include "rust/cxx.h"

namespace openmesh_sys {

struct Traits : public OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
typedef OpenMesh::TriMesh_ArrayKernelT<Traits> Mesh;

std::unique_ptr<Mesh> new_mesh(rust::Slice<const double> positions,
                               rust::Slice<const uint32_t> faces);
std::unique_ptr<Mesh> read_mesh(rust::Str path);
void write_mesh(const Mesh &mesh, rust::Str path, bool binary);

rust::Vec<double> positions(const Mesh &mesh);
rust::Vec<uint32_t> faces(const Mesh &mesh);

bool has_vertex_scalar(const Mesh &mesh, rust::Str name);
rust::Vec<double> vertex_scalar(const Mesh &mesh, rust::Str name);
void add_vertex_scalar(Mesh &mesh, rust::Str name, rust::Slice<const double> values);

}  // namespace openmesh_sys
