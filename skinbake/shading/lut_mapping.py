"""Curvature and N.L to curvature-LUT coordinates: the one definition.

The LUT contract (Penner and Borshukov 2011, "Pre-integrated skin shading",
GPU Pro 2, section on the lookup; axes as in ``contracts.md``): column ``x``
holds N.L at texel centres, ``u = (x + 0.5) / W``, ``N.L = 2u - 1``; row ``y``
holds curvature at ``v = 1 - (y + 0.5) / H`` (``v = 0`` is the bottom row,
as for mesh textures), ``curvature_per_mm = lo + v (hi - lo)``. Inverting,
the shader samples

    u = clamp(N.L * 0.5 + 0.5, 0, 1)
    v = clamp((k - lo) / (hi - lo), 0, 1)

with bilinear filtering and clamp-to-edge addressing; a sample at ``(u, v)``
with GPU texel-centre conventions lands exactly on the tabulated N.L and
curvature at the texel centres.

The two expressions below are the single source: :func:`lut_coordinates`
evaluates them with numpy (the preview renderer uses it) and
:mod:`skinbake.shaders.generate` pastes them into the GLSL and HLSL
functions ``skinLutCoord``. ``SKIN_LUT_CURVATURE_MIN_PER_MM`` and
``SKIN_LUT_CURVATURE_INV_RANGE_MM`` are the constants the generator writes
from the manifest (``lo`` and ``1 / (hi - lo)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError
from skinbake.shading.expressions import evaluate

#: Input names of the mapping (the same identifiers in every language).
LUT_INPUTS: tuple[str, str] = ("n_dot_l", "curvature_per_mm")

#: LUT column coordinate from N.L (contract: N.L = 2u - 1, inverted).
LUT_U_EXPRESSION = "clamp(n_dot_l * 0.5 + 0.5, 0.0, 1.0)"

#: LUT row coordinate from curvature in 1/mm (contract: k = lo + v (hi - lo), inverted).
LUT_V_EXPRESSION = (
    "clamp((curvature_per_mm - SKIN_LUT_CURVATURE_MIN_PER_MM) * SKIN_LUT_CURVATURE_INV_RANGE_MM, 0.0, 1.0)"
)


@dataclass(frozen=True)
class LutMapping:
    """The constants of the mapping, derived from the LUT's declared range.

    curvature_range_per_mm : (lo, hi) in 1/mm, hi > lo >= 0.
    """

    curvature_range_per_mm: tuple[float, float]

    def __post_init__(self) -> None:
        lo, hi = (float(x) for x in self.curvature_range_per_mm)
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo < 0 or not hi > lo:
            raise ParameterError(
                f"curvature_range_per_mm must be (lo, hi) with 0 <= lo < hi; got {self.curvature_range_per_mm!r}"
            )

    @property
    def constants(self) -> dict[str, float]:
        """Shader constants by name (what the generator writes)."""
        lo, hi = (float(x) for x in self.curvature_range_per_mm)
        return {
            "SKIN_LUT_CURVATURE_MIN_PER_MM": lo,
            "SKIN_LUT_CURVATURE_MAX_PER_MM": hi,
            "SKIN_LUT_CURVATURE_INV_RANGE_MM": 1.0 / (hi - lo),
        }


def lut_coordinates(
    n_dot_l: np.ndarray | float,
    curvature_per_mm: np.ndarray | float,
    mapping: LutMapping,
) -> tuple[np.ndarray, np.ndarray]:
    """LUT texture coordinates ``(u, v)``, each in [0, 1], same shape as the inputs.

    n_dot_l : cosine between normal and light, any shape (values outside
        [-1, 1] clamp to the LUT edge).
    curvature_per_mm : 1/mm, broadcastable against ``n_dot_l``; values outside
        the LUT range clamp to its first or last row. Non-finite curvature maps
        to the flat end (``v = 0``), non-finite N.L to ``u = 0.5`` (terminator).
    """
    ndl = np.asarray(n_dot_l, dtype=np.float64)
    k = np.asarray(curvature_per_mm, dtype=np.float64)
    ndl = np.where(np.isfinite(ndl), ndl, 0.0)
    k = np.where(np.isfinite(k), k, mapping.curvature_range_per_mm[0])
    names = {"n_dot_l": ndl, "curvature_per_mm": k, **mapping.constants}
    u = evaluate(LUT_U_EXPRESSION, names)
    v = evaluate(LUT_V_EXPRESSION, names)
    u, v = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
    return u.copy(), v.copy()
