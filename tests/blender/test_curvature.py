"""Curvature attributes: spheres against the closed form H = 1/r, Suzanne against the command-line
program on the same mesh, and re-running without piling up attributes."""

import csv
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from harness import (  # noqa: E402
    addon, activate, check, fresh_scene, ico_sphere, main, object_from_arrays, point_attribute, positions, run_cli,
    set_positions, test, triangles, uv_sphere,
)

# Schemes whose convergence conditions hold at every vertex of these spheres: Meyer's Δ⁴ (valence 6 with
# Theorem 2.1's symmetry, and the pole fans' symmetry), Xu's fitting operator Δᶠ (valence >= 5) and its
# two-ring variant (any valence).
CONVERGENT = ("meyer", "fitting", "fitting-2ring")
# Schemes whose theorems need a regular valence-6 neighbourhood: checked on the ico sphere's vertices
# whose two-ring has valence 6 throughout (the indirect operators reach that far).
VALENCE_SIX = ("direct", "averaged-gradient", "loop-gradient")
RADIUS = 2.0


def regular_vertices(obj, rings=2):
    """Vertices whose k-ring has valence 6 throughout (closed mesh: valence = faces at a vertex)."""
    t = triangles(obj)
    n = len(obj.data.vertices)
    ok = np.bincount(t.ravel(), minlength=n) == 6
    for _ in range(rings):
        grown = ok.copy()
        for a, b in ((0, 1), (1, 2), (2, 0)):
            np.logical_and.at(grown, t[:, a], ok[t[:, b]])
            np.logical_and.at(grown, t[:, b], ok[t[:, a]])
        ok = grown
    return ok


def sphere_errors(obj, scheme):
    addon()
    check(bpy.ops.mesh.beltrami_curvature(scheme=scheme) == {"FINISHED"}, "operator did not finish")
    h = point_attribute(obj, "mean_curvature").astype(np.float64)
    valid = point_attribute(obj, "curvature_valid")
    check(valid.all(), "%s: %d vertices invalid on a closed sphere" % (scheme, (~valid).sum()))
    return np.abs(h * RADIUS - 1.0)


@test
def uv_sphere_mean_curvature_is_one_over_r():
    worst = {}
    for scheme in CONVERGENT:
        obj = uv_sphere(RADIUS, 128, 64)  # quads and triangle fans: triangulated for the computation
        err = sphere_errors(obj, scheme)
        worst[scheme] = err.max()
        check(err.max() < 0.01, "%s: max |H r - 1| = %.4f at vertex %d" % (scheme, err.max(), err.argmax()))
    return ", ".join("%s %.2e" % kv for kv in worst.items())


@test
def ico_sphere_mean_curvature_is_one_over_r():
    worst = {}
    for scheme in CONVERGENT + VALENCE_SIX:
        # The indirect operators' constant is larger: one subdivision finer for them.
        obj = ico_sphere(RADIUS, 6 if scheme in VALENCE_SIX else 5)
        err = sphere_errors(obj, scheme)
        if scheme in VALENCE_SIX:
            err = err[regular_vertices(obj)]
        worst[scheme] = err.max()
        check(err.max() < 0.01, "%s: max |H r - 1| = %.4f" % (scheme, err.max()))
    return ", ".join("%s %.2e" % kv for kv in worst.items())


@test
def gaussian_curvature_on_sphere():
    obj = ico_sphere(RADIUS, 5)
    addon()
    bpy.ops.mesh.beltrami_curvature(scheme="meyer")
    k = point_attribute(obj, "gaussian_curvature").astype(np.float64)
    err = np.abs(k * RADIUS**2 - 1.0)
    check(err.max() < 0.05, "max |K r^2 - 1| = %.4f" % err.max())
    return "max |K r^2 - 1| = %.2e" % err.max()


