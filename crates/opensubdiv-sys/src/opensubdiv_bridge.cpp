#include "opensubdiv-sys/include/opensubdiv_bridge.h"
#include "opensubdiv-sys/src/lib.rs.h"

#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace opensubdiv_sys {

using namespace OpenSubdiv;

namespace {

// Far reports problems through a process-wide callback; the last message is kept per thread and
// appended to the exception's text.
thread_local std::string far_message;

void far_error_callback(Far::ErrorType, const char *message) {
    far_message = message ? message : "";
}

[[noreturn]] void fail(const std::string &what) {
    throw std::runtime_error(far_message.empty() ? what : what + ": " + far_message);
}

// Primvar views over `dim` doubles per vertex, as Far's interpolation templates expect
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

Sdc::Options::VtxBoundaryInterpolation boundary_rule(Boundary boundary) {
    switch (boundary) {
    case Boundary::None: return Sdc::Options::VTX_BOUNDARY_NONE;
    case Boundary::EdgeAndCorner: return Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER;
    default: return Sdc::Options::VTX_BOUNDARY_EDGE_ONLY;
    }
}

// Checks the arrays, installs the error callback and builds the Loop refiner of the mesh.
std::unique_ptr<Far::TopologyRefiner> loop_refiner(rust::Slice<const double> positions,
                                                   rust::Slice<const uint32_t> faces,
                                                   Boundary boundary) {
    far_message.clear();
    Far::SetErrorCallback(far_error_callback);
    size_t n_vertices = positions.size() / 3, n_faces = faces.size() / 3;
    if (positions.size() % 3 != 0 || faces.size() % 3 != 0)
        throw std::invalid_argument("positions and faces need 3 entries per element");
    if (n_vertices == 0 || n_faces == 0 || n_vertices > (size_t)INT32_MAX / 4 ||
        n_faces > (size_t)INT32_MAX / 16)
        throw std::invalid_argument("the mesh is empty or too large");
    for (size_t k = 0; k < faces.size(); ++k)
        if (faces[k] >= n_vertices)
            throw std::invalid_argument("face " + std::to_string(k / 3) +
                                        " has a vertex index out of range");

    std::vector<int> sizes(n_faces, 3), indices(faces.begin(), faces.end());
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
    std::unique_ptr<Far::TopologyRefiner> refiner(
        Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(desc, options));
    if (!refiner) fail("Far rejected the topology");
    return refiner;
}

rust::Vec<double> zeros(size_t n) {
    rust::Vec<double> v;
    v.reserve(n);
    for (size_t k = 0; k < n; ++k) v.push_back(0.0);
    return v;
}

// Limit value and both derivatives of `dim` doubles per vertex (level 0 carries full topology,
// which is all the limit masks need).
void limit_of(Far::PrimvarRefinerReal<double> const &primvar, const double *values, int dim,
              size_t n_vertices, rust::Vec<double> &value, rust::Vec<double> &d1,
              rust::Vec<double> &d2) {
    value = zeros(n_vertices * dim);
    d1 = zeros(n_vertices * dim);
    d2 = zeros(n_vertices * dim);
    View dv{value.data(), dim}, dd1{d1.data(), dim}, dd2{d2.data(), dim};
    primvar.Limit(ConstView{values, dim}, dv, dd1, dd2);
    if (!far_message.empty()) fail("Far's limit evaluation failed");
}

}  // namespace

Limit limit(rust::Slice<const double> positions, rust::Slice<const uint32_t> faces,
            Boundary boundary, rust::Slice<const double> fields, size_t n_fields) {
    auto refiner = loop_refiner(positions, faces, boundary);
    size_t n_vertices = positions.size() / 3;
    if (n_fields > 1024 || fields.size() != n_vertices * n_fields)
        throw std::invalid_argument("fields need n_fields (at most 1024) values per vertex");
    Far::PrimvarRefinerReal<double> primvar(*refiner);
    Limit out;
    limit_of(primvar, positions.data(), 3, n_vertices, out.positions, out.tangent1, out.tangent2);
    if (n_fields > 0)
        limit_of(primvar, fields.data(), (int)n_fields, n_vertices, out.fields, out.fields_d1,
                 out.fields_d2);
    return out;
}

