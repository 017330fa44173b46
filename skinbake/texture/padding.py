"""Padding (dilation) of texture charts beyond their borders.

Each texel outside the chart mask but within ``margin_px`` of it takes the
value of the nearest chart texel (exact Euclidean nearest, from the distance
transform of Maurer et al. 2003 as implemented by ``scipy.ndimage.
distance_transform_edt``). This is the "edge padding" of bakers such as
Blender (16 px margin by default): bilinear and mip sampling at a chart border
then reads chart values, never background.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError


@dataclass(frozen=True)
class ChartPadding:
    """Where padding takes each texel's value from, for one mask and margin (:meth:`of`), applied to
    any number of images of that mask (:meth:`apply`): the distance transform is nearly all of
    padding's cost (0.27 s at 2048^2), and a bake pads several maps of one mask (diffuse_blur six,
    curvature_map two; the head's six blurred maps at 2048^2 took 2.6 s to pad, Dec 25 2026).

    shape : (H, W); target, source : flat indices (texel outside the mask within the margin, its
    nearest chart texel); far : (H W,) bool, the texels outside beyond the margin (None where there
    are none); empty : the mask has no texel (everything is ``fill``)."""

    shape: tuple[int, int]
    target: np.ndarray
    source: np.ndarray
    far: np.ndarray | None
    empty: bool

    @classmethod
    def of(cls, mask: np.ndarray, margin_px: int) -> ChartPadding:
        from scipy import ndimage

        if margin_px < 0:
            raise ParameterError(f"padding margin must be >= 0 texels; got {margin_px}")
        m = np.asarray(mask, dtype=bool)
        none = np.zeros(0, dtype=np.int64)
        if not m.any() or m.all():
            return cls(m.shape, none, none, None, not m.any())
        dist, (iy, ix) = ndimage.distance_transform_edt(~m, return_indices=True)
        outside = ~m
        near = dist <= margin_px
        target = np.flatnonzero(outside & near)
        source = (iy.ravel()[target] * m.shape[1] + ix.ravel()[target]).astype(np.int64)
        far = (outside & ~near).ravel()
        return cls(m.shape, target, source, far if far.any() else None, False)

    def apply(self, image: np.ndarray, *, fill: float = 0.0) -> np.ndarray:
        """``image`` (H, W) or (H, W, C) padded (see :func:`pad_charts`): a new float32 array."""
        img = np.asarray(image)
        if img.shape[:2] != self.shape:
            raise ParameterError(f"mask shape {self.shape} does not match image shape {img.shape[:2]}")
        out = np.array(img, dtype=np.float32, copy=True)
        if self.empty:
            out[...] = fill
            return out
        flat = out.reshape(self.shape[0] * self.shape[1], -1)
        flat[self.target] = flat[self.source]  # (sources are chart texels: never targets)
        if self.far is not None:
            flat[self.far] = fill
        return out


def pad_charts(image: np.ndarray, mask: np.ndarray, margin_px: int, *, fill: float = 0.0) -> np.ndarray:
    """Dilate ``image`` beyond ``mask`` by ``margin_px`` texels.

    image : (H, W) or (H, W, C) float
    mask : (H, W) bool, True inside charts
    margin_px : texels of padding; 0 leaves the image as is (outside set to ``fill``).
    Texels farther than the margin are set to ``fill``. Returns a new array. Padding several images
    of one mask: :class:`ChartPadding`.
    """
    m = np.asarray(mask, dtype=bool)
    if m.shape != np.shape(image)[:2]:
        raise ParameterError(f"mask shape {m.shape} does not match image shape {np.shape(image)[:2]}")
    return ChartPadding.of(m, margin_px).apply(image, fill=fill)
