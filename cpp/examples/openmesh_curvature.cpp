// Mean curvature of an OpenMesh mesh into vertex properties (see beltrami/openmesh.hpp).
#include <beltrami/openmesh.hpp>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <cstdio>

using Mesh = OpenMesh::TriMesh_ArrayKernelT<>;

int main() {
    Mesh mesh;  // a tetrahedron; read one with OpenMesh::IO::read_mesh(mesh, path) instead
    Mesh::VertexHandle v[4] = {mesh.add_vertex({1, 1, 1}), mesh.add_vertex({1, -1, -1}),
                               mesh.add_vertex({-1, 1, -1}), mesh.add_vertex({-1, -1, 1})};
    mesh.add_face(v[0], v[1], v[2]), mesh.add_face(v[0], v[3], v[1]);
    mesh.add_face(v[0], v[2], v[3]), mesh.add_face(v[1], v[3], v[2]);

    beltrami::openmesh::curvature(mesh, beltrami::Scheme::meyer);  // throws beltrami::Error

    OpenMesh::VPropHandleT<double> h;
    mesh.get_property_handle(h, "v:mean_curvature");
    for (auto vh : mesh.vertices()) std::printf("H(%d) = %.6f\n", vh.idx(), mesh.property(h, vh));
    return 0;
}
