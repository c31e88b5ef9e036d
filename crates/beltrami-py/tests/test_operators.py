"""Operators and curvature against independent peers in the same interpreter: libigl,
robust_laplacian, potpourri3d, and closed forms. Tolerances are relative to the largest entry."""

import igl
import numpy as np
import potpourri3d as pp3d
import pytest
import robust_laplacian
import scipy.sparse as sp

import beltrami
from meshes import cgal_meshes, ellipsoid, icosphere, torus


def rel(a, b):
    """max |a − b| / max |b| of two matrices or arrays."""
    a = a.toarray() if sp.issparse(a) else np.asarray(a)
    b = b.toarray() if sp.issparse(b) else np.asarray(b)
    return np.abs(a - b).max() / np.abs(b).max()


def sparse_rel(a, b):
    return abs(sp.csr_matrix(a) - sp.csr_matrix(b)).max() / abs(sp.csr_matrix(b)).max()


MESHES = {
    "icosphere": icosphere(3),
    "torus": torus(48, 24, jitter=0.3, seed=1),
    "ellipsoid": ellipsoid(3),
}


def cases():
    out = list(MESHES.items())
    out += [(name, (V, F)) for name, V, F in cgal_meshes()]
    return out


@pytest.mark.parametrize("name,mesh", cases(), ids=[c[0] for c in cases()])
def test_meyer_pair_equals_libigl_cotmatrix_and_voronoi_massmatrix(name, mesh):
    V, F = mesh
    C, M = beltrami.stiffness_mass(V, F, scheme="meyer", mass="mixed")
    C_igl = igl.cotmatrix(V, F)
    if not np.isfinite(C_igl.data).all():
        pytest.skip("zero-area faces: libigl's cotangent weights are infinite there")
    # libigl's VORONOI mass is Meyer et al.'s mixed area (A/2 at an obtuse corner).
    M_igl = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    used = np.unique(F)
    C_igl, M_igl = C_igl[used][:, used], M_igl[used][:, used]
    assert sparse_rel(C[used][:, used], C_igl) < 1e-12
    assert sparse_rel(M[used][:, used], M_igl) < 1e-12
    # The scheme's own mass is the mixed one.
    _, M_own = beltrami.stiffness_mass(V, F)
    assert (M_own != M).nnz == 0


@pytest.mark.parametrize("name,mesh", list(MESHES.items()), ids=list(MESHES))
def test_meyer_laplacian_is_libigl_inverse_mass_times_cotmatrix(name, mesh):
    V, F = mesh
    L = beltrami.laplacian(V, F)
    C_igl = igl.cotmatrix(V, F)
    m = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
    want = sp.diags(1.0 / m) @ C_igl
    assert L.shape == (len(V), len(V))
    assert sparse_rel(L, want) < 1e-12
    # Negative semi-definite like cotmatrix: −C has non-negative eigenvalues, Δ has them ≤ 0.
    C, _ = beltrami.stiffness_mass(V, F)
    x = np.random.default_rng(0).normal(size=len(V))
    assert x @ (C @ x) < 0


def test_barycentric_and_voronoi_masses():
    V, F = MESHES["torus"]
    _, M = beltrami.stiffness_mass(V, F, mass="barycentric")
    assert sparse_rel(M, igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC)) < 1e-12
    # potpourri3d's vertex areas are barycentric too.
    assert rel(M.diagonal(), pp3d.vertex_areas(V, F)) < 1e-12
    _, G = beltrami.stiffness_mass(V, F, mass="galerkin")
    assert sparse_rel(G, igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_FULL)) < 1e-12
    # The pure Voronoi share sums to the total area, like every kind.
    _, Mv = beltrami.stiffness_mass(V, F, mass="voronoi")
    assert abs(Mv.sum() - M.sum()) < 1e-12 * M.sum()


def test_cotan_stiffness_equals_potpourri3d():
    V, F = MESHES["ellipsoid"]
    C, _ = beltrami.stiffness_mass(V, F, scheme="desbrun")
    # potpourri3d's cotan Laplacian is positive semi-definite: −C.
    assert sparse_rel(-C, pp3d.cotan_laplacian(V, F, denom_eps=0.0)) < 1e-12


@pytest.mark.parametrize("name,mesh", cases(), ids=[c[0] for c in cases()])
def test_robust_pair_equals_robust_laplacian(name, mesh):
    V, F = mesh
    C, M = beltrami.stiffness_mass(V, F, scheme="robust")
    L_rl, M_rl = robust_laplacian.mesh_laplacian(V, F, mollify_factor=1e-5)
    used = np.unique(F)
    # robust_laplacian's L is positive semi-definite: L_robust = −C.
    assert sparse_rel(-C[used][:, used], L_rl[used][:, used]) < 1e-10
    assert sparse_rel(M[used][:, used], M_rl[used][:, used]) < 1e-10


