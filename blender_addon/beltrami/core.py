"""The add-on's access to the ``beltrami`` Python package: the same bindings plain Python uses.

A 4.2+ extension gets the package from the wheel its manifest lists (Blender installs it on its
``sys.path``). The legacy add-on zip carries the same package unpacked in ``vendor/beltrami`` and
imports it relatively, since there the top-level name ``beltrami`` is this add-on itself.
The package is imported on first use, so the add-on registers (and its panel says why) without it.
"""

import sys
import threading

__all__ = ["Unavailable", "load", "available", "unavailable_reason", "version", "expected_errors",
           "summarize_defects"]


class Unavailable(ImportError):
    """The ``beltrami`` package cannot be imported; the message says why."""


_lock = threading.Lock()
_package = None
_reason = None


def _import():
    try:
        from .vendor import beltrami as package
    except ImportError as bundled:
        try:
            import beltrami as package
        except ImportError as e:
            raise Unavailable("beltrami package unavailable: %s; %s" % (bundled, e)) from e
        if not hasattr(package, "curvature"):  # the legacy add-on itself, without its vendor/
            raise Unavailable("beltrami package unavailable: %s" % bundled) from bundled
        return package
    # The compiled module raises the classes of ``beltrami._errors``; where ``beltrami`` is this
    # add-on, that name has to lead to the bundled package's module.
    sys.modules.setdefault("beltrami._errors", package._errors)
    return package


def load():
    """The ``beltrami`` package, imported once; raises :class:`Unavailable` with the reason."""
    global _package, _reason
    with _lock:
        if _package is None:
            try:
                _package = _import()
            except Unavailable as e:
                _reason = str(e)
                raise
            except Exception as e:  # e.g. a compiled module built for another platform
                _reason = "beltrami package unavailable: %s" % e
                raise Unavailable(_reason) from e
        return _package


def available():
    """Whether the package imports (never raises)."""
    try:
        load()
        return True
    except Unavailable:
        return False


def unavailable_reason():
    """Why :func:`load` failed, or ``None`` when the package is loaded."""
    return None if available() else _reason


def version():
    return load().__version__


def expected_errors():
    """The exceptions an operator reports instead of raising: bad input and the library's errors."""
    errors = (Unavailable, ValueError)
    return errors + (load().BeltramiError,) if available() else errors


def summarize_defects(defects):
    """A short summary of ``beltrami.Mesh.defects``, e.g.
    ``"1 non-manifold vertex (vertex 4113), 2 non-manifold edges"``; ``""`` when there are none."""
    by_code = {}
    for d in defects:
        by_code.setdefault(d.code, []).append(d)
    parts = []
    for code in sorted(by_code):
        items = by_code[code]
        kind = items[0].kind
        if len(items) == 1:
            text = "1 " + kind
        else:
            plural = kind.replace("vertex", "vertices").replace("edge", "edges").replace("face", "faces")
            text = "%d %s" % (len(items), plural)
        if code == 1:
            text += " (vertex %s)" % ", ".join(str(d.first) for d in items[:3])
        parts.append(text)
    return ", ".join(parts)
