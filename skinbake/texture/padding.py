"""Padding (dilation) of texture charts beyond their borders.

Each texel outside the chart mask but within ``margin_px`` of it takes the
value of the nearest chart texel (exact Euclidean nearest: for margins up to
:data:`WINDOW_MAX_MARGIN` a search over the offsets within the margin, nearest
first; beyond, the distance transform of Maurer et al. 2003 as implemented by
``scipy.ndimage.distance_transform_edt``). This is the "edge padding" of bakers such as
Blender (16 px margin by default): bilinear and mip sampling at a chart border
then reads chart values, never background.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError


@dataclass(frozen=True)
class ChartPadding:
    """Where padding takes each texel's value from, for one mask and margin (:meth:`of`), applied to
    any number of images of that mask (:meth:`apply`): finding the sources is nearly all of
    padding's cost, and a bake pads several maps of one mask (diffuse_blur six; the head's six
    blurred maps at 2048^2 took 2.6 s to pad with one distance transform each, Dec 25 2026).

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
        outside = ~m
        if margin_px <= WINDOW_MAX_MARGIN:
            target, source = _window_nearest(m, margin_px)
            far = outside.ravel()
            far[target] = False
        else:
            dist, (iy, ix) = ndimage.distance_transform_edt(outside, return_indices=True)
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

    def covered(self) -> np.ndarray:
        """(H, W) bool: the texels :meth:`apply` gives a chart value (the mask and its padded texels)."""
        if self.empty:
            return np.zeros(self.shape, dtype=bool)
        if self.far is None:
            return np.ones(self.shape, dtype=bool)
        return ~self.far.reshape(self.shape)


#: Margins up to this many texels find each padded texel's nearest chart texel by a search over the
#: offsets within the margin, nearest first; wider ones take the distance transform of the whole image.
#: Both are exact (between equidistant chart texels either may be taken). On the scanned head's mask,
#: margin 8 (the default): 2.4-2.8 s for the distance transform at 4096^2, 0.055-0.077 s for the search
#: (0.33 s against 0.01 s at 2048^2; Dec 25 2026).
WINDOW_MAX_MARGIN: int = 32


def _window_nearest(mask: np.ndarray, margin: int) -> tuple[np.ndarray, np.ndarray]:
    """(target, source) flat indices: every texel outside ``mask`` within ``margin`` (Euclidean, in
    texels) of it, and its nearest texel of ``mask``. Only the texels within the margin's square
    around the mask are searched (:func:`square_dilation`)."""
    r = int(margin)
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    d2 = dy * dy + dx * dx
    keep = (d2 <= r * r) & (d2 > 0)
    order = np.lexsort((dx[keep], dy[keep], d2[keep]))  # nearest first; ties in a fixed order
    offs = np.stack([dy[keep][order], dx[keep][order]], axis=1).astype(np.int64)
    cand = np.flatnonzero(square_dilation(mask, r) & ~mask)
    src = np.empty(len(cand), dtype=np.int64)
    _search_kernel()(mask, cand, offs, src)
    hit = src >= 0
    return cand[hit], src[hit]


def square_dilation(mask: np.ndarray, r: int) -> np.ndarray:
    """(H, W) bool: the texels within chessboard distance ``r`` of ``mask`` (its dilation by a
    ``2r + 1`` square), from :func:`skinbake.diffusion.chart_borders.chessboard_distance` of the
    complement: 0.047-0.055 s at 4096^2 on the scanned head's mask, where scipy's separable maximum
    filter took 0.30-0.40 s and a row-and-column sweep of this module's own 0.067-0.071 s (Dec 25 2026)."""
    from skinbake.diffusion.chart_borders import chessboard_distance

    m = np.asarray(mask, dtype=bool)
    return m | (chessboard_distance(~m) <= r)


@functools.cache
def _search_kernel():
    import numba

    @numba.njit(cache=True, nogil=True, parallel=True)
    def search(mask, cand, offs, src):
        h, w = mask.shape
        for i in numba.prange(len(cand)):
            y = cand[i] // w
            x = cand[i] - y * w
            found = -1
            for k in range(offs.shape[0]):
                yy = y + offs[k, 0]
                xx = x + offs[k, 1]
                if 0 <= yy < h and 0 <= xx < w and mask[yy, xx]:
                    found = yy * w + xx
                    break
            src[i] = found

    return search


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
