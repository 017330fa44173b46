"""Tangent-space normal maps: packing, detail blending, comparison against ground truths, blurring.

- :mod:`skinbake.normals.codec`: pack / unpack, green convention, BC5-style z, normal-map check;
- :mod:`skinbake.normals.blend`: the seven blend methods and :func:`blend_normals`;
- :mod:`skinbake.normals.tiling`: tiling a detail map onto the output resolution;
- :mod:`skinbake.normals.compare`: ground truths, angular error statistics, comparison sheet;
- :mod:`skinbake.normals.blurred`: normals blurred in millimetres per colour channel.
"""

from skinbake.normals.blend import BLEND_METHODS, DEFAULT_METHOD, blend_normals
from skinbake.normals.codec import pack_normals, unpack_normals

__all__ = ["BLEND_METHODS", "DEFAULT_METHOD", "blend_normals", "pack_normals", "unpack_normals"]
