"""The add-on's numpy API outside Blender: `python3 standalone_native.py ADDON_DIR` imports
`beltrami.native` from an unpacked add-on (no bpy), loads the bundled library and checks it against
closed forms. Results go to BELTRAMI_TEST_RESULTS like the Blender scripts'."""

import json
import os
import subprocess
import sys
import traceback

import numpy as np

addon_dir = os.path.abspath(sys.argv[1])
sys.path.insert(0, addon_dir)
from beltrami import native  # noqa: E402

TESTS = []


def test(fn):
    TESTS.append(fn)
    return fn


def check(cond, message):
    if not cond:
        raise AssertionError(message)


def icosphere(radius, subdivisions):
    """Loop-subdivided, projected icosahedron built in numpy (faces counter-clockwise from outside)."""
    g = (1 + 5**0.5) / 2
    p = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g), (0, -1, -g), (0, 1, -g),
         (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    p = [np.array(v, dtype=float) / np.linalg.norm(v) for v in p]
    for _ in range(subdivisions):
        mid = {}

        def m(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                v = p[a] + p[b]
                p.append(v / np.linalg.norm(v))
                mid[key] = len(p) - 1
            return mid[key]

        f = [t for a, b, c in f for t in ((a, m(a, b), m(c, a)), (b, m(b, c), m(a, b)), (c, m(c, a), m(b, c)),
                                          (m(a, b), m(b, c), m(c, a)))]
    return radius * np.array(p), np.array(f, dtype=np.uint32)


@test
def imports_without_blender():
    check("bpy" not in sys.modules, "bpy was imported")
    check(native.available(), "native core unavailable: %s" % native.unavailable_reason())
    check(native.library_path().startswith(addon_dir), "library not bundled: %s" % native.library_path())
    return "core %s" % native.version()


@test
def sphere_curvature_closed_form():
    p, t = icosphere(3.0, 4)
    c = native.curvature(p, t, scheme="meyer", mean_normal=True)
    check(c.valid.all(), "invalid vertices on a closed sphere")
    check(np.abs(c.mean * 3.0 - 1.0).max() < 0.01, "H r off by %.4f" % np.abs(c.mean * 3.0 - 1.0).max())
    # The mean curvature normal ½Δx points inwards with length H.
    n = native.vertex_normals(p, t)
    check(np.allclose(c.mean_normal, -c.mean[:, None] * n, atol=2e-3), "mean curvature normal is not -H n")


@test
def operator_rows_sum_to_zero():
    p, t = icosphere(1.0, 3)
    for scheme in ("meyer", "fitting", "polthier"):
        offsets, cols, vals = native.operator_csr(p, t, scheme=scheme)
        check(len(offsets) == len(p) + 1 and offsets[-1] == len(vals), "%s: CSR shape" % scheme)
        sums = np.add.reduceat(vals, offsets[:-1])
        scale = np.add.reduceat(np.abs(vals), offsets[:-1])
        check(np.abs(sums).max() <= 1e-10 * scale.max(), "%s: L·1 = %.3g" % (scheme, np.abs(sums).max()))


@test
def inputs_are_checked_in_python():
    p, t = icosphere(1.0, 1)
    for bad, what in ((p[:, :2], "positions"), (None, "triangles")):
        try:
            native.curvature(p if what == "triangles" else bad, t[:, :2] if what == "triangles" else t)
        except ValueError as e:
            check(what in str(e), "message %s" % e)
        else:
            raise AssertionError("bad %s accepted" % what)
    try:
        native.curvature(p, np.vstack([t, [[0, 1, 999]]]))
    except native.BeltramiError as e:
        check(e.status == "invalid mesh" and "999" in e.message, "%s: %s" % (e.status, e.message))
    else:
        raise AssertionError("an out-of-range index was accepted")


@test
def coercions_are_refused_with_the_argument_named():
    p, t = icosphere(1.0, 1)
    n = len(p)

    def refused(exc, needle, fn, *args, **kwargs):
        try:
            fn(*args, **kwargs)
        except exc as e:
            check(needle in str(e), "%s: message %r should name %r" % (exc.__name__, str(e), needle))
        else:
            raise AssertionError("%s(%r) accepted" % (fn.__name__, kwargs or args[2:]))

    refused(TypeError, "triangles", native.curvature, p, t.astype(np.float64) + 0.4)
    refused(ValueError, "steps", native.smooth, p, t, steps=2**64)
    refused(ValueError, "steps", native.smooth, p, t, steps=-1)
    refused(TypeError, "steps", native.smooth, p, t, steps=2.5)
    refused(ValueError, "scheme", native.curvature, p, t, scheme="meyer\0x")
    refused(TypeError, "scheme", native.curvature, p, t, scheme=7)
    refused(TypeError, "fixed", native.smooth, p, t, steps=1, fixed=np.full(n, 0.5))
    # A mask value of 256 pins its vertex (non-zero), as 1 does.
    pinned = np.zeros(n, dtype=np.int64)
    pinned[3] = 256
    out = native.smooth(p, t, steps=1, dt=1e-3, fixed=pinned)
    check((out[3] == p[3]).all(), "mask value 256 did not pin its vertex")
    check(not (out[4] == p[4]).all(), "an unpinned vertex did not move")
    # Callbacks returning numpy booleans or 0 cancel; None goes on.
    for stop in (np.False_, 0, False):
        try:
            native.smooth(p, t, steps=5, dt=1e-4, progress=lambda step, total, stop=stop: stop)
        except native.Cancelled:
            pass
        else:
            raise AssertionError("progress returning %r did not cancel" % (stop,))
    native.smooth(p, t, steps=2, dt=1e-4, progress=lambda step, total: None)
    native.smooth(p, t, steps=2, dt=1e-4, progress=lambda step, total: np.True_)


@test
def options_are_checked_by_the_core_builders():
    p, t = icosphere(1.0, 2)
    for kwargs, needle in ((dict(dt=-1.0), "got -1"), (dict(steps=0), "steps must be at least 1")):
        try:
            native.smooth(p, t, **kwargs)
        except native.BeltramiError as e:
            check(e.status == "invalid option" and needle in e.message, "%s: %s" % (e.status, e.message))
        else:
            raise AssertionError("smooth(%r) accepted" % kwargs)
    # Volume-preserving mean curvature flow keeps the unit sphere's size; without it r² = 1 − 4t.
    shrunk = np.linalg.norm(native.smooth(p, t, steps=5, dt=0.02), axis=1).mean()
    kept = np.linalg.norm(native.smooth(p, t, steps=5, dt=0.02, preserve_volume=True), axis=1).mean()
    check(abs(kept - 1.0) < 0.02 < abs(shrunk - 1.0), "radius %.4f kept, %.4f shrunk" % (kept, shrunk))
    # The steady state is for fairing only.
    region = np.zeros(len(p), dtype=bool)
    region[:5] = True
    out = native.fair_region(p, t, region, flow="steady")
    check((out[~region] == p[~region]).all(), "fairing moved vertices outside the region")
    try:
        native.smooth(p, t, flow="steady")
    except native.BeltramiError as e:
        check("steady" in e.message, e.message)
    else:
        raise AssertionError("smoothing accepted the steady state")


@test
def missing_library_is_reported_not_a_crash():
    code = ("import sys; sys.path.insert(0, %r); from beltrami import native; "
            "print(native.available()); print(native.unavailable_reason())\n"
            "try:\n    native.curvature([[0,0,0]], [[0,0,0]])\nexcept native.NativeUnavailable as e:\n    print('raised', e)"
            % addon_dir)
    env = dict(os.environ, BELTRAMI_LIBRARY="/nonexistent/libbeltrami.so")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    check(r.returncode == 0, "crashed: %s" % r.stderr)
    out = r.stdout.splitlines()
    check(out[0] == "False" and "native core unavailable" in out[1] and out[2].startswith("raised"), "got %s" % out)


failed = 0
for fn in TESTS:
    try:
        detail, outcome = fn(), "passed"
    except Exception as e:
        detail, outcome = "%s: %s" % (type(e).__name__, e), "failed"
        traceback.print_exc()
    failed += outcome == "failed"
    name = "standalone_native::" + fn.__name__
    print("[blender none] %s %s%s" % ("PASS" if outcome == "passed" else "FAIL", name, ": %s" % detail if detail else ""))
    if os.environ.get("BELTRAMI_TEST_RESULTS"):
        with open(os.environ["BELTRAMI_TEST_RESULTS"], "a") as f:
            f.write(json.dumps({"name": name, "outcome": outcome, "detail": detail, "blender": "none"}) + "\n")
sys.exit(1 if failed else 0)
