// Overhead of the C++ OpenMesh adapter over the plain library call, on a 1M-face torus.
//   direct:   beltrami_mesh_new + beltrami_operator_new + beltrami_curvature on flat arrays
//             (the Rust call; the C boundary itself costs nanoseconds)
//   openmesh: beltrami::openmesh::curvature(mesh) on an OpenMesh TriMesh, which also copies the
//             mesh out of OpenMesh and writes three vertex properties
// Prints the best of several runs of each and their ratio. Not a test: timings vary by machine.
#include <beltrami/openmesh.hpp>

#include "common.hpp"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace {

struct Traits : OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;

test::Soup torus(int nu, int nv) {
    test::Soup s;
    const double pi = std::acos(-1.0), R = 1.0, r = 0.4;
    std::uint64_t seed = 99;
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const double u = 2 * pi * (i + 0.3 * test::jitter(seed)) / nu;
            const double v = 2 * pi * (j + 0.3 * test::jitter(seed)) / nv;
            s.coords.insert(s.coords.end(), {(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
        }
    auto id = [&](int i, int j) { return std::uint32_t(((j + nv) % nv) * nu + (i + nu) % nu); };
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i)
            for (auto v : {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)}) s.tris.push_back(v);
    return s;
}

template <class F>
double best_seconds(int reps, F&& f) {
    double best = 1e300;
    for (int k = 0; k < reps; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
}

}  // namespace

int main(int argc, char** argv) {
    const int reps = argc > 1 ? std::atoi(argv[1]) : 5;
    const test::Soup s = torus(1000, 500);  // 1,000,000 faces, 500,000 vertices
    const std::size_t n = s.nv();
    OmMesh mesh;
    std::vector<OmMesh::VertexHandle> vh;
    vh.reserve(n);
    for (std::size_t i = 0; i < n; ++i) vh.push_back(mesh.add_vertex(OmMesh::Point(s.coords[3 * i], s.coords[3 * i + 1], s.coords[3 * i + 2])));
    for (std::size_t f = 0; f < s.nf(); ++f) mesh.add_face(vh[s.tris[3 * f]], vh[s.tris[3 * f + 1]], vh[s.tris[3 * f + 2]]);

    std::vector<double> h(n), hn(3 * n);
    std::vector<std::uint8_t> status(n);
    auto direct_call = [&] {
        beltrami_mesh* m = nullptr;
        beltrami_operator* op = nullptr;
        if (beltrami_mesh_new(s.coords.data(), s.coords.size(), s.tris.data(), s.tris.size(), &m) != BELTRAMI_OK ||
            beltrami_operator_new(m, BELTRAMI_SCHEME_MEYER, -1.0, &op) != BELTRAMI_OK ||
            beltrami_curvature(m, op, h.data(), hn.data(), nullptr, status.data(), n) != BELTRAMI_OK) {
            std::fprintf(stderr, "%s\n", beltrami_last_error_message());
            std::exit(1);
        }
        beltrami_operator_free(op);
        beltrami_mesh_free(m);
    };
    auto adapter_call = [&] { beltrami::openmesh::curvature(mesh, beltrami::Scheme::meyer); };
    // Interleaved, so that load from other processes hits both alike; the best run of each counts.
    double direct = 1e300, adapter = 1e300;
    for (int k = 0; k < reps; ++k) {
        direct = std::min(direct, best_seconds(1, direct_call));
        adapter = std::min(adapter, best_seconds(1, adapter_call));
    }

    std::printf("mesh: %zu faces, %zu vertices; best of %d\n", s.nf(), n, reps);
    std::printf("direct (C ABI = Rust call): %.1f ms\n", 1e3 * direct);
    std::printf("OpenMesh adapter:           %.1f ms\n", 1e3 * adapter);
    std::printf("overhead: %+.1f%%\n", 100.0 * (adapter / direct - 1.0));
    return 0;
}
