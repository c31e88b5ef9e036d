#include "openmesh-sys/include/openmesh_bridge.h"

#include <OpenMesh/Core/IO/MeshIO.hh>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace openmesh_sys {

namespace {

// OpenMesh takes C strings in the end: an embedded NUL would silently cut the text short.
std::string text(rust::Str s, const char *what) {
    std::string out(s);
    if (out.find('\0') != std::string::npos)
        throw std::invalid_argument(std::string(what) + " contains a NUL byte");
    return out;
}

}  // namespace

// OpenMesh's OBJ, OFF, PLY and STL writers store single-precision coordinates all the same; only
// .om keeps the doubles.
std::unique_ptr<Mesh> new_mesh(rust::Slice<const double> positions,
                               rust::Slice<const uint32_t> faces) {
    if (positions.size() % 3 != 0 || faces.size() % 3 != 0)
        throw std::invalid_argument("positions and faces need 3 entries per element");
    size_t n_vertices = positions.size() / 3, n_faces = faces.size() / 3;
    auto mesh = std::make_unique<Mesh>();
    mesh->reserve(n_vertices, 3 * n_faces, n_faces);
    std::vector<Mesh::VertexHandle> vh(n_vertices);
    for (size_t v = 0; v < n_vertices; ++v)
        vh[v] = mesh->add_vertex(
            Mesh::Point(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]));
    for (size_t f = 0; f < n_faces; ++f) {
        const uint32_t *t = &faces[3 * f];
        bool in_range = t[0] < n_vertices && t[1] < n_vertices && t[2] < n_vertices;
        if (!in_range || !mesh->add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid())
            throw std::invalid_argument(
                "OpenMesh rejected face " + std::to_string(f) +
                " (index out of range, or it would make the mesh non-manifold)");
    }
    return mesh;
}

// The format is chosen by the file's extension; polygons are split into triangle fans. The .om
// reader creates the double vertex properties the file stores.
std::unique_ptr<Mesh> read_mesh(rust::Str path) {
    auto mesh = std::make_unique<Mesh>();
    OpenMesh::IO::Options options;
    if (!OpenMesh::IO::read_mesh(*mesh, text(path, "path"), options))
        throw std::runtime_error(
            "OpenMesh could not read the file (unknown extension, missing file or malformed "
            "content)");
    return mesh;
}

// `binary` asks for the binary variant where the format has one (PLY, STL, OM). Persistent
// vertex properties are stored by the .om and PLY writers.
void write_mesh(const Mesh &mesh, rust::Str path, bool binary) {
    OpenMesh::IO::Options options;
    if (binary) options += OpenMesh::IO::Options::Binary;
    // Shortest round-trip representation of a double in the text formats.
    if (!OpenMesh::IO::write_mesh(mesh, text(path, "path"), options,
                                  std::numeric_limits<double>::max_digits10))
        throw std::runtime_error(
            "OpenMesh could not write the file (unknown extension or I/O failure)");
}

rust::Vec<double> positions(const Mesh &mesh) {
    rust::Vec<double> out;
    out.reserve(3 * mesh.n_vertices());
    for (auto v : mesh.vertices())
        for (int c = 0; c < 3; ++c) out.push_back(mesh.point(v)[c]);
    return out;
}

rust::Vec<uint32_t> faces(const Mesh &mesh) {
    rust::Vec<uint32_t> out;
    out.reserve(3 * mesh.n_faces());
    for (auto f : mesh.faces())
        for (auto v : mesh.fv_range(f)) out.push_back(static_cast<uint32_t>(v.idx()));
    return out;
}

bool has_vertex_scalar(const Mesh &mesh, rust::Str name) {
    OpenMesh::VPropHandleT<double> prop;
    return mesh.get_property_handle(prop, text(name, "property name"));
}

rust::Vec<double> vertex_scalar(const Mesh &mesh, rust::Str name) {
    std::string key = text(name, "property name");
    OpenMesh::VPropHandleT<double> prop;
    if (!mesh.get_property_handle(prop, key))
        throw std::out_of_range("no double vertex property '" + key + "'");
    rust::Vec<double> out;
    out.reserve(mesh.n_vertices());
    for (auto v : mesh.vertices()) out.push_back(mesh.property(prop, v));
    return out;
}

void add_vertex_scalar(Mesh &mesh, rust::Str name, rust::Slice<const double> values) {
    std::string key = text(name, "property name");
    // The .om writer silently skips names of the form "x:..." (its standard properties).
    if (key.size() >= 2 && key[1] == ':')
        throw std::invalid_argument("property name '" + key + "' has the reserved form 'x:...'");
    if (values.size() != mesh.n_vertices())
        throw std::invalid_argument("property '" + key + "' needs one value per vertex");
    OpenMesh::VPropHandleT<double> prop;
    if (mesh.get_property_handle(prop, key))
        throw std::invalid_argument("property '" + key + "' exists already");
    mesh.add_property(prop, key);
    mesh.property(prop).set_persistent(true);
    for (auto v : mesh.vertices()) mesh.property(prop, v) = values[v.idx()];
}

}  // namespace openmesh_sys
