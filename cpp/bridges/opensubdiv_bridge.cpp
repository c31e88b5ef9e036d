// C-style bridge from beltrami's Rust side to OpenSubdiv's Far and Bfr layers (Loop scheme only).
//
// Every entry point returns 0 on success and a non-zero code otherwise, writing a message into the
// caller's buffer; no C++ exception crosses the boundary. Outputs are written only on success.
#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <vector>

using namespace OpenSubdiv;

namespace {

enum Status : int {
    OK = 0,
    BAD_ARGUMENT = 1,
    TOPOLOGY_REJECTED = 2,
    EVALUATION_FAILED = 3,
    INTERNAL = 4,
};

// Far reports problems through a process-wide callback; keep the last message per thread so the
// Rust side can show what OpenSubdiv objected to.
thread_local std::string g_far_message;

void far_error_callback(Far::ErrorType, const char *message) {
    g_far_message = message ? message : "";
}

int fail(int code, const std::string &what, char *err, size_t err_len) {
    std::string text = what;
    if (!g_far_message.empty()) {
        text += ": ";
        text += g_far_message;
    }
    if (err && err_len > 0) {
        std::snprintf(err, err_len, "%s", text.c_str());
    }
    return code;
}

// A primvar view over `dim` doubles per vertex, as Far's interpolation templates expect
// (`Clear()` and `AddWithWeight(src, w)` on elements returned by `operator[]`).
struct ConstRef {
    const double *p;
};
struct Ref {
    double *p;
    int dim;
    void Clear() {
        for (int k = 0; k < dim; ++k) p[k] = 0.0;
    }
    void AddWithWeight(ConstRef const &src, double w) {
        for (int k = 0; k < dim; ++k) p[k] += w * src.p[k];
    }
    void AddWithWeight(Ref const &src, double w) {
        for (int k = 0; k < dim; ++k) p[k] += w * src.p[k];
    }
};
struct ConstView {
    const double *base;
    int dim;
    ConstRef operator[](int i) const { return ConstRef{base + (size_t)i * dim}; }
};
struct View {
    double *base;
    int dim;
    Ref operator[](int i) const { return Ref{base + (size_t)i * dim, dim}; }
};

Sdc::Options::VtxBoundaryInterpolation boundary_rule(int boundary) {
    switch (boundary) {
    case 0: return Sdc::Options::VTX_BOUNDARY_NONE;
    case 2: return Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER;
    default: return Sdc::Options::VTX_BOUNDARY_EDGE_ONLY;
    }
}

// Builds the Loop refiner of a triangle mesh; nullptr (with g_far_message set) when Far refuses it.
std::unique_ptr<Far::TopologyRefiner> loop_refiner(size_t n_vertices, const uint32_t *faces,
                                                   size_t n_faces, int boundary,
                                                   std::vector<int> &sizes,
                                                   std::vector<int> &indices) {
    sizes.assign(n_faces, 3);
    indices.resize(3 * n_faces);
    for (size_t k = 0; k < 3 * n_faces; ++k) indices[k] = (int)faces[k];

    Far::TopologyDescriptor desc;
    desc.numVertices = (int)n_vertices;
    desc.numFaces = (int)n_faces;
    desc.numVertsPerFace = sizes.data();
    desc.vertIndicesPerFace = indices.data();

    Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation(boundary_rule(boundary));
    sdc.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_NONE);

    Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options options(Sdc::SCHEME_LOOP, sdc);
    options.validateFullTopology = true;
    return std::unique_ptr<Far::TopologyRefiner>(
        Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(desc, options));
}

bool check_mesh(size_t n_vertices, const uint32_t *faces, size_t n_faces) {
    if (n_vertices == 0 || n_faces == 0 || n_vertices > (size_t)INT32_MAX / 4 ||
        n_faces > (size_t)INT32_MAX / 16)
        return false;
    for (size_t k = 0; k < 3 * n_faces; ++k)
        if (faces[k] >= n_vertices) return false;
    return true;
}

}  // namespace

struct beltrami_osd_hierarchy {
    std::vector<std::vector<double>> positions;  // per level, 3 per vertex
    std::vector<std::vector<uint32_t>> faces;    // per level, 3 per face
};

