// Hole filling side by side: CGAL's triangulate_refine_and_fair_hole (fairing continuity 0, 1, 2)
// and beltrami's default fill (through the C ABI, in the same process), on meshes with real holes
// and on discs cut out of closed meshes (where the removed surface is the truth).
//
// Usage: compare_holes DATA_DIR
// Prints one row per case: holes filled, mean distance of the new vertices to the removed
// surface (cut cases), patches with an edge bent past 90°, whether every original vertex kept its
// position bit for bit, and the time ratio beltrami / CGAL (CGAL at continuity 1, beltrami's
// default G1) per hole.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <vector>

extern "C" {
#include "beltrami.h"
}

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

struct Soup {
    std::vector<std::array<double, 3>> points;
    std::vector<std::array<uint32_t, 3>> faces;
};

struct Result {
    int holes = 0, filled = 0, folded = 0;
    double mean_distance = NAN;
    bool originals_kept = true;
    double seconds = 0;
};

static bool read_soup(const std::string& path, Soup& soup) {
    std::vector<Point> points;
    std::vector<std::vector<std::size_t>> polygons;
    if (!CGAL::IO::read_polygon_soup(path, points, polygons)) return false;
    for (auto& p : points) soup.points.push_back({p.x(), p.y(), p.z()});
    for (auto& f : polygons)
        for (std::size_t k = 1; k + 1 < f.size(); ++k)
            soup.faces.push_back({uint32_t(f[0]), uint32_t(f[k]), uint32_t(f[k + 1])});
    return true;
}

// Drops vertices no face uses (both libraries would treat them differently).
static Soup compact(const Soup& s) {
    std::vector<int64_t> index(s.points.size(), -1);
    Soup out;
    for (auto& f : s.faces)
        for (auto v : f)
            if (index[v] < 0) {
                index[v] = int64_t(out.points.size());
                out.points.push_back(s.points[v]);
            }
    for (auto& f : s.faces)
        out.faces.push_back({uint32_t(index[f[0]]), uint32_t(index[f[1]]), uint32_t(index[f[2]])});
    return out;
}

static std::array<double, 3> normal(const Soup& s, const std::array<uint32_t, 3>& f) {
    auto& a = s.points[f[0]];
    auto& b = s.points[f[1]];
    auto& c = s.points[f[2]];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    std::array<double, 3> n = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                               u[0] * v[1] - u[1] * v[0]};
    double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l > 0)
        for (auto& x : n) x /= l;
    return n;
}

// Patches (new faces joined through shared edges) with an edge, inside or on the rim, whose two
// faces' normals differ by more than 90° (or a degenerate face).
static int folded_patches(const Soup& s, std::size_t first_new_face) {
    std::map<std::pair<uint32_t, uint32_t>, std::size_t> by_edge;
    for (std::size_t f = 0; f < s.faces.size(); ++f)
        for (int e = 0; e < 3; ++e) by_edge[{s.faces[f][e], s.faces[f][(e + 1) % 3]}] = f;
    std::size_t n = s.faces.size();
    std::vector<int> component(n, -1);
    int components = 0;
    std::set<int> folded;
    for (std::size_t f0 = first_new_face; f0 < n; ++f0) {
        if (component[f0] >= 0) continue;
        std::queue<std::size_t> q;
        q.push(f0);
        component[f0] = components;
        while (!q.empty()) {
            auto f = q.front();
            q.pop();
            auto nf = normal(s, s.faces[f]);
            if (nf[0] == 0 && nf[1] == 0 && nf[2] == 0) folded.insert(components);
            for (int e = 0; e < 3; ++e) {
                auto it = by_edge.find({s.faces[f][(e + 1) % 3], s.faces[f][e]});
                if (it == by_edge.end()) continue;
                auto g = it->second;
                auto ng = normal(s, s.faces[g]);
                if (nf[0] * ng[0] + nf[1] * ng[1] + nf[2] * ng[2] < 0) folded.insert(components);
                if (g >= first_new_face && component[g] < 0) {
                    component[g] = components;
                    q.push(g);
                }
            }
        }
        ++components;
    }
    return int(folded.size());
}

