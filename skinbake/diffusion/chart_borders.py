"""The 2D normalised convolution at texels near a chart's border, at full resolution.

The fused FIR (:mod:`skinbake.diffusion.fir_fused`) normalises each 1D pass
over the texel's own run of chart texels. That is the 2D normalised
convolution over the chart (Knutsson and Westin 1993, "Normalized and
differential convolution", CVPR; :mod:`skinbake.diffusion.brute_force`) only
where the chart within the kernel's window is a rectangle. Near the border of
a real UV chart it is not: a short row run weighs as much in the column pass
as a full one, and chart texels reached only diagonally are left out. On the
scanned head's chart mask at 256^2 (white noise, sigmas of 1.7 to 5.6 texels)
that gave an RMS error of 1.1e-2 to 1.3e-2 within 2 texels of a border (max
0.18), against 1e-5 inside.

Here the texels whose window reaches outside the mask (:func:`targets`: their
chessboard distance to a texel outside the mask at most the kernel radius of
their widest local sigma) are computed again, chart by chart, as the ratio of
two plain convolutions over the chart's bounding box: ``N = G * (f m)`` and
``D = G * m``, ``m`` the chart's indicator (zero on every other texel, so no
other chart contributes), ``N / D`` the normalised convolution with the same
separable kernel (:func:`exact_at`; the FIR divides and writes ``N / D`` at the
texels it computes, ``ratio``, so no box-sized buffer holds ``N`` and ``D``:
260 MB for the scanned head's face chart at 4096^2); the pyramid's levels do
the same on their coarse grids. Outside the chart, inside its box, the U stretch is the nearest
chart texel's of the same row (it sets the row-pass kernels at outside texels
beside chart ones; with the chart's median there, a stretch varying along U
left a border RMS of 4.1e-3, max 2.4e-2, against 4.6e-4 now); the V stretch
is only read at chart texels.
"""

from __future__ import annotations

import numba
import numpy as np


def chessboard_distance(mask: np.ndarray) -> np.ndarray:
    """(H, W) int32: chessboard distance of each mask texel to the nearest texel outside the mask
    (the image's edge does not count: a window clipped by it is clipped for every texel alike); 0
    outside the mask; int32 max everywhere when no texel is outside.

    The two-pass chamfer transform with unit weights on all eight neighbours (Rosenfeld and Pfaltz
    1966, "Sequential operations in digital picture processing", JACM 13(4)), which is exact for
    the chessboard metric (scipy's ``distance_transform_cdt`` computes the same, 0.14 s at 4096^2
    against 0.03 s here).
    """
    big = np.iinfo(np.int32).max
    m = np.ascontiguousarray(mask, dtype=np.bool_)
    if m.all():
        return np.full(m.shape, big, dtype=np.int32)
    out = np.empty(m.shape, dtype=np.int32)
    _chamfer(m, out)
    return out


@numba.njit(cache=True, nogil=True)
def _chamfer(mask, d) -> None:
    """:func:`chessboard_distance`: a forward raster pass over the four causal neighbours, then a
    backward one over the other four (values start at h + w, above any distance in the image)."""
    h, w = mask.shape
    far = np.int32(h + w)
    for y in range(h):
        for x in range(w):
            if not mask[y, x]:
                d[y, x] = 0
                continue
            v = far
            if y > 0:
                v = min(v, d[y - 1, x] + 1)
                if x > 0:
                    v = min(v, d[y - 1, x - 1] + 1)
                if x + 1 < w:
                    v = min(v, d[y - 1, x + 1] + 1)
            if x > 0:
                v = min(v, d[y, x - 1] + 1)
            d[y, x] = v
    for y in range(h - 1, -1, -1):
        for x in range(w - 1, -1, -1):
            v = d[y, x]
            if v == 0:
                continue
            if y + 1 < h:
                v = min(v, d[y + 1, x] + 1)
                if x > 0:
                    v = min(v, d[y + 1, x - 1] + 1)
                if x + 1 < w:
                    v = min(v, d[y + 1, x + 1] + 1)
            if x + 1 < w:
                v = min(v, d[y, x + 1] + 1)
            d[y, x] = v


