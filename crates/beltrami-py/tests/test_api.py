"""Argument handling: every kind of bad input gives a clear, typed exception (never a crash), any
dtype and layout is accepted, a Mesh is reused, and the caller's arrays are never written."""

import pickle

import numpy as np
import pytest

import beltrami
from meshes import icosphere, torus

V0, F0 = icosphere(2)


def raises_input_error(argument, call, **attributes):
    with pytest.raises(ValueError) as e:
        call()
    err = e.value
    assert isinstance(err, beltrami.InvalidInputError) and isinstance(err, beltrami.BeltramiError)
    assert err.argument == argument, err
    assert str(err).startswith(argument + ": "), str(err)
    for k, v in attributes.items():
        assert getattr(err, k) == v, (k, getattr(err, k), str(err))
    return err


@pytest.mark.parametrize("V,what", [
    (V0[:, :2], "shape"), (V0.ravel(), "shape"), (np.zeros((0, 3)), "empty"),
    (V0.astype(complex), "dtype"), (V0.astype(str), "dtype"), (V0 > 0, "dtype"),
    ([[0, 0, 0], [1, 0]], "ragged"),
])
def test_bad_positions(V, what):
    raises_input_error("V", lambda: beltrami.Mesh(V, F0))


def test_non_finite_position_names_the_vertex():
    for bad in (np.nan, np.inf):
        V = V0.copy()
        V[7, 1] = bad
        raises_input_error("V", lambda: beltrami.laplacian(V, F0), vertex=7,
                           kind="non_finite_coordinate")


@pytest.mark.parametrize("F", [F0[:, :2], np.zeros((0, 3), int), F0.astype(str), F0 + 0.5])
def test_bad_faces(F):
    raises_input_error("F", lambda: beltrami.Mesh(V0, F))


@pytest.mark.parametrize("value", [-1, len(V0), 2**40])
def test_out_of_range_index_names_face_and_vertex(value):
    F = F0.copy()
    F[5, 2] = value
    raises_input_error("F", lambda: beltrami.curvature(V0, F), face=5, vertex=value,
                       kind="index_out_of_bounds")


def test_repeated_vertex_names_the_face():
    F = F0.copy()
    F[3] = [1, 1, 2]
    raises_input_error("F", lambda: beltrami.Mesh(V0, F), face=3, vertex=1,
                       kind="repeated_vertex")


@pytest.mark.parametrize("call,argument", [
    (lambda: beltrami.laplacian(V0, F0, scheme="nope"), None),
    (lambda: beltrami.stiffness_mass(V0, F0, mass="heavy"), None),
    (lambda: beltrami.stiffness_mass(V0, F0, scheme="fitting"), None),
    (lambda: beltrami.gradient(V0, F0, kind="sideways"), None),
    (lambda: beltrami.gradient(V0, F0, layout="diagonal"), "layout"),
    (lambda: beltrami.smooth(V0, F0, flow="fast"), None),
    (lambda: beltrami.smooth(V0, F0, steps=-1), "steps"),
    (lambda: beltrami.smooth(V0, F0, steps=2.5), "steps"),
    (lambda: beltrami.smooth(V0, F0, dt=-1e-3), "dt"),
    (lambda: beltrami.smooth(V0, F0, dt=float("nan")), "dt"),
    (lambda: beltrami.smooth(V0, F0, constraint="glued"), None),
    (lambda: beltrami.smooth(V0, F0, fixed=np.ones(3, bool)), "fixed"),
    (lambda: beltrami.smooth(V0, F0, progress=5), "progress"),
    (lambda: beltrami.fair_region(V0, F0, region=np.ones(len(V0) + 1, bool)), "region"),
    (lambda: beltrami.fair_region(V0, F0), "region"),
    (lambda: beltrami.fair_region(V0, F0, region=V0[:, 0]), "region"),
    (lambda: beltrami.fill_holes(V0, F0, continuity="g7"), None),
    (lambda: beltrami.laplacian(V0), "F"),
    (lambda: beltrami.laplacian(beltrami.Mesh(V0, F0), F0), "F"),
    (lambda: beltrami.laplacian(V0, F0, scheme=3), "scheme"),
])
def test_bad_options_are_value_errors(call, argument):
    with pytest.raises(ValueError) as e:
        call()
    assert isinstance(e.value, beltrami.InvalidInputError)
    assert e.value.argument == argument
    assert str(e.value)


