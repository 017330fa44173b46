"""Texel maps from a regular subgrid of texels: chart-safe bilinear interpolation.

A smooth per-texel quantity that costs much per sample (the thickness pass's rays) is computed at
every ``step``-th texel along each axis (rows and columns 0, step, 2 step, ...; :func:`grid_mask`)
and interpolated bilinearly to the texels between them (:func:`fill_from_grid`) from the grid
samples of the texel's own chart only: the bilinear weights of the corners in the chart,
renormalised (normalised convolution, Knutsson and Westin 1993, "Normalized and differential
convolution", CVPR), so that nothing from across a seam or another chart leaks in. A grid texel
keeps its own sample exactly; a texel none of whose four grid corners is in its chart (a chart
narrower than the step there) is returned in ``need`` for the caller to compute directly.

A texel that lacks some of its corners (between a chart's last lattice line and its edge, up to
``step - 1`` texels) gets the renormalised mean of the corners it has: constant extrapolation
across the missing ones, which is where the two sides of a UV seam disagree (on the scanned head at
1024^2, step 4: those 1 % of the texels had a p99 error of 7.1 mm against 1.4 mm elsewhere). They
are returned in ``partial``, for the caller to complete from a finer lattice.

One chart can come back close to itself in UV (the two arms of a U-shaped island, a few texels
apart across a gap, far apart on the surface). With the texels' surface points (``surface``),
a corner also counts only where its point is within ``KAPPA d s`` of the texel's point, ``d``
the texel distance between them and ``s`` the larger of the two faces' widest mm per texel
(the Jacobian's largest singular value): neighbours along the surface are ``d s`` apart at most
(a chord is no longer than its arc), the two arms of a U much further.

:func:`auto_step` picks the step from the texel spacing on the surface and the sample spacing
the quantity needs; where a chart is stretched so that the step's samples lie further apart than a
limit, :func:`refinement_steps` gives its texels a finer lattice (nested: every coarser lattice
texel is on it), whose value comes from that lattice's samples in the same way (the caller casts the
rays at the corners they weigh, :func:`lattice_corners`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from skinbake.errors import ParameterError

#: Largest step :func:`auto_step` returns.
MAX_STEP: int = 16

#: Slack of the surface-distance test (module docstring) over the bound ``d s``: the widest
#: spacing varies between the two faces and along the path.
KAPPA: float = 1.5


def auto_step(texel_mm: float, sample_spacing_mm: float, max_step: int = MAX_STEP) -> int:
    """The largest power of two ``s <= max_step`` with ``s * texel_mm <= sample_spacing_mm`` (1 when
    even one texel is wider, or the spacing is not a finite positive number)."""
    if not (np.isfinite(texel_mm) and texel_mm > 0 and np.isfinite(sample_spacing_mm) and sample_spacing_mm > 0):
        return 1
    step = 1
    while 2 * step <= max_step and 2 * step * texel_mm <= sample_spacing_mm:
        step *= 2
    return step


def refinement_steps(spacing_mm: np.ndarray, covered: np.ndarray, step: int, limit_mm: float) -> np.ndarray:
    """(H, W) int32: per covered texel, the lattice step its value is interpolated from: ``step``, or
    where ``step * spacing_mm`` exceeds ``limit_mm`` the largest power of two ``l < step`` with
    ``l * spacing_mm <= limit_mm`` (1 at least); 0 where not covered. ``spacing_mm`` (H, W): each
    texel's widest mm per texel (:func:`face_spacing_max` of its face); a non-finite one keeps ``step``.
    ``step`` a power of two."""
    if step < 1 or step & (step - 1):
        raise ParameterError(f"step must be a power of two >= 1; got {step!r}")
    if spacing_mm.shape != covered.shape:
        raise ParameterError(f"spacing {spacing_mm.shape} and covered {covered.shape} must have one shape")
    out = np.where(covered, step, 0).astype(np.int32)
    sp = np.where(covered & np.isfinite(spacing_mm), spacing_mm, 0.0)
    level = step
    while level > 1:
        wide = sp * level > limit_mm  # (wide at this level: wide at every coarser one too)
        level //= 2
        out[wide] = level
    return out


def lattice(shape: tuple[int, int], step: int) -> np.ndarray:
    """(H, W) bool: the texels on rows and columns that are multiples of ``step``."""
    out = np.zeros(shape, dtype=bool)
    out[::step, ::step] = True
    return out


def lattice_corners(region: np.ndarray, labels: np.ndarray, step: int) -> np.ndarray:
    """(H, W) bool: the ``step`` lattice's texels that :func:`fill_from_grid` weighs for some texel of
    ``region`` (H, W) bool: the corners of its lattice cell with a nonzero bilinear weight (itself
    alone on a lattice texel; one line on a lattice line), inside the image and in its chart."""
    _check(labels, step)
    if region.shape != labels.shape:
        raise ParameterError(f"region {region.shape} and labels {labels.shape} must have one shape")
    h, w = labels.shape
    ys, xs = np.nonzero(region & (labels >= 0))
    lab = labels[ys, xs]
    y0, x0 = ys - ys % step, xs - xs % step
    rows = (y0, np.where(ys % step > 0, y0 + step, y0))
    cols = (x0, np.where(xs % step > 0, x0 + step, x0))
    out = np.zeros((h, w), dtype=bool)
    for yy in rows:
        for xx in cols:
            ok = (yy < h) & (xx < w)
            ok[ok] = labels[yy[ok], xx[ok]] == lab[ok]
            out[yy[ok], xx[ok]] = True
    return out


def grid_mask(labels: np.ndarray, step: int) -> np.ndarray:
    """(H, W) bool: the texels with a label (>= 0) on rows and columns that are multiples of ``step``."""
    _check(labels, step)
    return lattice(labels.shape, step) & (labels >= 0)


def face_spacing_max(corner_positions_mm: np.ndarray, corner_uv: np.ndarray, width: int, height: int) -> np.ndarray:
    """(F,) the widest mm per texel of each face: the largest singular value of the Jacobian from
    texel coordinates to the surface (:func:`skinbake.diffusion.stretch.face_jacobians`, per UV unit,
    scaled to texels); +inf for a face with no UV area (it covers no texel)."""
    from skinbake.diffusion.stretch import face_jacobians

    jac = face_jacobians(corner_positions_mm, corner_uv) / np.array([width, height], dtype=np.float64)
    a = np.einsum("fi,fi->f", jac[:, :, 0], jac[:, :, 0])  # J^T J = [[a, b], [b, c]], its largest eigenvalue
    b = np.einsum("fi,fi->f", jac[:, :, 0], jac[:, :, 1])
    c = np.einsum("fi,fi->f", jac[:, :, 1], jac[:, :, 1])
    with np.errstate(invalid="ignore"):
        lam = 0.5 * (a + c + np.sqrt((a - c) ** 2 + 4.0 * b * b))
    return np.where(np.isfinite(lam), np.sqrt(lam), np.inf)


def fill_from_grid(values: np.ndarray, labels: np.ndarray, step: int, surface: tuple | None = None,
                   region: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Interpolate the grid samples of ``values`` (H, W) (read at :func:`grid_mask`'s texels only) to
    every labelled texel, within its label (module docstring).

    labels : (H, W) int64, the chart of each texel, -1 where there is none.
    surface : optional (face (H, W) int, bary (H, W, 3), corner_positions_mm (F, 3, 3), widest
        mm per texel per face (F,), :func:`face_spacing_max`): the surface-distance test too.
    region : optional (H, W) bool: only these texels are computed (the others as if unlabelled).
    Returns (out (H, W) float64: the interpolated values, NaN where none could be made or the texel
    has no label; need (H, W) bool: labelled texels with no grid corner in their chart; partial
    (H, W) bool: labelled texels with some but not all of their weighted corners, which ``out``
    extrapolates, module docstring).
    """
    _check(labels, step)
    if values.shape != labels.shape:
        raise ParameterError(f"values {values.shape} and labels {labels.shape} must have one shape")
    if region is not None and region.shape != labels.shape:
        raise ParameterError(f"region {region.shape} and labels {labels.shape} must have one shape")
    out = np.full(labels.shape, np.nan)
    need = np.zeros(labels.shape, dtype=bool)
    partial = np.zeros(labels.shape, dtype=bool)
    if surface is None:
        face = np.zeros((1, 1), np.int32)
        bary = np.zeros((1, 1, 3), np.float32)
        corners = np.zeros((1, 3, 3))
        smax = np.zeros(1)
    else:
        face, bary, corners, smax = surface
        if face.shape != labels.shape or bary.shape != labels.shape + (3,):
            raise ParameterError(f"surface face {face.shape} / bary {bary.shape} must match labels {labels.shape}")
    _fill(np.ascontiguousarray(values, dtype=np.float64), np.ascontiguousarray(labels, dtype=np.int64), int(step),
          surface is not None, np.ascontiguousarray(face, dtype=np.int32), np.ascontiguousarray(bary),
          np.ascontiguousarray(corners, dtype=np.float64), np.ascontiguousarray(smax, dtype=np.float64),
          float(KAPPA), region is not None,
          np.ascontiguousarray(region, dtype=np.bool_) if region is not None else np.zeros((1, 1), np.bool_),
          out, need, partial)
    return out, need, partial


