"""Linear blending: ``normalize(n1 + n2)``.

Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Linear
Blending" (REFERENCE.md section 4). Averages the two directions, so detail is
halved and a flat detail map pulls the base towards +Z.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """Linear: r = n1 + n2 (normalised by the kernel)."""
    return x1 + x2, y1 + y2, z1 + z2


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    return normalize_reference(n1 + n2)


METHOD = BlendMethod(
    name="linear",
    title="Linear",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Linear Blending'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=False,
)
