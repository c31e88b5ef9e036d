// beltrami for OpenMesh: operators on any OpenMesh::TriMesh_ArrayKernelT<Traits>, results written
// into named vertex properties (pmp-style names).
//
// Properties written (created when missing; an existing property of that name and type is reused):
//   "v:mean_curvature"         double              H = (k1 + k2) / 2, positive on a sphere
//   "v:mean_curvature_normal"  OpenMesh::Vec3d     1/2 L x (points inward on a sphere)
//   "v:lbo_valid"              bool                whether the operator's row is usable there;
//                                                  where false the two above are 0
// principal_curvatures() writes (names in PrincipalNames):
//   "v:k1", "v:k2"             double              principal curvatures, k1 >= k2 (1/r on a sphere)
//   "v:d1", "v:d2"             OpenMesh::Vec3d     their unit directions, d2 = n x d1
//   "v:principal_valid"        bool                whether the jet fit is usable there;
//                                                  where false the four above are 0
// plus, for apply() and gradient(), the caller's names (double in, double or Vec3d out).
//
// Vertex i of the beltrami mesh is OpenMesh's VertexHandle(i); faces keep OpenMesh's halfedge
// orientation. The mesh must not hold deleted elements (call garbage_collection() first).
#ifndef BELTRAMI_OPENMESH_HPP
#define BELTRAMI_OPENMESH_HPP

#include <beltrami/core.hpp>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <string>
#include <vector>

