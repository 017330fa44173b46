"""UV stretch map: millimetres of surface per texel along U and V, and the chart mask.

d'Eon and Luebke 2007 (GPU Gems 3 ch. 14, section 14.4.2, "Correcting for
UV distortion"): per texel, ``stretch_u = |dP/du|`` and ``stretch_v = |dP/dv|``
scaled to one texel (their shader stores the inverse and computes it from
screen-space derivatives; a bake has the mesh and computes it exactly). On a
triangle the surface position is affine in (u, v):

    P(u, v) = P0 + J [u - u0, v - v0]^T,  J = [P1 - P0, P2 - P0] [uv1 - uv0, uv2 - uv0]^-1

so ``J``'s columns ``dP/du``, ``dP/dv`` (mm per unit UV) are constant per face and

    stretch_u = |dP/du| / W,   stretch_v = |dP/dv| / H     (mm per texel)
    area per texel = |dP/du x dP/dv| / (W H)                (mm^2)

Degenerate faces: a triangle with zero UV area covers no texel (the
rasteriser skips it); one with zero surface area gives stretch 0 (the blur
treats it as the widest, capped). Non-finite positions give NaN, which the
blur replaces by the median stretch.

Check (:func:`chart_areas`): summing the area per texel over a chart's
texels gives the chart's surface area up to rasterisation error (texels along
the chart border); ``stretch_u * stretch_v`` integrates to the same area where
the UV map is orthogonal (no shear) and to more where it shears
(``|a x b| <= |a| |b|``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from skinbake.errors import InputError, ParameterError


@dataclass(frozen=True)
class StretchMap:
    """Result of :func:`stretch_map`.

    stretch_mm_per_texel : (H, W, 2) float32, mm per texel along U (x) and V (y); 0 outside charts
    mask : (H, W) bool, texels covered by a triangle (the chart mask)
    area_mm2_per_texel : (H, W) float32, surface area each texel stands for
    face : (H, W) int32, covering face (-1 outside)
    face_stretch : (F, 2) float64 mm per texel of each face; face_area_mm2 : (F,) float64
    face_uv_angle_deg : (F,) float64 :func:`uv_axis_angles` of each face (NaN: zero UV or surface length)
    """

    stretch_mm_per_texel: np.ndarray
    mask: np.ndarray
    area_mm2_per_texel: np.ndarray
    face: np.ndarray
    face_stretch: np.ndarray
    face_area_mm2: np.ndarray
    face_uv_angle_deg: np.ndarray

    def uv_angles_deg(self) -> np.ndarray:
        """(N,) float32 the angle (degrees, 0 .. 90) between the U and V directions on the surface at each
        chart texel whose face has one (in row order): its face's :attr:`face_uv_angle_deg`."""
        # a band of rows at a time: whole-image temporaries took 600 MiB at 4096^2 (Dec 25 2026), past
        # the stretch pass's declared peak
        angle = self.face_uv_angle_deg.astype(np.float32)
        parts = []
        rows = max(1, (1 << 20) // max(1, self.mask.shape[1]))
        for y in range(0, self.mask.shape[0], rows):
            a = angle[self.face[y:y + rows][self.mask[y:y + rows]]]
            parts.append(a[np.isfinite(a)])
        return np.concatenate(parts) if parts else np.zeros(0, np.float32)


def face_jacobians(corner_positions_mm: np.ndarray, corner_uv: np.ndarray) -> np.ndarray:
    """(F, 3, 2) ``J = [dP/du, dP/dv]`` per face in mm per UV unit (NaN for zero UV area).

    corner_positions_mm : (F, 3, 3); corner_uv : (F, 3, 2).
    """
    p = np.asarray(corner_positions_mm, dtype=np.float64)
    t = np.asarray(corner_uv, dtype=np.float64)
    e = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=2)  # (F, 3, 2)
    d = np.stack([t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]], axis=2)  # (F, 2, 2) columns: uv edges
    det = d[:, 0, 0] * d[:, 1, 1] - d[:, 0, 1] * d[:, 1, 0]
    ok = np.abs(det) > 1e-20
    safe = np.where(ok, det, 1.0)
    inv = np.empty_like(d)
    inv[:, 0, 0] = d[:, 1, 1] / safe
    inv[:, 0, 1] = -d[:, 0, 1] / safe
    inv[:, 1, 0] = -d[:, 1, 0] / safe
    inv[:, 1, 1] = d[:, 0, 0] / safe
    jac = np.einsum("fij,fjk->fik", e, inv)
    jac[~ok] = np.nan
    return jac