def test_face_gradient_equals_libigl_grad():
    V, F = MESHES["torus"]
    G = beltrami.gradient(V, F, kind="face", layout="stacked")
    G_igl = igl.grad(V, F)
    assert G.shape == G_igl.shape == (3 * len(F), len(V))
    assert sparse_rel(G, G_igl) < 1e-12
    # The interleaved layout is the same matrix with rows 3f + c.
    Gi = beltrami.gradient(V, F, kind="face")
    f = np.arange(len(F))
    assert sparse_rel(Gi[3 * f + 1], G_igl[len(F) + f]) < 1e-12


@pytest.mark.parametrize("kind", ["loop", "averaged"])
def test_vertex_gradients_are_exact_for_linear_functions_on_a_plane(kind):
    # A jittered planar torus cannot be used (not flat); the unit sphere's tangential part of
    # ∇(a·x) is a − (a·n)n, up to the discretization error.
    V, F = icosphere(4)
    a = np.array([0.3, -1.0, 0.5])
    g = (beltrami.gradient(V, F, kind=kind) @ (V @ a)).reshape(-1, 3)
    n = V / np.linalg.norm(V, axis=1, keepdims=True)
    want = a - (n @ a)[:, None] * n
    assert np.median(np.linalg.norm(g - want, axis=1)) < 2e-2 * np.linalg.norm(a)


def test_curvature_on_a_sphere_and_gaussian_against_libigl():
    r = 2.0
    V, F = icosphere(4, radius=r)
    hn, H, K, valid = beltrami.curvature(V, F)
    assert valid.all()
    assert np.abs(H - 1 / r).max() < 1e-2 / r
    assert np.abs(K - 1 / r**2).max() < 2e-2 / r**2
    # Δx/2 = −H n, n outward.
    n = V / r
    assert np.abs(hn + H[:, None] * n).max() < 1e-2 / r
    # K is libigl's angle defect over its Voronoi (mixed) mass.
    m = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI).diagonal()
    assert rel(K, igl.gaussian_curvature(V, F) / m) < 1e-12


def test_mean_curvature_on_a_torus_matches_the_closed_form():
    big_r, small_r = 1.0, 0.4
    V, F = torus(96, 48, big_r, small_r)
    c = beltrami.curvature(V, F, scheme="meyer")
    v = np.arctan2(V[:, 2], np.hypot(V[:, 0], V[:, 1]) - big_r)
    h = (big_r + 2 * small_r * np.cos(v)) / (2 * small_r * (big_r + small_r * np.cos(v)))
    assert c.valid.all()
    assert np.median(np.abs(c.mean - h) / np.abs(h)) < 1e-2


def test_principal_curvatures_match_libigl_in_order_and_value():
    V, F = ellipsoid(5)
    pd1, pd2, pv1, pv2 = beltrami.principal_curvatures(V, F)
    q1, q2, k1, k2, _bad = igl.principal_curvature(V, F)
    assert pd1.shape == pd2.shape == (len(V), 3) and pv1.shape == pv2.shape == (len(V),)
    assert (pv1 >= pv2).all() and (k1 >= k2 - 1e-12).all()
    assert np.median(np.abs(pv1 - k1) / np.abs(k1)) < 1e-2
    assert np.median(np.abs(pv2 - k2) / np.abs(k2)) < 1e-2
    # Directions agree up to sign where the two curvatures are well apart (not near umbilics).
    apart = (k1 - k2) > 0.2 * np.abs(k1)
    assert apart.sum() > len(V) // 4
    assert np.median(np.abs(np.sum(pd1 * q1, axis=1))[apart]) > 0.99
    assert np.median(np.abs(np.sum(pd2 * q2, axis=1))[apart]) > 0.99
    # The mean of the two is the H of curvature().
    H = beltrami.curvature(V, F).mean
    assert np.median(np.abs((pv1 + pv2) / 2 - H) / H) < 1e-2


def test_every_scheme_assembles_and_has_statuses():
    V, F = MESHES["torus"]
    mesh = beltrami.Mesh(V, F)
    for scheme in beltrami.SCHEMES:
        L = beltrami.laplacian(mesh, scheme=scheme)
        status = beltrami.vertex_status(mesh, scheme=scheme)
        assert L.shape == (len(V), len(V)) and status.shape == (len(V),)
        assert all(int(s) in beltrami.VERTEX_STATUS_NAMES for s in np.unique(status))
        # Rows of a Laplacian annihilate constants.
        assert np.abs(L @ np.ones(len(V))).max() < 1e-8 * abs(L).max()