namespace beltrami {
namespace openmesh {

/// The property names curvature() writes; change them to keep several results side by side.
struct Names {
    std::string mean_curvature = "v:mean_curvature";
    std::string mean_curvature_normal = "v:mean_curvature_normal";
    std::string valid = "v:lbo_valid";
};

/// The property names principal_curvatures() writes.
struct PrincipalNames {
    std::string k1 = "v:k1";
    std::string k2 = "v:k2";
    std::string d1 = "v:d1";
    std::string d2 = "v:d2";
    std::string valid = "v:principal_valid";
};

template <class Traits>
using OmTriMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;

namespace detail {
template <class T, class M>
OpenMesh::VPropHandleT<T> vertex_property(M& mesh, const std::string& name) {
    OpenMesh::VPropHandleT<T> h;
    if (!mesh.get_property_handle(h, name)) mesh.add_property(h, name);
    return h;
}

template <class T, class M>
OpenMesh::VPropHandleT<T> existing_vertex_property(const M& mesh, const std::string& name) {
    OpenMesh::VPropHandleT<T> h;
    if (!mesh.get_property_handle(h, name)) {
        throw Error(Status::invalid_option, "no vertex property '" + name + "' of the needed type");
    }
    return h;
}

template <class M>
void check_no_deleted(const M& mesh) {
    if (!mesh.has_vertex_status() && !mesh.has_face_status()) return;
    for (auto v : mesh.all_vertices())
        if (mesh.has_vertex_status() && mesh.status(v).deleted())
            throw Error(Status::invalid_mesh, "vertex " + std::to_string(v.idx()) +
                                                  " is deleted: call garbage_collection() first");
    for (auto f : mesh.all_faces())
        if (mesh.has_face_status() && mesh.status(f).deleted())
            throw Error(Status::invalid_mesh, "face " + std::to_string(f.idx()) +
                                                  " is deleted: call garbage_collection() first");
}
}  // namespace detail

/// Copies `mesh` into a beltrami mesh (positions as double, triangles in halfedge order).
template <class Traits>
Mesh to_mesh(const OmTriMesh<Traits>& mesh) {
    detail::check_no_deleted(mesh);
    std::vector<double> coords(3 * mesh.n_vertices());
    for (std::size_t i = 0; i < mesh.n_vertices(); ++i) {
        const auto& p = mesh.point(typename OmTriMesh<Traits>::VertexHandle(int(i)));
        coords[3 * i] = double(p[0]);
        coords[3 * i + 1] = double(p[1]);
        coords[3 * i + 2] = double(p[2]);
    }
    std::vector<std::uint32_t> indices(3 * mesh.n_faces());
    for (std::size_t f = 0; f < mesh.n_faces(); ++f) {
        // Follow next() from the face's halfedge: OpenMesh's counter-clockwise orientation.
        auto h = mesh.halfedge_handle(typename OmTriMesh<Traits>::FaceHandle(int(f)));
        for (int k = 0; k < 3; ++k) {
            indices[3 * f + k] = std::uint32_t(mesh.from_vertex_handle(h).idx());
            h = mesh.next_halfedge_handle(h);
        }
    }
    return Mesh(span<const double>(coords), span<const std::uint32_t>(indices));
}

/// Writes mean curvature, mean curvature normal and validity of an operator assembled on
/// `bmesh` (= to_mesh(mesh)) into the properties named by `names`.
template <class Traits>
void write_curvature(OmTriMesh<Traits>& mesh, const Mesh& bmesh, const Operator& op,
                     const Names& names = {}) {
    const std::size_t n = mesh.n_vertices();
    std::vector<double> h(n), hn(3 * n);
    std::vector<std::uint8_t> status(n);
    beltrami::curvature(bmesh, op, span<double>(h), span<double>(hn), span<double>(),
                        span<std::uint8_t>(status), n);
    auto ph = detail::vertex_property<double>(mesh, names.mean_curvature);
    auto pn = detail::vertex_property<OpenMesh::Vec3d>(mesh, names.mean_curvature_normal);
    auto pv = detail::vertex_property<bool>(mesh, names.valid);
    for (std::size_t i = 0; i < n; ++i) {
        const typename OmTriMesh<Traits>::VertexHandle v{int(i)};
        mesh.property(ph, v) = h[i];
        mesh.property(pn, v) = OpenMesh::Vec3d(hn[3 * i], hn[3 * i + 1], hn[3 * i + 2]);
        mesh.property(pv, v) = is_valid(status[i]);
    }
}

/// Assembles `scheme` on `mesh` and writes the curvature properties (see the file's header).
template <class Traits>
void curvature(OmTriMesh<Traits>& mesh, Scheme scheme = Scheme::meyer, const Names& names = {},
               double alpha = -1.0) {
    const Mesh bmesh = to_mesh(mesh);
    const Operator op = Operator::laplacian(bmesh, scheme, alpha);
    write_curvature(mesh, bmesh, op, names);
}

/// Principal curvatures and directions from the osculating jet into the properties named by
/// `names` (see the file's header).
template <class Traits>
void principal_curvatures(OmTriMesh<Traits>& mesh, const PrincipalNames& names = {}) {
    const PrincipalCurvatures p = beltrami::principal_curvatures(to_mesh(mesh));
    auto pk1 = detail::vertex_property<double>(mesh, names.k1);
    auto pk2 = detail::vertex_property<double>(mesh, names.k2);
    auto pd1 = detail::vertex_property<OpenMesh::Vec3d>(mesh, names.d1);
    auto pd2 = detail::vertex_property<OpenMesh::Vec3d>(mesh, names.d2);
    auto pv = detail::vertex_property<bool>(mesh, names.valid);
    for (std::size_t i = 0; i < mesh.n_vertices(); ++i) {
        const typename OmTriMesh<Traits>::VertexHandle v{int(i)};
        mesh.property(pk1, v) = p.k1[i];
        mesh.property(pk2, v) = p.k2[i];
        mesh.property(pd1, v) = OpenMesh::Vec3d(p.d1[3 * i], p.d1[3 * i + 1], p.d1[3 * i + 2]);
        mesh.property(pd2, v) = OpenMesh::Vec3d(p.d2[3 * i], p.d2[3 * i + 1], p.d2[3 * i + 2]);
        mesh.property(pv, v) = is_valid(p.status[i]);
    }
}

/// `to = L from` for double vertex properties; `to` is created when missing.
template <class Traits>
void apply(OmTriMesh<Traits>& mesh, const Operator& op, const std::string& from,
           const std::string& to) {
    const std::size_t n = mesh.n_vertices();
    auto pin = detail::existing_vertex_property<double>(mesh, from);
    std::vector<double> f(n), lf(n);
    for (std::size_t i = 0; i < n; ++i)
        f[i] = mesh.property(pin, typename OmTriMesh<Traits>::VertexHandle(int(i)));
    op.apply(span<const double>(f), span<double>(lf));
    auto pout = detail::vertex_property<double>(mesh, to);
    for (std::size_t i = 0; i < n; ++i)
        mesh.property(pout, typename OmTriMesh<Traits>::VertexHandle(int(i))) = lf[i];
}

/// `to = G from` with a gradient operator (3N x N): a double property in, a Vec3d property out.
template <class Traits>
void gradient(OmTriMesh<Traits>& mesh, const Operator& grad, const std::string& from,
              const std::string& to) {
    const std::size_t n = mesh.n_vertices();
    if (grad.rows() != 3 * n) {
        throw Error(Status::invalid_option, "not a gradient operator of this mesh (" +
                                                std::to_string(grad.rows()) + " rows)");
    }
    auto pin = detail::existing_vertex_property<double>(mesh, from);
    std::vector<double> f(n), g(3 * n);
    for (std::size_t i = 0; i < n; ++i)
        f[i] = mesh.property(pin, typename OmTriMesh<Traits>::VertexHandle(int(i)));
    grad.apply(span<const double>(f), span<double>(g));
    auto pout = detail::vertex_property<OpenMesh::Vec3d>(mesh, to);
    for (std::size_t i = 0; i < n; ++i)
        mesh.property(pout, typename OmTriMesh<Traits>::VertexHandle(int(i))) =
            OpenMesh::Vec3d(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
}

/// Assembles the gradient `kind` on `mesh` and writes `to = G from`.
template <class Traits>
void gradient(OmTriMesh<Traits>& mesh, Gradient kind, const std::string& from,
              const std::string& to) {
    const Mesh bmesh = to_mesh(mesh);
    gradient(mesh, Operator::gradient(bmesh, kind), from, to);
}

}  // namespace openmesh
}  // namespace beltrami

#endif  // BELTRAMI_OPENMESH_HPP
