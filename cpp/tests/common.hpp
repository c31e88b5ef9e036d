// Shared pieces of the C++ tests: a failure counter, meshes built from arrays, and reference
// results computed through the C ABI directly (the independent path the adapters must match).
#ifndef BELTRAMI_TESTS_COMMON_HPP
#define BELTRAMI_TESTS_COMMON_HPP

#include <beltrami.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace test {

inline int& failures() {
    static int n = 0;
    return n;
}

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (!(cond)) {                                                          \
            std::fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); \
            std::fprintf(stderr, __VA_ARGS__);                                  \
            std::fprintf(stderr, "\n");                                         \
            ++test::failures();                                                 \
        }                                                                       \
    } while (0)

/// Relative closeness at the level the adapters promise (1e-14; zeros must be zeros).
inline bool close(double a, double b, double rel = 1e-14) {
    return std::fabs(a - b) <= rel * std::fmax(std::fabs(a), std::fabs(b));
}

inline int finish(const char* name) {
    if (test::failures()) {
        std::fprintf(stderr, "%s: %d check(s) failed\n", name, test::failures());
        return 1;
    }
    std::printf("%s: all checks passed\n", name);
    return 0;
}

struct Soup {
    std::vector<double> coords;
    std::vector<std::uint32_t> tris;
    std::size_t nv() const { return coords.size() / 3; }
    std::size_t nf() const { return tris.size() / 3; }
};

/// Deterministic jitter in [-1, 1] (no <random> so that every platform gives the same mesh).
inline double jitter(std::uint64_t& s) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(s >> 11) / double(1ULL << 53) * 2.0 - 1.0;
}

/// The octahedron subdivided `levels` times onto the sphere of radius r, radially jittered by
/// up to `noise` (valences 4 and 6; closed).
inline Soup octasphere(double r, int levels, double noise = 0.0) {
    Soup s;
    s.coords = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    s.tris = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        std::vector<std::uint32_t> tris;
        auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            auto key = std::make_pair(std::min(a, b), std::max(a, b));
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            const auto m = std::uint32_t(s.nv());
            for (int c = 0; c < 3; ++c) s.coords.push_back(0.5 * (s.coords[3 * a + c] + s.coords[3 * b + c]));
            mid.emplace(key, m);
            return m;
        };
        for (std::size_t f = 0; f < s.nf(); ++f) {
            const std::uint32_t a = s.tris[3 * f], b = s.tris[3 * f + 1], c = s.tris[3 * f + 2];
            const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            for (std::uint32_t v : {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca}) tris.push_back(v);
        }
        s.tris = tris;
    }
    std::uint64_t seed = 12345;
    for (std::size_t i = 0; i < s.nv(); ++i) {
        double* p = &s.coords[3 * i];
        const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        const double k = r * (1.0 + noise * jitter(seed)) / len;
        for (int c = 0; c < 3; ++c) p[c] *= k;
    }
    return s;
}

/// An open paraboloid patch z = (x^2 + y^2)/2 over an n x n grid with jittered interior vertices
/// and alternating diagonals (a boundary, valences 4 to 8).
inline Soup paraboloid(int n, double noise = 0.2) {
    Soup s;
    std::uint64_t seed = 777;
    const double h = 2.0 / n;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            double x = -1 + i * h, y = -1 + j * h;
            if (i > 0 && i < n && j > 0 && j < n) {
                x += noise * h * jitter(seed);
                y += noise * h * jitter(seed);
            }
            s.coords.insert(s.coords.end(), {x, y, 0.5 * (x * x + y * y)});
        }
    auto id = [n](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            if ((i + j) % 2 == 0) {
                for (auto v : {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)})
                    s.tris.push_back(v);
            } else {
                for (auto v : {id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)})
                    s.tris.push_back(v);
            }
        }
    return s;
}

