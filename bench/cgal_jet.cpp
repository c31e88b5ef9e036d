// CGAL's Monge_via_jet_fitting at every vertex of an OFF mesh, for scripts/compare-curvature.
//
//   cgal_jet MESH.off OUT_PREFIX
//
// For each jet degree d = 2, 3, 4 and k = 2, 3 rings it fits the k-ring (grown until it holds the
// (d+1)(d+2)/2 points the fit needs, as CGAL's Mesh_estimation example does) with a Monge degree
// of 2, orients the Monge normal along the mesh's vertex normal, and writes
// OUT_PREFIX.cgal-d<d>-r<k>.csv with vertex,valid,H,K,k1,k2,d1x,d1y,d1z in beltrami's sign
// convention (positive on a sphere with outward normals: CGAL's k's with the sign flipped). It prints
// one line "cgal-d<d>-r<k>,<seconds>" per setting (the fitting loop only, not the file I/O).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Monge_via_jet_fitting.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Surface_mesh.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
using V = Mesh::Vertex_index;
using Fitting = CGAL::Monge_via_jet_fitting<K>;

// Vertices within `rings` edges of v, grown while fewer than `min_points` (v included).
static void gather(const Mesh& mesh, V v, unsigned rings, std::size_t min_points,
                   std::vector<int>& mark, int stamp, std::vector<V>& out) {
    out.clear();
    out.push_back(v);
    mark[v] = stamp;
    std::size_t begin = 0;
    for (unsigned r = 0; r < rings || out.size() < min_points; ++r) {
        std::size_t end = out.size();
        if (begin == end) break;
        for (std::size_t k = begin; k < end; ++k)
            for (V w : CGAL::vertices_around_target(mesh.halfedge(out[k]), mesh))
                if (mark[w] != stamp) {
                    mark[w] = stamp;
                    out.push_back(w);
                }
        begin = end;
    }
}

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: cgal_jet MESH.off OUT_PREFIX\n");
        return 2;
    }
    Mesh mesh;
    std::ifstream in(argv[1]);
    if (!(in >> mesh)) {
        std::fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    auto normals = mesh.add_property_map<V, K::Vector_3>("v:normal").first;
    CGAL::Polygon_mesh_processing::compute_vertex_normals(mesh, normals);
    std::vector<int> mark(mesh.number_of_vertices(), -1);
    std::vector<V> ring;
    std::vector<K::Point_3> points;
    int stamp = 0;
    for (unsigned degree = 2; degree <= 4; ++degree) {
        for (unsigned rings = 2; rings <= 3; ++rings) {
            std::size_t need = (degree + 1) * (degree + 2) / 2;
            std::size_t n = mesh.number_of_vertices();
            std::vector<double> k1(n, 0), k2(n, 0);
            std::vector<K::Vector_3> d1(n, K::Vector_3(0, 0, 0));
            std::vector<char> valid(n, 0);
            auto t0 = std::chrono::steady_clock::now();
            for (V v : mesh.vertices()) {
                gather(mesh, v, rings, need, mark, stamp++, ring);
                if (ring.size() < need) continue;
                points.clear();
                for (V w : ring) points.push_back(mesh.point(w));
                Fitting fitting;
                Fitting::Monge_form monge = fitting(points.begin(), points.end(), degree, 2);
                monge.comply_wrt_given_normal(normals[v]);
                // CGAL: z = ½(k_max x² + k_min y²) along the (outward) normal, so a sphere has
                // negative k's; beltrami's k₁ = −k_min along CGAL's minimal direction.
                k1[v] = -monge.principal_curvatures(1);
                k2[v] = -monge.principal_curvatures(0);
                d1[v] = monge.minimal_principal_direction();
                valid[v] = 1;
            }
            double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            char name[64];
            std::snprintf(name, sizeof name, "cgal-d%u-r%u", degree, rings);
            std::printf("%s,%.9g\n", name, seconds);
            std::string path = std::string(argv[2]) + "." + name + ".csv";
            FILE* out = std::fopen(path.c_str(), "w");
            if (!out) return 1;
            std::fprintf(out, "vertex,valid,H,K,k1,k2,d1x,d1y,d1z\n");
            for (std::size_t i = 0; i < n; ++i)
                std::fprintf(out, "%zu,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", i, valid[i],
                             0.5 * (k1[i] + k2[i]), k1[i] * k2[i], k1[i], k2[i], d1[i].x(), d1[i].y(),
                             d1[i].z());
            std::fclose(out);
        }
    }
    return 0;
}
