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
from numba import njit, prange

from skinbake.normals.blend._method import BlendMethod, normalize_reference
from skinbake.normals.blend._texel import detail_with_strength, finish, normalize3

#: t.z below this is the singular point n1 = -Z (t.z = 1 + z1 ~ (x1^2 + y1^2)/2 there).
SINGULAR_TZ = 1e-14


@njit(parallel=True, cache=True)
def _kernel(base, detail, strength, mask, out):
    per_texel = mask.shape[0] == base.shape[0]
    for i in prange(base.shape[0]):
        x1, y1, z1 = normalize3(np.float64(base[i, 0]), np.float64(base[i, 1]), np.float64(base[i, 2]), 0.0, 0.0, 1.0)
        x2, y2, z2 = detail_with_strength(
            np.float64(detail[i, 0]), np.float64(detail[i, 1]), np.float64(detail[i, 2]), strength)
        m = np.float64(mask[i] if per_texel else mask[0])
        # t = n1 + (0,0,1); t.z = 1 + z1, computed without cancellation for z1 < 0
        if z1 < 0.0:
            tz = (x1 * x1 + y1 * y1) / (1.0 - z1)
        else:
            tz = 1.0 + z1
        if tz > SINGULAR_TZ:
            # u = n2 * (-1, -1, 1); r = t dot(t, u) / t.z - u
            ux, uy, uz = -x2, -y2, z2
            k = (x1 * ux + y1 * uy + tz * uz) / tz
            rx, ry, rz = x1 * k - ux, y1 * k - uy, tz * k - uz
        else:
            # n1 = -Z: half-turn about +X
            rx, ry, rz = x2, -y2, -z2
        rx, ry, rz = finish(rx, ry, rz, x1, y1, z1, m)
        out[i, 0], out[i, 1], out[i, 2] = rx, ry, rz


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    t = n1 + np.array([0.0, 0.0, 1.0])
    u = n2 * np.array([-1.0, -1.0, 1.0])
    r = t * np.sum(t * u, axis=-1, keepdims=True) / t[..., 2:3] - u
    return normalize_reference(r)


METHOD = BlendMethod(
    name="rnm",
    title="RNM",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Reoriented Normal Mapping'",
    kernel=_kernel,
    reference=reference,
    keeps_flat_detail=True,
    exact_for="rotation",
)
