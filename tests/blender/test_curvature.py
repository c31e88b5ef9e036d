"""Curvature attributes: spheres against the closed form H = 1/r, principal curvatures on spheres and
a torus against their closed forms, Suzanne against the command-line program and the package on the
same mesh, and re-running without piling up attributes."""

import csv
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from harness import (  # noqa: E402
    addon, activate, check, fresh_scene, ico_sphere, main, object_from_arrays, package, point_attribute, point_vectors,
    positions, run_cli, set_positions, test, triangles, uv_sphere,
)

# Schemes whose convergence conditions hold at every vertex of these spheres: Meyer's Δ⁴ (valence 6 with
# Theorem 2.1's symmetry, and the pole fans' symmetry), Xu's fitting operator Δᶠ (valence >= 5) and its
# two-ring variant (any valence), and the osculating jet (any connectivity).
CONVERGENT = ("meyer", "fitting", "fitting-2ring", "jet")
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
    for name in ("mean_curvature", "gaussian_curvature", "curvature_valid", "mean_curvature_color") + PRINCIPAL:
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
    # The default writes the principal curvatures too, and they survive the return to Edit mode: the
    # package's values on the same mesh (this coarse sphere's κ is 5% off 1/r, so not the closed form).
    k_max, k_min, _, _, valid = principal_attributes(obj)
    _, _, ref_max, ref_min = package().principal_curvatures(positions(obj), triangles(obj))
    diff = max(np.abs(k_max - ref_max).max(), np.abs(k_min - ref_min).max())
    check(diff < 1e-6, "principal curvatures differ from the package's by %.3g" % diff)
    check(valid.all(), "principal curvatures invalid on a closed sphere")


# --- principal curvatures ------------------------------------------------------------------------

PRINCIPAL = ("principal_curvature_max", "principal_curvature_min", "principal_direction_max",
             "principal_direction_min", "principal_valid")
# Closed-form tolerances for the osculating jet (degree 4, error O(h³)), with the measured worst
# cases in the test reports: relative error of κ on spheres, |κ - κ_exact| r on the torus, and the
# directions' departure from unit length, tangency (to the exact normal) and orthogonality.
SPHERE_KAPPA = 5e-3
TORUS_KAPPA = 1e-2
DIRECTION = 2e-3
# The torus's direction of least curvature against the parallels' tangent: 1 - |cos|.
PARALLEL = 1e-5


def principal_attributes(obj):
    """(κ_max, κ_min, d_max, d_min, valid) as the operator wrote them, in float64."""
    k_max, k_min = (point_attribute(obj, n).astype(np.float64) for n in PRINCIPAL[:2])
    d_max, d_min = (point_vectors(obj, n).astype(np.float64) for n in PRINCIPAL[2:4])
    return k_max, k_min, d_max, d_min, point_attribute(obj, PRINCIPAL[4])


def direction_errors(d_max, d_min, normal):
    """Worst |‖d‖ - 1|, |d·n| and |d_max·d_min| over the given vertices."""
    unit = max(np.abs(np.linalg.norm(d, axis=1) - 1.0).max() for d in (d_max, d_min))
    tangent = max(np.abs(np.einsum("ij,ij->i", d, normal)).max() for d in (d_max, d_min))
    orthogonal = np.abs(np.einsum("ij,ij->i", d_max, d_min)).max()
    return unit, tangent, orthogonal


def check_directions(d_max, d_min, normal, label):
    unit, tangent, orthogonal = direction_errors(d_max, d_min, normal)
    check(unit < 1e-5, "%s: |d| - 1 up to %.2e" % (label, unit))
    check(tangent < DIRECTION, "%s: |d·n| up to %.2e" % (label, tangent))
    check(orthogonal < 1e-5, "%s: |d_max·d_min| up to %.2e" % (label, orthogonal))
    return "|d·n| %.1e" % tangent


def sphere_principal_report(obj, label):
    addon()
    # The defaults: the jet scheme, principal curvatures on.
    check(bpy.ops.mesh.beltrami_curvature() == {"FINISHED"}, "operator did not finish")
    k_max, k_min, d_max, d_min, valid = principal_attributes(obj)
    check(valid.all(), "%s: %d vertices without principal curvatures on a closed sphere" % (label, (~valid).sum()))
    err = np.abs(np.concatenate([k_max, k_min]) * RADIUS - 1.0)
    check(err.max() < SPHERE_KAPPA, "%s: max |κ r - 1| = %.4f" % (label, err.max()))
    check((k_max >= k_min).all(), "%s: κ_max < κ_min somewhere" % label)
    p = positions(obj)
    normal = p / np.linalg.norm(p, axis=1, keepdims=True)
    return "%s: max |κ r - 1| %.1e, %s" % (label, err.max(), check_directions(d_max, d_min, normal, label))