def targets(distance: np.ndarray, mask: np.ndarray, su: np.ndarray, sv: np.ndarray, sigma_max_mm: float,
            truncate: float, max_sigma_texels: float, active: np.ndarray | None = None,
            above_sigma_texels: float = 0.0) -> np.ndarray:
    """Mask texels (within ``active``) whose kernel window, radius ``ceil(truncate sigma)`` at their
    widest local sigma (``sigma_max_mm`` over the smaller spacing), reaches a texel outside the mask;
    only those whose sigma is at most ``max_sigma_texels`` (what :func:`exact_at`'s FIR takes) and,
    when ``above_sigma_texels`` > 0, more than it (:func:`redo_wide_borders`' texels)."""
    out = np.empty(mask.shape, dtype=np.bool_)
    act = np.zeros((1, 1), dtype=np.bool_) if active is None else np.ascontiguousarray(active, dtype=np.bool_)
    # (each axis is (1, 1) or (H, W) on its own: _sanitize_spacing makes a uniform axis (1, 1))
    _targets(np.ascontiguousarray(distance), np.ascontiguousarray(mask, dtype=np.bool_),
             np.ascontiguousarray(su, dtype=np.float32), np.ascontiguousarray(sv, dtype=np.float32),
             su.shape == (1, 1), sv.shape == (1, 1), float(sigma_max_mm), float(truncate), float(max_sigma_texels),
             float(above_sigma_texels), act, active is not None, out)
    return out


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _targets(distance, mask, su, sv, u_uniform: bool, v_uniform: bool, sigma: float, truncate: float,
             smax: float, smin: float, act, use_act: bool, out) -> None:
    """:func:`targets`, texel by texel (numpy's full-image temporaries cost 0.7 s per map at 4096^2),
    without a division: with ``s = sigma / narrow`` and an integer distance ``d``,
    ``d <= ceil(truncate s)`` is ``(d - 1) narrow < truncate sigma`` and ``smin < s <= smax`` is
    ``smin narrow < sigma <= smax narrow`` (``narrow > 0``), so that the loop over a row vectorises."""
    hh, ww = mask.shape
    reach = truncate * sigma
    for y in numba.prange(hh):
        for x in range(ww):
            a = su[0, 0] if u_uniform else su[y, x]
            b = sv[0, 0] if v_uniform else sv[y, x]
            ok = mask[y, x] and (act[y, x] if use_act else True)
            out[y, x] = ok and _is_target(a, b, distance[y, x], sigma, reach, smin, smax)


@numba.njit(cache=True, nogil=True, inline="always")
def _is_target(a, b, dist, sigma: float, reach: float, smin: float, smax: float) -> bool:
    """:func:`targets`' rule for a texel of spacings ``a``, ``b`` at chessboard distance ``dist``."""
    narrow = np.float64(a if a < b else b)
    d = np.float64(dist)
    return narrow > 0.0 and smin * narrow < sigma <= smax * narrow and (d - 1.0) * narrow < reach


def chart_input(img: np.ndarray, labels: np.ndarray, lab: int, box: tuple, su: np.ndarray, sv: np.ndarray):
    """(the :func:`~skinbake.diffusion.fir_fused.planar` copy of the box image ``f m`` of the K
    channels and ``m``, K + 1 planes; the box's U and V spacings: U outside the chart the nearest
    chart texel's of its row (:func:`row_nearest`), or (1, 1) uniform ones)."""
    from skinbake.diffusion.fir_fused import PAD

    y0, x0 = box[0].start, box[1].start
    h, w = box[0].stop - y0, box[1].stop - x0
    sub = np.empty((img.shape[2] + 1, h, w + 2 * PAD), dtype=np.float32)
    _chart_planar(np.ascontiguousarray(img, dtype=np.float32), np.ascontiguousarray(labels), int(lab),
                  y0, x0, PAD, sub)
    spacings = []
    for axis, sp in enumerate((su, sv)):
        if sp.shape == (1, 1):
            spacings.append(sp)
        elif axis == 0:  # U: the row pass runs at outside texels beside the chart's (module docstring)
            spacings.append(row_nearest(sp, labels, lab, box))
        else:  # V: the column pass runs at the chart's texels only
            spacings.append(np.ascontiguousarray(sp[box], dtype=np.float32))
    return sub, spacings[0], spacings[1]


