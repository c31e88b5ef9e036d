"""A diverging colour map for signed curvature (numpy only, no Blender).

Blue for negative, white at zero, red for positive (Moreland's "cool to warm"). The scale is clipped at
robust percentiles of the valid values so that a few extreme vertices (creases, near-degenerate
triangles) do not wash the rest out; zero always maps to white so the sign reads at a glance.
"""

import numpy as np

# Moreland's cool-warm control points, sRGB in [0, 1], at t = 0, 0.25, 0.5, 0.75, 1.
_CONTROL = np.array(
    [
        [0.230, 0.299, 0.754],
        [0.552, 0.690, 0.996],
        [0.866, 0.866, 0.866],
        [0.956, 0.604, 0.486],
        [0.706, 0.016, 0.150],
    ]
)
_INVALID = np.array([0.35, 0.35, 0.35])


def robust_limit(values, valid=None, percentile=98.0):
    """The symmetric clip ``m``: the given percentile of ``|value|`` over the valid vertices.
    Falls back to the largest magnitude, then to 1 when everything is zero."""
    v = np.asarray(values, dtype=np.float64)
    if valid is not None:
        v = v[np.asarray(valid, dtype=bool)]
    v = np.abs(v[np.isfinite(v)])
    if v.size == 0:
        return 1.0
    m = float(np.percentile(v, percentile))
    if m <= 0.0:
        m = float(v.max())
    return m if m > 0.0 else 1.0


def srgb_to_linear(c):
    """sRGB-encoded values in [0, 1] to linear light (Blender's float colours are linear)."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def diverging(values, valid=None, limit=None, linear=True):
    """RGBA (N, 4) float32 colours: ``values / limit`` clipped to [-1, 1] through the cool-warm map.
    Invalid vertices are grey. ``limit`` defaults to :func:`robust_limit`."""
    v = np.asarray(values, dtype=np.float64)
    if limit is None:
        limit = robust_limit(v, valid)
    t = (np.clip(np.nan_to_num(v / limit), -1.0, 1.0) + 1.0) * 0.5
    x = np.linspace(0.0, 1.0, len(_CONTROL))
    rgb = np.stack([np.interp(t, x, _CONTROL[:, k]) for k in range(3)], axis=1)
    if valid is not None:
        rgb[~np.asarray(valid, dtype=bool)] = _INVALID
    if linear:
        rgb = srgb_to_linear(rgb)
    rgba = np.ones((v.size, 4), dtype=np.float32)
    rgba[:, :3] = rgb
    return rgba