def uv_axis_angles(jac: np.ndarray) -> np.ndarray:
    """(F,) angle in degrees (0 .. 90) between each face's U and V directions on the surface, from
    :func:`face_jacobians`: ``sin(angle) = |dP/du x dP/dv| / (|dP/du| |dP/dv|)``, the ratio of the area
    per texel to ``stretch_u * stretch_v`` (module docstring); 90 where the UV map does not shear, NaN
    for a face with zero UV or surface area. The blur's per-axis stretch models 90 only
    (:mod:`skinbake.diffusion.brute_force`)."""
    du, dv = jac[:, :, 0], jac[:, :, 1]
    nu, nv = np.linalg.norm(du, axis=1), np.linalg.norm(dv, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_t = np.linalg.norm(np.cross(du, dv), axis=1) / (nu * nv)
    return np.degrees(np.arcsin(np.clip(sin_t, 0.0, 1.0)))


def stretch_map(mesh, width: int, height: int) -> StretchMap:
    """Bake the stretch map and chart mask of ``mesh`` (a :class:`~skinbake.geometry.skinmesh.SkinMesh`)."""
    from skinbake.texture.raster import rasterize_uv

    if not all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) for n in (width, height)) \
            or width < 1 or height < 1:
        raise ParameterError(f"stretch map size must be positive integers (texels); got {width!r} x {height!r}")
    if mesh.uv is None:
        raise InputError(f"{mesh.source or 'mesh'}: has no UVs; the stretch map needs a UV layout")
    cuv = mesh.corner_uv
    jac = face_jacobians(mesh.corner_positions_mm, cuv)
    du = np.linalg.norm(jac[:, :, 0], axis=1)
    dv = np.linalg.norm(jac[:, :, 1], axis=1)
    cross = np.linalg.norm(np.cross(jac[:, :, 0], jac[:, :, 1]), axis=1)
    face_stretch = np.stack([du / width, dv / height], axis=1)
    face_area_density = cross / (width * height)
    p = mesh.corner_positions_mm
    face_area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    raster = rasterize_uv(cuv, width, height)
    mask = raster.mask
    f = raster.face
    stretch = np.empty((height, width, 2), dtype=np.float32)
    area = np.empty((height, width), dtype=np.float32)
    # each texel takes its face's values (0 outside): one parallel pass (boolean-mask indexing took
    # 1.4 s at 4096^2, Dec 25 2026)
    _kernels()[0](f, face_stretch.astype(np.float32), face_area_density.astype(np.float32), stretch, area)
    return StretchMap(stretch, mask, area, f, face_stretch, face_area, uv_axis_angles(jac))