@numba.njit(cache=True, nogil=True, parallel=True)
def _chart_planar(img, labels, lab: int, y0: int, x0: int, pad: int, out) -> None:
    """``out`` (K + 1, h, w + 2 pad): the planes ``f m`` (K channels) and ``m`` of the box at (y0, x0),
    zero in each row's pads (the layout of :func:`~skinbake.diffusion.fir_fused.planar`)."""
    kk = img.shape[2]
    h = out.shape[1]
    w = out.shape[2] - 2 * pad
    for y in numba.prange(h):
        for c in range(kk + 1):
            for x in range(pad):
                out[c, y, x] = 0.0
                out[c, y, pad + w + x] = 0.0
        for x in range(w):
            if labels[y0 + y, x0 + x] == lab:
                for c in range(kk):
                    out[c, y, pad + x] = img[y0 + y, x0 + x, c]
                out[kk, y, pad + x] = 1.0
            else:
                for c in range(kk + 1):
                    out[c, y, pad + x] = 0.0


def row_nearest(sp: np.ndarray, labels: np.ndarray, lab: int, box: tuple) -> np.ndarray:
    """``sp[box]`` (float32) with each texel outside chart ``lab`` given the value of the nearest
    texel of the chart in its row (the left one at a tie; the chart's median in a row without
    one): the row pass's kernel beside the chart is the chart's."""
    h, w = box[0].stop - box[0].start, box[1].stop - box[1].start
    out = np.empty((h, w), dtype=np.float32)
    empty = np.zeros(h, dtype=np.bool_)
    _row_nearest(np.ascontiguousarray(sp, dtype=np.float32), np.ascontiguousarray(labels), int(lab),
                 box[0].start, box[1].start, out, empty)
    if empty.any():
        inside = labels[box] == lab
        out[empty] = np.float32(np.median(sp[box][inside])) if inside.any() else np.float32(1.0)
    return out


@numba.njit(cache=True, nogil=True, parallel=True)
def _row_nearest(sp, labels, lab: int, y0: int, x0: int, out, empty) -> None:
    """:func:`row_nearest`, one row at a time: each run of outside texels takes its left end's
    neighbour for its first half (ties included) and its right end's for the rest; ``empty[y]``
    set for a row without a chart texel (left for the caller)."""
    h, w = out.shape
    for y in numba.prange(h):
        yy = y0 + y
        x = 0
        while x < w:
            if labels[yy, x0 + x] == lab:
                out[y, x] = sp[yy, x0 + x]
                x += 1
                continue
            a = x
            while x < w and labels[yy, x0 + x] != lab:
                x += 1
            has_left = a > 0
            has_right = x < w
            for i in range(a, x):
                if has_left and (not has_right or i - (a - 1) <= x - i):
                    out[y, i] = sp[yy, x0 + a - 1]
                elif has_right:
                    out[y, i] = sp[yy, x0 + x]
                else:
                    empty[y] = True


