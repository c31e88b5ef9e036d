// C-style bridge from beltrami's Rust side to OpenMesh's file readers and writers.
//
// Every entry point returns 0 on success and a non-zero code otherwise, writing a message into the
// caller's buffer; no C++ exception crosses the boundary. Meshes use double-precision points so
// nothing is lost between Rust and OpenMesh.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace {

struct Traits : public OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
typedef OpenMesh::TriMesh_ArrayKernelT<Traits> Mesh;

enum Status : int {
    OK = 0,
    BAD_ARGUMENT = 1,
    READ_FAILED = 2,
    WRITE_FAILED = 3,
    FACE_REJECTED = 4,
    INTERNAL = 5,
};

int fail(int code, const std::string &what, char *err, size_t err_len) {
    if (err && err_len > 0) std::snprintf(err, err_len, "%s", what.c_str());
    return code;
}

// Builds an OpenMesh triangle mesh (double-precision points; note that OpenMesh's OBJ, OFF, PLY and
// STL writers store single-precision coordinates all the same, only .om keeps doubles); returns the index of a face OpenMesh refused, or -1.
long build(Mesh &mesh, const double *positions, size_t n_vertices, const uint32_t *faces,
           size_t n_faces) {
    mesh.reserve(n_vertices, 3 * n_faces, n_faces);
    std::vector<Mesh::VertexHandle> vh(n_vertices);
    for (size_t v = 0; v < n_vertices; ++v)
        vh[v] = mesh.add_vertex(
            Mesh::Point(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]));
    for (size_t f = 0; f < n_faces; ++f) {
        const uint32_t *t = faces + 3 * f;
        if (t[0] >= n_vertices || t[1] >= n_vertices || t[2] >= n_vertices) return (long)f;
        Mesh::FaceHandle fh = mesh.add_face(vh[t[0]], vh[t[1]], vh[t[2]]);
        if (!fh.is_valid()) return (long)f;
    }
    return -1;
}

}  // namespace

struct beltrami_om_mesh {
    std::vector<double> positions;
    std::vector<uint32_t> faces;
    std::vector<std::vector<double>> scalars;  // one per requested property; empty when absent
};

