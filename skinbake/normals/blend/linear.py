"""Linear blending: ``normalize(n1 + n2)``.

Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Linear
Blending" (REFERENCE.md section 4). Averages the two directions, so detail is
halved and a flat detail map pulls the base towards +Z.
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
        # Linear: r = n1 + n2 (normalised in finish)
        rx, ry, rz = finish(x1 + x2, y1 + y2, z1 + z2, x1, y1, z1, m)
        out[i, 0], out[i, 1], out[i, 2] = rx, ry, rz


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    return normalize_reference(n1 + n2)


METHOD = BlendMethod(
    name="linear",
    title="Linear",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Linear Blending'",
    kernel=_kernel,
    reference=reference,
    keeps_flat_detail=False,
)
