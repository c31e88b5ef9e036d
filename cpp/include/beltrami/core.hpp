// beltrami C++17 core: RAII handles over the C ABI (beltrami.h), status codes turned into
// exceptions carrying the library's message, and spans over the caller's data.
//
// This header wraps the C header only; it holds no numerics. Sign convention (the library's):
// L approximates div grad, L x = -(k1 + k2) n for the outward normal n, and the mean curvature
// H = (k1 + k2) / 2 is positive on a sphere.
#ifndef BELTRAMI_CORE_HPP
#define BELTRAMI_CORE_HPP

#include <beltrami.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace beltrami {

/// What a call returned; the values are the C ABI's.
enum class Status : int {
    ok = BELTRAMI_OK,
    null_argument = BELTRAMI_NULL_ARGUMENT,
    invalid_length = BELTRAMI_INVALID_LENGTH,
    invalid_mesh = BELTRAMI_INVALID_MESH,
    invalid_option = BELTRAMI_INVALID_OPTION,
    numerical_failure = BELTRAMI_NUMERICAL_FAILURE,
    diverged = BELTRAMI_DIVERGED,
    cancelled = BELTRAMI_CANCELLED,
    io = BELTRAMI_IO,
    panic = BELTRAMI_PANIC,
    unsupported = BELTRAMI_UNSUPPORTED,
    too_large = BELTRAMI_TOO_LARGE,
};

/// A failed call: the status and the library's message (which names the element at fault).
class Error : public std::runtime_error {
public:
    Error(Status status, const std::string& message)
        : std::runtime_error(message), status_(status) {}
    Status status() const noexcept { return status_; }

private:
    Status status_;
};

/// Throws `Error` unless `s` is `BELTRAMI_OK`.
inline void check(beltrami_status s) {
    if (s != BELTRAMI_OK) {
        throw Error(static_cast<Status>(s), beltrami_last_error_message());
    }
}

/// The library's version string ("MAJOR.MINOR.PATCH").
inline std::string version() { return beltrami_version_string(); }

/// A discretization; the names are the command line's `--scheme` names with '_' for '-'.
enum class Scheme : int {
    umbrella_uniform = BELTRAMI_SCHEME_UMBRELLA_UNIFORM,
    umbrella_area = BELTRAMI_SCHEME_UMBRELLA_AREA,
    umbrella_edge = BELTRAMI_SCHEME_UMBRELLA_EDGE,
    umbrella_cot = BELTRAMI_SCHEME_UMBRELLA_COT,
    polthier = BELTRAMI_SCHEME_POLTHIER,
    mayer = BELTRAMI_SCHEME_MAYER,
    desbrun = BELTRAMI_SCHEME_DESBRUN,
    meyer = BELTRAMI_SCHEME_MEYER,
    averaged_gradient = BELTRAMI_SCHEME_AVERAGED_GRADIENT,
    loop_gradient = BELTRAMI_SCHEME_LOOP_GRADIENT,
    direct = BELTRAMI_SCHEME_DIRECT,
    fitting = BELTRAMI_SCHEME_FITTING,
    fitting_2ring = BELTRAMI_SCHEME_FITTING_2RING,
    automatic = BELTRAMI_SCHEME_AUTO,
    jet = BELTRAMI_SCHEME_JET,
};

/// A discrete surface gradient.
enum class Gradient : int {
    averaged = BELTRAMI_GRADIENT_AVERAGED,
    loop = BELTRAMI_GRADIENT_LOOP,
};

/// The mass matrix kept with the stiffness matrix by `Operator::with_mass` (the C ABI's
/// `beltrami_mass_kind`); `scheme` is the scheme's own.
enum class MassKind : int {
    scheme = BELTRAMI_MASS_KIND_SCHEME,
    barycentric = BELTRAMI_MASS_KIND_BARYCENTRIC,
    voronoi = BELTRAMI_MASS_KIND_VORONOI,
    mixed = BELTRAMI_MASS_KIND_MIXED,
    galerkin = BELTRAMI_MASS_KIND_GALERKIN,
};

