// beltrami::cgal on CGAL::Surface_mesh and CGAL::Polyhedron_3 against the C ABI on the same
// arrays; named parameters (scheme, vertex_point_map, geom_traits) change what they should.
#include <beltrami/cgal.hpp>

#include "common.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/generators.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/boost/graph/iterator.h>
#include <CGAL/property_map.h>

#include <boost/property_map/property_map.hpp>

#include <cstring>
#include <map>
#include <unordered_map>

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Vector = K::Vector_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Polyhedron = CGAL::Polyhedron_3<K>;

template <class G>
G build(const test::Soup& s) {
    G g;
    using vd = typename boost::graph_traits<G>::vertex_descriptor;
    std::vector<vd> vs;
    for (std::size_t i = 0; i < s.nv(); ++i) {
        vd v = add_vertex(g);
        put(CGAL::get(CGAL::vertex_point, g), v, Point(s.coords[3 * i], s.coords[3 * i + 1], s.coords[3 * i + 2]));
        vs.push_back(v);
    }
    for (std::size_t f = 0; f < s.nf(); ++f) {
        std::vector<vd> tri = {vs[s.tris[3 * f]], vs[s.tris[3 * f + 1]], vs[s.tris[3 * f + 2]]};
        CGAL::Euler::add_face(tri, g);
    }
    return g;
}

/// Each vertex's index in the soup, found by its point (independent of any index map).
template <class G>
std::map<typename boost::graph_traits<G>::vertex_descriptor, std::size_t> soup_index(const G& g, const test::Soup& s) {
    std::map<std::array<double, 3>, std::size_t> by_point;
    for (std::size_t i = 0; i < s.nv(); ++i) by_point[{s.coords[3 * i], s.coords[3 * i + 1], s.coords[3 * i + 2]}] = i;
    std::map<typename boost::graph_traits<G>::vertex_descriptor, std::size_t> out;
    for (auto v : vertices(g)) {
        const Point& p = get(CGAL::vertex_point, g, v);
        out[v] = by_point.at({p.x(), p.y(), p.z()});
    }
    return out;
}

template <class G>
void run(const char* name, const test::Soup& s) {
    using vd = typename boost::graph_traits<G>::vertex_descriptor;
    const G g = build<G>(s);
    CHECK(num_vertices(g) == s.nv() && num_faces(g) == s.nf(), "%s: construction", name);
    const auto idx = soup_index(g, s);
    const std::vector<double> f = test::field(s);

    for (auto scheme : {beltrami::Scheme::meyer, beltrami::Scheme::desbrun, beltrami::Scheme::polthier}) {
        const test::Reference ref = test::reference(s, static_cast<beltrami_scheme>(scheme), f);
        std::map<vd, double> h, lf, in;
        std::map<vd, Vector> hn;
        std::map<vd, bool> ok;
        const auto np = beltrami::cgal::parameters::scheme(scheme);
        beltrami::cgal::curvature(g, boost::make_assoc_property_map(h), boost::make_assoc_property_map(hn),
                                  boost::make_assoc_property_map(ok), np);
        std::map<vd, double> h_only;
        beltrami::cgal::mean_curvature(g, boost::make_assoc_property_map(h_only), np);
        std::map<vd, Vector> hn_only;
        beltrami::cgal::mean_curvature_normals(g, boost::make_assoc_property_map(hn_only), np);
        for (auto v : vertices(g)) in[v] = f[idx.at(v)];
        const beltrami::Operator op = beltrami::cgal::laplacian(g, np);
        beltrami::cgal::apply(g, op, boost::make_assoc_property_map(in), boost::make_assoc_property_map(lf));
        for (auto v : vertices(g)) {
            const std::size_t i = idx.at(v);
            CHECK(test::close(h[v], ref.mean[i]), "%s: H at %zu: %.17g vs %.17g", name, i, h[v], ref.mean[i]);
            CHECK(h_only[v] == h[v], "%s: mean_curvature vs curvature at %zu", name, i);
            CHECK(test::close(hn[v].x(), ref.normal[3 * i]) && test::close(hn[v].y(), ref.normal[3 * i + 1]) &&
                      test::close(hn[v].z(), ref.normal[3 * i + 2]),
                  "%s: Hn at %zu", name, i);
            CHECK(hn_only[v] == hn[v], "%s: mean_curvature_normals vs curvature at %zu", name, i);
            CHECK(ok[v] == (ref.status[i] < 16), "%s: validity at %zu", name, i);
            CHECK(test::close(lf[v], ref.lf[i]), "%s: Lf at %zu", name, i);
        }
    }

    // vertex_point_map: the same graph scaled by 4 through a point map has H / 4 (and the graph's
    // own points are untouched). geom_traits is passed explicitly along the way.
    std::map<vd, Point> scaled;
    for (auto v : vertices(g)) {
        const Point& p = get(CGAL::vertex_point, g, v);
        scaled[v] = Point(4 * p.x(), 4 * p.y(), 4 * p.z());
    }
    std::map<vd, double> h1, h4;
    beltrami::cgal::mean_curvature(g, boost::make_assoc_property_map(h1));
    beltrami::cgal::mean_curvature(g, boost::make_assoc_property_map(h4),
                                   beltrami::cgal::parameters::scheme(beltrami::Scheme::meyer)
                                       .vertex_point_map(boost::make_assoc_property_map(scaled))
                                       .geom_traits(K()));
    for (auto v : vertices(g)) CHECK(test::close(4 * h4[v], h1[v], 1e-12), "%s: scaling through vertex_point_map", name);
}

