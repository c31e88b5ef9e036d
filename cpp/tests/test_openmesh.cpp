// beltrami::openmesh against the C ABI on the same arrays, and beltrami's one-rings and boundary
// flags against OpenMesh's own halfedge structure.
#include <beltrami/openmesh.hpp>

#include "common.hpp"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <cstring>

namespace {

// Float points on purpose: the adapter must work for any Traits.
struct FloatTraits : OpenMesh::DefaultTraits {};
struct DoubleTraits : OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};

template <class M>
M build(const test::Soup& s) {
    M m;
    std::vector<typename M::VertexHandle> vh;
    for (std::size_t i = 0; i < s.nv(); ++i)
        vh.push_back(m.add_vertex(typename M::Point(s.coords[3 * i], s.coords[3 * i + 1], s.coords[3 * i + 2])));
    for (std::size_t f = 0; f < s.nf(); ++f) m.add_face(vh[s.tris[3 * f]], vh[s.tris[3 * f + 1]], vh[s.tris[3 * f + 2]]);
    return m;
}

template <class M>
void run(const char* name, const test::Soup& s, beltrami::Scheme scheme) {
    M mesh = build<M>(s);
    const std::size_t n = mesh.n_vertices();
    CHECK(n == s.nv() && mesh.n_faces() == s.nf(), "%s: OpenMesh rejected faces", name);
    // The reference sees exactly the coordinates OpenMesh stores (float traits round them).
    test::Soup stored = s;
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) stored.coords[3 * i + c] = double(mesh.point(typename M::VertexHandle(int(i)))[c]);
    const std::vector<double> f = test::field(stored);
    const test::Reference ref = test::reference(stored, static_cast<beltrami_scheme>(scheme), f);

    beltrami::openmesh::curvature(mesh, scheme);
    OpenMesh::VPropHandleT<double> ph;
    OpenMesh::VPropHandleT<OpenMesh::Vec3d> pn;
    OpenMesh::VPropHandleT<bool> pv;
    CHECK(mesh.get_property_handle(ph, "v:mean_curvature"), "%s: no v:mean_curvature", name);
    CHECK(mesh.get_property_handle(pn, "v:mean_curvature_normal"), "%s: no v:mean_curvature_normal", name);
    CHECK(mesh.get_property_handle(pv, "v:lbo_valid"), "%s: no v:lbo_valid", name);

    OpenMesh::VPropHandleT<double> pf;
    mesh.add_property(pf, "v:f");
    for (std::size_t i = 0; i < n; ++i) mesh.property(pf, typename M::VertexHandle(int(i))) = f[i];
    const beltrami::Mesh bm = beltrami::openmesh::to_mesh(mesh);
    const beltrami::Operator op = beltrami::Operator::laplacian(bm, scheme);
    beltrami::openmesh::apply(mesh, op, "v:f", "v:lf");
    OpenMesh::VPropHandleT<double> plf;
    CHECK(mesh.get_property_handle(plf, "v:lf"), "%s: no v:lf", name);

    std::size_t valid = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const typename M::VertexHandle v{int(i)};
        CHECK(test::close(mesh.property(ph, v), ref.mean[i]), "%s: H[%zu] %.17g vs %.17g", name, i, mesh.property(ph, v), ref.mean[i]);
        for (int k = 0; k < 3; ++k)
            CHECK(test::close(mesh.property(pn, v)[k], ref.normal[3 * i + k]), "%s: Hn[%zu]", name, i);
        CHECK(mesh.property(pv, v) == (ref.status[i] < 16), "%s: valid[%zu]", name, i);
        CHECK(test::close(mesh.property(plf, v), ref.lf[i]), "%s: Lf[%zu]", name, i);
        valid += mesh.property(pv, v);

        // Boundary flags are OpenMesh's.
        CHECK(bool(ref.boundary[i]) == mesh.is_boundary(v), "%s: boundary flag of %zu", name, i);
        // One-ring order: ring[k] -> ring[k+1] is a counter-clockwise rotation of the outgoing
        // halfedge around v, and at the boundary the fan runs from the halfedge whose opposite is
        // a boundary halfedge to the boundary halfedge itself.
        const std::uint32_t* r = ref.ring.data() + ref.offsets[i];
        const std::size_t len = ref.offsets[i + 1] - ref.offsets[i];
        CHECK(len == mesh.valence(v), "%s: valence of %zu", name, i);
        auto out = [&](std::uint32_t j) { return mesh.find_halfedge(v, typename M::VertexHandle(int(j))); };
        for (std::size_t k = 0; k + 1 < len || (!mesh.is_boundary(v) && k < len); ++k) {
            const auto h = out(r[k]);
            CHECK(h.is_valid(), "%s: no halfedge %zu->%u", name, i, r[k]);
            CHECK(mesh.to_vertex_handle(mesh.ccw_rotated_halfedge_handle(h)).idx() == int(r[(k + 1) % len]),
                  "%s: ring of %zu out of order at %zu", name, i, k);
        }
        if (mesh.is_boundary(v) && len > 0) {
            CHECK(mesh.is_boundary(mesh.opposite_halfedge_handle(out(r[0]))), "%s: fan of %zu starts inside", name, i);
            CHECK(mesh.is_boundary(out(r[len - 1])), "%s: fan of %zu ends inside", name, i);
        }
    }
    CHECK(valid > n / 2, "%s: only %zu of %zu rows valid", name, valid, n);

    // Gradient of a property into a Vec3d property, or a clear exception while it is unavailable.
    try {
        beltrami::openmesh::gradient(mesh, beltrami::Gradient::averaged, "v:f", "v:grad_f");
        OpenMesh::VPropHandleT<OpenMesh::Vec3d> pg;
        CHECK(mesh.get_property_handle(pg, "v:grad_f"), "%s: no v:grad_f", name);
        const beltrami::Operator g = beltrami::Operator::gradient(bm, beltrami::Gradient::averaged);
        std::vector<double> want(3 * n);
        g.apply(beltrami::span<const double>(f), beltrami::span<double>(want));
        for (std::size_t i = 0; i < n; ++i)
            for (int k = 0; k < 3; ++k)
                CHECK(test::close(mesh.property(pg, typename M::VertexHandle(int(i)))[k], want[3 * i + k]), "%s: grad[%zu]", name, i);
    } catch (const beltrami::Error& e) {
        CHECK(e.status() == beltrami::Status::unsupported, "%s: gradient failed: %s", name, e.what());
        std::printf("%s: gradient not available yet (%s)\n", name, e.what());
    }

    // A missing input property is an exception naming it.
    try {
        beltrami::openmesh::apply(mesh, op, "v:nothing", "v:out");
        CHECK(false, "%s: no exception for a missing property", name);
    } catch (const beltrami::Error& e) {
        CHECK(std::strstr(e.what(), "v:nothing") != nullptr, "%s: message '%s'", name, e.what());
    }
}

