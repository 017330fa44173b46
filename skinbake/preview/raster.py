"""A z-buffered triangle rasteriser for the preview (CPU, numba).

Edge functions at pixel centres (Pineda 1988, "A parallel algorithm for
polygon rasterization"), a depth test on the reciprocal camera depth ``1/w``
(linear in screen space), and perspective-correct barycentrics: the
screen-space weights ``b_i`` become ``(b_i / w_i) / sum_j (b_j / w_j)``
(Heckbert and Moreton 1991, "Interpolation for polygon texture mapping and
shading"). The result is a G-buffer of face index and barycentrics per pixel,
from which any per-vertex attribute (UV, normal, position) is interpolated.
Triangles with a corner behind the near plane are dropped (the preview frames
the whole mesh, so none are).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError


@dataclass(frozen=True)
class GBuffer:
    """face : (H, W) int32, -1 background; bary : (H, W, 3) float32 perspective-correct; depth_mm : (H, W)."""

    face: np.ndarray
    bary: np.ndarray
    depth_mm: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        return self.face >= 0

    def interpolate(self, faces: np.ndarray, vertex_values: np.ndarray) -> np.ndarray:
        """Per-vertex values (V, C) interpolated at the covered pixels: (P, C) float64, P = mask.sum()."""
        m = self.mask
        f = self.face[m]
        b = self.bary[m].astype(np.float64)
        corner = np.asarray(vertex_values, dtype=np.float64)[np.asarray(faces)[f]]  # (P, 3, C)
        return np.einsum("pk,pkc->pc", b, corner)


def _kernel():
    import numba

    @numba.njit(cache=True, nogil=True)
    def raster(xy, inv_w, faces, width, height, near_inv, face_out, bary_out, zbuf):
        for f in range(faces.shape[0]):
            a = faces[f, 0]
            b = faces[f, 1]
            c = faces[f, 2]
            if inv_w[a] <= 0.0 or inv_w[b] <= 0.0 or inv_w[c] <= 0.0:
                continue
            if inv_w[a] > near_inv or inv_w[b] > near_inv or inv_w[c] > near_inv:
                continue
            x0 = xy[a, 0]
            y0 = xy[a, 1]
            x1 = xy[b, 0]
            y1 = xy[b, 1]
            x2 = xy[c, 0]
            y2 = xy[c, 1]
            area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            if not (abs(area) > 1e-12):
                continue
            inv = 1.0 / area
            xmin = max(int(np.floor(min(x0, min(x1, x2)) - 0.5)), 0)
            xmax = min(int(np.ceil(max(x0, max(x1, x2)) - 0.5)), width - 1)
            ymin = max(int(np.floor(min(y0, min(y1, y2)) - 0.5)), 0)
            ymax = min(int(np.ceil(max(y0, max(y1, y2)) - 0.5)), height - 1)
            for y in range(ymin, ymax + 1):
                py = y + 0.5
                for x in range(xmin, xmax + 1):
                    px = x + 0.5
                    w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) * inv
                    w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) * inv
                    w2 = 1.0 - w0 - w1
                    if w0 < -1e-9 or w1 < -1e-9 or w2 < -1e-9:
                        continue
                    z = w0 * inv_w[a] + w1 * inv_w[b] + w2 * inv_w[c]  # 1/w is linear in screen space
                    if z <= zbuf[y, x]:
                        continue
                    zbuf[y, x] = z
                    face_out[y, x] = f
                    p0 = w0 * inv_w[a] / z  # perspective-correct weights
                    p1 = w1 * inv_w[b] / z
                    bary_out[y, x, 0] = p0
                    bary_out[y, x, 1] = p1
                    bary_out[y, x, 2] = 1.0 - p0 - p1

    return raster


_RASTER = None


def rasterize(
    pixel_xy: np.ndarray, depth_mm: np.ndarray, faces: np.ndarray, width: int, height: int, *, near_mm: float = 1e-3
) -> GBuffer:
    """Rasterise projected triangles.

    pixel_xy : (V, 2) pixel coordinates (x right, y down); depth_mm : (V,) camera
    depth (> 0 in front); faces : (F, 3). Returns the :class:`GBuffer`.
    """
    global _RASTER
    if width < 1 or height < 1:
        raise ParameterError(f"preview size must be positive; got {width}x{height}")
    xy = np.ascontiguousarray(pixel_xy, dtype=np.float64)
    d = np.asarray(depth_mm, dtype=np.float64)
    inv_w = np.where((d > 0) & np.isfinite(d), 1.0 / np.where(d > 0, d, 1.0), -1.0)
    xy = np.where(np.isfinite(xy), xy, -1e30)
    if _RASTER is None:
        _RASTER = _kernel()
    face = np.full((height, width), -1, dtype=np.int32)
    bary = np.zeros((height, width, 3), dtype=np.float32)
    zbuf = np.zeros((height, width), dtype=np.float64)
    _RASTER(xy, inv_w, np.ascontiguousarray(faces, dtype=np.int64), int(width), int(height), 1.0 / near_mm,
            face, bary, zbuf)
    depth = np.where(zbuf > 0, 1.0 / np.where(zbuf > 0, zbuf, 1.0), np.inf)
    return GBuffer(face=face, bary=bary, depth_mm=depth)