def _check(labels: np.ndarray, step: int) -> None:
    if labels.ndim != 2:
        raise ParameterError(f"labels must be (H, W); got shape {labels.shape}")
    if int(step) != step or step < 1:
        raise ParameterError(f"step must be an integer >= 1; got {step!r}")


@numba.njit(cache=True, nogil=True, inline="always")
def _point(face, bary, corners, y: int, x: int):
    f = face[y, x]
    b0, b1, b2 = bary[y, x, 0], bary[y, x, 1], bary[y, x, 2]
    px = b0 * corners[f, 0, 0] + b1 * corners[f, 1, 0] + b2 * corners[f, 2, 0]
    py = b0 * corners[f, 0, 1] + b1 * corners[f, 1, 1] + b2 * corners[f, 2, 1]
    pz = b0 * corners[f, 0, 2] + b1 * corners[f, 1, 2] + b2 * corners[f, 2, 2]
    return px, py, pz


@numba.njit(cache=True, nogil=True, parallel=True)
def _fill(values, labels, step, use_surface, face, bary, corners, smax, kappa, use_region, region, out, need,
          partial) -> None:
    h, w = labels.shape
    inv = 1.0 / step
    for y in numba.prange(h):
        gy = y // step
        fy = (y - gy * step) * inv
        for x in range(w):
            lab = labels[y, x]
            if lab < 0 or (use_region and not region[y, x]):
                continue
            gx = x // step
            fx = (x - gx * step) * inv
            px = py = pz = 0.0
            if use_surface:
                px, py, pz = _point(face, bary, corners, y, x)
            acc = 0.0
            wsum = 0.0
            missing = False
            for dy in range(2):
                wy = fy if dy else 1.0 - fy
                if wy == 0.0:
                    continue
                yy = (gy + dy) * step
                for dx in range(2):
                    wx = fx if dx else 1.0 - fx
                    if wx == 0.0:
                        continue
                    xx = (gx + dx) * step
                    if yy >= h or xx >= w or labels[yy, xx] != lab:
                        missing = True
                        continue
                    if use_surface and (yy != y or xx != x):
                        qx, qy, qz = _point(face, bary, corners, yy, xx)
                        dist2 = (qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2
                        reach = kappa * math.sqrt((yy - y) ** 2 + (xx - x) ** 2) * max(smax[face[y, x]],
                                                                                       smax[face[yy, xx]])
                        if not dist2 <= reach * reach:
                            missing = True
                            continue
                    acc += wy * wx * values[yy, xx]
                    wsum += wy * wx
            if wsum > 0.0:
                out[y, x] = acc / wsum
                partial[y, x] = missing
            else:
                need[y, x] = True
