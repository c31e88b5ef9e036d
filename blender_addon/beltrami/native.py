"""beltrami's native core for numpy users: discrete Laplace–Beltrami operators, curvature, flows.

This module needs numpy and the beltrami shared library, never Blender: the add-on's operators are
built on it, and it is usable on its own::

    import numpy as np
    from beltrami import native          # with the add-on's parent folder on sys.path

    positions = np.array(...)            # (N, 3) float64
    triangles = np.array(...)            # (F, 3) uint32, counter-clockwise seen from outside
    c = native.curvature(positions, triangles, scheme="meyer")
    c.mean        # (N,) H = (k1 + k2) / 2, positive on a sphere with outward normals
    c.gaussian    # (N,) angle defect over the mixed area
    c.valid       # (N,) bool; invalid rows (boundary, degenerate one-rings) hold 0
    smoothed = native.smooth(positions, triangles, flow="mcf", steps=10, dt=1e-3)
    faired = native.fair_region(positions, triangles, region_mask, flow="sdf")
    new_positions, new_triangles = native.fill_holes(positions, triangles)
    rows, cols, values = native.operator_csr(positions, triangles, scheme="fitting")

Every function takes plain arrays and returns new ones; inputs are never modified. Errors of the
core come back as :class:`BeltramiError` (its ``status`` is the C ABI's status name, its message the
core's own text naming the element at fault); :class:`Cancelled` when a progress callback asked to
stop; :class:`NativeUnavailable` when the shared library cannot be loaded.

The library is looked for, in order, at ``$BELTRAMI_LIBRARY`` (a file path, for development) and in
the ``lib/`` folder beside this file (``libbeltrami.so``, ``libbeltrami.dylib`` or ``beltrami.dll``).
Every C function's ``argtypes``/``restype`` is declared once, when the library is loaded, before any
call; array arguments go through numpy ``ndpointer`` types, so an array of the wrong dtype or a
non-contiguous one is rejected in Python before C sees it.
"""

import ctypes
import operator
import os
import sys
import threading

import numpy as np

__all__ = [
    "SCHEMES",
    "FLOWS",
    "BeltramiError",
    "Cancelled",
    "NativeUnavailable",
    "Curvature",
    "load",
    "available",
    "unavailable_reason",
    "version",
    "library_path",
    "curvature",
    "smooth",
    "fair_region",
    "fill_holes",
    "operator_csr",
    "vertex_normals",
]

#: The schemes of the C ABI's ``beltrami_scheme`` enum, in its order (the CLI's ``--scheme`` names).
SCHEMES = (
    "umbrella-uniform",
    "umbrella-area",
    "umbrella-edge",
    "umbrella-cot",
    "polthier",
    "mayer",
    "desbrun",
    "meyer",
    "averaged-gradient",
    "loop-gradient",
    "direct",
    "fitting",
    "fitting-2ring",
    "auto",
    "jet",
)

#: The flows of the C ABI's ``beltrami_flow`` enum, in its order (the CLI's names).
FLOWS = ("mcf", "amcf", "sdf", "willmore")

_CONTINUITY = ("g0", "g1", "g2")

#: ``BELTRAMI_FLOW_STEADY_STATE``: fairing and hole filling solve ``Δᵏx = 0`` directly.
STEADY_STATE = "steady"

_STATUS_NAMES = {
    0: "ok",
    1: "null argument",
    2: "invalid length",
    3: "invalid mesh",
    4: "invalid option",
    5: "numerical failure",
    6: "diverged",
    7: "cancelled",
    8: "io",
    9: "panic",
    10: "unsupported",
    11: "too large",
}
_CANCELLED = 7

#: Vertex status values below this are usable operator rows (the C ABI's convention).
VALID_STATUS_LIMIT = 16


class NativeUnavailable(RuntimeError):
    """The shared library (or one of its functions) cannot be used; the message says why."""


class BeltramiError(RuntimeError):
    """A non-OK status from the core. ``status`` is its name, ``code`` its C value."""

    def __init__(self, code, message):
        self.code = code
        self.status = _STATUS_NAMES.get(code, "status %d" % code)
        self.message = message or self.status
        super().__init__(self.message)


