"""A tiny test runner for scripts that run inside Blender (``blender -b --python``) or under the
``bpy`` module (``python run_bpy.py``).

Each test script defines functions decorated with :func:`test` and ends with :func:`main`. Results
go to stdout (``PASS name`` / ``FAIL name: why``) and, one JSON object a line, to the file named by
``BELTRAMI_TEST_RESULTS``; ``scripts/test-blender`` counts those. The add-on is installed from the
zip named by ``BELTRAMI_ZIP`` into the user folders (``BLENDER_USER_*``, temporary) on first use.
"""

import json
import math
import os
import subprocess
import sys
import time
import traceback

import bpy
import numpy as np

_TESTS = []
VERSION = bpy.app.version
EXTENSIONS = VERSION >= (4, 2, 0)


def test(fn):
    _TESTS.append(fn)
    return fn


class Skip(Exception):
    """Raised by a test whose precondition is missing (counted as skipped, not passed)."""


def check(cond, message):
    if not cond:
        raise AssertionError(message)


# --- the add-on ---------------------------------------------------------------------------------

_module = None


def addon_module_name():
    return "bl_ext.user_default.beltrami" if EXTENSIONS else "beltrami"


def install_addon():
    """Installs the built zip the way a user would and enables it; returns the module name."""
    zip_path = extension_zip() if EXTENSIONS else os.environ["BELTRAMI_ZIP"]
    if EXTENSIONS:
        bpy.ops.extensions.package_install_files(
            filepath=zip_path, repo="user_default", enable_on_install=True
        )
    else:
        bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
        bpy.ops.preferences.addon_enable(module="beltrami")
    return addon_module_name()


def addon():
    """The enabled add-on's Python module (installing it first when this process has not)."""
    global _module
    if _module is None:
        name = addon_module_name()
        if name not in bpy.context.preferences.addons:
            install_addon()
        check(name in bpy.context.preferences.addons, "%s is not among the enabled add-ons" % name)
        _module = sys.modules[name]
    return _module


def extension_zip():
    """The 4.2+ extension zip: ``BELTRAMI_EXTENSION_ZIP``, else the one blender_addon/build wrote
    beside the legacy ``BELTRAMI_ZIP``."""
    legacy = os.environ["BELTRAMI_ZIP"]
    default = os.path.join(os.path.dirname(legacy),
                           os.path.basename(legacy).replace("beltrami-blender-", "beltrami-blender-extension-", 1))
    return os.environ.get("BELTRAMI_EXTENSION_ZIP") or default


def core():
    """The add-on's access module to the ``beltrami`` package (``core.py``)."""
    from importlib import import_module

    return import_module(addon().__name__ + ".core")


def package():
    """The ``beltrami`` Python package as the enabled add-on uses it."""
    return core().load()


# --- scenes and meshes --------------------------------------------------------------------------


def fresh_scene():
    if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    for mesh in list(bpy.data.meshes):
        bpy.data.meshes.remove(mesh)


def activate(obj):
    for o in bpy.context.view_layer.objects:
        if o is not None:  # a view layer can hold stale entries right after removals
            o.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def ico_sphere(radius=1.0, subdivisions=4):
    fresh_scene()
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=radius)
    return activate(bpy.context.active_object)


def uv_sphere(radius=1.0, segments=64, rings=32):
    fresh_scene()
    bpy.ops.mesh.primitive_uv_sphere_add(segments=segments, ring_count=rings, radius=radius)
    return activate(bpy.context.active_object)


def object_from_arrays(name, positions, triangles):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(map(float, p)) for p in positions], [], [tuple(map(int, t)) for t in triangles])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return activate(obj)


def positions(obj):
    mesh = obj.data
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def set_positions(obj, p):
    obj.data.vertices.foreach_set("co", np.ascontiguousarray(p, dtype=np.float32).ravel())
    obj.data.update()


def triangles(obj):
    mesh = obj.data
    mesh.calc_loop_triangles()
    t = np.empty(3 * len(mesh.loop_triangles), dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", t)
    return t.reshape(-1, 3)


def point_attribute(obj, name):
    attr = obj.data.attributes[name]
    out = np.empty(len(obj.data.vertices), dtype=bool if attr.data_type == "BOOLEAN" else np.float32)
    attr.data.foreach_get("value", out)
    return out


def point_vectors(obj, name):
    """A FLOAT_VECTOR POINT attribute as (N, 3) float32."""
    attr = obj.data.attributes[name]
    out = np.empty(3 * len(obj.data.vertices), dtype=np.float32)
    attr.data.foreach_get("vector", out)
    return out.reshape(-1, 3)


def volume(p, t):
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def select_vertices(obj, mask):
    """Sets the vertex selection (Object mode) and flushes it to edges and faces."""
    mesh = obj.data
    mask = np.asarray(mask, dtype=bool)
    mesh.vertices.foreach_set("select", mask)
    ev = np.empty(2 * len(mesh.edges), dtype=np.int32)
    mesh.edges.foreach_get("vertices", ev)
    mesh.edges.foreach_set("select", mask[ev.reshape(-1, 2)].all(axis=1))
    mesh.polygons.foreach_set("select", np.array([mask[list(f.vertices)].all() for f in mesh.polygons], dtype=bool))
    mesh.update()


def cli():
    path = os.environ.get("BELTRAMI_CLI", "")
    if not path or not os.path.isfile(path):
        raise Skip("no command-line program at BELTRAMI_CLI=%r" % path)
    return path


def run_cli(*args):
    r = subprocess.run([cli(), *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError("beltrami %s failed: %s" % (" ".join(args), r.stderr.strip()))
    return r


# --- running ------------------------------------------------------------------------------------


def main(script_file):
    results_path = os.environ.get("BELTRAMI_TEST_RESULTS")
    script = os.path.basename(script_file)
    tag = "blender %d.%d.%d" % VERSION[:3]
    failed = 0
    records = []
    for fn in _TESTS:
        name = "%s::%s" % (os.path.splitext(script)[0], fn.__name__)
        t0 = time.perf_counter()
        try:
            fresh_scene()
            detail = fn()
            outcome = "passed"
        except Skip as e:
            outcome, detail = "skipped", str(e)
        except Exception as e:
            outcome = "failed"
            detail = "%s: %s" % (type(e).__name__, e)
            traceback.print_exc()
        dt = time.perf_counter() - t0
        failed += outcome == "failed"
        word = {"passed": "PASS", "failed": "FAIL", "skipped": "SKIP"}[outcome]
        print("[%s] %s %s (%.2fs)%s" % (tag, word, name, dt, (": %s" % detail) if detail else ""), flush=True)
        records.append({"name": name, "outcome": outcome, "detail": detail, "blender": tag, "seconds": dt})
        if results_path:
            with open(results_path, "a", encoding="utf-8") as f:
                f.write(json.dumps(records[-1]) + "\n")
    if failed:
        raise SystemExit(1)
