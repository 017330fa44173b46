"""Texel coverage counts of a UV layout: where triangles overlap.

A texel centre (u = (x+0.5)/W, v = 1-(y+0.5)/H, the convention of
:mod:`skinbake.texture.raster`) is counted for a triangle when it lies
strictly inside it (every barycentric weight > ``EPS``), so two triangles
that only share an edge never both count a texel, and a count of 2 or more
means the UV footprints really overlap. Edge functions as in Pineda 1988
("A parallel algorithm for polygon rasterization", SIGGRAPH).
"""

from __future__ import annotations

import numpy as np

EPS = 1e-6


def _kernel():
    import numba

    @numba.njit(cache=True, nogil=True)
    def count(corner_uv, width, height, eps, count_out, first_out, second_out):
        for f in range(corner_uv.shape[0]):
            x0 = corner_uv[f, 0, 0] * width
            y0 = (1.0 - corner_uv[f, 0, 1]) * height
            x1 = corner_uv[f, 1, 0] * width
            y1 = (1.0 - corner_uv[f, 1, 1]) * height
            x2 = corner_uv[f, 2, 0] * width
            y2 = (1.0 - corner_uv[f, 2, 1]) * height
            area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            if not (abs(area) > 1e-12):
                continue
            xmin = max(int(np.floor(min(x0, min(x1, x2)))), 0)
            xmax = min(int(np.ceil(max(x0, max(x1, x2)))), width - 1)
            ymin = max(int(np.floor(min(y0, min(y1, y2)))), 0)
            ymax = min(int(np.ceil(max(y0, max(y1, y2)))), height - 1)
            for y in range(ymin, ymax + 1):
                py = y + 0.5
                for x in range(xmin, xmax + 1):
                    px = x + 0.5
                    w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / area
                    w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / area
                    w2 = 1.0 - w0 - w1
                    if w0 > eps and w1 > eps and w2 > eps:
                        c = count_out[y, x]
                        if c == 0:
                            first_out[y, x] = f
                        elif c == 1:
                            second_out[y, x] = f
                        count_out[y, x] = c + 1

    return count


_COUNT = None


def uv_coverage(corner_uv: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coverage of a UV layout on a ``width`` x ``height`` texel grid.

    corner_uv : (F, 3, 2) float UVs of each face corner.
    Returns ``count`` (H, W) int32 (triangles covering each texel centre),
    ``first`` and ``second`` (H, W) int32: the first two covering faces (-1 if none).
    """
    global _COUNT
    cuv = np.ascontiguousarray(corner_uv, dtype=np.float64)
    if cuv.ndim != 3 or cuv.shape[1:] != (3, 2):
        raise ValueError(f"corner_uv must be (F, 3, 2); got {cuv.shape}")
    if _COUNT is None:
        _COUNT = _kernel()
    count = np.zeros((height, width), np.int32)
    first = np.full((height, width), -1, np.int32)
    second = np.full((height, width), -1, np.int32)
    _COUNT(cuv, int(width), int(height), EPS, count, first, second)
    return count, first, second