static double point_triangle(const std::array<double, 3>& p, const std::array<double, 3>& a,
                             const std::array<double, 3>& b, const std::array<double, 3>& c) {
    K::Triangle_3 t(Point(a[0], a[1], a[2]), Point(b[0], b[1], b[2]), Point(c[0], c[1], c[2]));
    return std::sqrt(CGAL::to_double(CGAL::squared_distance(Point(p[0], p[1], p[2]), t)));
}

static void measure(const Soup& before, const Soup& after, const Soup* truth, Result& r) {
    for (std::size_t i = 0; i < before.points.size(); ++i)
        if (std::memcmp(before.points[i].data(), after.points[i].data(), 3 * sizeof(double)) != 0)
            r.originals_kept = false;
    r.folded = folded_patches(after, before.faces.size());
    if (truth && after.points.size() > before.points.size()) {
        double sum = 0;
        std::size_t count = 0;
        for (std::size_t i = before.points.size(); i < after.points.size(); ++i) {
            double best = INFINITY;
            for (auto& f : truth->faces)
                best = std::min(best, point_triangle(after.points[i], truth->points[f[0]],
                                                     truth->points[f[1]], truth->points[f[2]]));
            sum += best;
            ++count;
        }
        r.mean_distance = sum / double(count);
    }
}

static int border_loops(const Mesh& m, std::vector<Mesh::Halfedge_index>& loops) {
    std::set<Mesh::Halfedge_index> seen;
    for (auto h : m.halfedges()) {
        if (!m.is_border(h) || seen.count(h)) continue;
        loops.push_back(h);
        auto g = h;
        do {
            seen.insert(g);
            g = m.next(g);
        } while (g != h);
    }
    return int(loops.size());
}

static Result run_cgal(const Soup& holed, const Soup* truth, int continuity) {
    Result r;
    std::vector<Point> points;
    for (auto& p : holed.points) points.emplace_back(p[0], p[1], p[2]);
    std::vector<std::vector<std::size_t>> polygons;
    for (auto& f : holed.faces) polygons.push_back({f[0], f[1], f[2]});
    Mesh m;
    PMP::polygon_soup_to_polygon_mesh(points, polygons, m);
    std::vector<Mesh::Halfedge_index> loops;
    r.holes = border_loops(m, loops);
    auto t0 = std::chrono::steady_clock::now();
    for (auto h : loops) {
        std::vector<Mesh::Face_index> fs;
        std::vector<Mesh::Vertex_index> vs;
        bool ok = std::get<0>(PMP::triangulate_refine_and_fair_hole(
            m, h, std::back_inserter(fs), std::back_inserter(vs),
            CGAL::parameters::fairing_continuity(continuity)));
        r.filled += ok;
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Soup after;
    for (auto v : m.vertices()) {
        auto& p = m.point(v);
        after.points.push_back({p.x(), p.y(), p.z()});
    }
    // Original faces first, in their order, then the new ones (Surface_mesh appends faces).
    for (auto f : m.faces()) {
        std::array<uint32_t, 3> t;
        int k = 0;
        for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) t[k++] = uint32_t(v);
        after.faces.push_back(t);
    }
    measure(holed, after, truth, r);
    return r;
}

