"""Reoriented normal mapping (RNM): rotate the detail by the rotation taking +Z to the base.

    t = n1 + (0, 0, 1),  u = n2 * (-1, -1, 1),  r = t dot(t, u) / t.z - u

Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Reoriented
Normal Mapping", final listing (REFERENCE.md section 4). ``u`` is ``n2`` turned by
pi about +Z and ``r`` is ``u`` turned by pi about ``t`` (the bisector of +Z and
``n1``; ``|t|^2 = 2 t.z`` for unit ``n1``); the two half-turns compose to the
shortest rotation taking +Z to ``n1``. Exact for the rotation ground truth.

Singularity: ``t.z = 1 + n1.z`` is 0 at ``n1 = (0, 0, -1)`` (and a packed blue of
0 gives the same). Two guards:

- ``1 + z`` loses all its digits near ``z = -1``; for a unit ``n1`` with ``z < 0``
  it is computed as ``(x^2 + y^2) / (1 - z)`` instead (same value, no cancellation);
- at ``n1 = -Z`` exactly every half-turn about a horizontal axis takes +Z to
  ``n1``; the kernel picks the half-turn about +X, ``r = (n2.x, -n2.y, -n2.z)``,
  which is the limit of RNM as ``n1 -> -Z`` within the plane ``x = 0`` (there is
  no continuous choice over all directions of approach).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference

#: t.z below this is the singular point n1 = -Z (t.z = 1 + z1 ~ (x1^2 + y1^2)/2 there).
SINGULAR_TZ = 1e-14


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """RNM with the two guards of the module docstring."""
    # t = n1 + (0,0,1); t.z = 1 + z1, computed without cancellation for z1 < 0
    if z1 < 0.0:
        tz = (x1 * x1 + y1 * y1) / (1.0 - z1)
    else:
        tz = 1.0 + z1
    if tz > SINGULAR_TZ:
        # u = n2 * (-1, -1, 1); r = t dot(t, u) / t.z - u
        ux, uy, uz = -x2, -y2, z2
        k = (x1 * ux + y1 * uy + tz * uz) / tz
        return x1 * k - ux, y1 * k - uy, tz * k - uz
    # n1 = -Z: half-turn about +X
    return x2, -y2, -z2


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    t = n1 + np.array([0.0, 0.0, 1.0])
    u = n2 * np.array([-1.0, -1.0, 1.0])
    r = t * np.sum(t * u, axis=-1, keepdims=True) / t[..., 2:3] - u
    return normalize_reference(r)


METHOD = BlendMethod(
    name="rnm",
    title="RNM",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Reoriented Normal Mapping'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=True,
    exact_for="rotation",
)
