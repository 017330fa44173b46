"""Shear-aware texture-space Gaussian: a pass along U, then one along a slanted line (full resolution).

The stretch-corrected blur of :mod:`skinbake.diffusion.blur` (d'Eon and
Luebke 2007, GPU Gems 3 ch. 14, sec. 14.4.2: a pass along U at the local
``stretch_u``, then along V at ``stretch_v``) is the surface Gaussian only where
U and V are perpendicular on the surface. In general the surface Gaussian of
width ``sigma`` (mm) at a texel whose Jacobian is ``J = [j_x, j_y]`` (mm per
texel step along x and y) is, in texel offsets ``d``, ``exp(-|J d|^2 / (2
sigma^2))``: covariance ``C = sigma^2 (J^T J)^-1`` with ``E = j_x . j_x``,
``F = j_x . j_y``, ``G = j_y . j_y``. It splits exactly into a 1D Gaussian
along x followed by a 1D Gaussian along the line ``(x + mu t, y + t)``
(Geusebroek, Smeulders and van de Weijer 2003, "Fast anisotropic Gauss
filtering", IEEE TIP 12(8), sec. III: a filter along x, then along a direction
that is not the y axis):

    variance along x       a = sigma^2 / E             (the stretch-corrected pass along U, unchanged)
    slope                  mu = -F / E                 texels along x per row
    variance along t       b = sigma^2 E / (E G - F^2) (spacing |j_x x j_y| / |j_x| = area / stretch_u)

(``a + b mu^2 = C_xx``, ``b mu = C_xy``, ``b = C_yy``). The second pass reads
the first pass's rows at fractional x, linearly interpolated (as in
Geusebroek et al.), which adds up to 1/4 texel^2 of variance along x at the
taps between texels.

Per texel, in gather form like :mod:`skinbake.diffusion.fir_truncated`
(whose kernels it takes: sampled Gaussian, Lindeberg's discrete Gaussian below
:data:`~skinbake.diffusion.discrete_gaussian.SIGMA_SWITCH_TEXELS`), chart-safe
as a normalised convolution (Knutsson and Westin 1993) over each pass's run of
the texel's chart: along the slanted line a tap counts while both texels it
interpolates are in the chart. Cost grows with sigma (two full-resolution
passes, no pyramid, per-texel kernels; sums in float64, planes stored in
float32): the bake's ``[diffuse_blur] quality = "sheared"``, a reference for moderate sizes (the scanned head's six
maps at 1024^2 in one :func:`blur_sheared_stack`: 2.2-2.6 s, against 4.8-5.2 s
for the per-axis reference level and 0.26-0.35 s for the default one, three
alternating runs; 14.7 s at 2048^2, Dec 25 2026). Since the planes are float32
and two per chart (the slanted pass writes into the x pass's input) and each
pass's taps inside the box skip the per-tap bounds tests: at 1024^2 0.88-1.03 s
against 1.31-1.50 s, at 2048^2 5.3-7.6 s against 8.2-8.7 s (alternating runs in
fresh processes, the machine faster than in the runs above), results within 1.2e-7;
at 4096^2 the bake's diffuse_blur pass (``skinbake bake --only diffuse_blur
--force``, stretch pass included) 67.5 s and 2.81 GiB peak RSS against 103 s
and 5.28 GiB (which was past the 190 B per texel the pass declares to
:mod:`skinbake.pipeline.memory`: 302 B; now 144 B), the blurred normals' pass
57.8 s and 3.11 GiB (Dec 25 2026). The fast levels of :mod:`skinbake.diffusion.blur`
stay per-axis (the fused FIR, the pyramid and the exact chart borders would
each need the slanted pass).

Measured against the surface Gaussian
(:func:`~skinbake.diffusion.brute_force.surface_brute_force_at`; white noise,
RMS over sample texels whose kernel spans >= 3 texels, Dec 25 2026; tests in
``tests/diffusion/test_fir_sheared.py``): a plane whose U and V meet at 45-75
degrees 0.4 % of the blurred signal's spread (the per-axis blur 20-58 %); the
bundled sample head with its UVs sheared by ``u' = (u + v) / 2``, map 6 at
1024^2, 2.4e-4 against 9.9e-3; its unsheared layout 1.5e-4 / 2.0e-4 (maps 5 / 6)
as the per-axis reference (1.3e-4 / 1.9e-4). On the scanned head
(:func:`skinbake.bench.blur.surface_accuracy`) at 2048^2, maps 3-6: 2.9e-3,
3.5e-3, 1.7e-3, 1.1e-3 against the per-axis reference's 4.1e-3, 6.3e-3,
4.4e-3, 2.5e-3 (all maps 2.5e-3 against 4.5e-3); what is left is the scan's
per-face Jacobians changing from triangle to triangle within a kernel, which
neither local model follows (at 1024^2 map 4's few measurable texels, 0.4 % of
the charts' and all in the densest regions, where the angle changes by 20
degrees within 7 texels, came out 8.0e-3 against 6.4e-3). Without shear (``mu = 0``) it is the
per-axis blur with exact chart borders: within 2e-5 of the reference level on
an elliptical chart.
"""