@test
def sphere_principal_curvatures_are_one_over_r():
    uv = sphere_principal_report(uv_sphere(RADIUS, 128, 64), "uv sphere")
    ico = sphere_principal_report(ico_sphere(RADIUS, 5), "ico sphere")
    return uv + "; " + ico


def torus_arrays(major, minor, nu, nv):
    """A closed torus, faces counter-clockwise seen from outside; also each vertex's u and v."""
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    u, v = 2.0 * np.pi * i.ravel() / nu, 2.0 * np.pi * j.ravel() / nv
    ring = major + minor * np.cos(v)
    p = np.stack([ring * np.cos(u), ring * np.sin(u), minor * np.sin(v)], axis=1)
    a = (i * nv + j).ravel()
    b = (((i + 1) % nu) * nv + j).ravel()
    c = (((i + 1) % nu) * nv + (j + 1) % nv).ravel()
    d = (i * nv + (j + 1) % nv).ravel()
    t = np.concatenate([np.stack([a, b, c], axis=1), np.stack([a, c, d], axis=1)])
    return p, t, u, v


@test
def torus_principal_curvatures_match_closed_form():
    major, minor = 2.0, 0.5
    p, t, u, v = torus_arrays(major, minor, 160, 40)
    obj = object_from_arrays("torus", p, t)
    addon()
    check(bpy.ops.mesh.beltrami_curvature() == {"FINISHED"}, "operator did not finish")
    k_max, k_min, d_max, d_min, valid = principal_attributes(obj)
    check(valid.all(), "%d vertices without principal curvatures on a closed torus" % (~valid).sum())
    # Around the tube κ = 1/r; along the parallels κ = cos v / (R + r cos v), smaller everywhere.
    err_max = np.abs(k_max - 1.0 / minor).max() * minor
    err_min = np.abs(k_min - np.cos(v) / (major + minor * np.cos(v))).max() * minor
    check(err_max < TORUS_KAPPA, "max |κ_max - 1/r| r = %.4f" % err_max)
    check(err_min < TORUS_KAPPA, "max |κ_min - cos v/(R + r cos v)| r = %.4f" % err_min)
    normal = np.stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)], axis=1)
    report = check_directions(d_max, d_min, normal, "torus")
    # The direction of least curvature is the parallel's tangent (up to sign).
    parallel = np.stack([-np.sin(u), np.cos(u), np.zeros_like(u)], axis=1)
    off = (1.0 - np.abs(np.einsum("ij,ij->i", d_min, parallel))).max()
    check(off < PARALLEL, "d_min leaves the parallels by 1 - |cos| = %.2e" % off)
    return "max |Δκ| r: κ_max %.1e, κ_min %.1e; %s; d_min off the parallels %.1e" % (err_max, err_min, report, off)


def suzanne():
    """Suzanne as a triangle mesh from Blender's own loop triangles (the Triangulate modifier makes it
    non-manifold: edge 70-138 ends up in three faces)."""
    fresh_scene()
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    monkey = activate(bpy.context.active_object)
    obj = object_from_arrays("suzanne", positions(monkey), triangles(monkey))
    bpy.data.objects.remove(monkey, do_unlink=True)
    return obj


@test
def principal_attributes_equal_the_package():
    obj = suzanne()
    addon()
    check(bpy.ops.mesh.beltrami_curvature(scheme="meyer") == {"FINISHED"}, "operator did not finish")
    mesh = obj.data
    for name, kind in zip(PRINCIPAL, ("FLOAT", "FLOAT", "FLOAT_VECTOR", "FLOAT_VECTOR", "BOOLEAN")):
        attr = mesh.attributes.get(name)
        check(attr is not None and attr.data_type == kind and attr.domain == "POINT",
              "%s: %s" % (name, None if attr is None else (attr.data_type, attr.domain)))
    k_max, k_min, d_max, d_min, valid = principal_attributes(obj)
    beltrami = package()
    p, t = positions(obj), triangles(obj)
    ref_d_max, ref_d_min, ref_k_max, ref_k_min = beltrami.principal_curvatures(p, t)
    worst = 0.0
    for name, got, ref in (("κ_max", k_max, ref_k_max), ("κ_min", k_min, ref_k_min),
                           ("d_max", d_max, ref_d_max), ("d_min", d_min, ref_d_min)):
        # float32 attributes: within float32 rounding of the package's doubles.
        diff = np.abs(got - ref) / np.maximum(1.0, np.abs(ref))
        check(diff.max() < 1e-6, "%s differs from the package by %.3g" % (name, diff.max()))
        worst = max(worst, diff.max())
    # Valid exactly where the package's jet statuses are usable; zeros elsewhere.
    usable = beltrami.vertex_status(p, t, scheme="jet") < 16
    check((valid == usable).all(), "principal_valid differs from vertex_status at %d vertices" % (valid != usable).sum())
    check(valid.any(), "no valid vertex on Suzanne")
    zeros = np.abs(np.column_stack([k_max, k_min, d_max, d_min])[~valid]).max(initial=0.0)
    check(zeros == 0.0, "invalid vertices hold values up to %.3g" % zeros)
    return "max relative difference %.1e; %d of %d vertices valid" % (worst, valid.sum(), len(valid))