@test
def colour_attribute_is_active_and_diverging():
    fresh_scene()
    bpy.ops.mesh.primitive_torus_add(major_radius=1.0, minor_radius=0.4, major_segments=64, minor_segments=32)
    obj = activate(bpy.context.active_object)
    addon()
    bpy.ops.mesh.beltrami_curvature(scheme="fitting")
    mesh = obj.data
    colors = mesh.color_attributes
    attr = colors.get("mean_curvature_color")
    check(attr is not None and attr.domain == "POINT", "no POINT colour attribute")
    active = colors.active_color_name if hasattr(colors, "active_color_name") else colors.active_color.name
    check(active == "mean_curvature_color", "active colour is %r" % active)
    rgba = np.empty(4 * len(mesh.vertices), dtype=np.float32)
    attr.data.foreach_get("color", rgba)
    rgba = rgba.reshape(-1, 4)
    h = point_attribute(obj, "mean_curvature")
    # A torus has H < 0 on the inside (blue: blue > red) and H > 0 outside (red > blue).
    check((rgba[h < -0.1, 2] > rgba[h < -0.1, 0]).all(), "negative H not blue")
    check((rgba[h > 0.1, 0] > rgba[h > 0.1, 2]).all(), "positive H not red")


@test
def rerunning_replaces_attributes():
    obj = ico_sphere(1.0, 3)
    addon()
    bpy.ops.mesh.beltrami_curvature(scheme="meyer")
    first = sorted(a.name for a in obj.data.attributes)
    for scheme in ("fitting", "direct", "meyer"):
        bpy.ops.mesh.beltrami_curvature(scheme=scheme)
    again = sorted(a.name for a in obj.data.attributes)
    check(first == again, "attributes changed: %s -> %s" % (first, again))
    check(not any(".00" in n for n in again), "duplicated names: %s" % again)
    for name in ("mean_curvature", "gaussian_curvature", "curvature_valid", "mean_curvature_color"):
        check(name in again, "missing %s in %s" % (name, again))


@test
def edit_mode_curvature_and_back():
    obj = ico_sphere(1.0, 3)
    addon()
    bpy.ops.object.mode_set(mode="EDIT")
    check(bpy.ops.mesh.beltrami_curvature(scheme="meyer") == {"FINISHED"}, "operator did not finish")
    check(obj.mode == "EDIT", "left Edit mode")
    bpy.ops.object.mode_set(mode="OBJECT")
    h = point_attribute(obj, "mean_curvature")
    check(np.abs(h - 1.0).max() < 0.02, "H on the unit sphere off by %.3f" % np.abs(h - 1.0).max())


def read_obj_vertices(path):
    with open(path) as f:
        return np.array([[float(x) for x in line.split()[1:4]] for line in f if line.startswith("v ")])


def export_obj(path):
    kw = dict(filepath=path, export_selected_objects=True, apply_modifiers=False, export_normals=False,
              export_uv=False, export_materials=False, forward_axis="Y", up_axis="Z")
    bpy.ops.wm.obj_export(**kw)