class Cancelled(BeltramiError):
    """A progress callback asked the core to stop; the input was left as it was."""


# --- array argument types -----------------------------------------------------------------------


def _ndptr(dtype, writable=False, nullable=False):
    flags = ["C_CONTIGUOUS"] + (["WRITEABLE"] if writable else [])
    base = np.ctypeslib.ndpointer(dtype=dtype, flags=flags)
    if not nullable:
        return base

    def from_param(cls, obj):
        if obj is None:
            return None
        return base.from_param(obj)

    return type(base.__name__ + "_or_null", (base,), {"from_param": classmethod(from_param)})


_F64_IN = _ndptr(np.float64)
_U32_IN = _ndptr(np.uint32)
_U8_IN = _ndptr(np.uint8, nullable=True)
_F64_OUT = _ndptr(np.float64, writable=True, nullable=True)
_U32_OUT = _ndptr(np.uint32, writable=True, nullable=True)
_U8_OUT = _ndptr(np.uint8, writable=True, nullable=True)
_SIZE_OUT = _ndptr(np.uintp, writable=True, nullable=True)

_size_t = ctypes.c_size_t
_status = ctypes.c_int
_handle = ctypes.c_void_p
_handle_out = ctypes.POINTER(ctypes.c_void_p)
# The ABI passes enumerations as 32-bit unsigned values (checked on the Rust side).
_enum = ctypes.c_uint32
_size_t_out = ctypes.POINTER(ctypes.c_size_t)
_bool = ctypes.c_bool


PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int32, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_void_p)

# name: (restype, argtypes). The one place where the C signatures are written down.
_SIGNATURES = {
    "beltrami_version_string": (ctypes.c_char_p, []),
    "beltrami_last_error_message": (ctypes.c_char_p, []),
    "beltrami_mesh_new": (_status, [_F64_IN, _size_t, _U32_IN, _size_t, _handle_out]),
    "beltrami_mesh_free": (None, [_handle]),
    "beltrami_mesh_vertex_count": (_status, [_handle, _size_t_out]),
    "beltrami_mesh_face_count": (_status, [_handle, _size_t_out]),
    "beltrami_mesh_positions": (_status, [_handle, _F64_OUT, _size_t]),
    "beltrami_mesh_faces": (_status, [_handle, _U32_OUT, _size_t]),
    "beltrami_mesh_boundary_flags": (_status, [_handle, _U8_OUT, _size_t]),
    "beltrami_scheme_from_name": (_status, [ctypes.c_char_p, ctypes.POINTER(_enum)]),
    "beltrami_operator_new": (_status, [_handle, _enum, ctypes.c_double, _handle_out]),
    "beltrami_operator_free": (None, [_handle]),
    "beltrami_operator_dims": (_status, [_handle, _size_t_out, _size_t_out, _size_t_out]),
    "beltrami_operator_csr": (
        _status,
        [_handle, _U32_OUT, _size_t, _U32_OUT, _size_t, _F64_OUT, _size_t, _size_t_out, _size_t_out,
         _size_t_out],
    ),
    "beltrami_operator_apply": (_status, [_handle, _F64_IN, _size_t, _F64_OUT, _size_t]),
    "beltrami_operator_vertex_status": (_status, [_handle, _U8_OUT, _size_t]),
    "beltrami_curvature": (
        _status,
        [_handle, _handle, _F64_OUT, _F64_OUT, _F64_OUT, _U8_OUT, _size_t],
    ),
    "beltrami_flow_options_new": (_status, [_handle_out]),
    "beltrami_flow_options_free": (None, [_handle]),
    "beltrami_flow_options_set_flow": (_status, [_handle, _enum]),
    "beltrami_flow_options_set_scheme": (_status, [_handle, _enum, ctypes.c_double]),
    "beltrami_flow_options_set_steps": (_status, [_handle, _size_t]),
    "beltrami_flow_options_set_dt": (_status, [_handle, ctypes.c_double]),
    "beltrami_flow_options_set_implicit": (_status, [_handle, _bool]),
    "beltrami_flow_options_set_adaptive": (_status, [_handle, _bool]),
    "beltrami_flow_options_set_preserve_volume": (_status, [_handle, _bool]),
    "beltrami_fair_options_new": (_status, [_handle_out]),
    "beltrami_fair_options_free": (None, [_handle]),
    "beltrami_fair_options_set_flow": (_status, [_handle, _enum]),
    "beltrami_fair_options_set_continuity": (_status, [_handle, _enum]),
    "beltrami_fair_options_set_scheme": (_status, [_handle, _enum, ctypes.c_double]),
    "beltrami_fair_options_set_steps": (_status, [_handle, _size_t]),
    "beltrami_fair_options_set_dt": (_status, [_handle, ctypes.c_double]),
    "beltrami_smooth": (
        _status,
        [_handle, _handle, _U8_IN, _size_t, PROGRESS_FN, ctypes.c_void_p],
    ),
    "beltrami_fair_region": (
        _status,
        [_handle, _handle, _U8_IN, _size_t, PROGRESS_FN, ctypes.c_void_p],
    ),
    "beltrami_fill_holes": (_status, [_handle, _handle, _handle_out]),
    "beltrami_mesh_defects": (_status, [_handle, ctypes.c_void_p, _size_t, _size_t_out]),
}


