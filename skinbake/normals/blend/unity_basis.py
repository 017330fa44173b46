"""Unity's basis blending: the detail normal expressed in a basis built from the base.

Basis rows ``B0 = (n1.z, n1.y, -n1.x)``, ``B1 = (n1.x, n1.z, -n1.y)``, ``B2 = n1``;
``r = normalize(n2.x B0 + n2.y B1 + n2.z B2)``.

Source: Unity, GDC 2012 (as given by Barre-Brisebois and Hill 2012, "Blending in
Detail", section "Unity Blending"; REFERENCE.md section 4). The basis is not
orthonormal away from n1 = +Z, so detail is skewed on tilted bases.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """r = n2.x (n1.z, n1.y, -n1.x) + n2.y (n1.x, n1.z, -n1.y) + n2.z n1."""
    return (
        x2 * z1 + y2 * x1 + z2 * x1,
        x2 * y1 + y2 * z1 + z2 * y1,
        -x2 * x1 - y2 * y1 + z2 * z1,
    )


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    b0 = np.stack([n1[..., 2], n1[..., 1], -n1[..., 0]], axis=-1)
    b1 = np.stack([n1[..., 0], n1[..., 2], -n1[..., 1]], axis=-1)
    r = n2[..., 0:1] * b0 + n2[..., 1:2] * b1 + n2[..., 2:3] * n1
    return normalize_reference(r)


METHOD = BlendMethod(
    name="unity_basis",
    title="Unity basis",
    source="Unity GDC 2012, via Barre-Brisebois & Hill 2012, Blending in Detail, 'Unity Blending'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=True,
)
