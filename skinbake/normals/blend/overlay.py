"""Overlay blending on the packed values, then unpacked and normalised.

Per packed channel ``N = n/2 + 1/2``:
``N1 < 0.5 ? 2 N1 N2 : 1 - 2 (1 - N1)(1 - N2)`` (Photoshop's overlay).
Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Overlay
Blending" (REFERENCE.md section 4). An image-editing blend, not a geometric one:
a flat detail map (packed blue 1) pushes every base z to 1 where N1.z >= 0.5.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from skinbake.normals.blend._method import BlendMethod, normalize_reference


@njit(inline="always", cache=True)
def _overlay(a: float, b: float) -> float:
    """Overlay of packed channel values a (base) and b (detail), both in [0, 1]."""
    if a < 0.5:
        return 2.0 * a * b
    return 1.0 - 2.0 * (1.0 - a) * (1.0 - b)


@njit(inline="always", cache=True)
def texel(x1: float, y1: float, z1: float, x2: float, y2: float, z2: float):
    """Pack (n/2 + 1/2), overlay per channel, unpack (2N - 1)."""
    return (
        2.0 * _overlay(0.5 * x1 + 0.5, 0.5 * x2 + 0.5) - 1.0,
        2.0 * _overlay(0.5 * y1 + 0.5, 0.5 * y2 + 0.5) - 1.0,
        2.0 * _overlay(0.5 * z1 + 0.5, 0.5 * z2 + 0.5) - 1.0,
    )


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """The formula in plain numpy on unit (..., 3) arrays: the test cross-check and bench baseline."""
    a = n1 * 0.5 + 0.5
    b = n2 * 0.5 + 0.5
    r = np.where(a < 0.5, 2.0 * a * b, 1.0 - 2.0 * (1.0 - a) * (1.0 - b))
    return normalize_reference(r * 2.0 - 1.0)


METHOD = BlendMethod(
    name="overlay",
    title="Overlay",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Overlay Blending'",
    texel=texel,
    reference=reference,
    keeps_flat_detail=False,
)