// For each vertex, one incident face with a limit surface, regular when there is one (its
// box-spline patch is exact), evaluated at the vertex's corner.
Jets limit_jets(rust::Slice<const double> positions, rust::Slice<const uint32_t> faces,
                Boundary boundary) {
    auto refiner = loop_refiner(positions, faces, boundary);
    size_t n_vertices = positions.size() / 3, n_faces = faces.size() / 3;
    std::vector<int> face_of(n_vertices, -1), corner_of(n_vertices, 0);
    std::vector<uint8_t> kinds(n_vertices, 0);
    Bfr::RefinerSurfaceFactory<> factory(*refiner);
    Bfr::Surface<double> surface;
    for (size_t f = 0; f < n_faces; ++f) {
        if (!factory.FaceHasLimitSurface((int)f)) continue;
        bool regular = false, initialised = false;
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

    Jets out;
    out.derivatives = zeros(18 * n_vertices);
    std::vector<double> patch_points;
    Bfr::Surface<double>::PointDescriptor desc(3);
    for (size_t v = 0; v < n_vertices; ++v) {
        out.kind.push_back(kinds[v]);
        if (kinds[v] == 0) continue;
        if (!factory.InitVertexSurface<double>(face_of[v], &surface))
            fail("Bfr could not build the surface of face " + std::to_string(face_of[v]));
        patch_points.resize(3 * (size_t)surface.GetNumPatchPoints());
        surface.PreparePatchPoints(positions.data(), desc, patch_points.data(), desc);
        double uv[2];
        surface.GetParameterization().GetVertexCoord(corner_of[v], uv);
        double *o = out.derivatives.data() + 18 * v;
        surface.Evaluate(uv, patch_points.data(), desc, o, o + 3, o + 6, o + 9, o + 12, o + 15);
    }
    return out;
}

rust::Vec<Level> subdivide(rust::Slice<const double> positions, rust::Slice<const uint32_t> faces,
                           Boundary boundary, uint32_t levels) {
    if (levels > 8 || ((faces.size() / 3) << (2 * levels)) > (size_t)INT32_MAX / 4)
        throw std::invalid_argument("too many levels for this mesh");
    auto refiner = loop_refiner(positions, faces, boundary);
    Far::TopologyRefiner::UniformOptions uniform((int)levels);
    uniform.fullTopologyInLastLevel = true;
    refiner->RefineUniform(uniform);
    if (!far_message.empty()) fail("Far's uniform refinement failed");

    rust::Vec<Level> out;
    out.push_back(Level{});
    for (double x : positions) out[0].positions.push_back(x);
    for (uint32_t i : faces) out[0].faces.push_back(i);
    Far::PrimvarRefinerReal<double> primvar(*refiner);
    for (uint32_t l = 1; l <= levels; ++l) {
        Far::TopologyLevel const &level = refiner->GetLevel((int)l);
        Level next;
        next.positions = zeros(3 * (size_t)level.GetNumVertices());
        View dst{next.positions.data(), 3};
        primvar.Interpolate((int)l, ConstView{out[l - 1].positions.data(), 3}, dst);
        for (int f = 0; f < level.GetNumFaces(); ++f) {
            Far::ConstIndexArray fv = level.GetFaceVertices(f);
            if (fv.size() != 3) fail("Loop refinement produced a non-triangle");
            for (int c = 0; c < 3; ++c) next.faces.push_back((uint32_t)fv[c]);
        }
        out.push_back(std::move(next));
    }
    return out;
}

}  // namespace opensubdiv_sys
