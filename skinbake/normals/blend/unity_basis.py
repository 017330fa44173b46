"""Unity's basis blending: the detail normal expressed in a basis built from the base.

Basis rows ``B0 = (n1.z, n1.y, -n1.x)``, ``B1 = (n1.x, n1.z, -n1.y)``, ``B2 = n1``;
``r = normalize(n2.x B0 + n2.y B1 + n2.z B2)``.

Source: Unity, GDC 2012 (as given by Barre-Brisebois and Hill 2012, "Blending in
Detail", section "Unity Blending"; REFERENCE.md section 4). The basis is not
orthonormal away from n1 = +Z, so detail is skewed on tilted bases.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from skinbake.normals.blend._method import BlendMethod, normalize_reference
from skinbake.normals.blend._texel import detail_with_strength, finish, normalize3


@njit(parallel=True, cache=True)
def _kernel(base, detail, strength, mask, out):
    per_texel = mask.shape[0] == base.shape[0]
    for i in prange(base.shape[0]):
        x1, y1, z1 = normalize3(np.float64(base[i, 0]), np.float64(base[i, 1]), np.float64(base[i, 2]), 0.0, 0.0, 1.0)
        x2, y2, z2 = detail_with_strength(
            np.float64(detail[i, 0]), np.float64(detail[i, 1]), np.float64(detail[i, 2]), strength)
        m = np.float64(mask[i] if per_texel else mask[0])
        # r = n2.x (n1.z, n1.y, -n1.x) + n2.y (n1.x, n1.z, -n1.y) + n2.z n1
        rx = x2 * z1 + y2 * x1 + z2 * x1
        ry = x2 * y1 + y2 * z1 + z2 * y1
        rz = -x2 * x1 - y2 * y1 + z2 * z1
        rx, ry, rz = finish(rx, ry, rz, x1, y1, z1, m)
        out[i, 0], out[i, 1], out[i, 2] = rx, ry, rz


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    b0 = np.stack([n1[..., 2], n1[..., 1], -n1[..., 0]], axis=-1)
    b1 = np.stack([n1[..., 0], n1[..., 2], -n1[..., 1]], axis=-1)
    r = n2[..., 0:1] * b0 + n2[..., 1:2] * b1 + n2[..., 2:3] * n1
    return normalize_reference(r)


METHOD = BlendMethod(
    name="unity_basis",
    title="Unity basis",
    source="Unity GDC 2012, via Barre-Brisebois & Hill 2012, Blending in Detail, 'Unity Blending'",
    kernel=_kernel,
    reference=reference,
    keeps_flat_detail=True,
)
