"""Smoothing, fairing and hole filling through the operators, in Object and Edit mode."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bmesh  # noqa: E402
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from harness import (  # noqa: E402
    addon, check, ico_sphere, main, object_from_arrays, package, positions, select_vertices,
    set_positions, test, triangles, volume,
)


def noisy_sphere(subdivisions=4, amplitude=0.02, seed=7):
    obj = ico_sphere(1.0, subdivisions)
    p = positions(obj)
    rng = np.random.default_rng(seed)
    set_positions(obj, p * (1.0 + amplitude * rng.standard_normal(len(p)))[:, None])
    return obj


def relative_spread(p):
    r = np.linalg.norm(p - p.mean(axis=0), axis=1)
    return r.std() / r.mean()


@test
def smoothing_reduces_radius_spread():
    obj = noisy_sphere()
    addon()
    before = relative_spread(positions(obj))
    result = bpy.ops.mesh.beltrami_smooth(flow="mcf", scheme="meyer", steps=20, dt=1e-3, implicit=True)
    check(result == {"FINISHED"}, "operator returned %s" % result)
    after = relative_spread(positions(obj))
    check(before / after >= 3.0, "spread %.3g -> %.3g, only %.2fx" % (before, after, before / after))
    return "relative radius spread %.2e -> %.2e (%.1fx)" % (before, after, before / after)


@test
def every_flow_smooths():
    ratios = {}
    for flow, dt in (("mcf", 1e-3), ("amcf", 1e-3), ("sdf", 1e-5), ("willmore", 1e-5)):
        obj = noisy_sphere()
        addon()
        before = relative_spread(positions(obj))
        bpy.ops.mesh.beltrami_smooth(flow=flow, scheme="meyer", steps=10, dt=dt, implicit=True)
        after = relative_spread(positions(obj))
        ratios[flow] = before / after
        check(np.isfinite(positions(obj)).all(), "%s: non-finite positions" % flow)
        check(before / after > 1.5, "%s: spread %.3g -> %.3g" % (flow, before, after))
    return ", ".join("%s %.1fx" % kv for kv in ratios.items())


@test
def preserve_volume_keeps_volume():
    obj = noisy_sphere()
    addon()
    t = triangles(obj)
    v0 = volume(positions(obj), t)
    bpy.ops.mesh.beltrami_smooth(flow="mcf", scheme="meyer", steps=20, dt=2e-3, implicit=True, preserve_volume=True)
    v1 = volume(positions(obj), t)
    check(abs(v1 / v0 - 1.0) < 0.005, "volume %.6f -> %.6f (%.3f%%)" % (v0, v1, 100 * (v1 / v0 - 1)))
    # The same run without the option shrinks the sphere (r² ≈ 1 − 4t): the option is what holds it.
    obj = noisy_sphere()
    bpy.ops.mesh.beltrami_smooth(flow="mcf", scheme="meyer", steps=20, dt=2e-3, implicit=True, preserve_volume=False)
    v2 = volume(positions(obj), t)
    check(v2 / v0 < 0.95, "without preserve volume the volume went %.6f -> %.6f" % (v0, v2))
    return "volume change %.4f%% (without the option %.1f%%)" % (100 * (v1 / v0 - 1), 100 * (v2 / v0 - 1))


@test
def edit_mode_moves_only_selected_vertices():
    obj = noisy_sphere()
    addon()
    p0 = positions(obj)
    selected = p0[:, 2] > 0.0
    select_vertices(obj, selected)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_mode(type="VERT")
    result = bpy.ops.mesh.beltrami_smooth(flow="mcf", scheme="meyer", steps=10, dt=1e-3)
    check(result == {"FINISHED"}, "operator returned %s" % result)
    check(obj.mode == "EDIT", "left Edit mode")
    bpy.ops.object.mode_set(mode="OBJECT")
    p1 = positions(obj)
    check((p1[~selected] == p0[~selected]).all(), "%d unselected vertices moved" % (p1[~selected] != p0[~selected]).any(axis=1).sum())
    moved = (p1[selected] != p0[selected]).any(axis=1).mean()
    check(moved > 0.9, "only %.0f%% of the selected vertices moved" % (100 * moved))
    return "%d selected, %d pinned bit for bit" % (selected.sum(), (~selected).sum())


@test
def diverging_time_step_is_an_error_and_leaves_mesh():
    obj = noisy_sphere()
    addon()
    p0 = positions(obj)
    try:
        bpy.ops.mesh.beltrami_smooth(flow="mcf", scheme="meyer", steps=50, dt=10.0, implicit=False, adaptive=False)
    except RuntimeError as e:
        message = str(e)
    else:
        raise AssertionError("explicit dt = 10 did not report an error")
    check("beltrami" in message and "diverged" in message, "message: %s" % message)
    check((positions(obj) == p0).all(), "the mesh changed")
    return message.strip().splitlines()[0]


@test
def progress_reports_and_cancels():
    obj = noisy_sphere(3)
    nat = package()
    p, t = positions(obj), triangles(obj)
    seen = []
    out = nat.smooth(p, t, flow="mcf", steps=5, dt=1e-3, progress=lambda s, n: seen.append((s, n)))
    check(seen and seen[-1] == (5, 5), "progress calls %s" % seen)
    check(out.shape == p.shape and not (out == p).all(), "no smoothing happened")
    try:
        nat.smooth(p, t, flow="mcf", steps=50, dt=1e-3, progress=lambda s, n: s >= 2)
    except nat.Cancelled as e:
        check(e.kind == "cancelled", "kind %s" % e.kind)
    else:
        raise AssertionError("returning True from progress did not cancel")


def cap_setup(subdivisions=4, z0=0.75):
    obj = ico_sphere(1.0, subdivisions)
    p = positions(obj)
    cap = p[:, 2] > z0
    q = p.copy()
    q[cap, 2] = z0 + 0.3 * (q[cap, 2] - z0)  # squash the cap towards its base plane
    set_positions(obj, q)
    select_vertices(obj, cap)
    return obj, cap


@test
def fairing_a_cap_restores_the_sphere():
    errors = {}
    for flow in ("sdf", "willmore"):
        obj, cap = cap_setup()
        addon()
        before = np.abs(np.linalg.norm(positions(obj)[cap], axis=1) - 1.0).max()
        bpy.ops.object.mode_set(mode="EDIT")
        result = bpy.ops.mesh.beltrami_fair_selection(flow=flow, continuity="g1")
        check(result == {"FINISHED"}, "operator returned %s" % result)
        bpy.ops.object.mode_set(mode="OBJECT")
        err = np.abs(np.linalg.norm(positions(obj)[cap], axis=1) - 1.0).max()
        errors[flow] = (before, err)
        check(err < 0.01, "%s: cap radius error %.4f (was %.4f)" % (flow, err, before))
    return ", ".join("%s %.3f -> %.4f" % (f, a, b) for f, (a, b) in errors.items())


@test
def non_manifold_mesh_is_handled_without_moving_fixed_vertices():
    # Three faces on edge (0, 1): both ends non-manifold, every other vertex on the boundary, so no
    # vertex may move. Each operator either reports an error or runs; neither crashes or moves them.
    p = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (1, 1, 1)]
    t = [(0, 1, 2), (1, 0, 3), (0, 1, 4), (1, 5, 2)]
    obj = object_from_arrays("fin", p, t)
    addon()
    p0 = positions(obj)
    select_vertices(obj, np.ones(len(p0), dtype=bool))
    outcomes = []
    for name, op in (("smooth", bpy.ops.mesh.beltrami_smooth), ("fair", bpy.ops.mesh.beltrami_fair_selection),
                     ("fill", bpy.ops.mesh.beltrami_fill_holes)):
        try:
            op()
            outcomes.append("%s ran" % name)
        except RuntimeError as e:
            check("beltrami" in str(e), "%s: unexpected message %s" % (name, e))
            outcomes.append("%s reported an error" % name)
        check((positions(obj)[: len(p0)] == p0).all(), "%s moved a fixed vertex" % name)
    return ", ".join(outcomes)


def boundary_edge_count(obj):
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    n = sum(1 for e in bm.edges if e.is_boundary)
    bm.free()
    return n


def holed_sphere(with_quad=False, both_caps=False):
    """A unit icosphere with its cap above z = 0.8 removed (`both_caps`: also the one below
    z = −0.8, two holes); `with_quad` merges its lowest triangle with a neighbour into a quad."""
    obj = ico_sphere(1.0, 4)
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    cut = (lambda z: abs(z) > 0.8) if both_caps else (lambda z: z > 0.8)
    bmesh.ops.delete(bm, geom=[v for v in bm.verts if cut(v.co.z)], context="VERTS")
    if with_quad:
        bm.faces.ensure_lookup_table()
        low = min(bm.faces, key=lambda f: f.calc_center_median().z)
        bmesh.ops.dissolve_edges(bm, edges=[low.edges[0]])
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()
    return obj


@test
def fill_holes_closes_a_sphere():
    obj = holed_sphere()
    addon()
    p0 = positions(obj)
    check(boundary_edge_count(obj) > 0, "no hole to fill")
    result = bpy.ops.mesh.beltrami_fill_holes(flow="sdf", continuity="g1")
    check(result == {"FINISHED"}, "operator returned %s" % result)
    p1 = positions(obj)
    check(boundary_edge_count(obj) == 0, "%d boundary edges left" % boundary_edge_count(obj))
    check((p1[: len(p0)] == p0).all(), "original vertices moved")
    check(len(p1) > len(p0), "no vertices added")
    r = np.linalg.norm(p1[len(p0):], axis=1)
    check(np.abs(r - 1.0).max() < 0.05, "patch radius off by %.3f" % np.abs(r - 1.0).max())
    return "%d vertices added, patch radius error %.4f" % (len(p1) - len(p0), np.abs(r - 1.0).max())


@test
def fill_holes_writes_the_library_result_vertex_by_vertex():
    # A quad among the faces, so that the add-on's keeping Blender's own faces is exercised too.
    obj = holed_sphere(with_quad=True)
    check(any(len(f.vertices) == 4 for f in obj.data.polygons), "no quad among the faces")
    mod = addon()
    from importlib import import_module

    meshdata = import_module(mod.__name__ + ".meshdata")
    p0, t0 = meshdata.positions(obj.data), meshdata.triangles(obj.data)
    # An explicit dt, so that both sides take the same steps.
    options = dict(flow="sdf", continuity="g1", scheme="meyer", steps=20, dt=1e-2)
    want_p, want_t = package().fill_holes(p0, t0, **options)
    result = bpy.ops.mesh.beltrami_fill_holes(**options)
    check(result == {"FINISHED"}, "operator returned %s" % result)
    p1 = positions(obj)
    check(p1.shape == want_p.shape, "%d vertices, the library returned %d" % (len(p1), len(want_p)))
    # Blender keeps float32 coordinates: each must be the float32 rounding of the library's.
    want32 = want_p.astype(np.float32).astype(np.float64)
    bad = np.flatnonzero((p1 != want32).any(axis=1))
    check(len(bad) == 0, "%d vertices differ, first %s" % (len(bad), bad[:5]))
    got_t = sorted(tuple(sorted(t)) for t in triangles(obj).tolist())
    lib_t = sorted(tuple(sorted(t)) for t in want_t.tolist())
    check(got_t == lib_t, "the triangles differ from the library's")
    return "%d vertices and %d triangles as the library returned them" % (len(p1), len(lib_t))

@test
def fill_holes_by_default_solves_the_steady_state_of_the_chosen_holes():
    obj = holed_sphere(both_caps=True)
    mod = addon()
    from importlib import import_module

    meshdata = import_module(mod.__name__ + ".meshdata")
    p0, t0 = meshdata.positions(obj.data), meshdata.triangles(obj.data)
    open_edges = boundary_edge_count(obj)
    # The library's own default (no flow: Δ²x = 0 solved directly) on loop 0 alone.
    want_p, want_t, reports = package().fill_holes_report(p0, t0, holes=[0])
    check([r.outcome for r in reports] == ["filled"], "library reports %s" % (reports,))
    result = bpy.ops.mesh.beltrami_fill_holes(holes="0")
    check(result == {"FINISHED"}, "operator returned %s" % result)
    p1 = positions(obj)
    check(p1.shape == want_p.shape, "%d vertices, the library returned %d" % (len(p1), len(want_p)))
    want32 = want_p.astype(np.float32).astype(np.float64)
    check((p1 == want32).all(), "the vertices differ from the library's steady state")
    left = boundary_edge_count(obj)
    check(0 < left < open_edges, "%d of %d boundary edges left: not exactly one hole filled" % (left, open_edges))
    r = np.linalg.norm(p1[len(p0):], axis=1)
    check(np.abs(r - 1.0).max() < 0.05, "patch radius off by %.3f" % np.abs(r - 1.0).max())
    return "hole 0 of 2 filled (%d vertices), %d boundary edges left" % (len(p1) - len(p0), left)


@test
def fill_holes_skips_long_holes_and_refuses_a_bad_selection():
    obj = holed_sphere(both_caps=True)
    addon()
    p0 = positions(obj)
    open_edges = boundary_edge_count(obj)
    # Each loop has about as many vertices as boundary edges / 2: a limit of 3 skips both.
    result = bpy.ops.mesh.beltrami_fill_holes(max_hole_vertices=3)
    check(result == {"FINISHED"}, "operator returned %s" % result)
    check(positions(obj).shape == p0.shape and (positions(obj) == p0).all(), "a skipped hole changed the mesh")
    check(boundary_edge_count(obj) == open_edges, "a skipped hole was closed")
    try:
        bpy.ops.mesh.beltrami_fill_holes(holes="0,x")
        check(False, "a selection with 'x' was accepted")
    except RuntimeError as e:
        check("not a loop index" in str(e), "unexpected message %s" % e)
    check((positions(obj) == p0).all(), "a refused selection changed the mesh")
    return "both holes skipped at 3 vertices; 'x' refused"


main(__file__)
