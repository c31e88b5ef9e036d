"""beltrami: discrete Laplace–Beltrami operators, curvature, flows and hole filling on triangle meshes.

Arrays in, arrays out, as with libigl and robust_laplacian::

    import beltrami
    L = beltrami.laplacian(V, F)                    # scipy.sparse.csr_matrix, (n, n)
    C, M = beltrami.stiffness_mass(V, F)            # cotangent stiffness, mixed-area mass
    H = beltrami.curvature(V, F).mean               # (n,) mean curvature, > 0 on a sphere
    V2 = beltrami.smooth(V, F, flow="mcf", steps=5)

``V`` is an ``(n, 3)`` array of positions (any real dtype, any memory layout: converted once to
float64), ``F`` an ``(m, 3)`` array of vertex indices, counter-clockwise seen from outside (any
integer dtype, or floats holding integers). Every function takes ``(V, F)`` or a :class:`Mesh`,
which checks the arrays and builds the connectivity once for many calls. Inputs are never written
to: results are new arrays.

Sign convention: Δ approximates div ∇ and is negative semi-definite, as libigl's ``cotmatrix``;
``Δx = −2H n`` with ``H = (κ₁+κ₂)/2 > 0`` on a sphere with outward normals ``n``. robust_laplacian's
``L`` is positive semi-definite: ``L_robust = −C``.

Errors are :class:`BeltramiError` (bad input: :class:`InvalidInputError`, also a ``ValueError``),
with the library's message and the element at fault as attributes (``.vertex``, ``.face``, ...).
"""

from __future__ import annotations

from typing import Callable, NamedTuple, Optional, Tuple, Union

import numpy as np

from . import _errors, _native
from ._errors import BeltramiError, Cancelled, InvalidInputError

# The compiled module raises these classes; it is given the module, since this package's name may
# differ (the Blender add-on vendors it under its own).
_native._register_errors(_errors)

__version__ = _native.__version__

__all__ = [
    "Mesh", "Defect", "Curvature", "BeltramiError", "InvalidInputError", "Cancelled",
    "laplacian", "stiffness_mass", "gradient", "curvature", "principal_curvatures",
    "vertex_status", "smooth", "fair_region", "fill_holes", "fill_holes_report", "HoleReport",
    "SCHEMES", "MASS_KINDS", "GRADIENTS", "FLOWS", "VERTEX_STATUS_NAMES",
]

_scheme_names, _status_table = _native.tables()
#: Every scheme name (the library's and the command-line program's ``--scheme`` names).
SCHEMES: Tuple[str, ...] = tuple(_scheme_names)
#: Mass matrices of :func:`stiffness_mass`.
MASS_KINDS = ("mixed", "voronoi", "barycentric", "galerkin")
#: Gradients of :func:`gradient`.
GRADIENTS = ("loop", "averaged", "face")
#: Flows of :func:`smooth`: mean curvature, averaged (volume-keeping) mean curvature, surface
#: diffusion, Willmore.
FLOWS = ("mcf", "amcf", "sdf", "willmore")
#: Vertex status code → name. Codes below 16 are usable operator rows.
VERTEX_STATUS_NAMES = {code: name for code, name, _ in _status_table}

Progress = Callable[[int, int], object]


def _bad(argument: str, message: str, kind: str, **fields) -> InvalidInputError:
    return InvalidInputError("%s: %s" % (argument, message), kind=kind, argument=argument, **fields)


def _array(value, argument: str) -> np.ndarray:
    try:
        return np.asarray(value)
    except (ValueError, TypeError) as e:
        raise _bad(argument, "not an array (%s)" % e, "bad_array") from None


def _vertices(V) -> np.ndarray:
    a = _array(V, "V")
    if a.dtype.kind not in "fiu":
        raise _bad("V", "must hold real numbers, got dtype %s" % a.dtype, "bad_dtype")
    if a.ndim != 2 or a.shape[1] != 3:
        raise _bad("V", "must have shape (n, 3), got %s" % (a.shape,), "bad_shape")
    if a.shape[0] == 0:
        raise _bad("V", "is empty (0 vertices)", "empty_mesh")
    return np.ascontiguousarray(a, dtype=np.float64)