@test
def suzanne_matches_command_line():
    fresh_scene()
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    monkey = activate(bpy.context.active_object)
    # A triangle mesh from Blender's own loop triangles (the Triangulate modifier makes Suzanne
    # non-manifold: edge 70-138 ends up in three faces), so both sides see the same triangles.
    obj = object_from_arrays("suzanne", positions(monkey), triangles(monkey))
    bpy.data.objects.remove(monkey, do_unlink=True)
    # Coordinates on a 1/64 grid are exact in float32 and in the exporter's six decimals, so the
    # command-line program reads the very mesh the add-on sees.
    set_positions(obj, np.round(positions(obj) * 32.0 * 64.0) / 64.0)
    p = positions(obj)
    addon()
    report = []
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "suzanne.obj")
        export_obj(path)
        exported = read_obj_vertices(path)
        check(exported.shape == p.shape and (exported == p).all(), "the exporter changed the vertices")
        for scheme in ("meyer", "fitting", "direct", "umbrella-cot"):
            out = os.path.join(tmp, scheme + ".csv")
            run_cli("curvature", path, "--csv", out, "--scheme", scheme)
            with open(out) as f:
                rows = list(csv.DictReader(f))
            # New columns are appended after these, so existing readers keep working.
            check(list(rows[0].keys())[:7] == ["vertex", "valid", "hx", "hy", "hz", "mean_curvature", "gaussian_curvature"],
                  "CSV header %s" % list(rows[0].keys()))
            check([int(r["vertex"]) for r in rows] == list(range(len(p))), "CSV rows are not vertices 0..N-1")
            cli_h = np.array([float(r["mean_curvature"]) for r in rows])
            cli_k = np.array([float(r["gaussian_curvature"]) for r in rows])
            cli_valid = np.array([r["valid"].strip().lower() in ("1", "true") for r in rows])
            bpy.ops.mesh.beltrami_curvature(scheme=scheme)
            h = point_attribute(obj, "mean_curvature").astype(np.float64)
            k = point_attribute(obj, "gaussian_curvature").astype(np.float64)
            valid = point_attribute(obj, "curvature_valid")
            check((valid == cli_valid).all(), "%s: validity differs at %d vertices" % (scheme, (valid != cli_valid).sum()))
            # The attributes are float32: compare relative to the float32 rounding of the CLI's values.
            dh = np.abs(h - cli_h) / np.maximum(1.0, np.abs(cli_h))
            dk = np.abs(k - cli_k) / np.maximum(1.0, np.abs(cli_k))
            check(dh.max() < 1e-6, "%s: H differs by %.3g at vertex %d" % (scheme, dh.max(), dh.argmax()))
            check(dk.max() < 1e-6, "%s: K differs by %.3g at vertex %d" % (scheme, dk.max(), dk.argmax()))
            report.append("%s %.1e" % (scheme, max(dh.max(), dk.max())))
    return "max relative difference: " + ", ".join(report)


@test
def non_manifold_mesh_gets_curvature_and_a_findings_summary():
    from harness import core, package
    fresh_scene()
    # Two octahedra touching at one vertex (6): a non-manifold vertex with two closed fans.
    p = [(1, 0, 0), (0, 1, 0), (-1, 0, 0), (0, -1, 0), (0, 0, -1), (0, 0, 1)]
    t = [(0, 1, 5), (1, 2, 5), (2, 3, 5), (3, 0, 5), (1, 0, 4), (2, 1, 4), (3, 2, 4), (0, 3, 4)]
    # The second octahedron, 2 higher: its bottom (4) is the first's top (5).
    remap = {0: 6, 1: 7, 2: 8, 3: 9, 4: 5, 5: 10}
    p = p + [(x, y, z + 2) for (x, y, z) in p[:4]] + [(0, 0, 3)]
    t = t + [tuple(remap[v] for v in f) for f in t]
    obj = object_from_arrays("pinched", p, t)
    addon()
    for scheme in ("meyer", "fitting"):
        bpy.ops.mesh.beltrami_curvature(scheme=scheme)
        names = [a.name for a in obj.data.attributes]
        check("mean_curvature" in names and "curvature_valid" in names, "attributes %s" % names)
        valid = [bool(v) for v in point_attribute(obj, "curvature_valid")]
        # The pinch is flagged, and only it: the fitting has no row there, and Meyer's natural row
        # has no angle defect to go with it (the curvature needs both).
        check(not valid[5], "%s: vertex 5 valid" % scheme)
        check(sum(valid) == len(valid) - 1, "%s: %d of %d valid" % (scheme, sum(valid), len(valid)))
    mesh = package().Mesh(np.array(p, float), np.array(t, np.uint32))
    # One non-manifold vertex (code 1): vertex 5, where two fans meet.
    found = [(d.code, d.first, d.second, d.count) for d in mesh.defects]
    check(found == [(1, 5, 2, 2)], "defects %s" % (mesh.defects,))
    summary = core().summarize_defects(mesh.defects)
    check(summary == "1 non-manifold vertex (vertex 5)", summary)
    return summary


main(__file__)
