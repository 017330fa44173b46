"""Putting a normal map on the output texel grid: tiling the detail map, resampling the base.

Texel centres follow :mod:`skinbake.texture.raster`: output texel ``(x, y)`` is at
``u = (x + 0.5) / W``, ``v = 1 - (y + 0.5) / H``. A detail map tiled ``t`` times is
sampled at ``(u t, v t)`` with wrap-around addressing, bilinearly, on the unpacked
vectors, which are then renormalised.

When the tiled detail has more texels than the output (``t w / W > 1``), plain
bilinear sampling would alias (pores turn into moire); the detail is first
box-filtered (OpenCV ``INTER_AREA``) to about one texel per output texel, the
single level of a mip chain that a GPU would pick; each axis by its own ratio
(:mod:`skinbake.texture.resize`), as an anisotropic filter would.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from skinbake.errors import ParameterError
from skinbake.normals.codec import normalize


@njit(parallel=True, cache=True)
def _sample_grid(image, out_w, out_h, tiling, wrap, out):
    """Bilinear samples of ``image`` (h, w, C) at every output texel centre scaled by ``tiling``."""
    h, w, c = image.shape
    for y in prange(out_h):
        v = (1.0 - (y + 0.5) / out_h) * tiling
        fy_img = (1.0 - v) * h - 0.5  # texel-centre convention, row 0 = top
        if wrap:
            fy_img = fy_img - h * math.floor(fy_img / h)
        y0 = int(math.floor(fy_img))
        ty = fy_img - y0
        y1 = y0 + 1
        if wrap:
            y0 %= h
            y1 %= h
        else:
            y0 = min(max(y0, 0), h - 1)
            y1 = min(max(y1, 0), h - 1)
        for x in range(out_w):
            u = (x + 0.5) / out_w * tiling
            fx_img = u * w - 0.5
            if wrap:
                fx_img = fx_img - w * math.floor(fx_img / w)
            x0 = int(math.floor(fx_img))
            tx = fx_img - x0
            x1 = x0 + 1
            if wrap:
                x0 %= w
                x1 %= w
            else:
                x0 = min(max(x0, 0), w - 1)
                x1 = min(max(x1, 0), w - 1)
            for k in range(c):
                a = image[y0, x0, k] * (1.0 - tx) + image[y0, x1, k] * tx
                b = image[y1, x0, k] * (1.0 - tx) + image[y1, x1, k] * tx
                out[y, x, k] = a * (1.0 - ty) + b * ty


def _check(normals: np.ndarray, size: tuple[int, int], what: str) -> tuple[int, int]:
    if normals.ndim != 3 or normals.shape[2] != 3:
        raise ParameterError(f"{what} normals must have shape (H, W, 3); got {normals.shape}")
    width, height = (int(size[0]), int(size[1]))
    if width < 1 or height < 1:
        raise ParameterError(f"output size must be at least 1x1; got {size}")
    return width, height


def _prefilter(normals: np.ndarray, per_output_x: float, per_output_y: float) -> np.ndarray:
    """Box-filter ``normals`` down along each axis by its own input texels per output texel (an axis at
    most 1 is left alone: one ratio for both axes halved a 1024 x 256 map's rows baked at 256^2, 34 deg
    off, a tester's probe)."""
    from skinbake.texture.resize import resize

    h, w = normals.shape[:2]
    new_w = max(1, int(round(w / per_output_x))) if per_output_x > 1.0 else w
    new_h = max(1, int(round(h / per_output_y))) if per_output_y > 1.0 else h
    return resize(normals, new_w, new_h)  # (the same size: the array itself)


#: Below this many output texels per repeat of a tiling detail map (along the output's narrower side)
#: the anti-aliasing box filter leaves little of the detail: at 2 texels per repeat even the map's
#: lowest frequency (one cycle per repeat) is at the output's Nyquist frequency, below it every
#: frequency of the detail is above it and the repeats average towards their mean.
MIN_TEXELS_PER_REPEAT: float = 2.0


def tiling_note(tiling: float, size: tuple[int, int]) -> str | None:
    """A warning (naming ``textures.detail_normal.tiling``) when one repeat of the detail map spans
    fewer than :data:`MIN_TEXELS_PER_REPEAT` output texels of ``size = (W, H)``, else None."""
    per = min(size) / tiling
    if per >= MIN_TEXELS_PER_REPEAT:
        return None
    return (f"textures.detail_normal.tiling = {tiling:g}: one repeat of the detail map spans {per:.4g} output "
            f"texel(s) ({size[0]} x {size[1]} output); under {MIN_TEXELS_PER_REPEAT:g} texels per repeat the "
            "anti-aliasing filter averages the repeats towards the detail's mean normal (tiling is repeats "
            "across the whole UV square; the sample character uses 24)")


def tile_detail(detail: np.ndarray, tiling: float, size: tuple[int, int]) -> np.ndarray:
    """The detail normal map ``(h, w, 3)`` repeated ``tiling`` times across an output of
    ``size = (W, H)`` texels: ``(H, W, 3)`` float32 unit vectors."""
    width, height = _check(detail, size, "detail")
    if not (np.isfinite(tiling) and tiling > 0):
        raise ParameterError(f"detail tiling must be a finite number > 0; got {tiling!r}")
    src = np.ascontiguousarray(detail, dtype=np.float32)
    rx, ry = tiling * src.shape[1] / width, tiling * src.shape[0] / height
    if max(rx, ry) > 1.0:
        src = np.ascontiguousarray(_prefilter(src, rx, ry), dtype=np.float32)
    out = np.empty((height, width, 3), dtype=np.float32)
    _sample_grid(src, width, height, float(tiling), True, out)
    return normalize(out)


def resample_normals(normals: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Base normals ``(h, w, 3)`` on an output grid of ``size = (W, H)`` (bilinear, clamped
    at the edges, box-filtered first when shrinking), renormalised. Same size: a copy."""
    width, height = _check(normals, size, "base")
    src = np.ascontiguousarray(normals, dtype=np.float32)
    if src.shape[:2] == (height, width):
        return normalize(src)
    rx, ry = src.shape[1] / width, src.shape[0] / height
    if max(rx, ry) > 1.0:
        src = np.ascontiguousarray(_prefilter(src, rx, ry), dtype=np.float32)
    out = np.empty((height, width, 3), dtype=np.float32)
    _sample_grid(src, width, height, 1.0, False, out)
    return normalize(out)
