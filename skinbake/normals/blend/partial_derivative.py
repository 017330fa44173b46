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
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """PD: (n1.xy n2.z + n2.xy n1.z, n1.z n2.z)."""
    return x1 * z2 + x2 * z1, y1 * z2 + y2 * z1, z1 * z2


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    xy = n1[..., :2] * n2[..., 2:3] + n2[..., :2] * n1[..., 2:3]
    return normalize_reference(np.concatenate([xy, n1[..., 2:3] * n2[..., 2:3]], axis=-1))


METHOD = BlendMethod(
    name="partial_derivative",
    title="Partial derivative",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Partial Derivative Blending'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=True,
    exact_for="height",
)