static Result run_beltrami(const Soup& holed, const Soup* truth) {
    Result r;
    beltrami_mesh* mesh = nullptr;
    if (beltrami_mesh_new(holed.points[0].data(), 3 * holed.points.size(), holed.faces[0].data(),
                          3 * holed.faces.size(), &mesh) != BELTRAMI_OK) {
        std::fprintf(stderr, "beltrami: %s\n", beltrami_last_error_message());
        return r;
    }
    size_t loops = 0;
    beltrami_mesh_boundary_loop_count(mesh, &loops);
    r.holes = int(loops);
    beltrami_fair_options* options = nullptr;
    beltrami_fair_options_new(&options);
    std::vector<uint8_t> outcomes(loops);
    beltrami_mesh* out = nullptr;
    auto t0 = std::chrono::steady_clock::now();
    auto status = beltrami_fill_selected_holes(mesh, options, nullptr, 0, 0, outcomes.data(),
                                               outcomes.size(), &out);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    beltrami_fair_options_free(options);
    if (status != BELTRAMI_OK) {
        std::fprintf(stderr, "beltrami: %s\n", beltrami_last_error_message());
        beltrami_mesh_free(mesh);
        return r;
    }
    for (auto o : outcomes) r.filled += o == 0;  // BELTRAMI_HOLE_FILLED
    size_t n = 0, f = 0;
    beltrami_mesh_vertex_count(out, &n);
    beltrami_mesh_face_count(out, &f);
    Soup after;
    after.points.resize(n);
    after.faces.resize(f);
    beltrami_mesh_positions(out, after.points[0].data(), 3 * n);
    beltrami_mesh_faces(out, after.faces[0].data(), 3 * f);
    beltrami_mesh_free(out);
    beltrami_mesh_free(mesh);
    measure(holed, after, truth, r);
    return r;
}

// Removes the faces within `radius` of `seed` that are reachable from it through such faces; the
// removed faces are the truth. False when the cut is not one simple disc.
static bool cut_disc(const Soup& closed, uint32_t seed, double radius, Soup& holed, Soup& truth) {
    std::vector<std::vector<uint32_t>> faces_of(closed.points.size());
    for (uint32_t f = 0; f < closed.faces.size(); ++f)
        for (auto v : closed.faces[f]) faces_of[v].push_back(f);
    auto near = [&](uint32_t v) {
        auto& p = closed.points[v];
        auto& s = closed.points[seed];
        return std::hypot(p[0] - s[0], p[1] - s[1], p[2] - s[2]) < radius;
    };
    std::vector<bool> removed(closed.faces.size(), false);
    std::queue<uint32_t> q;
    for (auto f : faces_of[seed]) {
        removed[f] = true;
        q.push(f);
    }
    while (!q.empty()) {
        auto f = q.front();
        q.pop();
        for (auto v : closed.faces[f])
            if (near(v))
                for (auto g : faces_of[v])
                    if (!removed[g]) {
                        removed[g] = true;
                        q.push(g);
                    }
    }
    Soup kept;
    kept.points = closed.points;
    truth.points = closed.points;
    for (uint32_t f = 0; f < closed.faces.size(); ++f)
        (removed[f] ? truth : kept).faces.push_back(closed.faces[f]);
    holed = compact(kept);
    if (holed.points.size() + 0 == 0 || truth.faces.empty()) return false;
    // One new boundary loop, and every boundary vertex on exactly one boundary edge pair.
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (auto& t : holed.faces)
        for (int e = 0; e < 3; ++e) edges[{t[e], t[(e + 1) % 3]}]++;
    std::map<uint32_t, int> out_degree;
    int border = 0;
    for (auto& [e, c] : edges)
        if (!edges.count({e.second, e.first})) {
            ++border;
            if (++out_degree[e.first] > 1) return false;
        }
    if (border < 3) return false;
    std::vector<Point> pts;
    for (auto& p : holed.points) pts.emplace_back(p[0], p[1], p[2]);
    std::vector<std::vector<std::size_t>> polys;
    for (auto& f : holed.faces) polys.push_back({f[0], f[1], f[2]});
    if (!PMP::is_polygon_soup_a_polygon_mesh(polys)) return false;
    Mesh m;
    PMP::polygon_soup_to_polygon_mesh(pts, polys, m);
    std::vector<Mesh::Halfedge_index> loops;
    return border_loops(m, loops) == 1;
}

