"""Padding (dilation) of texture charts beyond their borders.

Each texel outside the chart mask but within ``margin_px`` of it takes the
value of the nearest chart texel (exact Euclidean nearest, from the distance
transform of Maurer et al. 2003 as implemented by ``scipy.ndimage.
distance_transform_edt``). This is the "edge padding" of bakers such as
Blender (16 px margin by default): bilinear and mip sampling at a chart border
then reads chart values, never background.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError


def pad_charts(image: np.ndarray, mask: np.ndarray, margin_px: int, *, fill: float = 0.0) -> np.ndarray:
    """Dilate ``image`` beyond ``mask`` by ``margin_px`` texels.

    image : (H, W) or (H, W, C) float
    mask : (H, W) bool, True inside charts
    margin_px : texels of padding; 0 leaves the image as is (outside set to ``fill``).
    Texels farther than the margin are set to ``fill``. Returns a new array.
    """
    from scipy import ndimage

    if margin_px < 0:
        raise ParameterError(f"padding margin must be >= 0 texels; got {margin_px}")
    img = np.asarray(image)
    m = np.asarray(mask, dtype=bool)
    if m.shape != img.shape[:2]:
        raise ParameterError(f"mask shape {m.shape} does not match image shape {img.shape[:2]}")
    out = np.array(img, dtype=np.float32, copy=True)
    if not m.any():
        out[...] = fill
        return out
    if m.all():
        return out
    dist, (iy, ix) = ndimage.distance_transform_edt(~m, return_indices=True)
    near = dist <= margin_px
    outside = ~m
    take = outside & near
    out[take] = img[iy[take], ix[take]]
    out[outside & ~near] = fill
    return out