/// Parses a command-line scheme name ("meyer", "fitting-2ring", ...).
inline Scheme scheme_from_name(const std::string& name) {
    beltrami_scheme s{};
    check(beltrami_scheme_from_name(name.c_str(), &s));
    return static_cast<Scheme>(s);
}

/// Whether a vertex status (from `Operator::vertex_status`) marks a usable row.
constexpr bool is_valid(std::uint8_t status) noexcept { return status < 16; }

/// The vertex statuses' values (the C ABI's; `status_name` gives their names).
namespace vertex_status {
constexpr std::uint8_t valid = 0, reduced_basis = 1, minimum_norm = 2, auto_meyer = 3,
                       auto_averaged_gradient = 4, auto_fitting = 5, auto_fitting_2ring = 6,
                       boundary = 16, near_boundary = 17, degenerate = 18, isolated = 19,
                       non_manifold = 20;
}  // namespace vertex_status

/// The name of a vertex status ("valid", …, "non-manifold"; "unknown" for other values).
inline const char* status_name(std::uint8_t status) noexcept {
    return beltrami_vertex_status_name(status);
}

/// A connectivity defect of a mesh: kind 1 non-manifold vertex (first = vertex, second = fans),
/// 2 non-manifold edge (first, second = its ends, count = faces), 3 inconsistently oriented edge,
/// 4 exact duplicate face (first = the dropped face, second = the face it repeats), 5 face repeating
/// another with the opposite orientation.
using Defect = beltrami_defect;

/// A non-owning view of `size` contiguous elements (std::span is C++20).
template <class T>
class span {
public:
    constexpr span() noexcept = default;
    constexpr span(T* data, std::size_t size) noexcept : data_(data), size_(size) {}
    template <class C, class = decltype(std::declval<C&>().data())>
    constexpr span(C& c) noexcept : data_(c.data()), size_(c.size()) {}
    constexpr T* data() const noexcept { return data_; }
    constexpr std::size_t size() const noexcept { return size_; }
    constexpr T& operator[](std::size_t i) const noexcept { return data_[i]; }
    constexpr T* begin() const noexcept { return data_; }
    constexpr T* end() const noexcept { return data_ + size_; }

private:
    T* data_ = nullptr;
    std::size_t size_ = 0;
};

namespace detail {
struct MeshFree {
    void operator()(beltrami_mesh* m) const noexcept { beltrami_mesh_free(m); }
};
struct OperatorFree {
    void operator()(beltrami_operator* o) const noexcept { beltrami_operator_free(o); }
};
struct FlowOptionsFree {
    void operator()(beltrami_flow_options* o) const noexcept { beltrami_flow_options_free(o); }
};
struct FairOptionsFree {
    void operator()(beltrami_fair_options* o) const noexcept { beltrami_fair_options_free(o); }
};
}  // namespace detail

/// Ordered one-rings: `ring(i)` lists vertex i's neighbours so that (i, r[k], r[k+1]) are faces
/// with that orientation (cyclic inside; an open fan from the outgoing boundary edge at the boundary).
struct OneRings {
    std::vector<std::uint32_t> offsets;  ///< N + 1 entries
    std::vector<std::uint32_t> ring;     ///< all rings, concatenated
    span<const std::uint32_t> operator()(std::size_t i) const {
        return {ring.data() + offsets[i], std::size_t(offsets[i + 1] - offsets[i])};
    }
};

/// A triangle mesh with its connectivity. Construction checks indices and finiteness (throws
/// `Error` with `Status::invalid_mesh` naming the element at fault); connectivity defects are
/// accepted, confined to the vertices they touch, and listed by `defects()`.
class Mesh {
public:
    /// `coords`: x0 y0 z0 x1 ... (3N values); `indices`: counter-clockwise triangles (3F values).
    Mesh(span<const double> coords, span<const std::uint32_t> indices) {
        beltrami_mesh* m = nullptr;
        check(beltrami_mesh_new(coords.data(), coords.size(), indices.data(), indices.size(), &m));
        handle_.reset(m);
    }
    /// Adopts a handle from the C ABI (e.g. beltrami_fill_holes); takes ownership.
    explicit Mesh(beltrami_mesh* adopted) : handle_(adopted) {}

