// beltrami::core: RAII handles, exceptions with the library's status and message, spans, and
// results equal to the C ABI's.
#include <beltrami/core.hpp>

#include "common.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

int main() {
    CHECK(beltrami::version() == std::to_string(BELTRAMI_VERSION_MAJOR) + "." +
                                     std::to_string(BELTRAMI_VERSION_MINOR) + "." +
                                     std::to_string(BELTRAMI_VERSION_PATCH),
          "version %s", beltrami::version().c_str());

    // Bad input: the exception carries the status and the element at fault.
    {
        const std::vector<double> coords = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        const std::vector<std::uint32_t> bad = {0, 1, 3};
        try {
            beltrami::Mesh m{beltrami::span<const double>(coords), beltrami::span<const std::uint32_t>(bad)};
            CHECK(false, "no exception for an out-of-range index");
        } catch (const beltrami::Error& e) {
            CHECK(e.status() == beltrami::Status::invalid_mesh, "status %d", int(e.status()));
            CHECK(std::strstr(e.what(), "face 0 refers to vertex 3") != nullptr, "message '%s'", e.what());
        }
        try {
            beltrami::scheme_from_name("cotan");
            CHECK(false, "no exception for an unknown scheme");
        } catch (const beltrami::Error& e) {
            CHECK(e.status() == beltrami::Status::invalid_option, "status %d", int(e.status()));
            CHECK(std::strstr(e.what(), "meyer") != nullptr, "message lists the schemes: '%s'", e.what());
        }
        CHECK(beltrami::scheme_from_name("fitting-2ring") == beltrami::Scheme::fitting_2ring, "name");
    }

    const test::Soup s = test::octasphere(1.5, 3);
    const std::vector<double> f = test::field(s);
    const test::Reference ref = test::reference(s, BELTRAMI_SCHEME_MEYER, f);
    const std::size_t n = s.nv();

    beltrami::Mesh mesh{beltrami::span<const double>(s.coords), beltrami::span<const std::uint32_t>(s.tris)};
    CHECK(mesh.vertex_count() == n && mesh.face_count() == s.nf(), "counts");
    CHECK(mesh.positions() == s.coords && mesh.faces() == s.tris, "read-back");
    const beltrami::OneRings rings = mesh.one_rings();
    CHECK(rings.offsets == ref.offsets && rings.ring == ref.ring, "one-rings");
    CHECK(rings(0).size() == 4, "vertex 0 of the octasphere has valence 4, got %zu", rings(0).size());

    // Moving a handle moves ownership (ASan would catch a double free).
    beltrami::Mesh moved = std::move(mesh);
    const beltrami::Operator op = beltrami::Operator::laplacian(moved, beltrami::Scheme::meyer);
    CHECK(op.rows() == n && op.cols() == n, "dims");
    const beltrami::Curvature c = beltrami::curvature(moved, op);
    for (std::size_t i = 0; i < n; ++i) {
        CHECK(test::close(c.mean[i], ref.mean[i]), "H[%zu]", i);
        CHECK(c.status[i] == ref.status[i], "status[%zu]", i);
        for (int k = 0; k < 3; ++k) CHECK(test::close(c.mean_normal[3 * i + k], ref.normal[3 * i + k]), "Hn[%zu]", i);
        CHECK(std::fabs(c.mean[i] * 1.5 - 1.0) < 1e-3, "H[%zu] = %g, not near 1/r", i, c.mean[i]);
    }
    const std::vector<double> lf = op.apply(beltrami::span<const double>(f));
    for (std::size_t i = 0; i < n; ++i) CHECK(test::close(lf[i], ref.lf[i]), "Lf[%zu]", i);

    // A span of the wrong length is an exception, and the output is untouched.
    std::vector<double> short_out(n - 1, 7.0);
    try {
        op.apply(beltrami::span<const double>(f), beltrami::span<double>(short_out));
        CHECK(false, "no exception for a short output");
    } catch (const beltrami::Error& e) {
        CHECK(e.status() == beltrami::Status::invalid_length, "status %d", int(e.status()));
        CHECK(std::strstr(e.what(), "out has length") != nullptr, "message '%s'", e.what());
    }
    for (double v : short_out) CHECK(v == 7.0, "output written on failure");

    // CSR read-back reproduces apply.
    const beltrami::Csr csr = op.csr();
    for (std::size_t r = 0; r < csr.rows; ++r) {
        double acc = 0.0;
        for (std::uint32_t k = csr.row_offsets[r]; k < csr.row_offsets[r + 1]; ++k) acc += csr.values[k] * f[csr.col_indices[k]];
        CHECK(acc == lf[r], "CSR row %zu", r);
    }

    // A bow-tie (two triangles sharing only vertex 0) is accepted: the defect is listed, and the
    // fan-based operator flags vertex 0 as non-manifold.
    {
        const std::vector<double> coords = {0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0};
        const std::vector<std::uint32_t> tris = {0, 1, 2, 0, 3, 4};
        beltrami::Mesh bowtie{beltrami::span<const double>(coords), beltrami::span<const std::uint32_t>(tris)};
        const std::vector<beltrami::Defect> defects = bowtie.defects();
        CHECK(defects.size() == 1 && defects[0].kind == 1 && defects[0].first == 0 && defects[0].second == 2,
              "defects %zu", defects.size());
        CHECK(bowtie.non_manifold_flags()[0] == 1 && bowtie.non_manifold_flags()[1] == 0, "flags");
        const beltrami::Operator fit = beltrami::Operator::laplacian(bowtie, beltrami::Scheme::fitting);
        const std::uint8_t s0 = fit.vertex_status(5)[0];
        CHECK(s0 == beltrami::vertex_status::non_manifold, "status %d", int(s0));
        CHECK(std::strcmp(beltrami::status_name(s0), "non-manifold") == 0, "name %s", beltrami::status_name(s0));
    }

    // Options: a rejected value throws with the value named, and leaves the options usable.
    {
        beltrami::FlowOptions options;
        try {
            options.dt(-2.0);
            CHECK(false, "no exception for a negative time step");
        } catch (const beltrami::Error& e) {
            CHECK(e.status() == beltrami::Status::invalid_option, "status %d", int(e.status()));
            CHECK(std::strstr(e.what(), "got -2") != nullptr, "message '%s'", e.what());
        }
        try {
            options.flow(beltrami::Flow::steady_state);
            CHECK(false, "no exception for the steady state in smoothing");
        } catch (const beltrami::Error& e) {
            CHECK(e.status() == beltrami::Status::invalid_option, "status %d", int(e.status()));
        }
        // Smoothing through the wrapper equals smoothing through the C builder.
        beltrami::Mesh a{beltrami::span<const double>(s.coords), beltrami::span<const std::uint32_t>(s.tris)};
        beltrami::Mesh b{beltrami::span<const double>(s.coords), beltrami::span<const std::uint32_t>(s.tris)};
        options.steps(10).dt(1e-2).adaptive(true).preserve_volume(true);
        beltrami::smooth(a, options);
        beltrami_flow_options* raw = nullptr;
        beltrami::check(beltrami_flow_options_new(&raw));
        beltrami::check(beltrami_flow_options_set_steps(raw, 10));
        beltrami::check(beltrami_flow_options_set_dt(raw, 1e-2));
        beltrami::check(beltrami_flow_options_set_adaptive(raw, true));
        beltrami::check(beltrami_flow_options_set_preserve_volume(raw, true));
        beltrami::check(beltrami_smooth(b.get(), raw, nullptr, 0, nullptr, nullptr));
        beltrami_flow_options_free(raw);
        CHECK(a.positions() == b.positions(), "wrapper and C builder smooth alike");
        CHECK(a.positions() != s.coords, "smoothing moved nothing");
        // Without the correction r² = 1.5² − 4·0.1 (r = 1.36); with it the sphere keeps r = 1.5.
        const std::vector<double> p = a.positions();
        double mean_r = 0.0;
        for (std::size_t i = 0; i < n; ++i) mean_r += std::sqrt(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] + p[3 * i + 2] * p[3 * i + 2]);
        mean_r /= double(n);
        CHECK(std::fabs(mean_r - 1.5) < 1e-2, "mean radius %g after volume-preserving smoothing", mean_r);
    }
    // Hole filling: a sphere with one face removed closes again, original vertices untouched.
    {
        std::vector<std::uint32_t> holed(s.tris.begin() + 3, s.tris.end());
        beltrami::Mesh open{beltrami::span<const double>(s.coords), beltrami::span<const std::uint32_t>(holed)};
        beltrami::FairOptions fair;
        fair.continuity(beltrami::Continuity::g1);
        const beltrami::Mesh closed = beltrami::fill_holes(open, fair);
        const std::vector<double> p = closed.positions();
        CHECK(std::equal(s.coords.begin(), s.coords.end(), p.begin()), "original vertices moved");
        const std::vector<std::uint8_t> flags = closed.boundary_flags();
        CHECK(std::all_of(flags.begin(), flags.end(), [](std::uint8_t f) { return f == 0; }),
              "the filled mesh still has a boundary");
    }
    return test::finish("test_core");
}