@test
def boundary_vertices_get_zeros_and_invalid():
    fresh_scene()
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=12, y_subdivisions=12, size=2.0)
    obj = activate(bpy.context.active_object)
    addon()
    check(bpy.ops.mesh.beltrami_curvature() == {"FINISHED"}, "operator did not finish")
    k_max, k_min, d_max, d_min, valid = principal_attributes(obj)
    p = positions(obj)
    boundary = np.isclose(np.abs(p[:, :2]).max(axis=1), 1.0)
    side = int(round(np.sqrt(len(p))))
    check(boundary.sum() == 4 * (side - 1), "%d boundary vertices on a %d x %d grid" % (boundary.sum(), side, side))
    check(not valid[boundary].any(), "%d boundary vertices valid" % valid[boundary].sum())
    values = np.column_stack([k_max, k_min, d_max, d_min])[boundary]
    check((values == 0.0).all(), "boundary vertices hold values up to %.3g" % np.abs(values).max())
    # The middle of a plane: flat, with in-plane directions.
    middle = np.abs(p[:, :2]).max(axis=1) < 0.5
    check(valid[middle].all(), "%d middle vertices invalid" % (~valid[middle]).sum())
    flat = np.abs(np.concatenate([k_max[middle], k_min[middle]])).max()
    check(flat < 1e-6, "κ up to %.2e on a plane" % flat)
    check_directions(d_max[middle], d_min[middle], np.tile([0.0, 0.0, 1.0], (middle.sum(), 1)), "plane")
    return "%d boundary vertices invalid, zeros; max |κ| %.1e in the middle" % (boundary.sum(), flat)


@test
def existing_attributes_are_reused_or_replaced():
    obj = ico_sphere(1.0, 3)
    addon()
    attrs = obj.data.attributes
    # Of the right type (kept), of the wrong type, and on the wrong domain (both replaced).
    attrs.new("principal_curvature_max", "FLOAT", "POINT")
    attrs.new("principal_direction_max", "FLOAT", "POINT")
    attrs.new("principal_valid", "FLOAT", "EDGE")
    before = sorted(a.name for a in attrs)
    for scheme in ("jet", "meyer", "jet"):
        check(bpy.ops.mesh.beltrami_curvature(scheme=scheme) == {"FINISHED"}, "operator did not finish")
    names = sorted(a.name for a in obj.data.attributes)
    check(len(names) == len(set(names)) and not any(".00" in n for n in names), "duplicated names: %s" % names)
    check(set(before) <= set(names) and set(PRINCIPAL) <= set(names), "attributes %s" % names)
    attrs = obj.data.attributes
    check(attrs["principal_direction_max"].data_type == "FLOAT_VECTOR", "direction not replaced by a vector")
    check(attrs["principal_valid"].data_type == "BOOLEAN" and attrs["principal_valid"].domain == "POINT",
          "principal_valid not replaced")
    check(point_attribute(obj, "principal_valid").all(), "invalid vertices on a closed sphere")
    return "%d attributes, none duplicated" % len(names)


@test
def principal_off_writes_none_of_them():
    obj = ico_sphere(1.0, 3)
    addon()
    check(bpy.ops.mesh.beltrami_curvature(principal=False) == {"FINISHED"}, "operator did not finish")
    names = {a.name for a in obj.data.attributes}
    check("mean_curvature" in names, "no mean_curvature in %s" % sorted(names))
    check(not names & set(PRINCIPAL), "written with the option off: %s" % sorted(names & set(PRINCIPAL)))