extern "C" {

// Reads any format OpenMesh knows (chosen by the file's extension). Polygons are split into
// triangle fans by OpenMesh. For each of the `n_names` names, the double-valued vertex property
// of that name is read too (only the .om format stores such properties).
int beltrami_om_read(const char *path, const char *const *names, size_t n_names,
                     beltrami_om_mesh **out, char *err, size_t err_len) {
    try {
        if (!path || !out || (n_names > 0 && !names))
            return fail(BAD_ARGUMENT, "null pointer", err, err_len);
        for (size_t k = 0; k < n_names; ++k)
            if (!names[k]) return fail(BAD_ARGUMENT, "null property name", err, err_len);
        Mesh mesh;
        OpenMesh::IO::Options options;
        if (!OpenMesh::IO::read_mesh(mesh, path, options))
            return fail(READ_FAILED, "OpenMesh could not read the file (unknown extension, "
                                     "missing file or malformed content)",
                        err, err_len);
        auto result = std::make_unique<beltrami_om_mesh>();
        size_t nv = mesh.n_vertices();
        result->positions.resize(3 * nv);
        for (size_t v = 0; v < nv; ++v) {
            Mesh::Point p = mesh.point(Mesh::VertexHandle((int)v));
            for (int c = 0; c < 3; ++c) result->positions[3 * v + c] = p[c];
        }
        result->faces.reserve(3 * mesh.n_faces());
        for (auto fh : mesh.faces()) {
            size_t corners = 0;
            for (auto v : mesh.fv_range(fh)) {
                result->faces.push_back((uint32_t)v.idx());
                ++corners;
            }
            if (corners != 3) return fail(INTERNAL, "a face is not a triangle", err, err_len);
        }
        result->scalars.resize(n_names);
        for (size_t k = 0; k < n_names; ++k) {
            // The .om reader creates the properties the file stores (it records their types), so
            // a property is present exactly when a double one of that name exists now.
            OpenMesh::VPropHandleT<double> prop;
            if (!mesh.get_property_handle(prop, names[k])) continue;
            result->scalars[k].resize(nv);
            for (size_t v = 0; v < nv; ++v)
                result->scalars[k][v] = mesh.property(prop, Mesh::VertexHandle((int)v));
        }
        *out = result.release();
        return OK;
    } catch (std::exception const &e) {
        return fail(INTERNAL, e.what(), err, err_len);
    } catch (...) {
        return fail(INTERNAL, "unknown C++ exception", err, err_len);
    }
}

void beltrami_om_mesh_sizes(const beltrami_om_mesh *m, size_t *n_vertices, size_t *n_faces) {
    if (n_vertices) *n_vertices = m ? m->positions.size() / 3 : 0;
    if (n_faces) *n_faces = m ? m->faces.size() / 3 : 0;
}

int beltrami_om_mesh_copy(const beltrami_om_mesh *m, double *positions, uint32_t *faces) {
    if (!m || !positions || !faces) return BAD_ARGUMENT;
    std::memcpy(positions, m->positions.data(), m->positions.size() * sizeof(double));
    std::memcpy(faces, m->faces.data(), m->faces.size() * sizeof(uint32_t));
    return OK;
}

// 1 and the values (n_vertices of them) when property `k` was found in the file, 0 otherwise.
int beltrami_om_mesh_scalar(const beltrami_om_mesh *m, size_t k, double *values) {
    if (!m || k >= m->scalars.size() || m->scalars[k].empty()) return 0;
    if (values) std::memcpy(values, m->scalars[k].data(), m->scalars[k].size() * sizeof(double));
    return 1;
}

void beltrami_om_mesh_free(beltrami_om_mesh *m) { delete m; }

// Writes a triangle mesh in the format of the file's extension. `binary` asks for the binary
// variant where the format has one (PLY, STL, OM). The `n_scalars` vertex fields
// (scalars[k * n_vertices + v]) become persistent double vertex properties named `names[k]`,
// which only the .om writer stores.
int beltrami_om_write(const char *path, const double *positions, size_t n_vertices,
                      const uint32_t *faces, size_t n_faces, int binary,
                      const char *const *names, const double *scalars, size_t n_scalars,
                      char *err, size_t err_len) {
    try {
        if (!path || !positions || !faces || (n_scalars > 0 && (!names || !scalars)))
            return fail(BAD_ARGUMENT, "null pointer", err, err_len);
        Mesh mesh;
        long bad = build(mesh, positions, n_vertices, faces, n_faces);
        if (bad >= 0)
            return fail(FACE_REJECTED,
                        "OpenMesh rejected face " + std::to_string(bad) +
                            " (index out of range, or it would make the mesh non-manifold)",
                        err, err_len);
        std::vector<OpenMesh::VPropHandleT<double>> props(n_scalars);
        for (size_t k = 0; k < n_scalars; ++k) {
            if (!names[k]) return fail(BAD_ARGUMENT, "null property name", err, err_len);
            // The .om writer silently skips names of the form "x:..." (its standard properties).
            if (std::strlen(names[k]) >= 2 && names[k][1] == ':')
                return fail(BAD_ARGUMENT,
                            std::string("property name '") + names[k] +
                                "' has the reserved form 'x:...'",
                            err, err_len);
            mesh.add_property(props[k], names[k]);
            mesh.property(props[k]).set_persistent(true);
            for (size_t v = 0; v < n_vertices; ++v)
                mesh.property(props[k], Mesh::VertexHandle((int)v)) =
                    scalars[k * n_vertices + v];
        }
        OpenMesh::IO::Options options;
        if (binary) options += OpenMesh::IO::Options::Binary;
        // Shortest round-trip representation of a double in the text formats.
        if (!OpenMesh::IO::write_mesh(mesh, path, options, std::numeric_limits<double>::max_digits10))
            return fail(WRITE_FAILED,
                        "OpenMesh could not write the file (unknown extension or I/O failure)",
                        err, err_len);
        return OK;
    } catch (std::exception const &e) {
        return fail(INTERNAL, e.what(), err, err_len);
    } catch (...) {
        return fail(INTERNAL, "unknown C++ exception", err, err_len);
    }
}

}  // extern "C"
