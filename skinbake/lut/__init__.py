"""Pre-integrated lookup tables for skin shading (Penner and Borshukov 2011).

| LUT | module | u axis | v axis |
| --- | --- | --- | --- |
| curvature | :mod:`.penner2011` | N.L = 2u - 1 | curvature 1/mm, linear |
| shadow penumbra | :mod:`.penumbra` | shadow value = u | 1/width (or width) mm, linear |

Both sample texel centres (``u = (x + 0.5) / W``, ``v = 1 - (y + 0.5) / H``,
row 0 = top), take any :class:`~skinbake.profiles.DiffusionProfile` (it is
normalised to a total reflectance of 1 per channel) and expose the quality
levels of :data:`QUALITY_LEVELS`. :mod:`.faceworks` adds the 8-bit delta
encoding; :mod:`.reference` holds the independent reference and the naive
numpy baseline used by tests and ``skinbake bench lut``.
"""

from __future__ import annotations

from skinbake.lut._quadrature import DEFAULT_QUALITY, QUALITY_LEVELS, QuadratureLevel, quality_level
from skinbake.lut.faceworks import decode_delta, encode_delta
from skinbake.lut.penner2011 import (
    DEFAULT_CURVATURE_RANGE_PER_MM,
    curvature_lut,
    curvature_lut_axes,
    preintegrate_ring,
)
from skinbake.lut.penumbra import (
    DEFAULT_SHARPENING,
    DEFAULT_WIDTH_RANGE_MM,
    penumbra_lut,
    penumbra_lut_axes,
    preintegrate_penumbra,
)

__all__ = [
    "DEFAULT_CURVATURE_RANGE_PER_MM",
    "DEFAULT_QUALITY",
    "DEFAULT_SHARPENING",
    "DEFAULT_WIDTH_RANGE_MM",
    "QUALITY_LEVELS",
    "QuadratureLevel",
    "curvature_lut",
    "curvature_lut_axes",
    "decode_delta",
    "encode_delta",
    "penumbra_lut",
    "penumbra_lut_axes",
    "preintegrate_penumbra",
    "preintegrate_ring",
    "quality_level",
]