    std::size_t vertex_count() const {
        std::size_t n = 0;
        check(beltrami_mesh_vertex_count(get(), &n));
        return n;
    }
    std::size_t face_count() const {
        std::size_t n = 0;
        check(beltrami_mesh_face_count(get(), &n));
        return n;
    }
    std::vector<double> positions() const {
        std::vector<double> out(3 * vertex_count());
        check(beltrami_mesh_positions(get(), out.data(), out.size()));
        return out;
    }
    std::vector<std::uint32_t> faces() const {
        std::vector<std::uint32_t> out(3 * face_count());
        check(beltrami_mesh_faces(get(), out.data(), out.size()));
        return out;
    }
    /// 1 for boundary (and isolated) vertices, 0 inside.
    std::vector<std::uint8_t> boundary_flags() const {
        std::vector<std::uint8_t> out(vertex_count());
        check(beltrami_mesh_boundary_flags(get(), out.data(), out.size()));
        return out;
    }
    /// The connectivity defects (empty on a manifold, consistently oriented mesh).
    std::vector<Defect> defects() const {
        std::size_t n = 0;
        check(beltrami_mesh_defects(get(), nullptr, 0, &n));
        std::vector<Defect> out(n);
        check(beltrami_mesh_defects(get(), out.data(), out.size(), &n));
        return out;
    }
    /// 1 for non-manifold vertices, 0 for the others.
    std::vector<std::uint8_t> non_manifold_flags() const {
        std::vector<std::uint8_t> out(vertex_count());
        check(beltrami_mesh_non_manifold_flags(get(), out.data(), out.size()));
        return out;
    }
    OneRings one_rings() const {
        std::size_t total = 0;
        check(beltrami_mesh_one_rings(get(), nullptr, 0, nullptr, 0, &total));
        OneRings r;
        r.offsets.resize(vertex_count() + 1);
        r.ring.resize(total);
        check(beltrami_mesh_one_rings(get(), r.offsets.data(), r.offsets.size(), r.ring.data(),
                                      r.ring.size(), &total));
        return r;
    }
    const beltrami_mesh* get() const noexcept { return handle_.get(); }
    beltrami_mesh* get() noexcept { return handle_.get(); }

private:
    std::unique_ptr<beltrami_mesh, detail::MeshFree> handle_;
};

/// A matrix in CSR form, copied out of an operator. Offsets and columns share the C ABI's one
/// index type, `uint32_t` (a larger matrix throws `Status::too_large`).
struct Csr {
    std::size_t rows = 0, cols = 0;
    std::vector<std::uint32_t> row_offsets;
    std::vector<std::uint32_t> col_indices;
    std::vector<double> values;
};

/// An assembled operator: an N x N Laplacian or a 3N x N gradient, with one status per vertex.
class Operator {
public:
    /// The Laplace-Beltrami operator of `scheme` (`alpha`: exponent of umbrella_edge only).
    static Operator laplacian(const Mesh& mesh, Scheme scheme, double alpha = -1.0) {
        beltrami_operator* o = nullptr;
        check(beltrami_operator_new(mesh.get(), static_cast<beltrami_scheme>(scheme), alpha, &o));
        return Operator(o);
    }
    /// The operator of a cotangent-family scheme (umbrella_cot, polthier, desbrun, meyer) with its
    /// stiffness matrix C and mass matrix M of `kind` kept (`stiffness()`, `mass()`); other
    /// schemes throw `Status::unsupported`.
    static Operator with_mass(const Mesh& mesh, Scheme scheme, MassKind kind = MassKind::scheme) {
        beltrami_operator* o = nullptr;
        check(beltrami_operator_new_with_mass(mesh.get(), static_cast<beltrami_scheme>(scheme),
                                              static_cast<beltrami_mass_kind>(kind), &o));
        return Operator(o);
    }
    /// A discrete surface gradient (3N x N; rows 3i..3i+2 are x, y, z at vertex i).
    static Operator gradient(const Mesh& mesh, Gradient kind) {
        beltrami_operator* o = nullptr;
        check(beltrami_gradient_new(mesh.get(), static_cast<beltrami_gradient>(kind), &o));
        return Operator(o);
    }