@functools.cache
def _kernels():
    """(fill, label_sums), compiled on first use (numba is not imported with this module)."""
    import numba
    from numba import prange

    @numba.njit(cache=True, nogil=True, parallel=True)
    def fill(face, face_stretch, face_area, stretch, area):
        h, w = face.shape
        for y in prange(h):
            for x in range(w):
                fi = face[y, x]
                if fi >= 0:
                    stretch[y, x, 0] = face_stretch[fi, 0]
                    stretch[y, x, 1] = face_stretch[fi, 1]
                    area[y, x] = face_area[fi]
                else:
                    stretch[y, x, 0] = 0.0
                    stretch[y, x, 1] = 0.0
                    area[y, x] = 0.0

    @numba.njit(cache=True, nogil=True, parallel=True)
    def label_sums(labels, count, area, stretch, nb, border):
        h, w = labels.shape
        tex = np.zeros((nb, count + 1), dtype=np.int64)
        ras = np.zeros((nb, count + 1))
        prod = np.zeros((nb, count + 1))
        edge = np.zeros((nb, count + 1), dtype=np.int64)
        for b in prange(nb):
            for y in range(b * h // nb, (b + 1) * h // nb):
                for x in range(w):
                    lab = labels[y, x]
                    if lab > 0:
                        tex[b, lab] += 1
                        ras[b, lab] += np.float64(area[y, x])
                        prod[b, lab] += np.float64(stretch[y, x, 0]) * np.float64(stretch[y, x, 1])
                        # a border texel: a 4-neighbour outside the mask or the image (the texels that
                        # scipy's binary_erosion with border_value=0 removes)
                        out = (x == 0 or y == 0 or x == w - 1 or y == h - 1 or labels[y, x - 1] == 0
                               or labels[y, x + 1] == 0 or labels[y - 1, x] == 0 or labels[y + 1, x] == 0)
                        border[y, x] = out
                        if out:
                            edge[b, lab] += 1
                    else:
                        border[y, x] = False
        return tex.sum(axis=0), ras.sum(axis=0), prod.sum(axis=0), edge.sum(axis=0)

    return fill, label_sums


@dataclass(frozen=True)
class ChartAreas:
    """Per-chart area check of :func:`chart_areas` (arrays indexed by chart, label - 1).

    labels : (H, W) int32 chart label per texel (0 outside)
    mesh_mm2 : surface area of the faces of each chart
    raster_mm2 : sum of the area per texel over the chart's texels
    stretch_mm2 : sum of stretch_u * stretch_v over the chart's texels
    texels : number of texels of each chart
    border_texels : those with a 4-neighbour outside the mask or the image
    face_chart : (F,) the chart label each face's area counts for (0: no chart at all)
    """

    labels: np.ndarray
    mesh_mm2: np.ndarray
    raster_mm2: np.ndarray
    stretch_mm2: np.ndarray
    texels: np.ndarray
    border_texels: np.ndarray
    face_chart: np.ndarray

    @property
    def relative_error(self) -> np.ndarray:
        """|raster - mesh| / mesh per chart (0 for a chart of zero area)."""
        m = self.mesh_mm2
        return np.where(m > 0, np.abs(self.raster_mm2 - m) / np.where(m > 0, m, 1.0), 0.0)


def chart_areas(smap: StretchMap, mesh) -> ChartAreas:
    """Compare each chart's rasterised area with its mesh area (charts = 4-connected texel components).

    Each face is assigned to the chart under its UV centroid (or the nearest
    chart texel when the centroid texel is empty: a k-d tree of the charts' border texels, which
    hold the nearest chart texel of any texel outside them; between equidistant charts either
    may be taken). One parallel pass makes the per-chart sums and border counts: scipy's labelled
    sums, distance transform and erosion took 4.3 s at 4096^2 on the scanned head, this 0.17 s
    (Dec 25 2026).
    """
    from scipy import ndimage

    h, w = smap.mask.shape
    labels, count = ndimage.label(smap.mask)
    labels = labels.astype(np.int32, copy=False)
    border = np.empty((h, w), dtype=np.bool_)
    texels, raster_mm2, stretch_mm2, border_texels = _kernels()[1](
        labels, int(count), np.ascontiguousarray(smap.area_mm2_per_texel, dtype=np.float32),
        np.ascontiguousarray(smap.stretch_mm_per_texel, dtype=np.float32), 4 * _threads(), border)
    cuv = mesh.corner_uv
    cen = np.nanmean(cuv, axis=1)
    cen = np.where(np.isfinite(cen), cen, 0.0)
    x = np.clip(np.floor(cen[:, 0] * w).astype(np.int64), 0, w - 1)
    y = np.clip(np.floor((1.0 - cen[:, 1]) * h).astype(np.int64), 0, h - 1)
    face_label = labels[y, x] if count else np.zeros(len(cuv), dtype=np.int32)
    off = np.flatnonzero(face_label == 0) if count else np.zeros(0, dtype=np.int64)
    if len(off):  # centroid texel outside the mask: the nearest chart texel's chart (a border texel)
        from scipy.spatial import cKDTree

        by, bx = np.nonzero(border)
        _, nearest = cKDTree(np.column_stack([by, bx])).query(np.column_stack([y[off], x[off]]))
        face_label = face_label.copy()
        face_label[off] = labels[by[nearest], bx[nearest]]
    fa = np.where(np.isfinite(smap.face_area_mm2), smap.face_area_mm2, 0.0)
    mesh_mm2 = np.bincount(face_label, weights=fa, minlength=count + 1)[1:]
    return ChartAreas(labels, mesh_mm2, raster_mm2[1:], stretch_mm2[1:], texels[1:], border_texels[1:],
                      np.asarray(face_label, dtype=np.int32))


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())
