"""Benchmark, not a test (run by scripts/bench-blender): the add-on's Smooth (semi-implicit mean
curvature flow, one step) against Blender's Laplacian Smooth modifier (one iteration, defaults) on the
same ico spheres, and curvature of a 1.3M-triangle mesh (read, compute, write attributes)."""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from harness import addon, activate, fresh_scene, package, positions, set_positions, triangles  # noqa: E402

REPEATS = int(os.environ.get("BELTRAMI_BENCH_REPEATS", "3"))


def noisy_ico(subdivisions):
    fresh_scene()
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=1.0)
    obj = activate(bpy.context.active_object)
    p = positions(obj)
    rng = np.random.default_rng(1)
    set_positions(obj, p * (1.0 + 0.01 * rng.standard_normal(len(p)))[:, None])
    return obj


def copy_of(obj):
    dup = obj.copy()
    dup.data = obj.data.copy()
    bpy.context.scene.collection.objects.link(dup)
    return activate(dup)


def timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def smooth_vs_laplacian(subdivisions):
    base = noisy_ico(subdivisions)
    n = len(base.data.vertices)
    ours, theirs, core = [], [], []
    nat = package()
    p, t = positions(base), triangles(base)
    for _ in range(REPEATS):
        obj = copy_of(base)
        ours.append(timed(lambda: bpy.ops.mesh.beltrami_smooth(flow="mcf", scheme="meyer", steps=1, dt=1e-3, implicit=True)))
        bpy.data.objects.remove(obj, do_unlink=True)
        core.append(timed(lambda: nat.smooth(p, t, flow="mcf", scheme="meyer", steps=1, dt=1e-3, implicit=True)))
    # The modifier takes minutes at 164k vertices (its solve dominates): timed once.
    for _ in range(1):
        obj = copy_of(base)
        mod = obj.modifiers.new("LaplacianSmooth", "LAPLACIANSMOOTH")  # defaults: 1 iteration
        theirs.append(timed(lambda: bpy.ops.object.modifier_apply(modifier=mod.name)))
        bpy.data.objects.remove(obj, do_unlink=True)
    a, b, c = min(ours), min(theirs), min(core)
    print("smooth  %7d vertices  beltrami Smooth %.3f s (core %.3f s)  Laplacian Smooth modifier %.2f s (once)  ratio %.0fx"
          % (n, a, c, b, b / a), flush=True)
    return n, a, b


def curvature_big(subdivisions=9):
    fresh_scene()
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=1.0)
    obj = activate(bpy.context.active_object)
    nf = len(obj.data.polygons)
    # H and K alone (the goal's measure); the jet's principal curvatures, on by default, once apart.
    times = [timed(lambda: bpy.ops.mesh.beltrami_curvature(scheme="meyer", principal=False)) for _ in range(REPEATS)]
    with_principal = timed(lambda: bpy.ops.mesh.beltrami_curvature(scheme="meyer", principal=True))
    from importlib import import_module
    meshdata = import_module(addon().__name__ + ".meshdata")
    t0 = time.perf_counter()
    p = meshdata.positions(obj.data)
    tr = meshdata.triangles(obj.data)
    t1 = time.perf_counter()
    c = package().curvature(p, tr, scheme="meyer")
    t2 = time.perf_counter()
    print("curvature %d triangles, %d vertices: operator %.3f s (read %.3f s, core %.3f s); goal < 2 s"
          % (nf, len(p), min(times), t1 - t0, t2 - t1), flush=True)
    print("curvature %d triangles with principal curvatures: operator %.3f s (once)" % (nf, with_principal), flush=True)
    return nf, min(times)


addon()
print("Blender %s, %d repeats, best time of each" % (bpy.app.version_string, REPEATS), flush=True)
for label, run in (("smooth 41k", lambda: smooth_vs_laplacian(7)), ("smooth 164k", lambda: smooth_vs_laplacian(8)),
                   ("curvature 1.3M", curvature_big)):
    try:
        run()
    except Exception as e:  # a benchmark reports what it could not measure and goes on
        print("%s: not measured: %s" % (label, e), flush=True)