    std::size_t rows() const { return dims()[0]; }
    std::size_t cols() const { return dims()[1]; }
    std::size_t nnz() const { return dims()[2]; }

    /// The matrix, read by the two-call rule (sizes first, then the arrays).
    Csr csr() const { return read_csr(beltrami_operator_csr); }
    /// The stiffness matrix C (N x N, symmetric); throws `Status::unsupported` unless the
    /// operator came from `with_mass`.
    Csr stiffness() const { return read_csr(beltrami_operator_stiffness_csr); }
    /// The mass matrix M (N x N): a lumped one holds its diagonal, one entry per row.
    Csr mass() const { return read_csr(beltrami_operator_mass_csr); }
    /// The diagonal of a lumped M (N values); throws `Status::unsupported` for galerkin.
    std::vector<double> mass_diagonal() const {
        std::vector<double> out(cols());
        check(beltrami_operator_mass_diagonal(get(), out.data(), out.size()));
        return out;
    }
    /// out = L f (f: cols values, out: rows values; they must not overlap).
    void apply(span<const double> f, span<double> out) const {
        check(beltrami_operator_apply(get(), f.data(), f.size(), out.data(), out.size()));
    }
    std::vector<double> apply(span<const double> f) const {
        std::vector<double> out(rows());
        apply(f, span<double>(out));
        return out;
    }
    /// out = L x for interleaved 3-vectors (x: 3 cols values, out: 3 rows values).
    void apply_vec3(span<const double> x, span<double> out) const {
        check(beltrami_operator_apply_vec3(get(), x.data(), x.size(), out.data(), out.size()));
    }
    /// One status per vertex; `is_valid(s)` tells whether the row is usable.
    std::vector<std::uint8_t> vertex_status(std::size_t vertex_count) const {
        std::vector<std::uint8_t> out(vertex_count);
        check(beltrami_operator_vertex_status(get(), out.data(), out.size()));
        return out;
    }
    const beltrami_operator* get() const noexcept { return handle_.get(); }

private:
    explicit Operator(beltrami_operator* o) : handle_(o) {}
    std::array<std::size_t, 3> dims() const;
    using CsrCall = beltrami_status (*)(const beltrami_operator*, std::uint32_t*, std::size_t,
                                        std::uint32_t*, std::size_t, double*, std::size_t,
                                        std::size_t*, std::size_t*, std::size_t*);
    Csr read_csr(CsrCall call) const {
        Csr c;
        std::size_t nnz = 0;
        check(call(get(), nullptr, 0, nullptr, 0, nullptr, 0, &c.rows, &c.cols, &nnz));
        c.row_offsets.resize(c.rows + 1);
        c.col_indices.resize(nnz);
        c.values.resize(nnz);
        check(call(get(), c.row_offsets.data(), c.row_offsets.size(), c.col_indices.data(),
                   c.col_indices.size(), c.values.data(), c.values.size(), &c.rows, &c.cols,
                   &nnz));
        return c;
    }
    std::unique_ptr<beltrami_operator, detail::OperatorFree> handle_;
};

/// Per-vertex curvature; empty vectors were not requested.
struct Curvature {
    std::vector<double> mean;         ///< H = (k1 + k2) / 2
    std::vector<double> mean_normal;  ///< 1/2 L x, interleaved
    std::vector<double> gaussian;     ///< angle defect over the mixed area
    std::vector<std::uint8_t> status; ///< the operator's vertex status
};

