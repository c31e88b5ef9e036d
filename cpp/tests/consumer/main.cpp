// Links against an installed beltrami: core, OpenMesh and CGAL adapters agree on a tetrahedron.
#include <beltrami/cgal.hpp>
#include <beltrami/openmesh.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <cmath>
#include <cstdio>

int main() {
    using K = CGAL::Exact_predicates_inexact_constructions_kernel;
    CGAL::Surface_mesh<K::Point_3> sm;
    OpenMesh::TriMesh_ArrayKernelT<> om;
    const double p[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    const int f[4][3] = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
    for (auto& q : p) {
        sm.add_vertex(K::Point_3(q[0], q[1], q[2]));
        om.add_vertex(OpenMesh::Vec3f(float(q[0]), float(q[1]), float(q[2])));
    }
    for (auto& t : f) {
        sm.add_face(CGAL::SM_Vertex_index(t[0]), CGAL::SM_Vertex_index(t[1]), CGAL::SM_Vertex_index(t[2]));
        om.add_face(OpenMesh::VertexHandle(t[0]), OpenMesh::VertexHandle(t[1]), OpenMesh::VertexHandle(t[2]));
    }
    auto h = sm.add_property_map<CGAL::SM_Vertex_index, double>("v:h", 0.0).first;
    beltrami::cgal::mean_curvature(sm, h);
    beltrami::openmesh::curvature(om);
    OpenMesh::VPropHandleT<double> oh;
    om.get_property_handle(oh, "v:mean_curvature");
    for (int i = 0; i < 4; ++i) {
        const double a = h[CGAL::SM_Vertex_index(i)], b = om.property(oh, OpenMesh::VertexHandle(i));
        if (!(a > 0) || std::fabs(a - b) > 1e-12 * a) {
            std::fprintf(stderr, "vertex %d: CGAL %.17g vs OpenMesh %.17g\n", i, a, b);
            return 1;
        }
    }
    std::printf("consumer: beltrami %s linked; H = %.6f at every vertex\n", beltrami::version().c_str(), h[CGAL::SM_Vertex_index(0)]);
    return 0;
}
