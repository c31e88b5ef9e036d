"""Meshes built in numpy for the tests (independent of the library's own shapes), and the optional
real meshes of BELTRAMI_CGAL_DATA."""

import os

import numpy as np


def icosphere(level=3, radius=1.0):
    """An icosahedron subdivided `level` times, projected to the sphere; counter-clockwise outward."""
    t = (1.0 + 5 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
         (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
         (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    V = [np.array(p, float) / np.linalg.norm(p) for p in v]
    F = list(f)
    for _ in range(level):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = V[a] + V[b]
                V.append(p / np.linalg.norm(p))
                mid[key] = len(V) - 1
            return mid[key]

        new = []
        for a, b, c in F:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        F = new
    return radius * np.array(V), np.array(F, dtype=np.int64)


def torus(nu=64, nv=32, big_r=1.0, small_r=0.4, jitter=0.0, seed=0):
    """A torus of nu × nv quads split into triangles, counter-clockwise outward."""
    u = 2 * np.pi * np.arange(nu) / nu
    v = 2 * np.pi * np.arange(nv) / nv
    uu, vv = np.meshgrid(u, v, indexing="ij")
    if jitter:
        rng = np.random.default_rng(seed)
        uu = uu + rng.uniform(-jitter, jitter, uu.shape) * 2 * np.pi / nu
        vv = vv + rng.uniform(-jitter, jitter, vv.shape) * 2 * np.pi / nv
    x = (big_r + small_r * np.cos(vv)) * np.cos(uu)
    y = (big_r + small_r * np.cos(vv)) * np.sin(uu)
    z = small_r * np.sin(vv)
    V = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    idx = lambda i, j: (i % nu) * nv + (j % nv)  # noqa: E731
    F = []
    for i in range(nu):
        for j in range(nv):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            F += [(a, b, c), (a, c, d)]
    return V, np.array(F, dtype=np.int64)


def ellipsoid(level=5, axes=(1.0, 0.8, 0.6)):
    V, F = icosphere(level)
    return V * np.asarray(axes), F


def grid(n=10):
    """A flat (n+1)² grid in the xy-plane: an open mesh with one boundary loop."""
    x, y = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="ij")
    V = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    F = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, \
                i * (n + 1) + j + 1
            F += [(a, b, c), (a, c, d)]
    return V, np.array(F, dtype=np.int64)


def sphere_with_hole(level=3):
    """An icosphere with the faces around one vertex removed (one boundary loop)."""
    V, F = icosphere(level)
    keep = ~(F == 0).any(axis=1)
    return V, F[keep]


def read_off(path):
    """OFF, polygons fan-triangulated."""
    with open(path) as fh:
        words = []
        for line in fh:
            line = line.split("#", 1)[0]
            words += line.split()
    k = 1 if words[0].upper().endswith("OFF") else 0
    nv, nf = int(words[k]), int(words[k + 1])
    k += 3
    V = np.array(words[k:k + 3 * nv], dtype=float).reshape(nv, 3)
    k += 3 * nv
    F = []
    for _ in range(nf):
        m = int(words[k])
        poly = [int(w) for w in words[k + 1:k + 1 + m]]
        k += 1 + m
        F += [(poly[0], poly[i], poly[i + 1]) for i in range(1, m - 1)]
    return V, np.array(F, dtype=np.int64)


def cgal_meshes(limit=4, max_faces=60000):
    """A few real meshes of BELTRAMI_CGAL_DATA (`meshes/*.off`), the smallest first; [] unset."""
    root = os.environ.get("BELTRAMI_CGAL_DATA")
    if not root:
        return []
    folder = os.path.join(root, "meshes")
    if not os.path.isdir(folder):
        return []
    paths = sorted((os.path.getsize(os.path.join(folder, p)), p) for p in os.listdir(folder)
                   if p.endswith(".off"))
    out = []
    for _, p in paths:
        try:
            V, F = read_off(os.path.join(folder, p))
        except (ValueError, IndexError):
            continue
        if 100 <= len(F) <= max_faces:
            out.append((p, V, F))
        if len(out) >= limit:
            break
    return out
