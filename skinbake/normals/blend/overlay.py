"""Overlay blending on the packed values, then unpacked and normalised.

Per packed channel ``N = n/2 + 1/2``:
``N1 < 0.5 ? 2 N1 N2 : 1 - 2 (1 - N1)(1 - N2)`` (Photoshop's overlay).
Source: Barre-Brisebois and Hill 2012, "Blending in Detail", section "Overlay
Blending" (REFERENCE.md section 4). An image-editing blend, not a geometric one:
a flat detail map (packed blue 1) pushes every base z to 1 where N1.z >= 0.5.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from skinbake.normals.blend._method import BlendMethod, normalize_reference
from skinbake.normals.blend._texel import detail_with_strength, finish, normalize3


@njit(inline="always", cache=True)
def _overlay(a: float, b: float) -> float:
    """Overlay of packed channel values a (base) and b (detail), both in [0, 1]."""
    if a < 0.5:
        return 2.0 * a * b
    return 1.0 - 2.0 * (1.0 - a) * (1.0 - b)


@njit(parallel=True, cache=True)
def _kernel(base, detail, strength, mask, out):
    per_texel = mask.shape[0] == base.shape[0]
    for i in prange(base.shape[0]):
        x1, y1, z1 = normalize3(np.float64(base[i, 0]), np.float64(base[i, 1]), np.float64(base[i, 2]), 0.0, 0.0, 1.0)
        x2, y2, z2 = detail_with_strength(
            np.float64(detail[i, 0]), np.float64(detail[i, 1]), np.float64(detail[i, 2]), strength)
        m = np.float64(mask[i] if per_texel else mask[0])
        # pack (n/2 + 1/2), overlay per channel, unpack (2N - 1)
        rx = 2.0 * _overlay(0.5 * x1 + 0.5, 0.5 * x2 + 0.5) - 1.0
        ry = 2.0 * _overlay(0.5 * y1 + 0.5, 0.5 * y2 + 0.5) - 1.0
        rz = 2.0 * _overlay(0.5 * z1 + 0.5, 0.5 * z2 + 0.5) - 1.0
        rx, ry, rz = finish(rx, ry, rz, x1, y1, z1, m)
        out[i, 0], out[i, 1], out[i, 2] = rx, ry, rz


def reference(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    a = n1 * 0.5 + 0.5
    b = n2 * 0.5 + 0.5
    r = np.where(a < 0.5, 2.0 * a * b, 1.0 - 2.0 * (1.0 - a) * (1.0 - b))
    return normalize_reference(r * 2.0 - 1.0)


METHOD = BlendMethod(
    name="overlay",
    title="Overlay",
    source="Barre-Brisebois & Hill 2012, Blending in Detail, 'Overlay Blending'",
    kernel=_kernel,
    reference=reference,
    keeps_flat_detail=False,
)