class Defect(ctypes.Structure):
    """One connectivity defect (``beltrami_defect``): ``kind`` 1 non-manifold vertex, 2 non-manifold
    edge, 3 inconsistently oriented edge, 4 duplicate face (dropped), 5 oppositely oriented duplicate."""

    _fields_ = [
        ("kind", ctypes.c_uint8),
        ("first", ctypes.c_uint64),
        ("second", ctypes.c_uint64),
        ("count", ctypes.c_uint64),
    ]


#: The names of the defect kinds, singular and plural.
DEFECT_KINDS = {
    1: ("non-manifold vertex", "non-manifold vertices"),
    2: ("non-manifold edge", "non-manifold edges"),
    3: ("inconsistently oriented edge", "inconsistently oriented edges"),
    4: ("duplicate face (dropped)", "duplicate faces (dropped)"),
    5: ("oppositely oriented duplicate face", "oppositely oriented duplicate faces"),
}


def summarize_findings(findings):
    """A short summary of ``findings`` (``(kind, first, second, count)`` tuples), e.g.
    ``"1 non-manifold vertex (vertex 4113), 2 non-manifold edges"``; ``""`` when there are none."""
    counts = {}
    for f in findings:
        counts.setdefault(f[0], []).append(f)
    parts = []
    for kind in sorted(counts):
        items = counts[kind]
        one, many = DEFECT_KINDS.get(kind, ("defect", "defects"))
        text = "%d %s" % (len(items), one if len(items) == 1 else many)
        if kind == 1:
            text += " (vertex %s)" % ", ".join(str(f[1]) for f in items[:3])
        parts.append(text)
    return ", ".join(parts)


def _library_file_name():
    if sys.platform.startswith("win"):
        return "beltrami.dll"
    if sys.platform == "darwin":
        return "libbeltrami.dylib"
    return "libbeltrami.so"


class _Library:
    def __init__(self, path):
        self.path = path
        self.cdll = ctypes.CDLL(path)
        self.missing = []
        self.fn = {}
        for name, (restype, argtypes) in _SIGNATURES.items():
            try:
                f = getattr(self.cdll, name)
            except AttributeError:
                self.missing.append(name)
                continue
            f.restype = restype
            f.argtypes = argtypes
            self.fn[name] = f
        for required in ("beltrami_last_error_message", "beltrami_mesh_new", "beltrami_mesh_free"):
            if required in self.missing:
                raise NativeUnavailable("%s does not export %s" % (path, required))

    def __getattr__(self, name):
        fn = self.__dict__.get("fn", {}).get("beltrami_" + name)
        if fn is None:
            raise NativeUnavailable(
                "native core unavailable: the library %s has no function beltrami_%s"
                % (self.__dict__.get("path"), name)
            )
        return fn

    def check(self, code):
        if code != 0:
            raw = self.fn["beltrami_last_error_message"]()
            message = raw.decode("utf-8", "replace") if raw else ""
            cls = Cancelled if code == _CANCELLED else BeltramiError
            raise cls(code, message)