from __future__ import annotations

import numba
import numpy as np

from skinbake.diffusion.discrete_gaussian import TABLE_RADIUS
from skinbake.diffusion.discrete_gaussian import table as dg_table
from skinbake.diffusion.fir_truncated import half_kernel

#: Widest local sigma (texels) along either pass; wider ones are taken as this (a chart's mean, in effect).
MAX_SIGMA_TEXELS = 256.0


def texel_shear(jac_face: np.ndarray, face: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Per texel ``(mu, spacing_t)`` float32 (H, W) of the slanted pass (module docstring) from the faces'
    Jacobians (:func:`skinbake.diffusion.stretch.face_jacobians`, mm per UV unit) and the raster's
    covering face (``face`` (H, W), -1 outside: 0 and +inf there).

    Texel x grows with u (``j_x = dP/du / W``) and texel y with -v (row 0 is the top of the image,
    v = 1: ``j_y = -dP/dv / H``). ``spacing_t = |j_x x j_y| / |j_x|`` is the mm per step along the
    slanted line's parameter t; a face with zero U length gets ``mu = 0`` and its V spacing."""
    jx = jac_face[:, :, 0] / width
    jy = -jac_face[:, :, 1] / height
    e = np.einsum("fi,fi->f", jx, jx)
    f = np.einsum("fi,fi->f", jx, jy)
    cross = np.linalg.norm(np.cross(jx, jy), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_f = np.where(e > 0, -f / e, 0.0)
        sp_f = np.where(e > 0, cross / np.sqrt(e), np.linalg.norm(jy, axis=1))
    mu_f = np.where(np.isfinite(mu_f), mu_f, 0.0)
    sp_f = np.where(np.isfinite(sp_f), sp_f, np.inf)
    inside = face >= 0
    idx = np.where(inside, face, 0)
    mu = np.where(inside, mu_f[idx], 0.0).astype(np.float32)
    sp = np.where(inside, sp_f[idx], np.inf).astype(np.float32)
    return mu, sp


def mesh_shear(mesh, mask: np.ndarray, face: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mu, spacing_t, labels)`` for :func:`blur_sheared` of ``mesh`` (a
    :class:`~skinbake.geometry.skinmesh.SkinMesh`) at the chart mask's size: :func:`texel_shear` of its
    faces' Jacobians over its UV raster (``face``: the raster's covering face when the caller has it,
    :class:`~skinbake.diffusion.stretch.StretchMap`'s; else rasterised here), and the mask's
    4-connected charts (as :mod:`skinbake.diffusion.blur`)."""
    from scipy import ndimage

    from skinbake.diffusion.stretch import face_jacobians
    from skinbake.texture.raster import rasterize_uv

    h, w = mask.shape
    if face is None:
        face = rasterize_uv(mesh.corner_uv, w, h).face
    mu, spt = texel_shear(face_jacobians(mesh.corner_positions_mm, mesh.corner_uv), face, w, h)
    labels, _ = ndimage.label(mask)
    return mu, spt, labels


def blur_sheared(image: np.ndarray, sigma_mm, stretch_u: np.ndarray, mu: np.ndarray, spacing_t: np.ndarray,
                 labels: np.ndarray, truncate: float = 6.0) -> np.ndarray:
    """The shear-aware Gaussian of ``sigma_mm`` (one, or (C,) per channel, mm): one map of
    :func:`blur_sheared_stack`."""
    return blur_sheared_stack(image, [sigma_mm], stretch_u, mu, spacing_t, labels, truncate)[0]


def blur_sheared_stack(image: np.ndarray, sigmas_mm, stretch_u: np.ndarray, mu: np.ndarray,
                       spacing_t: np.ndarray, labels: np.ndarray, truncate: float = 6.0) -> list[np.ndarray]:
    """The shear-aware Gaussians of ``sigmas_mm`` (M entries, each one sigma or (C,) per channel, mm;
    module docstring), as the 2D normalised convolution over each chart: per chart, the plain
    two-pass convolution of ``f m`` and ``m`` (``m`` the chart's texels, zero elsewhere) and their
    ratio at the chart's texels (Knutsson and Westin 1993), so that no other chart contributes and a
    chart's border is the kernel's own cut, not each pass's. Each chart's box, spacings and planes
    are made once for the M maps.

    image : (H, W, C) float; stretch_u : (H, W) mm per texel along x (the stretch map's U channel);
    mu, spacing_t : (H, W) from :func:`texel_shear`; labels : (H, W) int, the texel's chart (0
    outside every chart: returned unchanged). The pass along x at a texel off the chart (whose
    values the slanted pass reads) takes the stretch of the nearest chart texel in its row
    (:func:`skinbake.diffusion.chart_borders.row_nearest`). Spacings of 0 give the widest blur
    (:data:`MAX_SIGMA_TEXELS`), +inf or NaN none. Returns M (H, W, C) float32 arrays.
    """
    from scipy import ndimage

    from skinbake.diffusion.blur import _groups
    from skinbake.diffusion.chart_borders import row_nearest
    from skinbake.errors import ParameterError

    img = np.asarray(image, dtype=np.float32)
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3:
        raise ParameterError(f"image must be (H, W) or (H, W, C); got shape {np.shape(image)}")
    h, w, cc = img.shape
    if not np.isfinite(img).all():
        raise ParameterError("image has non-finite values")
    for name, a in (("stretch_u", stretch_u), ("mu", mu), ("spacing_t", spacing_t), ("labels", labels)):
        if np.shape(a) != (h, w):
            raise ParameterError(f"{name} must be (H, W) = ({h}, {w}); got {np.shape(a)}")
    sigs = [np.broadcast_to(np.asarray(s, dtype=np.float64), (cc,)).copy() for s in sigmas_mm]
    if not all(np.isfinite(s).all() and (s >= 0).all() for s in sigs):
        raise ParameterError(f"sigma_mm must be finite and >= 0; got {[s.tolist() for s in sigs]}")
    lab = np.ascontiguousarray(labels, dtype=np.int32)
    su_all = np.asarray(stretch_u, dtype=np.float32)
    # (a near-degenerate face's slope can be huge: beyond the image's size the line leaves it at its first
    # step anyway, and the clip keeps x + mu t within int64 in the kernel)
    mu_all = np.clip(np.nan_to_num(np.asarray(mu, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0),
                     -float(h + w), float(h + w)).astype(np.float32)
    st_all = np.asarray(spacing_t, dtype=np.float32)
    outs = [img.copy() for _ in sigs]
    table = dg_table()
    widest_mm = max((float(s.max()) for s in sigs), default=0.0)
    for k, box in enumerate(ndimage.find_objects(lab)):
        if box is None:
            continue
        su_c = su_all[box][lab[box] == k + 1]
        finite = su_c[np.isfinite(su_c) & (su_c > 0)]
        widest = _sigma_t(widest_mm, float(finite.min())) if finite.size else MAX_SIGMA_TEXELS
        pad = int(np.ceil(truncate * widest)) + 1  # the pass along x reaches this far beyond the chart
        y0, y1 = box[0].start, box[0].stop
        x0, x1 = max(0, box[1].start - pad), min(w, box[1].stop + pad)
        wide_box = (slice(y0, y1), slice(x0, x1))
        m = lab[wide_box] == k + 1
        su_box = row_nearest(su_all, lab, k + 1, wide_box)
        mu_box, st_box = mu_all[wide_box], st_all[wide_box]
        img_box = img[wide_box]
        for sig, out in zip(sigs, outs):
            sub = out[wide_box]
            for sg, chans in _groups(sig).items():  # channels of one sigma share a call, the weight plane last
                # float32 planes (each pass sums in float64), two box-sized buffers: the slanted pass
                # writes into the first, which the x pass has read (until Dec 25 2026 a float64 masked
                # copy and three float64 planes: the scanned head's pass at 4096^2 peaked at 5.28 GiB)
                planes = np.empty((y1 - y0, x1 - x0, len(chans) + 1), dtype=np.float32)
                for i, c in enumerate(chans):
                    np.copyto(planes[..., i], np.where(m, img_box[..., c], np.float32(0.0)))
                planes[..., -1] = m
                tmp = np.empty_like(planes)
                _plain_x(planes, sg, su_box, float(truncate), table, tmp)
                _plain_slanted(tmp, sg, mu_box, st_box, m, float(truncate), table, planes)
                del tmp
                den = planes[..., -1][m]
                for i, c in enumerate(chans):
                    sub[..., c][m] = planes[..., i][m] / den
                del planes
    return outs


@numba.njit(cache=True, nogil=True, inline="always")
def _sigma_t(sigma: float, spacing: float) -> float:
    """Local sigma in texels: 0 for +inf or NaN spacing, the cap for 0."""
    if not spacing < np.inf:
        return 0.0
    if spacing <= 0.0:
        return MAX_SIGMA_TEXELS
    return min(sigma / spacing, MAX_SIGMA_TEXELS)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _unit_kernel(s: float, truncate: float, table, wk) -> int:
    """``wk[0..R]`` the half kernel of sigma ``s`` texels normalised to a unit full sum; returns R."""
    r = half_kernel(s * s, truncate, table, wk)
    tot = wk[0]
    for k in range(1, r + 1):
        tot += 2.0 * wk[k]
    for k in range(r + 1):
        wk[k] /= tot
    return r


@numba.njit(cache=True, nogil=True, inline="always")
def _kernel_len(truncate: float) -> int:
    """Length of a kernel buffer for :func:`_unit_kernel` at any local sigma up to the cap."""
    return int(np.ceil(truncate * MAX_SIGMA_TEXELS)) + TABLE_RADIUS + 3


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _kernel_at(s: float, last: float, r: int, truncate: float, table, wk) -> tuple[float, int]:
    """``(s, R)`` with ``wk`` :func:`_unit_kernel` of sigma ``s``, recomputed only when ``s`` differs
    from the ``last`` one the buffer holds (of radius ``r``): a face's texels share their spacing."""
    if s != last:
        r = _unit_kernel(s, truncate, table, wk)
    return s, r


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _plain_x(planes, sigma: float, su, truncate: float, table, out) -> None:
    """Plain convolution along x (zero beyond the box), the kernel of each texel's own ``su`` (one
    kernel for every plane; recomputed only where ``su`` changes along the row: a face's texels share it)."""
    h, w, cc = planes.shape
    for y in numba.prange(h):
        wk = np.empty(_kernel_len(truncate), dtype=np.float64)
        acc = np.empty(cc, dtype=np.float64)
        row = planes[y]
        last, r = -1.0, 0
        for x in range(w):
            last, r = _kernel_at(_sigma_t(sigma, su[y, x]), last, r, truncate, table, wk)
            for c in range(cc):
                acc[c] = wk[0] * row[x, c]
            if x - r >= 0 and x + r < w:  # every tap inside the box: no test per tap
                for k in range(1, r + 1):
                    wkk = wk[k]
                    for c in range(cc):
                        acc[c] += wkk * (row[x + k, c] + row[x - k, c])
            else:
                for k in range(1, r + 1):
                    wkk = wk[k]
                    if x + k < w:
                        for c in range(cc):
                            acc[c] += wkk * row[x + k, c]
                    if x - k >= 0:
                        for c in range(cc):
                            acc[c] += wkk * row[x - k, c]
            for c in range(cc):
                out[y, x, c] = acc[c]


@numba.njit(cache=True, nogil=True, inline="always")
def _slanted_tap(tmp, yy: int, xf: float, wkk: float, w: int, cc: int, acc) -> None:
    """``acc += wkk`` times row ``yy`` of ``tmp`` linearly interpolated at ``xf`` (zero beyond the row)."""
    xi = int(np.floor(xf))
    fr = xf - xi
    row = tmp[yy]
    if xi >= 0 and xi + 1 < w:  # (the common case: both texels in the box)
        a = wkk * (1.0 - fr)
        b = wkk * fr
        for c in range(cc):
            acc[c] += a * row[xi, c] + b * row[xi + 1, c]
    else:
        if 0 <= xi < w:
            a = wkk * (1.0 - fr)
            for c in range(cc):
                acc[c] += a * row[xi, c]
        if 0 <= xi + 1 < w:
            b = wkk * fr
            for c in range(cc):
                acc[c] += b * row[xi + 1, c]


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _plain_slanted(tmp, sigma: float, mu, st, m, truncate: float, table, out) -> None:
    """Plain convolution along ``(x + mu t, y + t)`` (``tmp`` linearly interpolated along x, zero
    beyond the box) at the texels of ``m``, each with its own ``mu`` and ``st`` (the kernel
    recomputed only where ``st`` changes along the row); ``out`` is written at those texels only
    (it may be the x pass's input, which this pass does not read)."""
    h, w, cc = tmp.shape
    for y in numba.prange(h):
        wk = np.empty(_kernel_len(truncate), dtype=np.float64)
        acc = np.empty(cc, dtype=np.float64)  # (the sums in float64, stored as ``out``'s type)
        last, r = -1.0, 0
        for x in range(w):
            if not m[y, x]:
                continue
            slope = float(mu[y, x])
            last, r = _kernel_at(_sigma_t(sigma, st[y, x]), last, r, truncate, table, wk)
            for c in range(cc):
                acc[c] = wk[0] * tmp[y, x, c]
            for k in range(1, min(r, h - 1 - y) + 1):
                _slanted_tap(tmp, y + k, x + slope * k, wk[k], w, cc, acc)
            for k in range(1, min(r, y) + 1):
                _slanted_tap(tmp, y - k, x - slope * k, wk[k], w, cc, acc)
            for c in range(cc):
                out[y, x, c] = acc[c]