/// Curvature into caller buffers; an empty span skips that output. Sizes: N, 3N, N, N.
inline void curvature(const Mesh& mesh, const Operator& op, span<double> mean,
                      span<double> mean_normal, span<double> gaussian,
                      span<std::uint8_t> status, std::size_t n) {
    // The C call checks each buffer against n; a span of the wrong size is rejected here so that
    // the message says which.
    auto want = [](std::size_t have, std::size_t need, const char* what) {
        if (have != 0 && have != need) {
            throw Error(Status::invalid_length,
                        std::string(what) + " has length " + std::to_string(have) +
                            ", expected " + std::to_string(need));
        }
    };
    want(mean.size(), n, "mean");
    want(mean_normal.size(), 3 * n, "mean_normal");
    want(gaussian.size(), n, "gaussian");
    want(status.size(), n, "status");
    check(beltrami_curvature(mesh.get(), op.get(), mean.size() ? mean.data() : nullptr,
                             mean_normal.size() ? mean_normal.data() : nullptr,
                             gaussian.size() ? gaussian.data() : nullptr,
                             status.size() ? status.data() : nullptr, n));
}

/// All four curvature outputs as vectors.
inline Curvature curvature(const Mesh& mesh, const Operator& op) {
    const std::size_t n = mesh.vertex_count();
    Curvature c;
    c.mean.resize(n);
    c.mean_normal.resize(3 * n);
    c.gaussian.resize(n);
    c.status.resize(n);
    curvature(mesh, op, span<double>(c.mean), span<double>(c.mean_normal),
              span<double>(c.gaussian), span<std::uint8_t>(c.status), n);
    return c;
}

/// Per-vertex principal curvatures from the osculating jet (k1 >= k2; directions and normals
/// interleaved, 3N values; vertices with status >= 16 hold zeros).
struct PrincipalCurvatures {
    std::vector<double> k1, k2;
    std::vector<double> d1, d2;  ///< unit directions of k1 and k2; d2 = normal x d1
    std::vector<double> normal;  ///< the fit's unit normal, on the side of the mesh's orientation
    std::vector<std::uint8_t> status;
};

/// Principal curvatures and directions at every vertex (`beltrami_principal_curvatures`).
inline PrincipalCurvatures principal_curvatures(const Mesh& mesh) {
    const std::size_t n = mesh.vertex_count();
    PrincipalCurvatures p;
    p.k1.resize(n);
    p.k2.resize(n);
    p.d1.resize(3 * n);
    p.d2.resize(3 * n);
    p.normal.resize(3 * n);
    p.status.resize(n);
    check(beltrami_principal_curvatures(mesh.get(), p.k1.data(), p.k2.data(), p.d1.data(),
                                        p.d2.data(), p.normal.data(), p.status.data(), n));
    return p;
}

/// A geometric flow (the C ABI's `beltrami_flow`).
enum class Flow : int {
    mean_curvature = BELTRAMI_FLOW_MEAN_CURVATURE,
    averaged_mean_curvature = BELTRAMI_FLOW_AVERAGED_MEAN_CURVATURE,
    surface_diffusion = BELTRAMI_FLOW_SURFACE_DIFFUSION,
    willmore = BELTRAMI_FLOW_WILLMORE,
    steady_state = BELTRAMI_FLOW_STEADY_STATE,  ///< fairing and hole filling only
};

/// How a faired region joins the fixed mesh (the C ABI's `beltrami_continuity`).
enum class Continuity : int {
    g0 = BELTRAMI_CONTINUITY_G0,
    g1 = BELTRAMI_CONTINUITY_G1,
    g2 = BELTRAMI_CONTINUITY_G2,
};

