/* C smoke test of the beltrami C ABI: built with -std=c11 -Wall -Wextra -Werror against
 * include/beltrami.h and the shared library, run under AddressSanitizer by scripts/test-cpp.
 *
 * Checks real numbers, not just that calls return: on an octahedron subdivided onto a sphere of
 * radius r, Meyer's operator gives H = 1/r within the discretization error and L 1 = 0; the
 * one-rings are consistent with the faces; bad arguments give the documented statuses. */
#include "beltrami.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define CHECK(cond, ...)                                                                     \
    do {                                                                                     \
        if (!(cond)) {                                                                       \
            fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond);                  \
            fprintf(stderr, __VA_ARGS__);                                                    \
            fprintf(stderr, " [last error: %s]\n", beltrami_last_error_message());          \
            failures++;                                                                      \
        }                                                                                    \
    } while (0)

#define CHECK_STATUS(call, want)                                                             \
    do {                                                                                     \
        beltrami_status got_ = (call);                                                       \
        CHECK(got_ == (want), "%s returned %d, expected %d", #call, (int)got_, (int)(want)); \
    } while (0)

typedef struct {
    double *pos;
    uint32_t *tri;
    size_t nv, nf;
} soup;

/* The octahedron subdivided `levels` times at edge midpoints, every vertex pushed onto the sphere. */
static soup octasphere(double r, int levels) {
    static const double p0[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    static const uint32_t f0[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    soup s;
    s.nv = 6;
    s.nf = 8;
    s.pos = malloc(sizeof(double) * 3 * s.nv);
    s.tri = malloc(sizeof(uint32_t) * 3 * s.nf);
    memcpy(s.pos, p0, sizeof p0);
    memcpy(s.tri, f0, sizeof f0);
    for (int l = 0; l < levels; l++) {
        size_t nv = s.nv, ne = s.nv + s.nf - 2; /* Euler: V - E + F = 2 */
        uint32_t *mid = malloc(sizeof(uint32_t) * nv * nv);
        for (size_t i = 0; i < nv * nv; i++) mid[i] = UINT32_MAX;
        double *pos = malloc(sizeof(double) * 3 * (nv + ne));
        uint32_t *tri = malloc(sizeof(uint32_t) * 12 * s.nf);
        memcpy(pos, s.pos, sizeof(double) * 3 * nv);
        size_t next = nv;
        for (size_t f = 0; f < s.nf; f++) {
            uint32_t v[3], m[3];
            for (int k = 0; k < 3; k++) v[k] = s.tri[3 * f + k];
            for (int k = 0; k < 3; k++) {
                uint32_t a = v[k], b = v[(k + 1) % 3];
                uint32_t *slot = &mid[(a < b ? a : b) * nv + (a < b ? b : a)];
                if (*slot == UINT32_MAX) {
                    for (int c = 0; c < 3; c++) pos[3 * next + c] = 0.5 * (s.pos[3 * a + c] + s.pos[3 * b + c]);
                    *slot = (uint32_t)next++;
                }
                m[k] = *slot;
            }
            const uint32_t sub[4][3] = {{v[0], m[0], m[2]}, {m[0], v[1], m[1]}, {m[2], m[1], v[2]}, {m[0], m[1], m[2]}};
            memcpy(tri + 12 * f, sub, sizeof sub);
        }
        free(mid);
        free(s.pos);
        free(s.tri);
        s.pos = pos;
        s.tri = tri;
        s.nv = next;
        s.nf *= 4;
    }
    for (size_t i = 0; i < s.nv; i++) {
        double *p = s.pos + 3 * i;
        double len = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        for (int c = 0; c < 3; c++) p[c] *= r / len;
    }
    return s;
}

static void test_version(void) {
    char want[64];
    snprintf(want, sizeof want, "%d.%d.%d", BELTRAMI_VERSION_MAJOR, BELTRAMI_VERSION_MINOR,
             BELTRAMI_VERSION_PATCH);
    CHECK(strcmp(beltrami_version_string(), want) == 0, "version %s vs macros %s",
          beltrami_version_string(), want);
}

static void test_errors(void) {
    const double coords[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint32_t bad[3] = {0, 1, 7};
    beltrami_mesh *mesh = (beltrami_mesh *)&failures; /* a sentinel that must survive */
    CHECK_STATUS(beltrami_mesh_new(coords, 9, bad, 3, &mesh), BELTRAMI_INVALID_MESH);
    CHECK(strstr(beltrami_last_error_message(), "face 0 refers to vertex 7") != NULL, "message");
    CHECK(mesh == (beltrami_mesh *)&failures, "out-pointer written on failure");
    CHECK_STATUS(beltrami_mesh_new(coords, 8, bad, 3, &mesh), BELTRAMI_INVALID_LENGTH);
    CHECK_STATUS(beltrami_mesh_new(NULL, 9, bad, 3, &mesh), BELTRAMI_NULL_ARGUMENT);
    CHECK_STATUS(beltrami_mesh_new(coords, 9, bad, 3, NULL), BELTRAMI_NULL_ARGUMENT);
    beltrami_mesh_free(NULL);
    beltrami_operator_free(NULL);

    beltrami_scheme scheme = BELTRAMI_SCHEME_AUTO;
    CHECK_STATUS(beltrami_scheme_from_name("fitting-2ring", &scheme), BELTRAMI_OK);
    CHECK(scheme == BELTRAMI_SCHEME_FITTING_2RING, "scheme %d", (int)scheme);
    CHECK(strcmp(beltrami_last_error_message(), "") == 0, "message cleared on success");
    CHECK_STATUS(beltrami_scheme_from_name("no-such-scheme", &scheme), BELTRAMI_INVALID_OPTION);
    CHECK(scheme == BELTRAMI_SCHEME_FITTING_2RING, "out written on failure");
}

static void test_sphere(void) {
    const double r = 2.5;
    soup s = octasphere(r, 4);
    beltrami_mesh *mesh = NULL;
    CHECK_STATUS(beltrami_mesh_new(s.pos, 3 * s.nv, s.tri, 3 * s.nf, &mesh), BELTRAMI_OK);
    if (!mesh) return;
    size_t nv = 0, nf = 0;
    CHECK_STATUS(beltrami_mesh_vertex_count(mesh, &nv), BELTRAMI_OK);
    CHECK_STATUS(beltrami_mesh_face_count(mesh, &nf), BELTRAMI_OK);
    CHECK(nv == s.nv && nf == s.nf, "counts %zu %zu", nv, nf);

    beltrami_operator *op = NULL;
    CHECK_STATUS(beltrami_operator_new(mesh, BELTRAMI_SCHEME_MEYER, 0.0, &op), BELTRAMI_OK);
    double *h = malloc(sizeof(double) * nv);
    double *hn = malloc(sizeof(double) * 3 * nv);
    uint8_t *status = malloc(nv);
    CHECK_STATUS(beltrami_curvature(mesh, op, h, hn, NULL, status, nv), BELTRAMI_OK);
    double worst = 0.0, mean = 0.0;
    for (size_t i = 0; i < nv; i++) {
        CHECK(status[i] < 16, "vertex %zu status %u", i, status[i]);
        double e = fabs(h[i] * r - 1.0);
        worst = e > worst ? e : worst;
        mean += e / (double)nv;
        /* The mean curvature normal points inward on a sphere: <hn, p> < 0, |hn| = |H|. */
        const double *p = s.pos + 3 * i, *v = hn + 3 * i;
        double dot = v[0] * p[0] + v[1] * p[1] + v[2] * p[2];
        CHECK(dot < 0, "vertex %zu: mean curvature normal points outward", i);
        CHECK(fabs(sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) - fabs(h[i])) <= 1e-12 * fabs(h[i]),
              "vertex %zu: |Hn| != |H|", i);
    }
    printf("octasphere r=%.2f, %zu vertices: |H r - 1| mean %.2e, max %.2e\n", r, nv, mean, worst);
    /* Four subdivisions (h ~ r/16): the error is O(h^2) on this symmetric mesh, ~2e-5 here. */
    CHECK(mean < 1e-3, "mean relative error %.3e", mean);
    CHECK(worst < 1e-3, "max relative error %.3e", worst);

    /* L 1 = 0 up to rounding. */
    double *ones = malloc(sizeof(double) * nv), *l1 = malloc(sizeof(double) * nv);
    for (size_t i = 0; i < nv; i++) ones[i] = 1.0;
    CHECK_STATUS(beltrami_operator_apply(op, ones, nv, l1, nv), BELTRAMI_OK);
    /* CSR by the two-call rule: NULL buffers give the shape, then buffers of those sizes. */
    size_t rows = 0, cols = 0, nnz = 0;
    CHECK_STATUS(beltrami_operator_csr(op, NULL, 0, NULL, 0, NULL, 0, &rows, &cols, &nnz), BELTRAMI_OK);
    CHECK(rows == nv && cols == nv && nnz >= nv, "dims %zu %zu %zu", rows, cols, nnz);
    uint32_t *ro = malloc(sizeof(uint32_t) * (rows + 1));
    uint32_t *ci = malloc(sizeof(uint32_t) * nnz);
    double *va = malloc(sizeof(double) * nnz);
    CHECK_STATUS(beltrami_operator_csr(op, ro, rows + 1, ci, nnz, va, nnz, &rows, &cols, &nnz), BELTRAMI_OK);
    CHECK(ro[rows] == nnz, "last row offset %u, nnz %zu", ro[rows], nnz);
    double big = 0.0;
    for (size_t k = 0; k < nnz; k++) big = fabs(va[k]) > big ? fabs(va[k]) : big;
    for (size_t i = 0; i < nv; i++) CHECK(fabs(l1[i]) <= 1e-12 * big, "(L 1)[%zu] = %g", i, l1[i]);
    /* The CSR arrays reproduce apply: row 0 by hand. */
    double row0 = 0.0;
    for (uint32_t k = ro[0]; k < ro[1]; k++) row0 += va[k] * s.pos[3 * ci[k] + 2];
    double *z = malloc(sizeof(double) * nv), *lz = malloc(sizeof(double) * nv);
    for (size_t i = 0; i < nv; i++) z[i] = s.pos[3 * i + 2];
    CHECK_STATUS(beltrami_operator_apply(op, z, nv, lz, nv), BELTRAMI_OK);
    CHECK(row0 == lz[0], "CSR row 0 %.17g vs apply %.17g", row0, lz[0]);
    CHECK_STATUS(beltrami_operator_apply(op, z, nv - 1, lz, nv), BELTRAMI_INVALID_LENGTH);

    /* One-rings: ask the size, then copy; every (i, ring[k], ring[k+1]) is oriented like a face. */
    size_t total = 0;
    CHECK_STATUS(beltrami_mesh_one_rings(mesh, NULL, 0, NULL, 0, &total), BELTRAMI_OK);
    CHECK(total == 3 * nf, "ring total %zu (closed mesh: 2E = 3F)", total);
    uint32_t *off = malloc(sizeof(uint32_t) * (nv + 1)), *ring = malloc(sizeof(uint32_t) * total);
    CHECK_STATUS(beltrami_mesh_one_rings(mesh, off, nv + 1, ring, total, &total), BELTRAMI_OK);
    uint8_t *flags = malloc(nv);
    CHECK_STATUS(beltrami_mesh_boundary_flags(mesh, flags, nv), BELTRAMI_OK);
    for (size_t i = 0; i < nv; i++) {
        CHECK(flags[i] == 0, "vertex %zu on the boundary of a closed mesh", i);
        size_t n = off[i + 1] - off[i];
        for (size_t k = 0; k < n; k++) {
            uint32_t a = ring[off[i] + k], b = ring[off[i] + (k + 1) % n];
            int found = 0;
            for (size_t f = 0; f < nf && !found; f++) {
                const uint32_t *t = s.tri + 3 * f;
                for (int c = 0; c < 3; c++)
                    if (t[c] == i && t[(c + 1) % 3] == a && t[(c + 2) % 3] == b) found = 1;
            }
            CHECK(found, "no face (%zu, %u, %u)", i, a, b);
        }
    }

    /* Options: a bad value is refused by its setter, named in the message; volume-preserving mean
     * curvature flow keeps the sphere's size (without it, r^2 = r0^2 - 4 t would shrink it). */
    beltrami_flow_options *options = NULL;
    CHECK_STATUS(beltrami_flow_options_new(&options), BELTRAMI_OK);
    CHECK_STATUS(beltrami_flow_options_set_dt(options, -1.0), BELTRAMI_INVALID_OPTION);
    CHECK(strstr(beltrami_last_error_message(), "got -1") != NULL, "message names the value");
    CHECK_STATUS(beltrami_flow_options_set_flow(options, (beltrami_flow)17), BELTRAMI_INVALID_OPTION);
    CHECK_STATUS(beltrami_flow_options_set_steps(options, 10), BELTRAMI_OK);
    CHECK_STATUS(beltrami_flow_options_set_dt(options, 0.05), BELTRAMI_OK);
    CHECK_STATUS(beltrami_flow_options_set_preserve_volume(options, true), BELTRAMI_OK);
    CHECK_STATUS(beltrami_smooth(mesh, options, NULL, 0, NULL, NULL), BELTRAMI_OK);
    beltrami_flow_options_free(options);
    double *moved = malloc(sizeof(double) * 3 * nv), radius = 0.0;
    CHECK_STATUS(beltrami_mesh_positions(mesh, moved, 3 * nv), BELTRAMI_OK);
    for (size_t i = 0; i < nv; i++) {
        const double *p = moved + 3 * i;
        radius += sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / (double)nv;
    }
    CHECK(fabs(radius - r) < 1e-2 * r, "mean radius %.6f after volume-preserving flow, was %.2f", radius, r);

    free(moved);
    free(ro); free(ci); free(va); free(z); free(lz); free(off); free(ring); free(flags);
    free(ones); free(l1); free(h); free(hn); free(status);
    beltrami_operator_free(op);
    beltrami_mesh_free(mesh);
    free(s.pos);
    free(s.tri);
}

/* The stiffness/mass pair and principal curvatures from C: the Galerkin mass sums to the sphere's
 * area (to the discretization), its diagonal is refused, and k1 = k2 = 1/r. */
static void test_pair_and_principal(void) {
    const double r = 1.5, pi = acos(-1.0);
    soup s = octasphere(r, 4);
    beltrami_mesh *mesh = NULL;
    CHECK_STATUS(beltrami_mesh_new(s.pos, 3 * s.nv, s.tri, 3 * s.nf, &mesh), BELTRAMI_OK);
    if (!mesh) return;
    beltrami_operator *op = NULL;
    CHECK_STATUS(beltrami_operator_new_with_mass(mesh, BELTRAMI_SCHEME_MAYER, BELTRAMI_MASS_KIND_MIXED, &op),
                 BELTRAMI_UNSUPPORTED);
    CHECK_STATUS(beltrami_operator_new_with_mass(mesh, BELTRAMI_SCHEME_MEYER, (beltrami_mass_kind)9, &op),
                 BELTRAMI_INVALID_OPTION);
    CHECK_STATUS(beltrami_operator_new_with_mass(mesh, BELTRAMI_SCHEME_MEYER, BELTRAMI_MASS_KIND_GALERKIN, &op),
                 BELTRAMI_OK);
    size_t rows = 0, cols = 0, nnz = 0;
    CHECK_STATUS(beltrami_operator_mass_csr(op, NULL, 0, NULL, 0, NULL, 0, &rows, &cols, &nnz), BELTRAMI_OK);
    uint32_t *ro = malloc(sizeof(uint32_t) * (rows + 1)), *ci = malloc(sizeof(uint32_t) * nnz);
    double *va = malloc(sizeof(double) * nnz), total = 0.0;
    CHECK_STATUS(beltrami_operator_mass_csr(op, ro, rows + 1, ci, nnz, va, nnz, &rows, &cols, &nnz), BELTRAMI_OK);
    for (size_t k = 0; k < nnz; k++) total += va[k];
    CHECK(fabs(total / (4 * pi * r * r) - 1.0) < 2e-2, "mass %.6f vs sphere area %.6f", total, 4 * pi * r * r);
    double *d = malloc(sizeof(double) * s.nv);
    CHECK_STATUS(beltrami_operator_mass_diagonal(op, d, s.nv), BELTRAMI_UNSUPPORTED);
    double *k1 = malloc(sizeof(double) * s.nv), *k2 = malloc(sizeof(double) * s.nv);
    CHECK_STATUS(beltrami_principal_curvatures(mesh, k1, k2, NULL, NULL, NULL, NULL, s.nv), BELTRAMI_OK);
    for (size_t i = 0; i < s.nv; i++)
        CHECK(fabs(k1[i] * r - 1.0) < 1e-2 && fabs(k2[i] * r - 1.0) < 1e-2 && k1[i] >= k2[i],
              "vertex %zu: k1 %.6f k2 %.6f", i, k1[i], k2[i]);
    CHECK_STATUS(beltrami_principal_curvatures(mesh, k1, k2, NULL, NULL, NULL, NULL, s.nv + 1),
                 BELTRAMI_INVALID_LENGTH);
    free(ro); free(ci); free(va); free(d); free(k1); free(k2);
    beltrami_operator_free(op);
    beltrami_mesh_free(mesh);
    free(s.pos);
    free(s.tri);
}

int main(void) {
    test_version();
    test_errors();
    test_sphere();
    test_pair_and_principal();
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("C smoke test: all checks passed\n");
    return 0;
}
