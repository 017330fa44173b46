"""Whiteout blending: ``normalize(n1.xy + n2.xy, n1.z n2.z)``.

Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Whiteout
Blending" (after Christopher Oat's, REFERENCE.md section 4). Like partial
derivatives with the slopes' ``1/z`` weights dropped.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """Whiteout: (n1.xy + n2.xy, n1.z n2.z)."""
    return x1 + x2, y1 + y2, z1 * z2


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    return normalize_reference(np.concatenate([n1[..., :2] + n2[..., :2], n1[..., 2:3] * n2[..., 2:3]], axis=-1))


METHOD = BlendMethod(
    name="whiteout",
    title="Whiteout",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Whiteout Blending'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=True,
)