def _faces(F, n: int) -> np.ndarray:
    a = _array(F, "F")
    if a.dtype.kind not in "iuf":
        raise _bad("F", "must hold vertex indices, got dtype %s" % a.dtype, "bad_dtype")
    if a.ndim != 2 or a.shape[1] != 3:
        raise _bad("F", "must have shape (m, 3), got %s" % (a.shape,), "bad_shape")
    if a.shape[0] == 0:
        raise _bad("F", "is empty (0 faces)", "empty_mesh")
    if a.dtype.kind == "f":
        bad = ~(np.isfinite(a) & (a == np.round(a)))
        if bad.any():
            face = int(np.argwhere(bad)[0][0])
            raise _bad("F", "face %d holds %r, not a vertex index" % (face, a[bad][0]),
                       "bad_dtype", face=face)
    # Two reductions find whether any index is out of range; only then is the first one located.
    if a.min() < 0 or a.max() >= n:
        outside = (a < 0) | (a >= n)
        face, corner = (int(x) for x in np.argwhere(outside)[0])
        vertex = int(a[face, corner])
        raise _bad("F", "face %d refers to vertex %d, but the mesh has %d vertices"
                   % (face, vertex, n), "index_out_of_bounds", face=face, vertex=vertex,
                   vertex_count=n)
    # uint32 and int64 (numpy's default, libigl's) go to the library as they are, narrowed there in
    # one pass; any other integer type is converted once.
    if a.dtype == np.uint32 or a.dtype == np.int64:
        return np.ascontiguousarray(a)
    return np.ascontiguousarray(a, dtype=np.int64)


def _mask(value, n: int, argument: str) -> np.ndarray:
    a = _array(value, argument).reshape(-1)
    if a.dtype.kind not in "biu":
        raise _bad(argument, "must hold booleans or integers, got dtype %s" % a.dtype, "bad_dtype")
    if a.size != n:
        raise _bad(argument, "has %d entries for %d vertices" % (a.size, n), "length_mismatch",
                   expected=n, found=a.size)
    return np.ascontiguousarray(a != 0)