/// principal_curvatures() writes v:k1, v:k2, v:d1, v:d2 and v:principal_valid equal to the C ABI's;
/// on the cylinder of radius r, k1 = 1/r and k2 = 0 away from the rims.
void principal(const char* name, const test::Soup& s, double cylinder_r, double cylinder_h) {
    using M = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;
    M mesh = build<M>(s);
    const test::PrincipalReference ref = test::principal_reference(s);
    beltrami::openmesh::principal_curvatures(mesh);
    OpenMesh::VPropHandleT<double> pk1, pk2;
    OpenMesh::VPropHandleT<OpenMesh::Vec3d> pd1, pd2;
    OpenMesh::VPropHandleT<bool> pv;
    CHECK(mesh.get_property_handle(pk1, "v:k1") && mesh.get_property_handle(pk2, "v:k2") &&
              mesh.get_property_handle(pd1, "v:d1") && mesh.get_property_handle(pd2, "v:d2") &&
              mesh.get_property_handle(pv, "v:principal_valid"),
          "%s: properties missing", name);
    double e1 = 0.0, e2 = 0.0;
    for (std::size_t i = 0; i < s.nv(); ++i) {
        const M::VertexHandle v{int(i)};
        CHECK(mesh.property(pk1, v) == ref.k1[i] && mesh.property(pk2, v) == ref.k2[i], "%s: k at %zu", name, i);
        for (int k = 0; k < 3; ++k)
            CHECK(mesh.property(pd1, v)[k] == ref.d1[3 * i + k] && mesh.property(pd2, v)[k] == ref.d2[3 * i + k],
                  "%s: d at %zu", name, i);
        CHECK(mesh.property(pv, v) == (ref.status[i] < 16), "%s: valid at %zu", name, i);
        if (cylinder_r > 0 && test::away_from_rims(s, i, cylinder_h, 0.5)) {
            e1 = std::fmax(e1, std::fabs(mesh.property(pk1, v) * cylinder_r - 1.0));
            e2 = std::fmax(e2, std::fabs(mesh.property(pk2, v) * cylinder_r));
        }
    }
    if (cylinder_r > 0) {
        std::printf("%s: max |k1 r - 1| = %.2e, max |k2 r| = %.2e\n", name, e1, e2);
        CHECK(e1 < 1e-2 && e2 < 1e-2, "%s: %g %g", name, e1, e2);
    }
}

}  // namespace

int main() {
    using DMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;
    using FMesh = OpenMesh::TriMesh_ArrayKernelT<FloatTraits>;
    const test::Soup sphere = test::octasphere(2.0, 3, 0.05);
    const test::Soup cap = test::paraboloid(12);
    run<DMesh>("double sphere meyer", sphere, beltrami::Scheme::meyer);
    run<DMesh>("double sphere desbrun", sphere, beltrami::Scheme::desbrun);
    run<DMesh>("double cap meyer", cap, beltrami::Scheme::meyer);
    run<FMesh>("float cap mayer", cap, beltrami::Scheme::mayer);
    run<FMesh>("float sphere umbrella-uniform", sphere, beltrami::Scheme::umbrella_uniform);

    principal("principal sphere", sphere, 0.0, 0.0);
    principal("principal cylinder", test::cylinder(0.8, 3.0, 40, 40), 0.8, 3.0);

    return test::finish("test_openmesh");
}
