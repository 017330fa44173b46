"""UDN blending: ``normalize(n1.xy + n2.xy, n1.z)``.

Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "UDN
Blending" (Unreal Developer Network, REFERENCE.md section 4). Whiteout without
the detail's z: cheap, flattens strong detail.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """UDN: (n1.xy + n2.xy, n1.z)."""
    return x1 + x2, y1 + y2, z1


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    return normalize_reference(np.concatenate([n1[..., :2] + n2[..., :2], n1[..., 2:3]], axis=-1))


METHOD = BlendMethod(
    name="udn",
    title="UDN",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'UDN Blending'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=True,
)