/// An open cylinder x^2 + y^2 = r^2, 0 <= z <= h: `around` x `along` quads split alternately,
/// counter-clockwise seen from outside (so the outward normal gives k1 = 1/r, k2 = 0).
inline Soup cylinder(double r, double h, int around, int along) {
    Soup s;
    const double pi = std::acos(-1.0);
    for (int j = 0; j <= along; ++j)
        for (int i = 0; i < around; ++i) {
            const double t = 2.0 * pi * (i + 0.5 * (j % 2)) / around;
            s.coords.insert(s.coords.end(), {r * std::cos(t), r * std::sin(t), h * j / along});
        }
    auto id = [around](int i, int j) { return std::uint32_t(j * around + (i % around)); };
    for (int j = 0; j < along; ++j)
        for (int i = 0; i < around; ++i) {
            // Rows are offset by half a step, so the triangles are near-equilateral.
            if (j % 2 == 0) {
                for (auto v : {id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)})
                    s.tris.push_back(v);
            } else {
                for (auto v : {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)})
                    s.tris.push_back(v);
            }
        }
    return s;
}

/// Principal curvatures through the C ABI alone.
struct PrincipalReference {
    std::vector<double> k1, k2, d1, d2, normal;
    std::vector<std::uint8_t> status;
};

inline PrincipalReference principal_reference(const Soup& s) {
    PrincipalReference r;
    const std::size_t n = s.nv();
    r.k1.resize(n);
    r.k2.resize(n);
    r.d1.resize(3 * n);
    r.d2.resize(3 * n);
    r.normal.resize(3 * n);
    r.status.resize(n);
    beltrami_mesh* m = nullptr;
    if (beltrami_mesh_new(s.coords.data(), s.coords.size(), s.tris.data(), s.tris.size(), &m) != BELTRAMI_OK ||
        beltrami_principal_curvatures(m, r.k1.data(), r.k2.data(), r.d1.data(), r.d2.data(), r.normal.data(),
                                      r.status.data(), n) != BELTRAMI_OK) {
        std::fprintf(stderr, "principal_reference: %s\n", beltrami_last_error_message());
        std::abort();
    }
    beltrami_mesh_free(m);
    return r;
}

/// Whether vertex i of a cylinder soup lies at least `margin` from both rims.
inline bool away_from_rims(const Soup& s, std::size_t i, double h, double margin) {
    const double z = s.coords[3 * i + 2];
    return z >= margin && z <= h - margin;
}

/// What the adapters must reproduce, computed through the C ABI alone.
struct Reference {
    std::vector<double> mean, normal, lf;
    std::vector<std::uint8_t> status, boundary;
    std::vector<std::uint32_t> offsets, ring;
};

/// `f` is applied with the same operator (lf = L f).
inline Reference reference(const Soup& s, beltrami_scheme scheme, const std::vector<double>& f) {
    Reference r;
    const std::size_t n = s.nv();
    beltrami_mesh* m = nullptr;
    beltrami_operator* op = nullptr;
    if (beltrami_mesh_new(s.coords.data(), s.coords.size(), s.tris.data(), s.tris.size(), &m) != BELTRAMI_OK ||
        beltrami_operator_new(m, scheme, -1.0, &op) != BELTRAMI_OK) {
        std::fprintf(stderr, "reference: %s\n", beltrami_last_error_message());
        std::abort();
    }
    r.mean.resize(n);
    r.normal.resize(3 * n);
    r.status.resize(n);
    r.boundary.resize(n);
    r.lf.resize(n);
    std::size_t total = 0;
    bool ok = beltrami_curvature(m, op, r.mean.data(), r.normal.data(), nullptr, r.status.data(), n) == BELTRAMI_OK &&
              beltrami_operator_apply(op, f.data(), n, r.lf.data(), n) == BELTRAMI_OK &&
              beltrami_mesh_boundary_flags(m, r.boundary.data(), n) == BELTRAMI_OK &&
              beltrami_mesh_one_rings(m, nullptr, 0, nullptr, 0, &total) == BELTRAMI_OK;
    r.offsets.resize(n + 1);
    r.ring.resize(total);
    ok = ok && beltrami_mesh_one_rings(m, r.offsets.data(), n + 1, r.ring.data(), total, &total) == BELTRAMI_OK;
    if (!ok) {
        std::fprintf(stderr, "reference: %s\n", beltrami_last_error_message());
        std::abort();
    }
    beltrami_operator_free(op);
    beltrami_mesh_free(m);
    return r;
}

/// A smooth test field.
inline std::vector<double> field(const Soup& s) {
    std::vector<double> f(s.nv());
    for (std::size_t i = 0; i < s.nv(); ++i) {
        const double* p = &s.coords[3 * i];
        f[i] = std::sin(p[0]) * p[1] + p[2] * p[2];
    }
    return f;
}

}  // namespace test

#endif
