"""Flows, fairing and hole filling against the same computations written with libigl's matrices
and scipy's solvers, and the progress and cancellation contract."""

import os
import signal
import threading

import igl
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import beltrami
from meshes import icosphere, sphere_with_hole, torus


def libigl_implicit_mcf(V, F, dt, steps):
    """Desbrun et al.'s implicit fairing with Meyer's operator: (M − dt C) x⁺ = M x, the matrices
    of the current surface each step."""
    X = V.copy()
    for _ in range(steps):
        C = igl.cotmatrix(X, F)
        M = igl.massmatrix(X, F, igl.MASSMATRIX_TYPE_VORONOI)
        X = spla.spsolve((M - dt * C).tocsc(), M @ X)
    return X


def test_implicit_mean_curvature_flow_equals_libigl_implicit_fairing():
    V, F = torus(40, 20, jitter=0.3, seed=3)
    dt = 2e-3
    got = beltrami.smooth(V, F, flow="mcf", steps=3, dt=dt)
    want = libigl_implicit_mcf(V, F, dt, 3)
    assert np.abs(got - want).max() < 1e-9
    assert not np.array_equal(got, V)


def test_explicit_flow_equals_forward_euler_with_libigl_matrices():
    V, F = icosphere(3)
    V = V * (1 + 0.02 * np.random.default_rng(0).normal(size=(len(V), 1)))
    dt = 1e-5
    got = beltrami.smooth(V, F, flow="mcf", steps=2, dt=dt, implicit=False)
    X = V.copy()
    for _ in range(2):
        C = igl.cotmatrix(X, F)
        m = igl.massmatrix(X, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
        X = X + dt * (C @ X) / m[:, None]
    assert np.abs(got - X).max() < 1e-12


def test_sphere_shrinks_by_the_closed_form_under_mean_curvature_flow():
    V, F = icosphere(4)
    t, steps = 0.05, 50
    out = beltrami.smooth(V, F, flow="mcf", steps=steps, dt=t / steps)
    r = np.linalg.norm(out, axis=1).mean()
    # r(t)² = r₀² − 4t.
    assert abs(r - np.sqrt(1 - 4 * t)) < 5e-3


def libigl_steady_fairing(V, F, free, k, passes=3):
    """Δᵏx = 0 on the free vertices with libigl's cotangent and mixed-area matrices, each pass with
    the previous pass's weights."""
    X = V.copy()
    held = ~free
    for _ in range(passes):
        C = igl.cotmatrix(X, F).tocsr()
        Minv = sp.diags(1.0 / igl.massmatrix(X, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal())
        A = C
        for _ in range(k - 1):
            A = C @ Minv @ A
        A = A.tocsr()
        rhs = -A[free][:, held] @ X[held]
        X = X.copy()
        X[free] = spla.spsolve(A[free][:, free].tocsc(), rhs)
    return X


@pytest.mark.parametrize("continuity,k", [("g0", 1), ("g1", 2), ("g2", 3)])
def test_steady_fairing_equals_the_libigl_solve(continuity, k):
    V, F = icosphere(3)
    free = V[:, 2] > 0.6
    rng = np.random.default_rng(1)
    V = V.copy()
    V[free] += 0.05 * rng.normal(size=(free.sum(), 3))
    got = beltrami.fair_region(V, F, region=free, continuity=continuity)
    want = libigl_steady_fairing(V, F, free, k)
    assert np.abs(got - want).max() < 1e-8
    # Every other vertex stays, bit for bit.
    assert np.array_equal(got[~free], V[~free])


def test_flow_fairing_moves_only_the_region():
    V, F = icosphere(3)
    region = V[:, 2] > 0.6
    got = beltrami.fair_region(beltrami.Mesh(V, F), region=region, flow="sdf", steps=5)
    assert np.array_equal(got[~region], V[~region])
    assert not np.array_equal(got[region], V[region])


def test_fill_holes_closes_the_sphere_and_keeps_the_original():
    V, F = sphere_with_hole(3)
    mesh = beltrami.Mesh(V, F)
    assert len(mesh.boundary_loops) == 1
    V2, F2 = beltrami.fill_holes(mesh)
    assert np.array_equal(V2[: len(V)], V) and np.array_equal(F2[: len(F)], F)
    assert len(V2) > len(V)
    assert beltrami.Mesh(V2, F2).boundary_loops == []
    # A G1 patch on a unit sphere stays close to it.
    assert np.abs(np.linalg.norm(V2[len(V):], axis=1) - 1).max() < 0.05


def test_progress_sees_every_step_and_a_true_return_cancels():
    V, F = icosphere(2)
    seen = []
    beltrami.smooth(V, F, steps=4, progress=lambda s, t: seen.append((s, t)))
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    before = V.copy()
    with pytest.raises(beltrami.Cancelled) as e:
        beltrami.smooth(V, F, steps=10, progress=lambda s, t: s >= 2)
    assert e.value.step is not None
    assert np.array_equal(V, before)


class Stop(Exception):
    pass


@pytest.mark.parametrize("call", ["smooth", "fair_region", "fill_holes"])
def test_a_raising_callback_cancels_with_its_own_exception(call):
    V, F = sphere_with_hole(2)
    before = (V.copy(), F.copy())

    def progress(step, total):
        raise Stop("stop at %d" % step)

    with pytest.raises(Stop):
        if call == "smooth":
            beltrami.smooth(V, F, steps=5, progress=progress)
        elif call == "fair_region":
            beltrami.fair_region(V, F, region=V[:, 2] > 0.5, flow="mcf", progress=progress)
        else:
            beltrami.fill_holes(V, F, progress=progress)
    assert np.array_equal(V, before[0]) and np.array_equal(F, before[1])


@pytest.fixture
def keyboard_interrupt():
    """Python's own SIGINT handler for the test: a runner started in the background inherits SIGINT
    ignored, and then Python installs none, so no KeyboardInterrupt could come."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_cancels_a_flow_and_leaves_the_input(keyboard_interrupt):
    V, F = icosphere(3)
    before = V.copy()
    steps_seen = []

    def progress(step, total):
        steps_seen.append(step)
        if step == 3:
            # What Ctrl-C does, at a known step: the interrupt arrives while the flow runs.
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        beltrami.smooth(V, F, steps=50, dt=1e-9, progress=progress)
    assert steps_seen[-1] == 3, "the flow stops at the step the interrupt came in"
    assert np.array_equal(V, before)


def test_ctrl_c_from_outside_stops_a_flow_without_a_callback(keyboard_interrupt):
    # The interrupt comes from another thread while the flow runs with the GIL released and no
    # progress callback: the per-step signal check must still see it. On this octahedron the
    # 10⁶ steps take tens of seconds, so an interrupt that is not honoured fails the test (the flow
    # finishes) instead of hanging it; the signal is sent 0.2 s in.
    V = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, -1]], float)
    F = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1], [5, 2, 1], [5, 3, 2], [5, 4, 3],
                  [5, 1, 4]])
    before = V.copy()
    timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    result = None
    try:
        with pytest.raises(KeyboardInterrupt):
            result = beltrami.smooth(V, F, steps=10**6, dt=1e-9)
    finally:
        timer.cancel()
    # Raised from inside the call (a signal seen only after it returned would have set `result`).
    assert result is None
    assert np.array_equal(V, before)


def test_divergence_is_a_typed_error_with_a_suggested_step():
    V, F = icosphere(3)
    with pytest.raises(beltrami.BeltramiError) as e:
        beltrami.smooth(V, F, steps=3, dt=1.0, implicit=False)
    assert e.value.kind == "diverged" and e.value.suggested_dt > 0
    assert not isinstance(e.value, ValueError)


def test_fill_holes_report_fills_the_chosen_loop_and_reports_each_hole():
    # Two holes: the faces around vertex 0 and around its antipode removed.
    V, F = icosphere(3)
    antipode = int(np.argmax(np.linalg.norm(V - V[0], axis=1)))
    far = ~((F == 0) | (F == antipode)).any(axis=1)
    mesh = beltrami.Mesh(V, F[far])
    loops = mesh.boundary_loops
    assert len(loops) == 2
    V2, F2, reports = beltrami.fill_holes_report(mesh, holes=[1])
    assert [r.hole for r in reports] == [1]
    (r,) = reports
    assert r.outcome == "filled" and r.continuity == "g1" and r.vertices == len(loops[1])
    assert len(V2) == len(V) + r.new_vertices and len(F2) == len(F[far]) + r.new_faces
    assert np.array_equal(V2[: len(V)], V)
    assert len(beltrami.Mesh(V2, F2).boundary_loops) == 1
    # A limit below both loops' sizes skips both, says why, and leaves the mesh as it was.
    limit = min(len(loop) for loop in loops) - 1
    V3, F3, skipped = beltrami.fill_holes_report(mesh, max_hole_vertices=limit)
    assert [s.outcome for s in skipped] == ["skipped", "skipped"]
    assert all(s.message for s in skipped)
    assert np.array_equal(V3, V) and np.array_equal(F3, F[far])
    with pytest.raises(beltrami.InvalidInputError):
        beltrami.fill_holes_report(mesh, holes=[7])
