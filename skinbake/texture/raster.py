"""Rasterise a mesh's UV layout: which triangle covers each texel, and where.

Conventions (used by every texture-space pass):
- texel ``(x, y)`` has its centre at ``u = (x + 0.5) / W``, ``v = 1 - (y + 0.5) / H``
  (row 0 is the top of the image, ``v = 0`` the bottom, as in OBJ/OpenGL);
- a texel is covered by a triangle when its centre lies inside the triangle's
  UV footprint (edge functions, inclusive of edges); where triangles overlap,
  the lowest face index wins, so the result is deterministic;
- triangles with zero UV area are skipped (they cover no texel).

The kernel is a scanline edge-function rasteriser (Pineda 1988, "A parallel
algorithm for polygon rasterization", SIGGRAPH) compiled with numba.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError


#: UV coordinates this far outside [0, 1] are off the 0..1 tile (the one tile a bake covers).
UV_TILE_TOL: float = 1e-6


def off_tile(uv: np.ndarray) -> np.ndarray:
    """(N,) bool: the vertices of ``uv`` (N, 2) with a coordinate outside the 0..1 tile (by more than
    :data:`UV_TILE_TOL`); their triangles' texels beyond the tile are not baked."""
    uv = np.asarray(uv)
    return ((uv < -UV_TILE_TOL) | (uv > 1 + UV_TILE_TOL)).any(axis=1)


@dataclass(frozen=True)
class UVRaster:
    """Result of :func:`rasterize_uv`.

    face : (H, W) int32, covering face index, -1 where no triangle covers the texel
    bary : (H, W, 3) float32, barycentric weights of the face's three corners
    """

    face: np.ndarray
    bary: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        """(H, W) bool, texels covered by some triangle."""
        return self.face >= 0

    @property
    def shape(self) -> tuple[int, int]:
        return self.face.shape  # type: ignore[return-value]

    def interpolate(self, corner_values: np.ndarray, fill: float = 0.0) -> np.ndarray:
        """Barycentric interpolation of per-corner values over covered texels.

        corner_values : (F, 3) or (F, 3, C) values at each face corner.
        Returns (H, W) or (H, W, C) float32, ``fill`` where uncovered.
        """
        cv = np.asarray(corner_values)
        squeeze = cv.ndim == 2
        if squeeze:
            cv = cv[..., None]
        h, w = self.face.shape
        out = np.empty((h, w, cv.shape[2]), dtype=np.float32)
        # one parallel pass in float64 (boolean-mask indexing and einsum took 1.1 s at 4096^2, Dec 25 2026)
        _interp_kernel()(self.face, self.bary, np.ascontiguousarray(cv, dtype=np.float64), float(fill), out)
        return out[..., 0] if squeeze else out


@functools.cache
def _kernel():
    import numba

    @numba.njit(cache=True, nogil=True)
    def raster(corner_uv, width, height, face_out, bary_out):
        nf = corner_uv.shape[0]
        for f in range(nf):
            # pixel-space coordinates of the corners (x right, y down)
            x0 = corner_uv[f, 0, 0] * width
            y0 = (1.0 - corner_uv[f, 0, 1]) * height
            x1 = corner_uv[f, 1, 0] * width
            y1 = (1.0 - corner_uv[f, 1, 1]) * height
            x2 = corner_uv[f, 2, 0] * width
            y2 = (1.0 - corner_uv[f, 2, 1]) * height
            area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            if not (abs(area) > 1e-12):
                continue
            xmin = max(int(np.floor(min(x0, min(x1, x2)) - 0.5)), 0)
            xmax = min(int(np.ceil(max(x0, max(x1, x2)) - 0.5)), width - 1)
            ymin = max(int(np.floor(min(y0, min(y1, y2)) - 0.5)), 0)
            ymax = min(int(np.ceil(max(y0, max(y1, y2)) - 0.5)), height - 1)
            inv = 1.0 / area
            eps = -1e-9
            for y in range(ymin, ymax + 1):
                py = y + 0.5
                for x in range(xmin, xmax + 1):
                    if face_out[y, x] >= 0:
                        continue
                    px = x + 0.5
                    w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) * inv
                    w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) * inv
                    w2 = 1.0 - w0 - w1
                    if w0 >= eps and w1 >= eps and w2 >= eps:
                        face_out[y, x] = f
                        bary_out[y, x, 0] = w0
                        bary_out[y, x, 1] = w1
                        bary_out[y, x, 2] = w2

    return raster


@functools.cache
def _interp_kernel():
    """The per-texel barycentric interpolation of :meth:`UVRaster.interpolate`, compiled on first use."""
    import numba

    @numba.njit(cache=True, nogil=True, parallel=True)
    def interp(face, bary, cv, fill, out):
        h, w = face.shape
        nc = cv.shape[2]
        for y in numba.prange(h):
            for x in range(w):
                f = face[y, x]
                if f >= 0:
                    b0 = np.float64(bary[y, x, 0])
                    b1 = np.float64(bary[y, x, 1])
                    b2 = np.float64(bary[y, x, 2])
                    for c in range(nc):
                        out[y, x, c] = np.float32(b0 * cv[f, 0, c] + b1 * cv[f, 1, c] + b2 * cv[f, 2, c])
                else:
                    for c in range(nc):
                        out[y, x, c] = np.float32(fill)

    return interp


def rasterize_uv(corner_uv: np.ndarray, width: int, height: int) -> UVRaster:
    """Rasterise per-corner UVs ``(F, 3, 2)`` into a ``height x width`` texel grid.

    UVs outside [0, 1] are clipped to the texture (no wrapping). Non-finite UVs
    make that triangle cover nothing.
    """
    if width <= 0 or height <= 0:
        raise ParameterError(f"raster size must be positive; got {width}x{height}")
    cuv = np.ascontiguousarray(corner_uv, dtype=np.float64)
    if cuv.ndim != 3 or cuv.shape[1:] != (3, 2):
        raise ParameterError(f"corner_uv must have shape (F, 3, 2); got {cuv.shape}")
    cuv = np.where(np.isfinite(cuv), cuv, np.nan)
    face = np.full((height, width), -1, dtype=np.int32)
    bary = np.zeros((height, width, 3), dtype=np.float32)
    # Triangles with a NaN corner have a NaN area and are skipped by the kernel.
    _kernel()(cuv, int(width), int(height), face, bary)
    return UVRaster(face=face, bary=bary)