def redo_borders(img: np.ndarray, sigma_mm: np.ndarray, spacing, mask: np.ndarray, chans: np.ndarray | None,
                 active: np.ndarray | None, dest: np.ndarray, dest_chans: np.ndarray, truncate: float) -> None:
    """:func:`exact_at` the :func:`targets` of ``mask`` (within ``active``): the texels whose window
    reaches outside the mask, for the blur methods' full-resolution FIR.

    The targets are found among the stack's :meth:`~skinbake.diffusion.blur.Spacing.border_band`
    texels only (:func:`band_targets`, the same rule as :func:`targets`): a target's sigma is at
    most ``max_sigma_texels`` and its window reaches outside within ``truncate`` sigmas, so its
    chessboard distance is at most :func:`band_depth`. On the scanned head's mask at 4096^2 that
    band holds 10 % of the texels; the whole-image :func:`targets`, the per-chart counts and the
    per-chart masks it replaces were three passes over the image per map."""
    from skinbake.diffusion.fir_fused import max_sigma_texels

    smax = max_sigma_texels(truncate)
    sigma_max = float(np.max(sigma_mm))
    depth = band_depth(truncate, smax)  # (64: the FIR's tap radius)
    assert depth <= _DISTANCE_CAP, "the distances are capped below the band's depth"
    band, starts = spacing.border_band(mask, depth)
    keep = band_targets(band, spacing.distance(mask), mask.shape, spacing.u, spacing.v, sigma_max, truncate, smax,
                        active)
    labels, boxes = spacing.border_charts(mask)
    w = mask.shape[1]

    def parts():
        for lab in range(1, len(boxes) + 1):
            sel = band[starts[lab]:starts[lab + 1]][keep[starts[lab]:starts[lab + 1]]]
            if not len(sel):
                continue
            ys, xs = boxes[lab - 1]

            def fill(here: np.ndarray, sel=sel, y0=ys.start, x0=xs.start) -> None:
                here.fill(False)
                here[sel // w - y0, sel % w - x0] = True

            yield lab, fill

    _exact_parts(img, sigma_mm, spacing, mask, chans, parts(), dest, dest_chans, truncate)


#: :meth:`~skinbake.diffusion.blur.Spacing.distance` caps the chessboard distance at this (uint8).
_DISTANCE_CAP = 255


def band_depth(truncate: float, smax: float) -> int:
    """The largest chessboard distance of a :func:`targets` texel whose sigma is at most ``smax``
    texels: ``(d - 1) narrow < truncate sigma <= truncate smax narrow``, so ``d < truncate smax + 1``."""
    return int(np.floor(truncate * smax)) + 1


def band_lists(distance: np.ndarray, mask: np.ndarray, labels: np.ndarray, nlab: int,
               depth: int) -> tuple[np.ndarray, np.ndarray]:
    """The texels of ``mask`` whose ``distance`` is at most ``depth``, as flat indices grouped by chart:
    (indices (N,) int64, starts (nlab + 2,) int64); chart ``lab``'s are ``indices[starts[lab] :
    starts[lab + 1]]``, in raster order."""
    counts = np.zeros(nlab + 2, dtype=np.int64)
    _band_count(distance.reshape(-1), mask.reshape(-1), labels.reshape(-1), int(depth), counts)
    starts = np.zeros(nlab + 2, dtype=np.int64)
    np.cumsum(counts[:-1], out=starts[1:])
    out = np.empty(int(starts[-1]), dtype=np.int64)
    _band_fill(distance.reshape(-1), mask.reshape(-1), labels.reshape(-1), int(depth), starts.copy(), out)
    return out, starts


@numba.njit(cache=True, nogil=True)
def _band_count(dist, mask, labels, depth: int, counts) -> None:
    """Per label, the texels :func:`band_lists` keeps (at ``counts[label]``)."""
    for i in range(dist.shape[0]):
        if mask[i] and dist[i] <= depth:
            counts[labels[i]] += 1


@numba.njit(cache=True, nogil=True)
def _band_fill(dist, mask, labels, depth: int, pos, out) -> None:
    """:func:`band_lists`' indices, each at the next position of its label."""
    for i in range(dist.shape[0]):
        if mask[i] and dist[i] <= depth:
            lab = labels[i]
            out[pos[lab]] = i
            pos[lab] += 1


def band_targets(band: np.ndarray, distance: np.ndarray, shape: tuple, su: np.ndarray, sv: np.ndarray,
                 sigma_max_mm: float, truncate: float, max_sigma_texels: float,
                 active: np.ndarray | None = None) -> np.ndarray:
    """(N,) bool: which texels of ``band`` (flat indices of a ``shape`` image) are :func:`targets`
    (the same rule, texel by texel)."""
    keep = np.empty(band.shape[0], dtype=np.bool_)
    act = np.zeros(1, dtype=np.bool_) if active is None else np.ascontiguousarray(active, dtype=np.bool_).reshape(-1)
    _band_targets(band, np.ascontiguousarray(distance).reshape(-1),
                  np.ascontiguousarray(su, dtype=np.float32).reshape(-1),
                  np.ascontiguousarray(sv, dtype=np.float32).reshape(-1), su.shape == (1, 1), sv.shape == (1, 1),
                  float(sigma_max_mm), float(truncate), float(max_sigma_texels), act, active is not None, keep)
    return keep


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _band_targets(band, distance, su, sv, u_uniform: bool, v_uniform: bool, sigma: float, truncate: float,
                  smax: float, act, use_act: bool, keep) -> None:
    """:func:`band_targets`: :func:`_targets`' test at each band texel (all of them in the mask; no
    lower sigma bound: ``smin`` 0, as :func:`redo_borders` calls :func:`targets`)."""
    reach = truncate * sigma
    for j in numba.prange(band.shape[0]):
        i = band[j]
        a = su[0] if u_uniform else su[i]
        b = sv[0] if v_uniform else sv[i]
        keep[j] = (act[i] if use_act else True) and _is_target(a, b, distance[i], sigma, reach, 0.0, smax)


def exact_at(img: np.ndarray, sigma_mm: np.ndarray, spacing, mask: np.ndarray, chans: np.ndarray | None,
             todo: np.ndarray, dest: np.ndarray, dest_chans: np.ndarray, truncate: float) -> None:
    """Write the 2D normalised convolution of ``img[..., chans]`` (local sigma ``sigma_mm`` per channel)
    at the texels ``todo`` into ``dest[..., dest_chans]``, chart by chart (module docstring).

    spacing : the stack's :class:`skinbake.diffusion.blur.Spacing` (its :meth:`border_charts` of
    ``mask`` and the cached :meth:`chart_input` of each chart).
    """
    labels, boxes = spacing.border_charts(mask)
    todo = np.ascontiguousarray(todo, dtype=np.bool_)
    counts = _label_counts(labels, todo, len(boxes) + 1)

    def parts():
        for lab in np.flatnonzero(counts[1:]) + 1:
            ys, xs = boxes[lab - 1]

            def fill(here: np.ndarray, lab=int(lab), y0=ys.start, x0=xs.start) -> None:
                _chart_part(todo, labels, lab, y0, x0, here)

            yield int(lab), fill

    _exact_parts(img, sigma_mm, spacing, mask, chans, parts(), dest, dest_chans, truncate)


def _exact_parts(img: np.ndarray, sigma_mm: np.ndarray, spacing, mask: np.ndarray, chans: np.ndarray | None,
                 parts, dest: np.ndarray, dest_chans: np.ndarray, truncate: float) -> None:
    """:func:`exact_at` for ``parts``: (label, fill) per chart with texels to compute, ``fill(here)``
    setting its box-sized bool ``here`` to them."""
    from skinbake.diffusion import fir_fused as ff
    from skinbake.diffusion.blur import _groups

    chans = np.arange(img.shape[2], dtype=np.int64) if chans is None else np.asarray(chans, dtype=np.int64)
    labels, boxes = spacing.border_charts(mask)
    groups = _groups(sigma_mm)
    kk = img.shape[2]
    for lab, fill in parts:
        ys, xs = boxes[lab - 1]
        shape = (ys.stop - ys.start, xs.stop - xs.start)
        if shape == (1, 1):
            continue  # (a one-texel chart is a rectangle: the run result is exact)
        here = spacing.buffer("border_here", shape, np.bool_)
        fill(here)
        _, sub_planar, su, sv, extremes = spacing.chart_input(img, mask, int(lab))
        for s, idx in groups.items():
            picked = np.concatenate([chans[idx], [kk]]).astype(np.int64)
            every = len(picked) == kk + 1 and np.array_equal(picked, np.arange(kk + 1))
            src = sub_planar if every else np.ascontiguousarray(sub_planar[picked])
            # N = G * (f m) and D = G * m over the box (every box texel "inside": the plain
            # convolution of its planes), N / D written into dest at the texels here
            ff.fir_fused(None, np.full(len(picked), s), su, sv, _ALL_INSIDE, truncate, full=True, src=src,
                         extremes=extremes, active=here, out=dest, out_chans=np.asarray(dest_chans, dtype=np.int64)[idx],
                         out_at=(ys.start, xs.start), ratio=True, plain=True)


def redo_wide_borders(img: np.ndarray, sigma_mm: np.ndarray, spacing, mask: np.ndarray, active: np.ndarray | None,
                      dest: np.ndarray, truncate: float) -> None:
    """For the full-resolution separable FIR (:mod:`.fir_truncated`, the reference levels): the
    texels near a border whose sigma is wider than :func:`redo_borders` takes (the fused FIR's tap
    radius), as the ratio ``N / D`` of two plain convolutions over each chart's box with that same
    separable FIR (its per-run normalisation divides ``N`` and ``D`` alike, so the ratio is the 2D
    normalised convolution). Without it they kept the FIR's per-run normalisation: on a ring chart
    6 texels wide at sigma 20 texels, 4.3e-2 off the brute force (white noise in [0, 1])."""
    from skinbake.diffusion.fir_fused import max_sigma_texels

    dist = spacing.distance(mask)
    widest = float(np.max(sigma_mm))
    todo = targets(dist, mask, spacing.u, spacing.v, widest, truncate, np.inf, active,
                   above_sigma_texels=max_sigma_texels(truncate))
    if not todo.any():
        return
    from skinbake.diffusion import discrete_gaussian as dg
    from skinbake.diffusion import iir_young_van_vliet as iir
    from skinbake.diffusion import separable as sep
    from skinbake.diffusion.blur import _groups
    from skinbake.diffusion.fir_fused import PAD

    labels, boxes = spacing.border_charts(mask)
    counts = _label_counts(labels, np.ascontiguousarray(todo), len(boxes) + 1)
    coef, mult, table = iir.coefficient_table(5), iir.section_multiplicity(5), dg.table()
    kk = img.shape[2]
    for lab in np.flatnonzero(counts[1:]) + 1:
        ys, xs = boxes[lab - 1]
        h, w = ys.stop - ys.start, xs.stop - xs.start
        if (h, w) == (1, 1):
            continue  # (a one-texel chart is a rectangle: the run result is exact)
        _, planes, su, sv, _ = spacing.chart_input(img, mask, int(lab))
        # f m and m in the box at (1, 1) of a larger array with zeros around it: each line of the
        # box is one run that the FIR normalises (a line wholly inside takes the uniform fast path,
        # which extends the line's ends instead: N and D would no longer share one normalisation),
        # and each axis is long enough that the FIR's sigma cap (twice the line length) is the
        # image's wherever it applies
        def length(n: int, axis: int, sp: np.ndarray) -> int:
            fin = sp[np.isfinite(sp) & (sp > 0)]
            wide = widest / float(fin.min()) if fin.size else 0.0  # (the widest local sigma, texels)
            return max(n + 2, min(mask.shape[axis], int(np.ceil(wide / 2.0)) + 2))

        hp, wp = length(h, 0, sv), length(w, 1, su)
        box_img = np.zeros((hp, wp, kk + 1), dtype=np.float32)
        box_img[1:h + 1, 1:w + 1] = planes[:, :, PAD:PAD + w].transpose(1, 2, 0)
        inside = np.zeros((hp, wp), dtype=np.bool_)
        inside[1:h + 1, 1:w + 1] = True
        here = todo[ys, xs] & (labels[ys, xs] == lab)
        yy, xx = np.nonzero(here)
        with np.errstate(divide="ignore"):
            lsu, lsv = (np.log(sp if sp.shape == (1, 1) else
                               np.pad(sp, ((1, hp - h - 1), (1, wp - w - 1)), mode="edge")).astype(np.float32)
                        for sp in (su, sv))
        for s, idx in _groups(sigma_mm).items():
            src = np.ascontiguousarray(box_img[..., list(idx) + [kk]])
            lsig = np.log(np.full(src.shape[2], s))
            tmp, res = np.empty_like(src), np.empty_like(src)
            sep.pass_rows(sep.MODE_FIR, src, inside, lsu, int(su.shape != (1, 1)), lsig, coef, mult, truncate,
                          table, tmp)
            sep.pass_cols(sep.MODE_FIR, tmp, inside, lsv, int(sv.shape != (1, 1)), lsig, coef, mult, truncate,
                          table, res)
            den = res[yy + 1, xx + 1, -1]
            ok = den > 1e-30
            for j, c in enumerate(idx):
                dest[ys.start + yy[ok], xs.start + xx[ok], c] = res[yy[ok] + 1, xx[ok] + 1, j] / den[ok]


#: The mask of :func:`exact_at`'s box convolutions (``full``: every texel inside, the mask not read).
_ALL_INSIDE = np.ones((1, 1), dtype=np.bool_)


@numba.njit(cache=True, nogil=True)
def _label_counts(labels, todo, n: int):
    """(n,) int64: the texels of ``todo`` per label of ``labels`` (labels 0 .. n - 1)."""
    counts = np.zeros(n, dtype=np.int64)
    h, w = labels.shape
    for y in range(h):
        for x in range(w):
            if todo[y, x]:
                counts[labels[y, x]] += 1
    return counts


@numba.njit(cache=True, nogil=True, parallel=True)
def _chart_part(todo, labels, lab: int, y0: int, x0: int, here) -> None:
    """``here`` (h, w) = the texels of ``todo`` in chart ``lab``, in the box at (y0, x0)."""
    h, w = here.shape
    for y in numba.prange(h):
        for x in range(w):
            here[y, x] = todo[y0 + y, x0 + x] and labels[y0 + y, x0 + x] == lab
