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


#: How a signed curvature becomes the LUT's curvature axis (``[curvature] lut_mapping``):
#: ``magnitude`` takes ``|k|``, ``convex`` takes ``max(k, 0)`` (a concave surface reads flat).
CURVATURE_MAPPINGS: tuple[str, str] = ("magnitude", "convex")


def curvature_for_lut(curvature_per_mm, mapping: str = "magnitude") -> np.ndarray:
    """The LUT axis input ``k'`` of a signed curvature (1/mm): ``|k|`` or ``max(k, 0)``
    (:data:`CURVATURE_MAPPINGS`); the shaders' ``SKIN_CURVATURE_CONVEX`` selects the same."""
    if mapping not in CURVATURE_MAPPINGS:
        raise ParameterError(f"curvature LUT mapping must be one of {', '.join(CURVATURE_MAPPINGS)}; got {mapping!r}")
    k = np.asarray(curvature_per_mm, dtype=np.float64)
    return np.abs(k) if mapping == "magnitude" else np.maximum(k, 0.0)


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


# --------------------------------------------------------------------------- shadow-penumbra LUT
# Penner and Borshukov 2011, section on shadows: the penumbra LUT is indexed by the unscattered shadow value
# (u) and the penumbra width in world units (v). skinbake's LUT pass records its axes in the manifest data:
# "shadow_range" for u, and for v either "inverse_width_range_per_mm" with v_axis "inverse_width"
# (1/width linear in v, so narrow penumbrae get more rows) or "width_range_mm" with v_axis "width".

PENUMBRA_INPUTS: tuple[str, str] = ("shadow", "penumbra_width_mm")

PENUMBRA_U_EXPRESSION = "clamp((shadow - SKIN_PENUMBRA_SHADOW_MIN) * SKIN_PENUMBRA_SHADOW_INV_RANGE, 0.0, 1.0)"

#: v for ``v_axis = "inverse_width"``: the width is clamped to the table first, so 1/width is finite.
PENUMBRA_V_INVERSE_WIDTH_EXPRESSION = (
    "clamp((1.0 / clamp(penumbra_width_mm, SKIN_PENUMBRA_WIDTH_MIN_MM, SKIN_PENUMBRA_WIDTH_MAX_MM)"
    " - SKIN_PENUMBRA_V_MIN) * SKIN_PENUMBRA_V_INV_RANGE, 0.0, 1.0)"
)
#: v for ``v_axis = "width"``.
PENUMBRA_V_WIDTH_EXPRESSION = (
    "clamp((penumbra_width_mm - SKIN_PENUMBRA_V_MIN) * SKIN_PENUMBRA_V_INV_RANGE, 0.0, 1.0)"
)


@dataclass(frozen=True)
class PenumbraMapping:
    """Axes of the penumbra LUT: shadow range (u), width range in mm, and which quantity is linear in v."""

    shadow_range: tuple[float, float]
    width_range_mm: tuple[float, float]
    v_axis: str = "inverse_width"

    def __post_init__(self) -> None:
        s0, s1 = self.shadow_range
        w0, w1 = self.width_range_mm
        if not (s1 > s0) or not (0 < w0 < w1) or not np.isfinite([s0, s1, w0, w1]).all():
            raise ParameterError(f"penumbra LUT axes must be increasing ranges with widths > 0; got shadow "
                                 f"{self.shadow_range!r}, width {self.width_range_mm!r}")
        if self.v_axis not in ("inverse_width", "width"):
            raise ParameterError(f"penumbra v_axis must be 'inverse_width' or 'width'; got {self.v_axis!r}")

    @classmethod
    def from_data(cls, data: dict) -> "PenumbraMapping | None":
        """From the lut_penumbra manifest data; None when the axes are not recorded."""
        try:
            shadow = tuple(float(x) for x in data.get("shadow_range", (0.0, 1.0)))
            width = tuple(float(x) for x in data["width_range_mm"])
        except (KeyError, TypeError, ValueError):
            return None
        return cls(shadow, width, str(data.get("v_axis", "inverse_width")))  # type: ignore[arg-type]

    @property
    def v_expression(self) -> str:
        return PENUMBRA_V_INVERSE_WIDTH_EXPRESSION if self.v_axis == "inverse_width" else PENUMBRA_V_WIDTH_EXPRESSION

    @property
    def constants(self) -> dict[str, float]:
        s0, s1 = (float(x) for x in self.shadow_range)
        w0, w1 = (float(x) for x in self.width_range_mm)
        v0, v1 = (1.0 / w1, 1.0 / w0) if self.v_axis == "inverse_width" else (w0, w1)
        return {
            "SKIN_PENUMBRA_SHADOW_MIN": s0,
            "SKIN_PENUMBRA_SHADOW_INV_RANGE": 1.0 / (s1 - s0),
            "SKIN_PENUMBRA_WIDTH_MIN_MM": w0,
            "SKIN_PENUMBRA_WIDTH_MAX_MM": w1,
            "SKIN_PENUMBRA_V_MIN": v0,
            "SKIN_PENUMBRA_V_INV_RANGE": 1.0 / (v1 - v0),
        }


def penumbra_coordinates(shadow, penumbra_width_mm, mapping: PenumbraMapping) -> tuple[np.ndarray, np.ndarray]:
    """Penumbra-LUT ``(u, v)`` in [0, 1] from the unscattered shadow value and the penumbra width in mm."""
    s = np.asarray(shadow, dtype=np.float64)
    w = np.asarray(penumbra_width_mm, dtype=np.float64)
    s = np.where(np.isfinite(s), s, 1.0)
    w = np.where(np.isfinite(w), w, mapping.width_range_mm[1])
    names = {"shadow": s, "penumbra_width_mm": w, **mapping.constants}
    u = evaluate(PENUMBRA_U_EXPRESSION, names)
    v = evaluate(mapping.v_expression, names)
    u, v = np.broadcast_arrays(np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64))
    return u.copy(), v.copy()
