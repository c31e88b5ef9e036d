"""The exceptions of beltrami. The compiled module raises them from the library's typed errors (one
mapping, in ``src/errors.rs``); the argument checks of :mod:`beltrami` raise them too."""

from __future__ import annotations

from typing import Any, Optional


class BeltramiError(RuntimeError):
    """An error of the beltrami library, with the library's message.

    ``kind`` names the error (``"non_finite_coordinate"``, ``"diverged"``, ...); ``argument`` the
    Python argument it is about (``"V"``, ``"F"``, ``"region"``), when there is one. The elements at
    fault are attributes: ``vertex``, ``face``, ``edge`` (a pair of vertices), ``other_face``,
    ``step`` (of a flow) and ``suggested_dt``; those the error does not name are ``None``. Any
    other field of the library's error (``vertex_count``, ``expected``, ``found``, ``option``, ...)
    is an attribute too.
    """

    vertex: Optional[int]
    face: Optional[int]
    edge: Optional[tuple]
    other_face: Optional[int]
    step: Optional[int]
    suggested_dt: Optional[float]

    def __init__(self, message: str, kind: Optional[str] = None, argument: Optional[str] = None,
                 **fields: Any) -> None:
        super().__init__(message)
        self.message = message
        self.kind = kind
        self.argument = argument
        for name in ("vertex", "face", "edge", "other_face", "step", "suggested_dt"):
            setattr(self, name, None)
        for name, value in fields.items():
            setattr(self, name, value)

    def __reduce__(self):
        fields = {k: v for k, v in self.__dict__.items()
                  if k not in ("message", "kind", "argument")}
        return (_rebuild, (type(self), self.message, self.kind, self.argument, fields))


class InvalidInputError(BeltramiError, ValueError):
    """Bad input: an array of the wrong shape, dtype or content, a mesh the operation cannot take,
    an unknown option. Also a :class:`ValueError`."""


class Cancelled(BeltramiError):
    """A progress callback returned a true value: the computation stopped and the input is as it
    was. (A callback that raises, and Ctrl-C, stop it too, with their own exception.)"""


def _rebuild(cls, message, kind, argument, fields):
    return cls(message, kind=kind, argument=argument, **fields)