def test_unknown_scheme_lists_the_known_ones():
    with pytest.raises(beltrami.InvalidInputError) as e:
        beltrami.laplacian(V0, F0, scheme="nope")
    assert "meyer" in str(e.value) and e.value.kind == "invalid_option"


def test_any_dtype_and_layout_give_the_same_result():
    want = beltrami.laplacian(V0, F0)
    variants = [
        (np.asfortranarray(V0), F0),
        (V0, F0.astype(np.int32)),
        (V0, F0.astype(np.uint16)),
        (V0, F0.astype(np.float64)),
        (V0, np.asfortranarray(F0)),
        (np.hstack([V0, V0])[:, :3], F0),
        (V0.tolist(), F0.tolist()),
    ]
    for V, F in variants:
        got = beltrami.laplacian(V, F)
        assert abs(got - want).max() == 0
    # Other real dtypes are converted once, as numpy would.
    V32 = V0.astype(np.float32)
    assert abs(beltrami.laplacian(V32, F0) - beltrami.laplacian(V32.astype(float), F0)).max() == 0
    Vi = np.round(V0 * 1000).astype(np.int64)
    assert abs(beltrami.laplacian(Vi, F0) - beltrami.laplacian(Vi.astype(float), F0)).max() == 0


def test_a_reused_mesh_gives_the_same_results():
    V, F = torus(24, 12, jitter=0.2)
    mesh = beltrami.Mesh(V, F)
    for _ in range(2):
        assert abs(beltrami.laplacian(mesh) - beltrami.laplacian(V, F)).max() == 0
        c1, c2 = beltrami.curvature(mesh), beltrami.curvature(V, F)
        assert all(np.array_equal(a, b) for a, b in zip(c1, c2))
        p1, p2 = beltrami.principal_curvatures(mesh), beltrami.principal_curvatures(V, F)
        assert all(np.array_equal(a, b) for a, b in zip(p1, p2))
        assert np.array_equal(beltrami.smooth(mesh, steps=2), beltrami.smooth(V, F, steps=2))
    assert np.array_equal(mesh.V, V) and np.array_equal(mesh.F, F)
    assert mesh.vertex_count == len(V) and mesh.face_count == len(F)


def test_inputs_are_never_written():
    V, F = V0.copy(), F0.copy()
    V.flags.writeable = False
    F.flags.writeable = False
    out = beltrami.smooth(V, F, steps=3)
    assert out.flags.writeable and not np.shares_memory(out, V)
    assert np.array_equal(V, V0) and np.array_equal(F, F0)
    mesh = beltrami.Mesh(V, F)
    beltrami.smooth(mesh, steps=3)
    assert np.array_equal(mesh.V, V0)


def test_defects_and_vertex_status_name_a_bow_tie():
    # Two tetrahedra sharing vertex 0: a non-manifold vertex.
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],
                  [-1, 0, 0], [0, -1, 0], [0, 0, -1]], float)
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    F = np.vstack([tet, np.where(tet == 0, 0, tet + 3)])
    mesh = beltrami.Mesh(V, F)
    defects = mesh.defects
    assert [d.kind for d in defects] == ["non-manifold vertex"]
    assert defects[0].first == 0 and defects[0].code == 1 and "vertex 0" in defects[0].message
    # The fan-based schemes leave its row at zero and say why; the per-face ones have a row there.
    status = mesh.vertex_status("fitting")
    assert beltrami.VERTEX_STATUS_NAMES[int(status[0])] == "non-manifold"
    assert beltrami.VERTEX_STATUS_NAMES[int(mesh.vertex_status("meyer")[0])] == "valid"
    assert beltrami.VERTEX_STATUS_NAMES[0] == "valid"
    assert beltrami.Mesh(V0, F0).defects == []


def test_exceptions_pickle_with_their_attributes():
    V = V0.copy()
    V[4, 0] = np.nan
    with pytest.raises(beltrami.BeltramiError) as e:
        beltrami.Mesh(V, F0)
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is beltrami.InvalidInputError and back.vertex == 4
    assert str(back) == str(e.value)


def test_version_and_tables():
    assert beltrami.__version__.count(".") == 2
    assert "meyer" in beltrami.SCHEMES and "robust" in beltrami.SCHEMES
