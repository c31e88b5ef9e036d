"""The add-on's bundled ``beltrami`` package outside Blender: `python3 standalone_package.py ADDON_DIR`
imports it through the add-on's ``core`` module from an unpacked legacy zip (no bpy) and checks it
against closed forms. Results go to BELTRAMI_TEST_RESULTS like the Blender scripts'."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import traceback

import numpy as np

addon_dir = os.path.abspath(sys.argv[1])
sys.path.insert(0, addon_dir)
from beltrami import core  # noqa: E402

bl = core.load()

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



class Skip(Exception):
    """A test whose precondition is missing (counted as skipped)."""


def vertex_normals(p, t):
    """Area-weighted unit vertex normals."""
    t = t.astype(np.intp)
    fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, t[:, k], fn)
    return n / np.linalg.norm(n, axis=1)[:, None]


def raises(exc, fn, *args, **kwargs):
    try:
        fn(*args, **kwargs)
    except exc as e:
        return e
    raise AssertionError("%s(%s) did not raise %s" % (fn.__name__, kwargs, exc.__name__))


@test
def imports_without_blender():
    check("bpy" not in sys.modules, "bpy was imported")
    check(core.available(), "beltrami package unavailable: %s" % core.unavailable_reason())
    bundled = os.path.join(addon_dir, "beltrami", "vendor", "beltrami") + os.sep
    for module in (bl, bl._native):
        check(module.__file__.startswith(bundled), "%s not bundled: %s" % (module.__name__, module.__file__))
    return "beltrami %s" % core.version()


@test
def sphere_curvature_closed_form():
    p, t = icosphere(3.0, 4)
    c = bl.curvature(p, t, scheme="meyer")
    check(c.valid.all(), "invalid vertices on a closed sphere")
    check(np.abs(c.mean * 3.0 - 1.0).max() < 0.01, "H r off by %.4f" % np.abs(c.mean * 3.0 - 1.0).max())
    # The mean curvature normal ½Δx points inwards with length H.
    n = vertex_normals(p, t)
    check(np.allclose(c.mean_curvature_normal, -c.mean[:, None] * n, atol=2e-3), "mean curvature normal is not -H n")


@test
def operator_rows_sum_to_zero():
    try:
        import scipy  # noqa: F401  (the package's matrix functions need it)
    except ImportError:
        raise Skip("no scipy for beltrami.laplacian") from None
    p, t = icosphere(1.0, 3)
    for scheme in ("meyer", "fitting", "polthier"):
        L = bl.laplacian(p, t, scheme=scheme)
        check(L.shape == (len(p), len(p)), "%s: shape %s" % (scheme, L.shape))
        sums = np.abs(L @ np.ones(len(p))).max()
        check(sums <= 1e-10 * abs(L).sum(axis=1).max(), "%s: L·1 = %.3g" % (scheme, sums))


@test
def errors_are_typed_and_name_the_element():
    p, t = icosphere(1.0, 1)
    e = raises(bl.InvalidInputError, bl.curvature, p[:, :2], t)
    check(e.argument == "V" and isinstance(e, ValueError), "%r: %s" % (e.argument, e))
    e = raises(bl.InvalidInputError, bl.curvature, p, np.vstack([t, [[0, 1, 999]]]))
    check(e.face == len(t) and e.vertex == 999, "face %r vertex %r: %s" % (e.face, e.vertex, e))
    e = raises(bl.InvalidInputError, bl.curvature, p, t.astype(np.float64) + 0.4)
    check(e.argument == "F" and e.face == 0, "%r face %r: %s" % (e.argument, e.face, e))
    for kwargs, argument in ((dict(steps=-1), "steps"), (dict(steps=2.5), "steps"), (dict(dt=-1.0), "dt"),
                             (dict(scheme=7), "scheme"), (dict(fixed=np.full(len(p), 0.5)), "fixed")):
        e = raises(bl.InvalidInputError, bl.smooth, p, t, **kwargs)
        check(e.argument == argument or argument in str(e), "%s: %s" % (kwargs, e))


@test
def masks_and_progress_follow_the_package_conventions():
    p, t = icosphere(1.0, 1)
    # A mask value of 256 pins its vertex (non-zero), as 1 does.
    pinned = np.zeros(len(p), dtype=np.int64)
    pinned[3] = 256
    out = bl.smooth(p, t, steps=1, dt=1e-3, fixed=pinned)
    check((out[3] == p[3]).all(), "mask value 256 did not pin its vertex")
    check(not (out[4] == p[4]).all(), "an unpinned vertex did not move")
    # A true value cancels (the add-on's Esc); None and false values go on.
    for stop in (np.True_, 1, True):
        e = raises(bl.Cancelled, bl.smooth, p, t, steps=5, dt=1e-4, progress=lambda step, total, stop=stop: stop)
        check(e.kind == "cancelled", "kind %s" % e.kind)
    for go_on in (None, False, np.False_, 0):
        bl.smooth(p, t, steps=2, dt=1e-4, progress=lambda step, total, go_on=go_on: go_on)


@test
def flows_keep_their_closed_forms():
    p, t = icosphere(1.0, 2)
    # Volume-preserving mean curvature flow keeps the unit sphere's size; without it r² = 1 − 4t.
    shrunk = np.linalg.norm(bl.smooth(p, t, steps=5, dt=0.02), axis=1).mean()
    kept = np.linalg.norm(bl.smooth(p, t, steps=5, dt=0.02, preserve_volume=True), axis=1).mean()
    check(abs(kept - 1.0) < 0.02 < abs(shrunk - 1.0), "radius %.4f kept, %.4f shrunk" % (kept, shrunk))
    region = np.zeros(len(p), dtype=bool)
    region[:5] = True
    out = bl.fair_region(p, t, region)  # the steady state
    check((out[~region] == p[~region]).all(), "fairing moved vertices outside the region")


@test
def missing_package_is_reported_not_a_crash():
    # The add-on without its vendor/ folder: `import beltrami` then finds the add-on itself.
    tmp = tempfile.mkdtemp()
    try:
        shutil.copytree(os.path.join(addon_dir, "beltrami"), os.path.join(tmp, "beltrami"),
                        ignore=shutil.ignore_patterns("vendor"))
        code = ("import sys; sys.path.insert(0, %r); from beltrami import core; "
                "print(core.available()); print(core.unavailable_reason())\n"
                "try:\n    core.load()\nexcept core.Unavailable as e:\n    print('raised', e)" % tmp)
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    finally:
        shutil.rmtree(tmp)
    check(r.returncode == 0, "crashed: %s" % r.stderr)
    out = r.stdout.splitlines()
    check(out[0] == "False" and "beltrami package unavailable" in out[1] and out[2].startswith("raised"), "got %s" % out)


failed = 0
for fn in TESTS:
    try:
        detail, outcome = fn(), "passed"
    except Skip as e:
        detail, outcome = str(e), "skipped"
    except Exception as e:
        detail, outcome = "%s: %s" % (type(e).__name__, e), "failed"
        traceback.print_exc()
    failed += outcome == "failed"
    name = "standalone_package::" + fn.__name__
    word = {"passed": "PASS", "failed": "FAIL", "skipped": "SKIP"}[outcome]
    print("[blender none] %s %s%s" % (word, name, ": %s" % detail if detail else ""))
    if os.environ.get("BELTRAMI_TEST_RESULTS"):
        with open(os.environ["BELTRAMI_TEST_RESULTS"], "a") as f:
            f.write(json.dumps({"name": name, "outcome": outcome, "detail": detail, "blender": "none"}) + "\n")
sys.exit(1 if failed else 0)
