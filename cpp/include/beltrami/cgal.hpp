// beltrami for CGAL: free functions over any triangulated FaceListGraph (CGAL::Surface_mesh,
// CGAL::Polyhedron_3, ...), in the manner of CGAL::Polygon_mesh_processing::compute_vertex_normals:
// results go into the caller's vertex property maps, options come as named parameters.
//
// Named parameters understood:
//   CGAL::parameters::vertex_point_map(vpm)   default: get(CGAL::vertex_point, g)
//   CGAL::parameters::geom_traits(gt)         default: the kernel of the point type
//   CGAL::parameters::vertex_index_map(vim)   default: CGAL::get_initialized_vertex_index_map(g)
//   beltrami::cgal::parameters::scheme(s)     default: beltrami::Scheme::meyer
// Chain them starting from the scheme, e.g.
//   beltrami::cgal::parameters::scheme(beltrami::Scheme::meyer).vertex_point_map(vpm)
// or pass a CGAL parameter pack to scheme(s, np).
//
// Licence note: this header uses CGAL's BGL interface; CGAL's mesh packages are GPL, so a program
// that includes it is subject to CGAL's licence. The beltrami::cgal CMake target is kept separate.
#ifndef BELTRAMI_CGAL_HPP
#define BELTRAMI_CGAL_HPP

#include <beltrami/core.hpp>

#include <CGAL/Named_function_parameters.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/boost/graph/named_params_helper.h>
#include <CGAL/boost/graph/properties.h>

#include <boost/graph/graph_traits.hpp>

#include <string>
#include <vector>