_lock = threading.Lock()
_loaded = None
_load_error = None


def library_path():
    """Where the library is looked for: ``$BELTRAMI_LIBRARY`` if set, else the bundled ``lib/``."""
    override = os.environ.get("BELTRAMI_LIBRARY")
    if override:
        return override
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "lib", _library_file_name())


def load():
    """Loads the library once and returns it; raises :class:`NativeUnavailable` with the reason."""
    global _loaded, _load_error
    with _lock:
        if _loaded is not None:
            return _loaded
        path = library_path()
        if not os.path.isfile(path):
            _load_error = "native core unavailable: no library at %s" % path
        else:
            try:
                _loaded = _Library(path)
                return _loaded
            except NativeUnavailable as e:
                _load_error = "native core unavailable: %s" % e
            except OSError as e:
                _load_error = "native core unavailable: cannot load %s (%s)" % (path, e)
        raise NativeUnavailable(_load_error)


def available():
    """Whether the library loads (never raises)."""
    try:
        load()
        return True
    except NativeUnavailable:
        return False


def unavailable_reason():
    """Why :func:`load` failed, or ``None`` when the library is loaded."""
    return None if available() else _load_error


def missing_functions():
    """Functions of the agreed C ABI that the loaded library does not export."""
    return list(load().missing)


def version():
    """The core's version string."""
    return load().version_string().decode()


# --- handles ------------------------------------------------------------------------------------


