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
    // The stiffness/mass pair: equal to the C ABI's arrays, and the closed forms of C and M.
    {
        beltrami::Mesh sphere{beltrami::span<const double>(s.coords), beltrami::span<const std::uint32_t>(s.tris)};
        double area = 0.0;  // the triangles' total area, computed here independently
        for (std::size_t t = 0; t < s.nf(); ++t) {
            const double* a = &s.coords[3 * s.tris[3 * t]];
            const double* b = &s.coords[3 * s.tris[3 * t + 1]];
            const double* c3 = &s.coords[3 * s.tris[3 * t + 2]];
            const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            const double v[3] = {c3[0] - a[0], c3[1] - a[1], c3[2] - a[2]};
            const double w[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
            area += 0.5 * std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        }
        for (auto kind : {beltrami::MassKind::scheme, beltrami::MassKind::barycentric, beltrami::MassKind::voronoi,
                          beltrami::MassKind::mixed, beltrami::MassKind::galerkin}) {
            const beltrami::Operator pair = beltrami::Operator::with_mass(sphere, beltrami::Scheme::meyer, kind);
            const beltrami::Csr c = pair.stiffness(), m = pair.mass();
            beltrami_operator* raw = nullptr;
            beltrami::check(beltrami_operator_new_with_mass(sphere.get(), BELTRAMI_SCHEME_MEYER,
                                                            static_cast<beltrami_mass_kind>(kind), &raw));
            std::size_t rows = 0, cols = 0, nnz = 0;
            beltrami::check(beltrami_operator_stiffness_csr(raw, nullptr, 0, nullptr, 0, nullptr, 0, &rows, &cols, &nnz));
            std::vector<std::uint32_t> ro(rows + 1), ci(nnz);
            std::vector<double> va(nnz);
            beltrami::check(beltrami_operator_stiffness_csr(raw, ro.data(), ro.size(), ci.data(), ci.size(), va.data(),
                                                            va.size(), &rows, &cols, &nnz));
            beltrami_operator_free(raw);
            CHECK(c.rows == n && c.cols == n && c.row_offsets == ro && c.col_indices == ci && c.values == va,
                  "kind %d: stiffness differs from the C ABI's", int(kind));
            // C is symmetric with zero row sums (C 1 = 0).
            double row_sum_max = 0.0, scale = 0.0;
            for (std::size_t r = 0; r < n; ++r) {
                double sum = 0.0;
                for (std::uint32_t k = c.row_offsets[r]; k < c.row_offsets[r + 1]; ++k) {
                    sum += c.values[k];
                    scale = std::fmax(scale, std::fabs(c.values[k]));
                    const std::uint32_t j = c.col_indices[k];
                    double back = 0.0;
                    for (std::uint32_t q = c.row_offsets[j]; q < c.row_offsets[j + 1]; ++q)
                        if (c.col_indices[q] == r) back = c.values[q];
                    CHECK(back == c.values[k], "C not symmetric at (%zu, %u)", r, j);
                }
                row_sum_max = std::fmax(row_sum_max, std::fabs(sum));
            }
            CHECK(row_sum_max <= 1e-12 * scale, "C 1 = %g, not 0", row_sum_max);
            // Every mass kind sums to the total area.
            double total = 0.0;
            for (double x : m.values) total += x;
            CHECK(std::fabs(total - area) <= 1e-12 * area, "kind %d: mass %.17g, area %.17g", int(kind), total, area);
            if (kind == beltrami::MassKind::galerkin) {
                CHECK(m.values.size() == c.values.size(), "galerkin M has C's pattern: %zu vs %zu", m.values.size(),
                      c.values.size());
                try {
                    pair.mass_diagonal();
                    CHECK(false, "no exception for the galerkin diagonal");
                } catch (const beltrami::Error& e) {
                    CHECK(e.status() == beltrami::Status::unsupported, "status %d", int(e.status()));
                }
            } else {
                const std::vector<double> d = pair.mass_diagonal();
                CHECK(m.values.size() == n && d == m.values, "kind %d: lumped M is its diagonal", int(kind));
            }
        }
        // The scheme's own mass: L = M^-1 C at every (valid) row of the closed sphere.
        const beltrami::Operator own = beltrami::Operator::with_mass(sphere, beltrami::Scheme::meyer);
        const beltrami::Csr l = own.csr(), c = own.stiffness();
        const std::vector<double> d = own.mass_diagonal();
        CHECK(l.col_indices == c.col_indices, "L and C share a pattern");
        double worst = 0.0;
        for (std::size_t r = 0; r < n; ++r)
            for (std::uint32_t k = c.row_offsets[r]; k < c.row_offsets[r + 1]; ++k)
                worst = std::fmax(worst, std::fabs(l.values[k] - c.values[k] / d[r]) / std::fabs(l.values[k]));
        CHECK(worst < 1e-12, "L = M^-1 C to %g", worst);
        try {
            beltrami::Operator::with_mass(sphere, beltrami::Scheme::mayer);
            CHECK(false, "no exception for a scheme without a pair");
        } catch (const beltrami::Error& e) {
            CHECK(e.status() == beltrami::Status::unsupported, "status %d", int(e.status()));
            CHECK(std::strstr(e.what(), "no stiffness/mass pair") != nullptr, "message '%s'", e.what());
        }
        try {
            op.stiffness();
            CHECK(false, "no exception for an operator without a pair");
        } catch (const beltrami::Error& e) {
            CHECK(e.status() == beltrami::Status::unsupported, "status %d", int(e.status()));
        }
    }
    // Principal curvatures: equal to the C ABI's, and the closed forms of the sphere and cylinder.
    {
        // Level 4: at level 3 the valence-4 vertices' two-rings are too coarse (|k r - 1| = 2.8e-2).
        const test::Soup fine = test::octasphere(1.5, 4);
        const std::size_t nf4 = fine.nv();
        beltrami::Mesh sphere{beltrami::span<const double>(fine.coords), beltrami::span<const std::uint32_t>(fine.tris)};
        const beltrami::PrincipalCurvatures p = beltrami::principal_curvatures(sphere);
        const test::PrincipalReference pr = test::principal_reference(fine);
        CHECK(p.k1 == pr.k1 && p.k2 == pr.k2 && p.d1 == pr.d1 && p.d2 == pr.d2 && p.normal == pr.normal &&
                  p.status == pr.status,
              "principal curvatures differ from the C ABI's");
        double worst = 0.0;
        for (std::size_t i = 0; i < nf4; ++i) {
            CHECK(p.k1[i] >= p.k2[i], "k1 < k2 at %zu", i);
            worst = std::fmax(worst, std::fmax(std::fabs(p.k1[i] * 1.5 - 1.0), std::fabs(p.k2[i] * 1.5 - 1.0)));
        }
        std::printf("sphere r = 1.5, %zu vertices: max |k r - 1| = %.2e\n", nf4, worst);
        CHECK(worst < 1e-2, "sphere: max |k r - 1| = %g", worst);

        const double r = 0.8, h = 3.0;
        const test::Soup cyl = test::cylinder(r, h, 40, 40);
        beltrami::Mesh cm{beltrami::span<const double>(cyl.coords), beltrami::span<const std::uint32_t>(cyl.tris)};
        const beltrami::PrincipalCurvatures q = beltrami::principal_curvatures(cm);
        double e1 = 0.0, e2 = 0.0, axial = 0.0;
        std::size_t inner = 0;
        for (std::size_t i = 0; i < cyl.nv(); ++i) {
            if (!test::away_from_rims(cyl, i, h, 0.5)) continue;
            ++inner;
            CHECK(beltrami::is_valid(q.status[i]), "cylinder vertex %zu status %d", i, int(q.status[i]));
            e1 = std::fmax(e1, std::fabs(q.k1[i] * r - 1.0));
            e2 = std::fmax(e2, std::fabs(q.k2[i] * r));
            // d1 goes round the axis, d2 along it.
            axial = std::fmax(axial, std::fmax(std::fabs(q.d1[3 * i + 2]), 1.0 - std::fabs(q.d2[3 * i + 2])));
        }
        std::printf("cylinder r = %g, %zu inner vertices: max |k1 r - 1| = %.2e, max |k2 r| = %.2e, "
                    "direction error %.2e\n", r, inner, e1, e2, axial);
        CHECK(inner > 0, "no inner cylinder vertices");
        CHECK(e1 < 1e-2 && e2 < 1e-2 && axial < 1e-3, "cylinder: %g %g %g", e1, e2, axial);
    }
    return test::finish("test_core");
}
