// Mean curvature of a CGAL::Surface_mesh into a property map (see beltrami/cgal.hpp).
#include <beltrami/cgal.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/generators.h>
#include <cstdio>

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

int main() {
    Mesh mesh;  // an icosahedron of radius 2; read one with CGAL::IO::read_polygon_mesh instead
    CGAL::make_icosahedron(mesh, K::Point_3(0, 0, 0), 2.0);

    auto h = mesh.add_property_map<Mesh::Vertex_index, double>("v:mean_curvature", 0.0).first;
    auto n = mesh.add_property_map<Mesh::Vertex_index, K::Vector_3>("v:mean_curvature_normal").first;
    auto ok = mesh.add_property_map<Mesh::Vertex_index, bool>("v:lbo_valid", false).first;
    beltrami::cgal::curvature(mesh, h, n, ok, beltrami::cgal::parameters::scheme(beltrami::Scheme::meyer));

    for (auto v : mesh.vertices()) std::printf("H(%u) = %.6f valid %d\n", unsigned(v), h[v], int(ok[v]));
    return 0;
}