@test
def jet_is_the_default_scheme_and_every_scheme_is_offered():
    addon()
    props = bpy.ops.mesh.beltrami_curvature.get_rna_type().properties
    check(props["scheme"].default == "jet", "default scheme %r" % props["scheme"].default)
    offered = {item.identifier for item in props["scheme"].enum_items}
    names = ("jet", "meyer", "fitting", "fitting-2ring", "direct", "averaged-gradient", "loop-gradient", "auto",
             "desbrun", "mayer", "polthier", "umbrella-cot", "umbrella-edge", "umbrella-area", "umbrella-uniform")
    missing = [n for n in names if n not in offered]
    check(not missing, "schemes missing: %s" % missing)
    unknown = sorted(offered - set(package().SCHEMES))
    check(not unknown, "schemes the package does not know: %s" % unknown)
    # The option shows in the redo panel: a registered, visible property, on by default.
    check(props["principal"].default is True and not props["principal"].is_hidden, "principal option hidden or off")
    # The other operators keep their default.
    check(bpy.ops.mesh.beltrami_smooth.get_rna_type().properties["scheme"].default == "meyer", "smooth's default changed")


def read_obj_vertices(path):
    with open(path) as f:
        return np.array([[float(x) for x in line.split()[1:4]] for line in f if line.startswith("v ")])


def export_obj(path):
    kw = dict(filepath=path, export_selected_objects=True, apply_modifiers=False, export_normals=False,
              export_uv=False, export_materials=False, forward_axis="Y", up_axis="Z")
    bpy.ops.wm.obj_export(**kw)


def read_csv_columns(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    # New columns are appended after these, so existing readers keep working.
    check(list(rows[0].keys())[:7] == ["vertex", "valid", "hx", "hy", "hz", "mean_curvature", "gaussian_curvature"],
          "CSV header %s" % list(rows[0].keys()))
    check([int(r["vertex"]) for r in rows] == list(range(len(rows))), "CSV rows are not vertices 0..N-1")
    columns = {key: np.array([float(r[key]) for r in rows]) for key in rows[0] if key != "valid"}
    columns["valid"] = np.array([r["valid"].strip().lower() in ("1", "true") for r in rows])
    return columns


def relative_difference(got, ref):
    """Relative to the float32 rounding of the command line's values."""
    return np.abs(got - ref) / np.maximum(1.0, np.abs(ref))


def check_principal_against_cli(obj, cols):
    k_max, k_min, d_max, d_min, valid = principal_attributes(obj)
    pairs = [(k_max, cols["k1"]), (k_min, cols["k2"]),
             (d_max, np.column_stack([cols["d1x"], cols["d1y"], cols["d1z"]])),
             (d_min, np.column_stack([cols["d2x"], cols["d2y"], cols["d2z"]]))]
    worst = max(relative_difference(got, ref).max() for got, ref in pairs)
    check(worst < 1e-6, "principal curvatures differ from the CSV's by %.3g" % worst)
    return worst


@test
def suzanne_matches_command_line():
    obj = suzanne()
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
        # None: both programs' default scheme (the jet).
        for scheme in (None, "meyer", "fitting", "direct", "umbrella-cot"):
            out = os.path.join(tmp, "%s.csv" % scheme)
            options = () if scheme is None else ("--scheme", scheme)
            run_cli("curvature", path, "--csv", out, *options)
            cols = read_csv_columns(out)
            check(len(cols["valid"]) == len(p), "%d CSV rows for %d vertices" % (len(cols["valid"]), len(p)))
            bpy.ops.mesh.beltrami_curvature(**({} if scheme is None else {"scheme": scheme}))
            h = point_attribute(obj, "mean_curvature").astype(np.float64)
            k = point_attribute(obj, "gaussian_curvature").astype(np.float64)
            valid = point_attribute(obj, "curvature_valid")
            name = scheme or "default"
            check((valid == cols["valid"]).all(),
                  "%s: validity differs at %d vertices" % (name, (valid != cols["valid"]).sum()))
            dh = relative_difference(h, cols["mean_curvature"])
            dk = relative_difference(k, cols["gaussian_curvature"])
            check(dh.max() < 1e-6, "%s: H differs by %.3g at vertex %d" % (name, dh.max(), dh.argmax()))
            check(dk.max() < 1e-6, "%s: K differs by %.3g at vertex %d" % (name, dk.max(), dk.argmax()))
            worst = max(dh.max(), dk.max(), check_principal_against_cli(obj, cols))
            report.append("%s %.1e" % (name, worst))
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