def _positions_array(positions):
    p = np.ascontiguousarray(positions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError("positions must have shape (N, 3), got %r" % (p.shape,))
    return p


def _triangles_array(triangles):
    t = np.asarray(triangles)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError("triangles must have shape (F, 3), got %r" % (t.shape,))
    # Indices are never rounded: a float (or bool) array is refused, not truncated.
    if t.size and t.dtype.kind not in "iu":
        raise TypeError("triangles must hold integer indices, got dtype %s" % t.dtype)
    if t.size and (t.min() < 0 or t.max() > 0xFFFFFFFF):
        raise ValueError("triangle indices must fit in uint32")
    return np.ascontiguousarray(t, dtype=np.uint32)


def _mask_array(mask, n, what):
    if mask is None:
        return None
    m = np.asarray(mask).ravel()
    if m.size and m.dtype.kind not in "biu":
        raise TypeError("%s must hold booleans or integers, got dtype %s" % (what, m.dtype))
    if m.size != n:
        raise ValueError("%s has %d entries for %d vertices" % (what, m.size, n))
    # Non-zero is set, whatever the integer type (no cast to uint8 first, where 256 would be 0).
    return np.ascontiguousarray(m != 0, dtype=np.uint8)


_SIZE_MAX = 2 ** (8 * ctypes.sizeof(ctypes.c_size_t)) - 1


def _count(value, what):
    """A non-negative integer that fits in size_t; floats and bools are refused, not rounded."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError("%s must be an integer, got %r" % (what, value))
    try:
        v = operator.index(value)
    except TypeError:
        raise TypeError("%s must be an integer, got %r" % (what, value)) from None
    if v < 0 or v > _SIZE_MAX:
        raise ValueError("%s must be in 0..%d, got %d" % (what, _SIZE_MAX, v))
    return v


def _name(value, what):
    """A name for the C side: a str without NUL (C would read only up to it)."""
    if not isinstance(value, str):
        raise TypeError("%s must be a str, got %r" % (what, value))
    if "\0" in value:
        raise ValueError("%s must not contain a NUL character, got %r" % (what, value))
    return value.lower()


class _Mesh:
    """An owned ``beltrami_mesh`` handle, freed on close."""

    def __init__(self, lib, positions, triangles):
        self.lib = lib
        p = _positions_array(positions)
        t = _triangles_array(triangles)
        handle = ctypes.c_void_p()
        lib.check(lib.mesh_new(p.ravel(), p.size, t.ravel(), t.size, ctypes.byref(handle)))
        self.handle = handle
        self.n = p.shape[0]

    @classmethod
    def adopt(cls, lib, handle):
        self = cls.__new__(cls)
        self.lib = lib
        self.handle = handle
        count = ctypes.c_size_t()
        lib.check(lib.mesh_vertex_count(handle, ctypes.byref(count)))
        self.n = count.value
        return self

    def positions(self):
        out = np.empty(3 * self.n, dtype=np.float64)
        self.lib.check(self.lib.mesh_positions(self.handle, out, out.size))
        return out.reshape(-1, 3)

    def faces(self):
        count = ctypes.c_size_t()
        self.lib.check(self.lib.mesh_face_count(self.handle, ctypes.byref(count)))
        out = np.empty(3 * count.value, dtype=np.uint32)
        self.lib.check(self.lib.mesh_faces(self.handle, out, out.size))
        return out.reshape(-1, 3)

    def defects(self):
        """The mesh's connectivity defects as ``(kind, first, second, count)`` tuples (empty with a
        library that predates the query)."""
        if "beltrami_mesh_defects" not in self.lib.fn:
            return []
        count = ctypes.c_size_t()
        self.lib.check(self.lib.mesh_defects(self.handle, None, 0, ctypes.byref(count)))
        out = (Defect * count.value)()
        self.lib.check(self.lib.mesh_defects(self.handle, ctypes.cast(out, ctypes.c_void_p), count.value,
                                             ctypes.byref(count)))
        return [(d.kind, d.first, d.second, d.count) for d in out]

    def close(self):
        if self.handle:
            self.lib.mesh_free(self.handle)
            self.handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


def _scheme_value(lib, scheme):
    name = _name(scheme, "scheme")
    if "beltrami_scheme_from_name" in lib.fn:
        value = _enum()
        lib.check(lib.scheme_from_name(name.encode(), ctypes.byref(value)))
        return value.value
    if name not in SCHEMES:
        raise BeltramiError(4, "unknown scheme '%s'; known: %s" % (name, ", ".join(SCHEMES)))
    return SCHEMES.index(name)


class _Operator:
    def __init__(self, lib, mesh, scheme, alpha):
        self.lib = lib
        handle = ctypes.c_void_p()
        lib.check(
            lib.operator_new(mesh.handle, _scheme_value(lib, scheme), float(alpha), ctypes.byref(handle))
        )
        self.handle = handle

    def close(self):
        if self.handle:
            self.lib.operator_free(self.handle)
            self.handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --- the API ------------------------------------------------------------------------------------


class Curvature:
    """Per-vertex results of :func:`curvature` (all arrays of length N)."""

    __slots__ = ("mean", "gaussian", "valid", "status", "mean_normal", "findings")

    def __init__(self, mean, gaussian, status, mean_normal, findings=()):
        self.mean = mean
        self.gaussian = gaussian
        self.status = status
        self.valid = status < VALID_STATUS_LIMIT
        self.mean_normal = mean_normal
        #: The mesh's connectivity defects, ``(kind, first, second, count)``; each is confined to the
        #: vertices it touches (status 20, non-manifold, in the fan-based schemes).
        self.findings = list(findings)


def curvature(positions, triangles, scheme="meyer", alpha=-1.0, mean_normal=False):
    """Mean curvature ``H = (k1+k2)/2``, Gaussian curvature and the validity of every vertex.

    ``scheme`` is a name of :data:`SCHEMES`; ``alpha`` the exponent of ``umbrella-edge``.
    With ``mean_normal=True`` the result also holds the mean curvature normal ``Δx/2`` (N, 3).
    Invalid vertices (``valid`` false) hold 0.
    """
    lib = load()
    with _Mesh(lib, positions, triangles) as mesh, _Operator(lib, mesh, scheme, alpha) as op:
        n = mesh.n
        mean = np.empty(n, dtype=np.float64)
        gaussian = np.empty(n, dtype=np.float64)
        status = np.empty(n, dtype=np.uint8)
        normal = np.empty(3 * n, dtype=np.float64) if mean_normal else None
        lib.check(lib.curvature(mesh.handle, op.handle, mean, normal, gaussian, status, n))
        return Curvature(mean, gaussian, status, None if normal is None else normal.reshape(-1, 3),
                         mesh.defects())


def operator_csr(positions, triangles, scheme="meyer", alpha=-1.0):
    """The assembled operator ``L`` (Δf ≈ L f) as CSR arrays ``(row_offsets, columns, values)``,
    ready for ``scipy.sparse.csr_matrix((values, columns, row_offsets))``, plus nothing else."""
    lib = load()
    with _Mesh(lib, positions, triangles) as mesh, _Operator(lib, mesh, scheme, alpha) as op:
        rows, cols, nnz = ctypes.c_size_t(), ctypes.c_size_t(), ctypes.c_size_t()
        shape = (ctypes.byref(rows), ctypes.byref(cols), ctypes.byref(nnz))
        # Two calls: NULL buffers give the shape, then buffers of that size.
        lib.check(lib.operator_csr(op.handle, None, 0, None, 0, None, 0, *shape))
        offsets = np.empty(rows.value + 1, dtype=np.uint32)
        columns = np.empty(nnz.value, dtype=np.uint32)
        values = np.empty(nnz.value, dtype=np.float64)
        lib.check(
            lib.operator_csr(
                op.handle, offsets, offsets.size, columns, columns.size, values, values.size, *shape
            )
        )
        return offsets.astype(np.int64), columns, values


class _Options:
    """An owned options builder (``beltrami_flow_options`` or ``beltrami_fair_options``) with the
    core's defaults, changed through its checked setters; freed on close."""

    def __init__(self, lib, kind):
        self.lib = lib
        self.kind = kind
        handle = ctypes.c_void_p()
        lib.check(getattr(lib, kind + "_options_new")(ctypes.byref(handle)))
        self.handle = handle

    def set(self, option, *values):
        self.lib.check(getattr(self.lib, "%s_options_set_%s" % (self.kind, option))(self.handle, *values))

    def close(self):
        if self.handle:
            getattr(self.lib, self.kind + "_options_free")(self.handle)
            self.handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _flow_value(flow, allow_steady=False):
    name = _name(flow, "flow")
    if allow_steady and name == STEADY_STATE:
        return len(FLOWS)  # BELTRAMI_FLOW_STEADY_STATE follows the flows
    if name not in FLOWS:
        known = FLOWS + ((STEADY_STATE,) if allow_steady else ())
        raise BeltramiError(4, "unknown flow '%s'; known: %s" % (flow, ", ".join(known)))
    return FLOWS.index(name)