namespace beltrami {
namespace cgal {

namespace parameters {
/// The tag of the `scheme` named parameter.
enum scheme_t { scheme_tag };

/// The discretization to use (a named parameter that chains with CGAL's).
inline CGAL::Named_function_parameters<Scheme, scheme_t> scheme(Scheme s) {
    return CGAL::Named_function_parameters<Scheme, scheme_t>(s);
}

/// The discretization, prepended to an existing CGAL parameter pack.
template <class T, class Tag, class Base>
CGAL::Named_function_parameters<Scheme, scheme_t, CGAL::Named_function_parameters<T, Tag, Base>>
scheme(Scheme s, const CGAL::Named_function_parameters<T, Tag, Base>& np) {
    return CGAL::Named_function_parameters<Scheme, scheme_t,
                                           CGAL::Named_function_parameters<T, Tag, Base>>(s, np);
}
}  // namespace parameters

namespace detail {

template <class NP>
Scheme scheme_of(const NP& np) {
    return CGAL::parameters::choose_parameter(
        CGAL::parameters::get_parameter(np, parameters::scheme_tag), Scheme::meyer);
}

/// The graph's vertices in index order, and the beltrami mesh built from it.
template <class G>
struct Indexed {
    using vertex_descriptor = typename boost::graph_traits<G>::vertex_descriptor;
    std::vector<vertex_descriptor> vertices;
    Mesh mesh;
};

template <class G, class NP>
Indexed<G> index(const G& g, const NP& np) {
    using CGAL::parameters::choose_parameter;
    using CGAL::parameters::get_parameter;
    using VPM = typename CGAL::GetVertexPointMap<G, NP>::const_type;
    using GT = typename CGAL::GetGeomTraits<G, NP>::type;
    const VPM vpm = choose_parameter(get_parameter(np, CGAL::internal_np::vertex_point),
                                     get_const_property_map(CGAL::vertex_point, g));
    const GT gt = choose_parameter<GT>(get_parameter(np, CGAL::internal_np::geom_traits));
    const auto vim = CGAL::get_initialized_vertex_index_map(g, np);

    if (!CGAL::is_triangle_mesh(g)) {
        throw Error(Status::invalid_mesh, "the graph has a face that is not a triangle");
    }
    const std::size_t n = num_vertices(g);
    std::vector<typename boost::graph_traits<G>::vertex_descriptor> verts(n);
    std::vector<double> coords(3 * n);
    auto x = gt.compute_x_3_object();
    auto y = gt.compute_y_3_object();
    auto z = gt.compute_z_3_object();
    for (auto v : vertices(g)) {
        const std::size_t i = get(vim, v);
        verts[i] = v;
        const auto& p = get(vpm, v);
        coords[3 * i] = CGAL::to_double(x(p));
        coords[3 * i + 1] = CGAL::to_double(y(p));
        coords[3 * i + 2] = CGAL::to_double(z(p));
    }
    std::vector<std::uint32_t> indices;
    indices.reserve(3 * num_faces(g));
    for (auto f : faces(g)) {
        auto h = halfedge(f, g);
        for (int k = 0; k < 3; ++k) {
            indices.push_back(std::uint32_t(get(vim, source(h, g))));
            h = next(h, g);
        }
    }
    return Indexed<G>{std::move(verts),
                      Mesh(span<const double>(coords), span<const std::uint32_t>(indices))};
}

template <class G, class NP>
using geom_traits_t = typename CGAL::GetGeomTraits<G, NP>::type;

}  // namespace detail

/// The beltrami mesh of `g` (vertex i is the vertex whose vertex_index_map value is i).
template <class G, class NP = CGAL::parameters::Default_named_parameters>
Mesh to_mesh(const G& g, const NP& np = CGAL::parameters::default_values()) {
    return detail::index(g, np).mesh;
}

/// Mean curvature H = (k1 + k2) / 2 (a FT-valued vertex map), the mean curvature normal
/// 1/2 L x (a Vector_3-valued map) and the operator's validity (a bool-valued map) from one
/// assembly of the scheme. Invalid vertices (boundary, for the interior schemes) get 0 and false.
template <class G, class VertexScalarMap, class VertexVectorMap, class VertexBoolMap,
          class NP = CGAL::parameters::Default_named_parameters>
void curvature(const G& g, VertexScalarMap mean, VertexVectorMap normal, VertexBoolMap valid,
               const NP& np = CGAL::parameters::default_values()) {
    using GT = detail::geom_traits_t<G, NP>;
    using FT = typename GT::FT;
    const GT gt = CGAL::parameters::choose_parameter<GT>(
        CGAL::parameters::get_parameter(np, CGAL::internal_np::geom_traits));
    const auto ix = detail::index(g, np);
    const Operator op = Operator::laplacian(ix.mesh, detail::scheme_of(np));
    const Curvature c = beltrami::curvature(ix.mesh, op);
    auto vec = gt.construct_vector_3_object();
    for (std::size_t i = 0; i < ix.vertices.size(); ++i) {
        put(mean, ix.vertices[i], FT(c.mean[i]));
        put(normal, ix.vertices[i],
            vec(FT(c.mean_normal[3 * i]), FT(c.mean_normal[3 * i + 1]),
                FT(c.mean_normal[3 * i + 2])));
        put(valid, ix.vertices[i], is_valid(c.status[i]));
    }
}

/// Mean curvature H = (k1 + k2) / 2 into a vertex map (0 where the scheme is undefined).
template <class G, class VertexScalarMap, class NP = CGAL::parameters::Default_named_parameters>
void mean_curvature(const G& g, VertexScalarMap mean,
                    const NP& np = CGAL::parameters::default_values()) {
    using FT = typename detail::geom_traits_t<G, NP>::FT;
    const auto ix = detail::index(g, np);
    const Operator op = Operator::laplacian(ix.mesh, detail::scheme_of(np));
    const std::size_t n = ix.vertices.size();
    std::vector<double> h(n);
    beltrami::curvature(ix.mesh, op, span<double>(h), {}, {}, {}, n);
    for (std::size_t i = 0; i < n; ++i) put(mean, ix.vertices[i], FT(h[i]));
}

/// The mean curvature normal 1/2 L x into a Vector_3-valued vertex map.
template <class G, class VertexVectorMap, class NP = CGAL::parameters::Default_named_parameters>
void mean_curvature_normals(const G& g, VertexVectorMap normal,
                            const NP& np = CGAL::parameters::default_values()) {
    using GT = detail::geom_traits_t<G, NP>;
    using FT = typename GT::FT;
    const GT gt = CGAL::parameters::choose_parameter<GT>(
        CGAL::parameters::get_parameter(np, CGAL::internal_np::geom_traits));
    const auto ix = detail::index(g, np);
    const Operator op = Operator::laplacian(ix.mesh, detail::scheme_of(np));
    const std::size_t n = ix.vertices.size();
    std::vector<double> hn(3 * n);
    beltrami::curvature(ix.mesh, op, {}, span<double>(hn), {}, {}, n);
    auto vec = gt.construct_vector_3_object();
    for (std::size_t i = 0; i < n; ++i)
        put(normal, ix.vertices[i], vec(FT(hn[3 * i]), FT(hn[3 * i + 1]), FT(hn[3 * i + 2])));
}

/// Principal curvatures k1 >= k2 (FT-valued vertex maps), their unit directions d1, d2
/// (Vector_3-valued maps; d2 = n x d1) and the fit's validity (a bool-valued map), from the
/// osculating jet on the two-ring. Invalid vertices get 0, null vectors and false. The `scheme`
/// parameter is not used (the jet is the one method).
template <class G, class VertexScalarMap, class VertexVectorMap, class VertexBoolMap,
          class NP = CGAL::parameters::Default_named_parameters>
void principal_curvatures(const G& g, VertexScalarMap k1, VertexScalarMap k2, VertexVectorMap d1,
                          VertexVectorMap d2, VertexBoolMap valid,
                          const NP& np = CGAL::parameters::default_values()) {
    using GT = detail::geom_traits_t<G, NP>;
    using FT = typename GT::FT;
    const GT gt = CGAL::parameters::choose_parameter<GT>(
        CGAL::parameters::get_parameter(np, CGAL::internal_np::geom_traits));
    const auto ix = detail::index(g, np);
    const PrincipalCurvatures p = beltrami::principal_curvatures(ix.mesh);
    auto vec = gt.construct_vector_3_object();
    for (std::size_t i = 0; i < ix.vertices.size(); ++i) {
        const auto v = ix.vertices[i];
        put(k1, v, FT(p.k1[i]));
        put(k2, v, FT(p.k2[i]));
        put(d1, v, vec(FT(p.d1[3 * i]), FT(p.d1[3 * i + 1]), FT(p.d1[3 * i + 2])));
        put(d2, v, vec(FT(p.d2[3 * i]), FT(p.d2[3 * i + 1]), FT(p.d2[3 * i + 2])));
        put(valid, v, is_valid(p.status[i]));
    }
}

/// The operator of the scheme named in `np`, assembled on `g`.
template <class G, class NP = CGAL::parameters::Default_named_parameters>
Operator laplacian(const G& g, const NP& np = CGAL::parameters::default_values()) {
    return Operator::laplacian(detail::index(g, np).mesh, detail::scheme_of(np));
}

/// `out = L in` for scalar vertex maps, with an operator from `laplacian(g, np)` (or any N x N
/// operator of this graph's mesh, vertex order as given by the vertex index map).
template <class G, class InMap, class OutMap, class NP = CGAL::parameters::Default_named_parameters>
void apply(const G& g, const Operator& op, InMap in, OutMap out,
           const NP& np = CGAL::parameters::default_values()) {
    using Out = typename boost::property_traits<OutMap>::value_type;
    const auto vim = CGAL::get_initialized_vertex_index_map(g, np);
    const std::size_t n = num_vertices(g);
    std::vector<typename boost::graph_traits<G>::vertex_descriptor> verts(n);
    std::vector<double> f(n), lf(n);
    for (auto v : vertices(g)) {
        const std::size_t i = get(vim, v);
        verts[i] = v;
        f[i] = CGAL::to_double(get(in, v));
    }
    op.apply(span<const double>(f), span<double>(lf));
    for (std::size_t i = 0; i < n; ++i) put(out, verts[i], Out(lf[i]));
}

}  // namespace cgal
}  // namespace beltrami

#endif  // BELTRAMI_CGAL_HPP