extern "C" {

// Limit positions and both limit tangents, at the base vertices, of the positions (3 per vertex)
// and of `n_fields` scalar fields (interleaved: fields[v * n_fields + k]). Every output array has
// the size of its input (3n for positions, n * n_fields for fields); the field outputs may be null
// when n_fields == 0.
int beltrami_osd_limit(const double *positions, size_t n_vertices, const uint32_t *faces,
                       size_t n_faces, int boundary, const double *fields, size_t n_fields,
                       double *limit_pos, double *tan1, double *tan2, double *limit_fields,
                       double *dfields1, double *dfields2, char *err, size_t err_len) {
    try {
        g_far_message.clear();
        Far::SetErrorCallback(far_error_callback);
        if (!positions || !faces || !limit_pos || !tan1 || !tan2 ||
            (n_fields > 0 && (!fields || !limit_fields || !dfields1 || !dfields2)))
            return fail(BAD_ARGUMENT, "null pointer", err, err_len);
        if (!check_mesh(n_vertices, faces, n_faces) || n_fields > 1024)
            return fail(BAD_ARGUMENT, "mesh is empty, too large or has an index out of range",
                        err, err_len);
        std::vector<int> sizes, indices;
        auto refiner = loop_refiner(n_vertices, faces, n_faces, boundary, sizes, indices);
        if (!refiner) return fail(TOPOLOGY_REJECTED, "Far rejected the topology", err, err_len);
        // Level 0 carries full topology, which is all the limit masks need.
        Far::PrimvarRefinerReal<double> primvar(*refiner);

        std::vector<double> p(3 * n_vertices), t1(3 * n_vertices), t2(3 * n_vertices);
        ConstView src{positions, 3};
        View dp{p.data(), 3}, d1{t1.data(), 3}, d2{t2.data(), 3};
        primvar.Limit(src, dp, d1, d2);
        if (!g_far_message.empty()) return fail(EVALUATION_FAILED, "Limit failed", err, err_len);

        std::vector<double> fp, f1, f2;
        if (n_fields > 0) {
            size_t len = n_vertices * n_fields;
            fp.resize(len);
            f1.resize(len);
            f2.resize(len);
            ConstView fsrc{fields, (int)n_fields};
            View fdp{fp.data(), (int)n_fields}, fd1{f1.data(), (int)n_fields},
                fd2{f2.data(), (int)n_fields};
            primvar.Limit(fsrc, fdp, fd1, fd2);
            if (!g_far_message.empty())
                return fail(EVALUATION_FAILED, "Limit of fields failed", err, err_len);
            std::memcpy(limit_fields, fp.data(), len * sizeof(double));
            std::memcpy(dfields1, f1.data(), len * sizeof(double));
            std::memcpy(dfields2, f2.data(), len * sizeof(double));
        }
        std::memcpy(limit_pos, p.data(), p.size() * sizeof(double));
        std::memcpy(tan1, t1.data(), t1.size() * sizeof(double));
        std::memcpy(tan2, t2.data(), t2.size() * sizeof(double));
        return OK;
    } catch (std::exception const &e) {
        return fail(INTERNAL, e.what(), err, err_len);
    } catch (...) {
        return fail(INTERNAL, "unknown C++ exception", err, err_len);
    }
}

// Limit position, first and second derivatives of the limit surface at every base vertex,
// evaluated by Bfr on one incident face at the vertex's corner (a regular face when there is one:
// its box-spline patch is exact). Per vertex, `out` receives 18 doubles — P, Du, Dv, Duu, Duv, Dvv
// — and `kind` 0 (no incident face: outputs zero), 1 (regular face used), 2 (irregular face used).
int beltrami_osd_limit_derivatives(const double *positions, size_t n_vertices,
                                   const uint32_t *faces, size_t n_faces, int boundary,
                                   double *out, uint8_t *kind, char *err, size_t err_len) {
    try {
        g_far_message.clear();
        Far::SetErrorCallback(far_error_callback);
        if (!positions || !faces || !out || !kind)
            return fail(BAD_ARGUMENT, "null pointer", err, err_len);
        if (!check_mesh(n_vertices, faces, n_faces))
            return fail(BAD_ARGUMENT, "mesh is empty, too large or has an index out of range",
                        err, err_len);
        std::vector<int> sizes, indices;
        auto refiner = loop_refiner(n_vertices, faces, n_faces, boundary, sizes, indices);
        if (!refiner) return fail(TOPOLOGY_REJECTED, "Far rejected the topology", err, err_len);

        // For each vertex: a regular incident face if any, else any incident face.
        std::vector<int> face_of(n_vertices, -1), corner_of(n_vertices, 0);
        std::vector<uint8_t> kinds(n_vertices, 0);
        Bfr::RefinerSurfaceFactory<> factory(*refiner);
        Bfr::Surface<double> surface;
        for (size_t f = 0; f < n_faces; ++f) {
            if (!factory.FaceHasLimitSurface((int)f)) continue;
            bool regular = false;
            bool initialised = false;
            for (int c = 0; c < 3; ++c) {
                uint32_t v = faces[3 * f + c];
                if (kinds[v] == 1) continue;
                if (!initialised) {
                    if (!factory.InitVertexSurface<double>((int)f, &surface)) break;
                    regular = surface.IsRegular();
                    initialised = true;
                }
                if (kinds[v] == 0 || regular) {
                    face_of[v] = (int)f;
                    corner_of[v] = c;
                    kinds[v] = regular ? 1 : 2;
                }
            }
        }

        std::vector<double> result(18 * n_vertices, 0.0);
        std::vector<double> patch_points;
        Bfr::Surface<double>::PointDescriptor desc(3);
        for (size_t v = 0; v < n_vertices; ++v) {
            if (kinds[v] == 0) continue;
            if (!factory.InitVertexSurface<double>(face_of[v], &surface))
                return fail(EVALUATION_FAILED, "Bfr could not build a face surface", err, err_len);
            patch_points.resize(3 * (size_t)surface.GetNumPatchPoints());
            surface.PreparePatchPoints(positions, desc, patch_points.data(), desc);
            double uv[2];
            surface.GetParameterization().GetVertexCoord(corner_of[v], uv);
            double *o = &result[18 * v];
            surface.Evaluate(uv, patch_points.data(), desc, o, o + 3, o + 6, o + 9, o + 12,
                             o + 15);
        }
        std::memcpy(out, result.data(), result.size() * sizeof(double));
        std::memcpy(kind, kinds.data(), kinds.size());
        return OK;
    } catch (std::exception const &e) {
        return fail(INTERNAL, e.what(), err, err_len);
    } catch (...) {
        return fail(INTERNAL, "unknown C++ exception", err, err_len);
    }
}

// Uniform Loop subdivision, `levels` times; the result holds every level (0 = the input).
int beltrami_osd_subdivide(const double *positions, size_t n_vertices, const uint32_t *faces,
                           size_t n_faces, int boundary, unsigned levels,
                           beltrami_osd_hierarchy **out, char *err, size_t err_len) {
    try {
        g_far_message.clear();
        Far::SetErrorCallback(far_error_callback);
        if (!positions || !faces || !out) return fail(BAD_ARGUMENT, "null pointer", err, err_len);
        if (!check_mesh(n_vertices, faces, n_faces))
            return fail(BAD_ARGUMENT, "mesh is empty, too large or has an index out of range",
                        err, err_len);
        if (levels > 8 || (n_faces << (2 * levels)) > (size_t)INT32_MAX / 4)
            return fail(BAD_ARGUMENT, "too many levels for this mesh", err, err_len);
        std::vector<int> sizes, indices;
        auto refiner = loop_refiner(n_vertices, faces, n_faces, boundary, sizes, indices);
        if (!refiner) return fail(TOPOLOGY_REJECTED, "Far rejected the topology", err, err_len);
        Far::TopologyRefiner::UniformOptions uniform((int)levels);
        uniform.fullTopologyInLastLevel = true;
        refiner->RefineUniform(uniform);
        if (!g_far_message.empty())
            return fail(EVALUATION_FAILED, "uniform refinement failed", err, err_len);

        auto h = std::make_unique<beltrami_osd_hierarchy>();
        h->positions.resize(levels + 1);
        h->faces.resize(levels + 1);
        h->positions[0].assign(positions, positions + 3 * n_vertices);
        h->faces[0].assign(faces, faces + 3 * n_faces);
        Far::PrimvarRefinerReal<double> primvar(*refiner);
        for (unsigned l = 1; l <= levels; ++l) {
            Far::TopologyLevel const &level = refiner->GetLevel((int)l);
            h->positions[l].resize(3 * (size_t)level.GetNumVertices());
            ConstView src{h->positions[l - 1].data(), 3};
            View dst{h->positions[l].data(), 3};
            primvar.Interpolate((int)l, src, dst);
            h->faces[l].resize(3 * (size_t)level.GetNumFaces());
            for (int f = 0; f < level.GetNumFaces(); ++f) {
                Far::ConstIndexArray fv = level.GetFaceVertices(f);
                if (fv.size() != 3)
                    return fail(INTERNAL, "Loop refinement produced a non-triangle", err, err_len);
                for (int c = 0; c < 3; ++c) h->faces[l][3 * (size_t)f + c] = (uint32_t)fv[c];
            }
        }
        *out = h.release();
        return OK;
    } catch (std::exception const &e) {
        return fail(INTERNAL, e.what(), err, err_len);
    } catch (...) {
        return fail(INTERNAL, "unknown C++ exception", err, err_len);
    }
}

// Sizes of level `level` (0 when out of range).
void beltrami_osd_hierarchy_sizes(const beltrami_osd_hierarchy *h, unsigned level,
                                  size_t *n_vertices, size_t *n_faces) {
    if (!h || level >= h->positions.size()) {
        if (n_vertices) *n_vertices = 0;
        if (n_faces) *n_faces = 0;
        return;
    }
    if (n_vertices) *n_vertices = h->positions[level].size() / 3;
    if (n_faces) *n_faces = h->faces[level].size() / 3;
}

// Copies level `level` into caller buffers of the sizes reported above; returns 0 on success.
int beltrami_osd_hierarchy_copy(const beltrami_osd_hierarchy *h, unsigned level, double *positions,
                                uint32_t *faces) {
    if (!h || !positions || !faces || level >= h->positions.size()) return BAD_ARGUMENT;
    std::memcpy(positions, h->positions[level].data(),
                h->positions[level].size() * sizeof(double));
    std::memcpy(faces, h->faces[level].data(), h->faces[level].size() * sizeof(uint32_t));
    return OK;
}

void beltrami_osd_hierarchy_free(beltrami_osd_hierarchy *h) { delete h; }

}  // extern "C"