def _count(value, argument: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise _bad(argument, "must be an integer, got %r" % (value,), "bad_dtype")
    if value < 0:
        raise _bad(argument, "must be non-negative, got %d" % value, "invalid_option")
    return int(value)


def _time_step(dt) -> Optional[float]:
    if dt is None:
        return None
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise _bad("dt", "must be positive and finite, got %r" % dt, "invalid_option")
    return dt


def _callback(progress) -> Optional[Progress]:
    if progress is not None and not callable(progress):
        raise _bad("progress", "must be callable, got %r" % (progress,), "invalid_option")
    return progress


class Defect(NamedTuple):
    """A connectivity defect. ``kind``: ``"non-manifold vertex"`` (``first`` the vertex, ``count``
    its fans), ``"non-manifold edge"`` (``first``, ``second`` the edge, ``count`` its faces),
    ``"inconsistently oriented edge"`` (the edge), ``"duplicate face (dropped)"`` and
    ``"oppositely oriented duplicate face"`` (``first`` the face, ``second`` the face it repeats).
    ``code`` is 1 to 5 in that order (the C ABI's)."""

    kind: str
    code: int
    first: int
    second: int
    count: int
    message: str


class Mesh:
    """A triangle mesh, checked once, with its connectivity built once.

    ``Mesh(V, F)``: ``V`` ``(n, 3)`` positions, ``F`` ``(m, 3)`` counter-clockwise triangles. Raises
    :class:`InvalidInputError` for a wrong shape or dtype, an empty array, an index out of range, a
    face repeating a vertex, a NaN or infinite coordinate. Defects of connectivity (non-manifold
    vertices and edges, inconsistent orientation, duplicate faces) are not errors: each is
    confined to the vertices it touches, which get a status saying so, and listed in
    :attr:`defects`. Pass a ``Mesh`` instead of ``(V, F)`` to every function to reuse it.
    """

    __slots__ = ("_native",)

    def __init__(self, V, F) -> None:
        v = _vertices(V)
        self._native = _native.NativeMesh(v, _faces(F, v.shape[0]))

    @property
    def vertex_count(self) -> int:
        return self._native.vertex_count

    @property
    def face_count(self) -> int:
        return self._native.face_count

    @property
    def V(self) -> np.ndarray:
        """A copy of the positions, ``(n, 3)`` float64."""
        return self._native.vertices()

    @property
    def F(self) -> np.ndarray:
        """A copy of the triangles, ``(m, 3)`` int64."""
        return self._native.faces()

    @property
    def defects(self) -> list:
        """The connectivity defects, as :class:`Defect` tuples (empty on a clean manifold mesh)."""
        return [Defect(*d) for d in self._native.defects()]

    @property
    def degenerate_faces(self) -> np.ndarray:
        """Indices of the faces of zero area."""
        return self._native.degenerate_faces()

    @property
    def boundary_loops(self) -> list:
        """The boundary loops (holes), each an array of vertex indices."""
        return self._native.boundary_loops()

    def vertex_status(self, scheme: str = "meyer", alpha: float = -1.0) -> np.ndarray:
        """See :func:`vertex_status`."""
        return vertex_status(self, scheme=scheme, alpha=alpha)

    def __repr__(self) -> str:
        return "beltrami.Mesh(%d vertices, %d faces)" % (self.vertex_count, self.face_count)


MeshLike = Union[Mesh, np.ndarray]


def _mesh(V, F) -> Mesh:
    if isinstance(V, Mesh):
        if F is not None:
            raise _bad("F", "must be None when a Mesh is given", "invalid_option")
        return V
    if F is None:
        raise _bad("F", "is required unless V is a Mesh", "invalid_option")
    return Mesh(V, F)


def _name(value, argument: str) -> str:
    if not isinstance(value, str):
        raise _bad(argument, "must be a str, got %r" % (value,), "invalid_option")
    return value


def _csr(parts):
    import scipy.sparse as sp  # only the matrix functions need scipy

    indptr, indices, data, shape = parts
    return sp.csr_matrix((data, indices, indptr), shape=shape, copy=False)


def laplacian(V, F=None, scheme: str = "meyer", alpha: float = -1.0):
    """The Laplace–Beltrami operator Δ of ``scheme`` as an ``(n, n)`` ``scipy.sparse.csr_matrix``:
    ``(Δf)_i = Σ_k L_ik f_k`` for one value per vertex.

    ``scheme`` is one of :data:`SCHEMES` (``alpha`` the exponent of ``umbrella-edge``). ``meyer``
    (Meyer et al.'s Δ⁴) is ``M⁻¹C`` with libigl's ``cotmatrix`` ``C`` and
    ``massmatrix(..., MASSMATRIX_TYPE_VORONOI)`` ``M``, at the rows where it is defined.
    Negative semi-definite like ``cotmatrix`` (robust_laplacian's ``L`` is ``−C``). Rows where the
    scheme is undefined (boundary, degenerate, ...) are zero: see :func:`vertex_status`.
    """
    mesh = _mesh(V, F)
    return _csr(_native.laplacian(mesh._native, _name(scheme, "scheme"), float(alpha)))


def stiffness_mass(V, F=None, scheme: str = "meyer", mass: Optional[str] = None,
                   alpha: float = -1.0):
    """The stiffness and mass matrices ``(C, M)``, both ``(n, n)`` csr_matrix, with Δ = M⁻¹C.

    ``C`` is symmetric negative semi-definite, ``C·1 = 0``: libigl's ``cotmatrix`` for the
    cotangent schemes (``meyer``, ``desbrun``, ``polthier``, ``umbrella-cot``), assembled over every
    face (boundary rows included); the intrinsic Delaunay ones for ``robust`` (equal to
    robust_laplacian's ``−L``, mollified likewise) and ``intrinsic-delaunay``.
    ``mass``: ``"mixed"`` (Meyer's mixed Voronoi area, libigl's ``MASSMATRIX_TYPE_VORONOI``),
    ``"voronoi"`` (the pure circumcentric share), ``"barycentric"``, ``"galerkin"`` (the consistent
    P1 mass, not diagonal); ``None`` takes the scheme's own (mixed for meyer, barycentric for
    desbrun and the intrinsic schemes, as robust_laplacian's ``M``).
    """
    mesh = _mesh(V, F)
    mass = None if mass is None else _name(mass, "mass")
    c, m = _native.stiffness_mass(mesh._native, _name(scheme, "scheme"), float(alpha), mass)
    return _csr(c), _csr(m)


def gradient(V, F=None, kind: str = "loop", layout: str = "interleaved"):
    """A gradient operator as a csr_matrix with ``n`` columns.

    ``kind``: ``"loop"`` (Xu's ∇ᴸ, the Loop limit gradient) and ``"averaged"`` (∇ᴬ, the face
    gradients averaged by area) give one gradient per vertex, ``(3n, n)``; ``"face"`` gives libigl's
    ``grad``, the constant gradient of the linear interpolant on each face, ``(3m, n)``. With
    ``layout="interleaved"`` rows ``3i, 3i+1, 3i+2`` are the x, y, z components at element ``i``;
    with ``layout="stacked"`` rows ``i``, ``N+i``, ``2N+i`` are (libigl's layout for ``grad``).
    """
    mesh = _mesh(V, F)
    kind = _name(kind, "kind")
    if layout not in ("interleaved", "stacked"):
        raise _bad("layout", "must be 'interleaved' or 'stacked', got %r" % (layout,),
                   "invalid_option")
    g = _csr(_native.gradient_matrix(mesh._native, kind))
    if layout == "stacked":
        count = g.shape[0] // 3
        order = np.arange(3 * count).reshape(count, 3).T.reshape(-1)
        g = g[order]
    return g


class Curvature(NamedTuple):
    """What :func:`curvature` gives (unpacks as a 4-tuple)."""

    #: ``(n, 3)`` the mean curvature normal ``Δx/2 = −H n``.
    mean_curvature_normal: np.ndarray
    #: ``(n,)`` signed mean curvature ``H = (κ₁+κ₂)/2``, positive on a sphere with outward normals.
    mean: np.ndarray
    #: ``(n,)`` Gaussian curvature ``K``: the angle defect over Meyer's mixed area.
    gaussian: np.ndarray
    #: ``(n,)`` bool: where both the operator's row and the angle defect are defined (interior
    #: vertices with sound one-rings); elsewhere the values are 0.
    valid: np.ndarray


def curvature(V, F=None, scheme: str = "meyer", alpha: float = -1.0) -> Curvature:
    """Mean curvature normal ``(n, 3)``, signed mean curvature ``H`` ``(n,)``, Gaussian curvature ``K``
    ``(n,)`` and the validity mask ``(n,)``, as a :class:`Curvature` named tuple.

    ``H`` comes from ``‖Δx‖/2`` with Δ of ``scheme``, its sign from the area-weighted vertex normal:
    ``H > 0`` on a sphere with outward normals (libigl's ``principal_curvature`` gives its mean
    curvature with the same sign; the raw ``cotmatrix·V`` is ``2 M (−H n)``).
    """
    mesh = _mesh(V, F)
    return Curvature(*_native.curvatures(mesh._native, _name(scheme, "scheme"), float(alpha)))


def principal_curvatures(V, F=None):
    """Principal curvature directions and values, in the order of libigl's ``principal_curvature``:
    ``(PD1, PD2, PV1, PV2)`` with ``PD1`` ``(n, 3)`` the direction of maximal curvature, ``PD2`` of
    minimal, ``PV1`` ``(n,)`` the maximal value and ``PV2`` the minimal, ``PV1 ≥ PV2``.

    From a weighted quartic osculating jet on the two-ring (Cazals–Pouget), which converges on any
    connectivity. Signs as libigl's: both positive on a sphere with outward normals (faces
    counter-clockwise seen from outside); ``(PV1 + PV2)/2`` estimates the ``H`` of :func:`curvature`.
    Directions are unit and tangent, ``PD2 = n × PD1``. Vertices where the fit is undefined
    (boundary, degenerate) hold zeros; :func:`vertex_status` with ``scheme="jet"`` names them.
    """
    mesh = _mesh(V, F)
    d1, d2, k1, k2, _status = _native.principal_curvatures(mesh._native)
    return d1, d2, k1, k2


def vertex_status(V, F=None, scheme: str = "meyer", alpha: float = -1.0) -> np.ndarray:
    """The status of every row of ``scheme``'s operator, ``(n,)`` uint8 codes; names in
    :data:`VERTEX_STATUS_NAMES` (``0`` ``"valid"``; 16 and above mark rows left at zero:
    ``"boundary"``, ``"degenerate"``, ``"non-manifold"``, ...)."""
    mesh = _mesh(V, F)
    return _native.vertex_status(mesh._native, _name(scheme, "scheme"), float(alpha))


_PROGRESS_DOC = """``progress(step, total)`` is called after every step; returning ``None`` or a false
    value goes on, a true value stops with :class:`Cancelled`, an exception stops and is raised as
    it is. Ctrl-C (``KeyboardInterrupt``) stops the computation too. On every error the input is
    left as it was (no array of the caller's is ever written)."""


def smooth(V, F=None, flow: str = "mcf", steps: int = 10, dt: Optional[float] = None,
           implicit: bool = True, scheme: str = "meyer", adaptive: bool = False,
           preserve_volume: bool = False, constraint: str = "free", fixed=None,
           progress: Optional[Progress] = None, alpha: float = -1.0) -> np.ndarray:
    """Evolves the surface by ``flow`` (one of :data:`FLOWS`) and returns the new positions
    ``(n, 3)``.

    ``dt``: the time step in the mesh's units (length² for mcf/amcf, length⁴ for sdf/willmore);
    ``None`` takes the squared (fourth power of the) mean edge length for semi-implicit steps, half
    the stability bound before each step for explicit ones. ``implicit`` chooses semi-implicit
    steps (a sparse solve each, stable at any dt) or forward Euler. ``fixed`` (``n`` booleans) pins
    vertices; ``constraint`` ``"boundary"`` or ``"boundary-ring"`` also pins the boundary (and its
    ring). A step that blows up raises :class:`BeltramiError` with ``kind == "diverged"`` and
    ``.suggested_dt``.
    """
    mesh = _mesh(V, F)
    n = mesh.vertex_count
    return _native.smooth(
        mesh._native, _name(flow, "flow"), _name(scheme, "scheme"), float(alpha),
        _count(steps, "steps"), _time_step(dt), bool(implicit), bool(adaptive),
        bool(preserve_volume), _name(constraint, "constraint"),
        None if fixed is None else _mask(fixed, n, "fixed"), _callback(progress))


def fair_region(V, F=None, region=None, flow: Optional[str] = None, continuity: str = "g1",
                steps: int = 20, dt: Optional[float] = None, scheme: str = "meyer",
                progress: Optional[Progress] = None, alpha: float = -1.0) -> np.ndarray:
    """Fairs the vertices where ``region`` (``n`` booleans) is true; every other vertex stays where
    it is, exactly. Returns the new positions ``(n, 3)``.

    ``flow=None`` solves the steady state ``Δᵏx = 0`` directly (k = 1, 2, 3 for ``continuity``
    ``"g0"``, ``"g1"``, ``"g2"``); a flow name runs ``steps`` semi-implicit steps of it instead
    (``dt=None``: from the region's size).
    """
    mesh = _mesh(V, F)
    if region is None:
        raise _bad("region", "is required", "invalid_option")
    return _native.fair_region(
        mesh._native, _mask(region, mesh.vertex_count, "region"),
        None if flow is None else _name(flow, "flow"), _name(continuity, "continuity"),
        _name(scheme, "scheme"), float(alpha), _count(steps, "steps"), _time_step(dt),
        _callback(progress))


def fill_holes(V, F=None, flow: Optional[str] = None, continuity: str = "g1", steps: int = 20,
               dt: Optional[float] = None, scheme: str = "meyer", max_hole_vertices: int = 0,
               progress: Optional[Progress] = None, alpha: float = -1.0):
    """Fills every hole (boundary loop) with a fair patch and returns ``(V2, F2)`` of the new mesh:
    the original vertices and faces keep their indices and positions, new ones are appended.

    ``flow``, ``continuity``, ``steps`` and ``dt`` are as in :func:`fair_region`; loops with more
    than ``max_hole_vertices`` vertices are left open (0: no limit). A hole no patch fits raises
    :class:`InvalidInputError` (``kind == "unsupported"``). The library fills all holes in one
    go, so ``progress`` is called once, ``(1, 1)``, when they are filled, and can still cancel.
    """
    V2, F2, reports = fill_holes_report(V, F, None, flow, continuity, steps, dt, scheme,
                                        max_hole_vertices, progress, alpha)
    for r in reports:
        if r.outcome == "failed":
            raise InvalidInputError("hole %d (%d vertices) could not be filled: %s"
                                    % (r.hole, r.vertices, r.message), kind="unsupported")
    return V2, F2


class HoleReport(NamedTuple):
    """What :func:`fill_holes_report` did with one hole."""

    #: Index of the loop in :attr:`Mesh.boundary_loops`.
    hole: int
    #: Its number of vertices.
    vertices: int
    #: ``"filled"``, ``"skipped"`` or ``"failed"`` (left open as it was).
    outcome: str
    #: Vertices and faces the patch added (0 unless filled).
    new_vertices: int
    new_faces: int
    #: The continuity reached (``"g0"``, ``"g1"``, ``"g2"``; lower than asked when the asked one
    #: folded the patch), ``""`` unless filled.
    continuity: str
    #: Why it was skipped or failed; for a filled hole, what the loop forced on the patch (empty
    #: for an ordinary patch).
    message: str


def fill_holes_report(V, F=None, holes=None, flow: Optional[str] = None, continuity: str = "g1",
                      steps: int = 20, dt: Optional[float] = None, scheme: str = "meyer",
                      max_hole_vertices: int = 0, progress: Optional[Progress] = None,
                      alpha: float = -1.0):
    """:func:`fill_holes` with per-hole control: returns ``(V2, F2, reports)``, one
    :class:`HoleReport` per hole, and never fails for one hole (it is left open and reported).

    ``holes``: indices into :attr:`Mesh.boundary_loops` of the loops to fill (``None``: all); an
    index out of range raises :class:`InvalidInputError`. The other arguments are as in
    :func:`fill_holes`.
    """
    mesh = _mesh(V, F)
    if holes is not None:
        holes = [_count(h, "holes") for h in holes]
    v2, f2, rows = _native.fill_holes_report(
        mesh._native, holes, None if flow is None else _name(flow, "flow"),
        _name(continuity, "continuity"), _name(scheme, "scheme"), float(alpha),
        _count(steps, "steps"), _time_step(dt), _count(max_hole_vertices, "max_hole_vertices"),
        _callback(progress))
    return v2, f2, [HoleReport(*row) for row in rows]


for _f in (smooth, fair_region):
    _f.__doc__ += "\n    " + _PROGRESS_DOC + "\n"
del _f