static void print_row(const std::string& name, const Result c[3], const Result& b) {
    auto dist = [](double d) {
        static char buf[4][32];
        static int k = 0;
        k = (k + 1) % 4;
        if (std::isnan(d))
            std::snprintf(buf[k], 32, "—");
        else
            std::snprintf(buf[k], 32, "%.2e", d);
        return buf[k];
    };
    std::printf("| %s | %d | %d/%d/%d | %d | %s / %s / %s | %s | %d/%d/%d | %d | %s/%s | %.2f |\n",
                name.c_str(), b.holes, c[0].filled, c[1].filled, c[2].filled, b.filled,
                dist(c[0].mean_distance), dist(c[1].mean_distance), dist(c[2].mean_distance),
                dist(b.mean_distance), c[0].folded, c[1].folded, c[2].folded, b.folded,
                (c[0].originals_kept && c[1].originals_kept && c[2].originals_kept) ? "yes" : "NO",
                b.originals_kept ? "yes" : "NO", c[1].seconds > 0 ? b.seconds / c[1].seconds : NAN);
    std::fflush(stdout);
}

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s DATA_DIR\n", argv[0]);
        return 2;
    }
    std::string dir = argv[1];
    std::printf(
        "| case | holes | CGAL filled c0/c1/c2 | beltrami filled | CGAL mean distance c0 / c1 / "
        "c2 | beltrami mean distance | CGAL folded c0/c1/c2 | beltrami folded | originals "
        "kept CGAL/beltrami | time beltrami/CGAL c1 |\n|---|---|---|---|---|---|---|---|---|---|\n");
    double sums[4] = {0, 0, 0, 0};
    int cut_cases = 0;
    double time_cgal = 0, time_beltrami = 0;
    auto run = [&](const std::string& name, const Soup& holed, const Soup* truth) {
        Result c[3];
        for (int k = 0; k < 3; ++k) c[k] = run_cgal(holed, truth, k);
        Result b = run_beltrami(holed, truth);
        print_row(name, c, b);
        time_cgal += c[1].seconds;
        time_beltrami += b.seconds;
        if (truth && !std::isnan(b.mean_distance) && !std::isnan(c[0].mean_distance) &&
            !std::isnan(c[1].mean_distance) && !std::isnan(c[2].mean_distance)) {
            for (int k = 0; k < 3; ++k) sums[k] += c[k].mean_distance;
            sums[3] += b.mean_distance;
            ++cut_cases;
        }
    };
    for (const char* name : {"elephant-with-holes.off", "mech-holes-shark.off", "holes.off",
                             "hole.off", "triangular_hole.off", "corner_with_hole.off"}) {
        Soup s;
        if (!read_soup(dir + "/" + name, s)) {
            std::fprintf(stderr, "skipping %s: not readable\n", name);
            continue;
        }
        run(name, compact(s), nullptr);
    }
    for (const char* name : {"elephant.off", "sphere966.off", "head.off", "cow.off",
                             "camel.off", "fandisk.off", "bunny00.off", "lion-head.off"}) {
        Soup s;
        if (!read_soup(dir + "/" + name, s)) {
            std::fprintf(stderr, "skipping %s: not readable\n", name);
            continue;
        }
        Soup closed = compact(s);
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (auto& p : closed.points)
            for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
        double diagonal = std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
        int made = 0;
        for (int k = 0; k < 40 && made < 2; ++k) {
            uint32_t seed = uint32_t((k * 7919ull) % closed.points.size());
            double radius = (made % 2 == 0 ? 0.05 : 0.1) * diagonal;
            Soup holed, truth;
            if (!cut_disc(closed, seed, radius, holed, truth)) continue;
            char label[128];
            std::snprintf(label, sizeof label, "%s cut at %u, r = %.2f·diag", name, seed,
                          radius / diagonal);
            run(label, holed, &truth);
            ++made;
        }
    }
    if (cut_cases > 0)
        std::printf(
            "\nmean distance over %d cut-out cases: CGAL c0 %.3e, c1 %.3e, c2 %.3e; beltrami "
            "%.3e\n",
            cut_cases, sums[0] / cut_cases, sums[1] / cut_cases, sums[2] / cut_cases,
            sums[3] / cut_cases);
    std::printf("total fill time: CGAL c1 %.3f s, beltrami %.3f s (ratio %.2f)\n", time_cgal,
                time_beltrami, time_beltrami / time_cgal);
    return 0;
}