def _common_options(lib, opts, flow, scheme, alpha, steps, dt, allow_steady):
    """Sets the options both builders have; ``None`` keeps the core's default."""
    if flow is not None:
        opts.set("flow", _flow_value(flow, allow_steady))
    if scheme is not None or alpha is not None:
        opts.set("scheme", _scheme_value(lib, scheme or "meyer"), float(-1.0 if alpha is None else alpha))
    if steps is not None:
        opts.set("steps", _count(steps, "steps"))
    if dt is not None:
        opts.set("dt", float(dt))


def _flow_options(lib, flow, scheme, alpha, steps, dt, implicit, adaptive, preserve_volume):
    opts = _Options(lib, "flow")
    try:
        _common_options(lib, opts, flow, scheme, alpha, steps, dt, allow_steady=False)
        for option, value in (("implicit", implicit), ("adaptive", adaptive),
                              ("preserve_volume", preserve_volume)):
            if value is not None:
                opts.set(option, bool(value))
    except BaseException:
        opts.close()
        raise
    return opts


def _fair_options(lib, flow, scheme, alpha, steps, dt, continuity):
    opts = _Options(lib, "fair")
    try:
        _common_options(lib, opts, flow, scheme, alpha, steps, dt, allow_steady=True)
        if continuity is not None:
            c = _name(continuity, "continuity")
            if c not in _CONTINUITY:
                raise BeltramiError(4, "unknown continuity '%s'; known: %s" % (continuity, ", ".join(_CONTINUITY)))
            opts.set("continuity", _CONTINUITY.index(c))
    except BaseException:
        opts.close()
        raise
    return opts