/// principal_curvatures() through vertex maps equals the C ABI's; on the cylinder of radius r,
/// k1 = 1/r, k2 = 0 away from the rims, d1 round the axis and d2 along it.
template <class G>
void principal(const char* name, const test::Soup& s, double r, double h) {
    using vd = typename boost::graph_traits<G>::vertex_descriptor;
    const G g = build<G>(s);
    const auto idx = soup_index(g, s);
    const test::PrincipalReference ref = test::principal_reference(s);
    std::map<vd, double> k1, k2;
    std::map<vd, Vector> d1, d2;
    std::map<vd, bool> ok;
    beltrami::cgal::principal_curvatures(g, boost::make_assoc_property_map(k1), boost::make_assoc_property_map(k2),
                                         boost::make_assoc_property_map(d1), boost::make_assoc_property_map(d2),
                                         boost::make_assoc_property_map(ok));
    double e1 = 0.0, e2 = 0.0, axial = 0.0;
    for (auto v : vertices(g)) {
        const std::size_t i = idx.at(v);
        CHECK(k1[v] == ref.k1[i] && k2[v] == ref.k2[i], "%s: k at %zu", name, i);
        CHECK(d1[v] == Vector(ref.d1[3 * i], ref.d1[3 * i + 1], ref.d1[3 * i + 2]) &&
                  d2[v] == Vector(ref.d2[3 * i], ref.d2[3 * i + 1], ref.d2[3 * i + 2]),
              "%s: d at %zu", name, i);
        CHECK(ok[v] == (ref.status[i] < 16), "%s: valid at %zu", name, i);
        if (test::away_from_rims(s, i, h, 0.5)) {
            e1 = std::fmax(e1, std::fabs(k1[v] * r - 1.0));
            e2 = std::fmax(e2, std::fabs(k2[v] * r));
            axial = std::fmax(axial, std::fmax(std::fabs(d1[v].z()), 1.0 - std::fabs(d2[v].z())));
        }
    }
    std::printf("%s: max |k1 r - 1| = %.2e, max |k2 r| = %.2e, direction error %.2e\n", name, e1, e2, axial);
    CHECK(e1 < 1e-2 && e2 < 1e-2 && axial < 1e-3, "%s: %g %g %g", name, e1, e2, axial);
}

}  // namespace

int main() {
    const test::Soup sphere = test::octasphere(1.0, 3, 0.05);
    const test::Soup cap = test::paraboloid(10);
    run<SurfaceMesh>("Surface_mesh sphere", sphere);
    run<SurfaceMesh>("Surface_mesh cap", cap);
    run<Polyhedron>("Polyhedron_3 sphere", sphere);
    run<Polyhedron>("Polyhedron_3 cap", cap);

    const test::Soup cyl = test::cylinder(0.8, 3.0, 40, 40);
    principal<SurfaceMesh>("Surface_mesh cylinder", cyl, 0.8, 3.0);
    principal<Polyhedron>("Polyhedron_3 cylinder", cyl, 0.8, 3.0);

    // A quad is refused with a message, not read as a triangle.
    SurfaceMesh quad;
    auto a = quad.add_vertex(Point(0, 0, 0)), b = quad.add_vertex(Point(1, 0, 0)), c = quad.add_vertex(Point(1, 1, 0)),
         d = quad.add_vertex(Point(0, 1, 0));
    quad.add_face(a, b, c, d);
    try {
        std::map<SurfaceMesh::Vertex_index, double> h;
        beltrami::cgal::mean_curvature(quad, boost::make_assoc_property_map(h));
        CHECK(false, "no exception for a quad");
    } catch (const beltrami::Error& e) {
        CHECK(e.status() == beltrami::Status::invalid_mesh, "status %d", int(e.status()));
        CHECK(std::strstr(e.what(), "triangle") != nullptr, "message '%s'", e.what());
    }
    return test::finish("test_cgal");
}
