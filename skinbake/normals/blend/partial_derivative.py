"""Partial-derivative (PD) blending: add the height-field slopes.

A normal ``n`` is the normal of a height field with gradient ``-n.xy / n.z``.
Adding the two gradients and taking the normal of the sum gives
``normalize(-(g1 + g2), 1)``; multiplying through by ``n1.z n2.z`` removes the
divisions (so z -> 0 does not blow up):

    r = normalize(n1.xy n2.z + n2.xy n1.z, n1.z n2.z)        (REFERENCE.md section 4)

Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Partial
Derivative Blending" (after Mikkelsen's derivative maps). Exact for the
height-field ground truth (composed heights).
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
        # PD: (n1.xy n2.z + n2.xy n1.z, n1.z n2.z)
        rx, ry, rz = finish(x1 * z2 + x2 * z1, y1 * z2 + y2 * z1, z1 * z2, x1, y1, z1, m)
        out[i, 0], out[i, 1], out[i, 2] = rx, ry, rz


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    xy = n1[..., :2] * n2[..., 2:3] + n2[..., :2] * n1[..., 2:3]
    return normalize_reference(np.concatenate([xy, n1[..., 2:3] * n2[..., 2:3]], axis=-1))


METHOD = BlendMethod(
    name="partial_derivative",
    title="Partial derivative",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Partial Derivative Blending'",
    kernel=_kernel,
    reference=reference,
    keeps_flat_detail=True,
    exact_for="height",
)