/// Options of `smooth` over the C builder `beltrami_flow_options`: made with the library's
/// defaults; each setter checks its value (throwing `Error` with `Status::invalid_option` and
/// leaving the options as they were) and returns `*this` for chaining. The options' meanings
/// are documented once, on the C setters in beltrami.h.
class FlowOptions {
public:
    FlowOptions() {
        beltrami_flow_options* o = nullptr;
        check(beltrami_flow_options_new(&o));
        handle_.reset(o);
    }
    FlowOptions& flow(Flow f) {
        check(beltrami_flow_options_set_flow(get(), static_cast<beltrami_flow>(f)));
        return *this;
    }
    FlowOptions& scheme(Scheme s, double alpha = -1.0) {
        check(beltrami_flow_options_set_scheme(get(), static_cast<beltrami_scheme>(s), alpha));
        return *this;
    }
    FlowOptions& steps(std::size_t n) {
        check(beltrami_flow_options_set_steps(get(), n));
        return *this;
    }
    FlowOptions& dt(double t) {
        check(beltrami_flow_options_set_dt(get(), t));
        return *this;
    }
    FlowOptions& implicit(bool on) {
        check(beltrami_flow_options_set_implicit(get(), on));
        return *this;
    }
    FlowOptions& adaptive(bool on) {
        check(beltrami_flow_options_set_adaptive(get(), on));
        return *this;
    }
    FlowOptions& preserve_volume(bool on) {
        check(beltrami_flow_options_set_preserve_volume(get(), on));
        return *this;
    }
    const beltrami_flow_options* get() const noexcept { return handle_.get(); }
    beltrami_flow_options* get() noexcept { return handle_.get(); }

private:
    std::unique_ptr<beltrami_flow_options, detail::FlowOptionsFree> handle_;
};

/// Options of `fair_region` and `fill_holes` over the C builder `beltrami_fair_options` (as
/// `FlowOptions`).
class FairOptions {
public:
    FairOptions() {
        beltrami_fair_options* o = nullptr;
        check(beltrami_fair_options_new(&o));
        handle_.reset(o);
    }
    FairOptions& flow(Flow f) {
        check(beltrami_fair_options_set_flow(get(), static_cast<beltrami_flow>(f)));
        return *this;
    }
    FairOptions& continuity(Continuity c) {
        check(beltrami_fair_options_set_continuity(get(), static_cast<beltrami_continuity>(c)));
        return *this;
    }
    FairOptions& scheme(Scheme s, double alpha = -1.0) {
        check(beltrami_fair_options_set_scheme(get(), static_cast<beltrami_scheme>(s), alpha));
        return *this;
    }
    FairOptions& steps(std::size_t n) {
        check(beltrami_fair_options_set_steps(get(), n));
        return *this;
    }
    FairOptions& dt(double t) {
        check(beltrami_fair_options_set_dt(get(), t));
        return *this;
    }
    const beltrami_fair_options* get() const noexcept { return handle_.get(); }
    beltrami_fair_options* get() noexcept { return handle_.get(); }

private:
    std::unique_ptr<beltrami_fair_options, detail::FairOptionsFree> handle_;
};

/// Evolves `mesh` by the flow of `options`; `fixed` (empty, or one byte per vertex, non-zero =
/// pinned). On any error the mesh is unchanged and `Error` is thrown.
inline void smooth(Mesh& mesh, const FlowOptions& options, span<const std::uint8_t> fixed = {}) {
    check(beltrami_smooth(mesh.get(), options.get(), fixed.size() ? fixed.data() : nullptr,
                          fixed.size(), nullptr, nullptr));
}

/// Fairs the vertices marked in `region` (one byte per vertex, non-zero = may move).
inline void fair_region(Mesh& mesh, const FairOptions& options, span<const std::uint8_t> region) {
    check(beltrami_fair_region(mesh.get(), options.get(), region.data(), region.size(), nullptr,
                               nullptr));
}

/// A new mesh with every hole filled: original vertices keep their indices and positions.
inline Mesh fill_holes(const Mesh& mesh, const FairOptions& options = FairOptions()) {
    beltrami_mesh* out = nullptr;
    check(beltrami_fill_holes(mesh.get(), options.get(), &out));
    return Mesh(out);
}

inline std::array<std::size_t, 3> Operator::dims() const {
    std::array<std::size_t, 3> d{};
    check(beltrami_operator_dims(get(), &d[0], &d[1], &d[2]));
    return d;
}

}  // namespace beltrami

#endif  // BELTRAMI_CORE_HPP