class _Progress:
    """Adapts a Python ``progress(step, total) -> bool`` (False cancels) to the C callback."""

    def __init__(self, progress):
        self.progress = progress
        self.error = None
        self.c = PROGRESS_FN(self._call) if progress is not None else PROGRESS_FN()

    def _call(self, step, total, _user):
        try:
            # None (no return value) goes on; anything else by its truth, numpy booleans included.
            result = self.progress(int(step), int(total))
            return 0 if result is None or bool(result) else 1
        except BaseException as e:  # an exception must not unwind through C
            self.error = e
            return 1

    def reraise(self):
        if self.error is not None:
            raise self.error


def _run_flow(fn_name, positions, triangles, mask, mask_name, progress, make_options):
    lib = load()
    with _Mesh(lib, positions, triangles) as mesh:
        m = _mask_array(mask, mesh.n, mask_name)
        with make_options(lib) as opts:
            cb = _Progress(progress)
            try:
                code = getattr(lib, fn_name)(
                    mesh.handle, opts.handle, m, 0 if m is None else m.size, cb.c, None
                )
            finally:
                cb.reraise()
        lib.check(code)
        return mesh.positions()


def smooth(
    positions,
    triangles,
    flow="mcf",
    scheme=None,
    steps=None,
    dt=None,
    implicit=None,
    adaptive=None,
    preserve_volume=None,
    fixed=None,
    progress=None,
    alpha=None,
):
    """Evolves the surface by a flow of :data:`FLOWS` and returns the new positions (N, 3).

    ``fixed`` (N booleans) pins vertices. ``progress(step, total)`` is called after every step and
    returns False to cancel (:class:`Cancelled` is raised). Options left at ``None`` take the core's
    defaults (those of ``beltrami_flow_options_new``). A step that blows up raises :class:`BeltramiError` with status
    ``"diverged"`` and a suggested time step.
    """
    return _run_flow(
        "smooth",
        positions,
        triangles,
        fixed,
        "fixed",
        progress,
        lambda lib: _flow_options(lib, flow, scheme, alpha, steps, dt, implicit, adaptive, preserve_volume),
    )


def fair_region(
    positions,
    triangles,
    region,
    flow="sdf",
    continuity="g1",
    scheme=None,
    steps=None,
    dt=None,
    progress=None,
    alpha=None,
):
    """Fairs the vertices where ``region`` is true (G1: the ring just outside stays fixed too) and
    returns the new positions (N, 3). ``flow`` is ``"sdf"`` or ``"willmore"`` for G1 continuity, or
    ``"steady"`` for the steady state solved directly. Options left at ``None`` take the core's
    defaults (those of ``beltrami_fair_options_new``)."""
    return _run_flow(
        "fair_region",
        positions,
        triangles,
        region,
        "region",
        progress,
        lambda lib: _fair_options(lib, flow, scheme, alpha, steps, dt, continuity),
    )


def fill_holes(positions, triangles, flow="sdf", continuity="g1", scheme=None, steps=None, dt=None):
    """Fills every hole with a fair patch; returns ``(positions, triangles)`` of the closed mesh.
    The original vertices keep their index and position; new ones are appended."""
    lib = load()
    with _Mesh(lib, positions, triangles) as mesh, \
            _fair_options(lib, flow, scheme, None, steps, dt, continuity) as opts:
        out = ctypes.c_void_p()
        lib.check(lib.fill_holes(mesh.handle, opts.handle, ctypes.byref(out)))
        with _Mesh.adopt(lib, out) as filled:
            return filled.positions(), filled.faces()


def vertex_normals(positions, triangles):
    """Area-weighted unit vertex normals, in numpy (zero at isolated vertices)."""
    p = _positions_array(positions)
    t = _triangles_array(triangles).astype(np.intp)
    fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, t[:, k], fn)
    length = np.linalg.norm(n, axis=1)
    nz = length > 0
    n[nz] /= length[nz, None]
    return n
