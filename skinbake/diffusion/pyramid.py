"""Wide Gaussians at reduced resolution: binomial pyramid, coarse recursive blur, bilinear upsampling.

A Gaussian of many texels is band-limited, so it can be computed on a grid
decimated by ``D = 2^L`` (Burt and Adelson 1983, "The Laplacian pyramid as
a compact image code", IEEE Trans. Commun. 31(4), sec. II: repeated
low-pass filtering and decimation by 2; the Gaussian of variance ``s^2`` is
then the coarse Gaussian of variance ``s^2 / D^2`` plus the pyramid's own
filtering). One level here:

- low-pass: the binomial kernel ``[1 3 3 1] / 8`` along each axis, centred
  between two texels: coarse texel ``j`` takes texels ``2j - 2 .. 2j + 1`` of
  the level below, so that the first texel of the box is in two coarse
  texels, ``0`` and ``1``, as every other texel is (each texel's four taps,
  in two coarse texels, weigh 1/2 in all), and coarse texel ``i`` of level
  ``L`` sits at fine position ``i D - (D - 1) / 2`` of the box
  (:func:`origin`). (With taps ``2j - 1 .. 2j + 2`` the box's first row and
  column lost the 1/8 of their weight that coarse texel -1 would hold, at
  every level: the chart's first texels weighed up to a quarter too little in
  every blur within two sigmas of them, so the default level's RMS error at
  a chart border was 2e-3 to 4e-3 of the range on white noise against 1e-5
  to 8e-5 inside, Dec 17 2026.) The kernel has variance 3/4 (in the level's
  texels^2) and a triple zero at the level's Nyquist frequency, so what
  aliases into the pass band of the coarse Gaussian is attenuated by
  ``(pi f)^3``;
- decimation by 2 (:func:`coarse_size` texels from ``n``).

Upsampling is bilinear from level ``L`` straight to the fine texel
(``u = (x + (D - 1)/2) / D``), which adds a variance ``D^2 phi (1 - phi)``
for a texel at fractional coarse position ``phi``: ``(2 D^2 + 1) / 12`` on
average over the ``D`` phases.

Variance bookkeeping (the variances of convolved kernels add, d'Eon and
Luebke 2007 sec. 14.4.2): the pyramid contributes
``sum_(l < L) (3/4) 4^l = (D^2 - 1) / 4`` fine texels^2, the interpolation
``(2 D^2 + 1) / 12``, so the coarse blur gets

    sigma_coarse^2 = (sigma^2 - K(D)) / D^2,   K(D) = (5 D^2 - 2) / 12      (texels^2)

and the total variance of the fine-texel result is exactly ``sigma^2`` (on
average over the phases; the phase-to-phase spread is ``+- D^2 / 16``
texels^2 for D >= 4, none for D = 2).

Chart safety: everything is a normalised convolution (Knutsson and Westin
1993) on one chart at a time (4-connected component of the mask). The
pyramid carries ``f m`` and ``m`` (``m`` that chart's indicator), the
coarse blur filters both with the same weights, and the upsampling
interpolates both with the same weights; the result ``N / D`` is a
positive-weighted average of that chart's texels only, so a constant stays
constant up to the border and nothing outside the chart contributes.

Stretch: the inverse squared spacing ``1 / spacing^2`` (the local variance
per mm^2 of sigma, in fine texels^2) is carried through the pyramid (weighted
by ``m``), so each coarse texel knows the mean variance ``s^2`` its fine
texels ask for; its coarse spacing is set so that its local coarse sigma is
``sqrt(s^2 - K) / D``.

This module holds the numba kernels; :mod:`skinbake.diffusion.blur` chooses
``D`` per chart and map (:func:`level_for`), or, where the stretch varies too
much inside a chart, per texel (:func:`texel_levels`, :func:`texel_codes`,
:func:`coarse_needs`).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import uint64

#: The coarse Gaussian must stay at least this wide (coarse texels); smaller D otherwise.
COARSE_MIN_SIGMA: float = 2.5

#: Largest decimation factor.
MAX_FACTOR: int = 16

#: Binomial low-pass taps at offsets -1.5, -0.5, 0.5, 1.5 from the coarse texel centre.
_W0 = 0.125
_W1 = 0.375


def extra_variance(factor: int) -> float:
    """K(D) = (5 D^2 - 2) / 12: fine texels^2 added by the pyramid and the interpolation."""
    return (5.0 * factor * factor - 2.0) / 12.0


def level_for(sigma_texels_min: float, coarse_min: float = COARSE_MIN_SIGMA) -> int:
    """Largest factor D (power of 2, <= MAX_FACTOR) keeping the coarse sigma >= ``coarse_min``; 1: no pyramid."""
    factor = 1
    while factor < MAX_FACTOR:
        nxt = 2 * factor
        if not sigma_texels_min**2 - extra_variance(nxt) >= (coarse_min * nxt) ** 2:
            break
        factor = nxt
    return factor


@numba.njit(cache=True, nogil=True)
def coarse_size(n: int) -> int:
    """Coarse samples of a level of ``n`` texels: every texel of the level below has all its
    decimation taps and its two bilinear neighbours in it (the first sample's taps start two
    texels before the first texel, the last's end at or after the last)."""
    return (n + 3) // 2


@numba.njit(cache=True, nogil=True)
def origin(factor: int) -> float:
    """Fine position minus ``D`` times the coarse position: coarse texel ``i`` of level ``D = 2^L``
    sits at fine position ``i D - (D - 1) / 2`` of its box (module docstring); upsampling reads
    ``u = (x - origin) / D``."""
    return -0.5 * (factor - 1)


@numba.njit(cache=True, nogil=True)
def interval_start(i: int, factor: int) -> int:
    """The first fine texel (box coordinates) whose bilinear pair is coarse ``i``, ``i + 1``
    (power-of-2 ``factor`` >= 2)."""
    return i * factor - factor // 2 + 1


# --- numba kernels -----------------------------------------------------------------------------
#
# Implementation notes (speed only; the maths is the module docstring's):
#
# - Each kernel runs over bands of output rows in parallel (prange; a band is a plain jitted
#   function). down_first and down_next filter rows and columns in one sweep per band (a ring
#   of four row-filtered rows), so no full-size intermediate array is allocated; upsample
#   interpolates each coarse row along x once (two are kept) and blends them for every fine row.
# - Within a row the data are de-interleaved into contiguous channel planes; along x the
#   planes of the decimating pass are split into even and odd texels, so that the four taps
#   read four contiguous planes. The innermost loops are branch-free, contiguous and
#   vectorised (SIMD). Plane strides are padded (:func:`_plane`) so that the planes of a
#   buffer do not all fall on the same cache sets.
# - Flat buffers are indexed with uint64 (numba's negative-index wraparound on a signed index
#   not provably >= 0 blocks SIMD); uint64 is never mixed with int64 (that gives float64).
# - The channel counts of the common cases (C = 1 or 3 image channels; K = 2, 4 or 6 pyramid
#   channels; whole-texel stores of 1 or 3 output channels) and the power-of-2 factors are
#   passed as constants to the helpers, which LLVM must inline (``forceinline``), so that it
#   sees the interleave strides (shuffles instead of gathers or scalar code); other values take
#   the same helpers with run-time counts and plane-by-plane loops.
# - A loop touches few distinct memory streams: LLVM gives up on SIMD when a loop needs too
#   many run-time aliasing checks, and a loop over channels containing the label test would
#   be unswitched on it (the image channels of a texel are therefore written out).
# - Chart labels are applied by selection when a row is loaded (never by multiplication: the
#   texels of other charts may hold anything).

#: fastmath without "no NaN / no inf": FMA contraction and reassociation (SIMD), while
#: comparisons keep their IEEE meaning.
_FASTMATH = {"contract", "reassoc", "nsz", "arcp", "afn"}

_F0 = np.float32(_W0)
_F1 = np.float32(_W1)
_U1 = np.uint64(1)
_U2 = np.uint64(2)

#: ``den > 1e-30`` (float64) as a float32 comparison ``den >= _DEN_MIN``: the smallest float32 above 1e-30.
_DEN_MIN = np.float32(1e-30)
if not float(_DEN_MIN) > 1e-30:
    _DEN_MIN = np.nextafter(_DEN_MIN, np.float32(1.0))
assert float(_DEN_MIN) > 1e-30 >= float(np.nextafter(_DEN_MIN, np.float32(0.0)))

_JIT = dict(cache=True, nogil=True, error_model="numpy", fastmath=_FASTMATH)
_PARALLEL = dict(_JIT, parallel=True)
_INLINE = dict(cache=True, nogil=True, error_model="numpy", fastmath=_FASTMATH, forceinline=True)


@numba.njit(**_JIT)
def _n_bands(n: int) -> int:
    """Row bands (prange iterations) of an ``n``-row output: at most 64, of at least 32 rows."""
    return max(1, min(n // 32, 64))


@numba.njit(**_JIT)
def _plane(n: int) -> int:
    """Stride (float32) of a plane of ``n`` values in a multi-plane buffer: a multiple of 16, plus 16."""
    return ((n + 15) // 16 + 1) * 16


@numba.njit(**_JIT)
def _label_as(labels, lab: int):
    """``lab`` in the dtype of ``labels`` (a cheaper comparison), and whether it is representable."""
    tmp = np.empty(1, dtype=labels.dtype)
    tmp[0] = lab
    return tmp[0], tmp[0] == lab


#: Cap of :func:`_inv_sq` (a spacing below 1e-15 mm; sums of a few thousand stay finite in float32).
_INV_SQ_MAX = np.float32(1e30)


@numba.njit(**_INLINE)
def _inv_sq(u):
    """``1 / u^2`` (0 for u = inf), capped at ``_INV_SQ_MAX``."""
    r = np.float32(1.0) / u
    return min(r * r, _INV_SQ_MAX)


@numba.njit(**_INLINE)
def _first_row(imf, ib, lf, lb, lab, uf, vf, sb, w: int, cc: int, vary: int, pad, pe: int, tm: bool) -> None:
    """One fine row of the chart into the even/odd planes of ``pad``.

    Reads texels ``x = 0 .. w-1`` at flat offsets ``ib + x cc`` (image), ``lb + x``
    (labels), ``sb + x`` (spacings ``uf``, ``vf``). Plane ``k`` (``f m`` for the C
    channels, ``m``, then when ``vary`` ``m / spacing^2``, :func:`_inv_sq`) has its even part ``E`` at
    ``2 k pe`` and its odd part ``O`` at ``(2 k + 1) pe``, for the row with one zero texel in
    front (texel ``x`` at ``x + 1``): texel ``2 q`` goes to ``E[q + 1]``, ``2 q + 1`` to
    ``O[q + 1]`` (``E[0]``, ``O[0]``, texels -2 and -1, and the tails stay zero).
    ``tm``: ``cc`` is the constant 1 or 3 and the channels are written texel by texel;
    otherwise plane by plane.
    """
    ucc = uint64(cc)
    pp = uint64(2 * pe)
    un = uint64(pe)
    zero = np.float32(0.0)
    one = np.float32(1.0)
    half = uint64(w // 2)
    km = ucc * pp
    ku = km + pp
    kv = ku + pp
    if tm:
        p1 = pp
        p2 = pp + pp
        for q in range(half):
            xa = q + q
            xb = xa + _U1
            ea = lf[lb + xa] == lab
            eb = lf[lb + xb] == lab
            ia = ib + xa * ucc
            ja = ib + xb * ucc
            a0 = np.float32(imf[ia])
            b0 = np.float32(imf[ja])
            pad[q + _U1] = a0 if ea else zero
            pad[un + q + _U1] = b0 if eb else zero
            if cc == 3:
                a1 = np.float32(imf[ia + _U1])
                a2 = np.float32(imf[ia + _U2])
                b1 = np.float32(imf[ja + _U1])
                b2 = np.float32(imf[ja + _U2])
                pad[p1 + q + _U1] = a1 if ea else zero
                pad[p1 + un + q + _U1] = b1 if eb else zero
                pad[p2 + q + _U1] = a2 if ea else zero
                pad[p2 + un + q + _U1] = b2 if eb else zero
            pad[km + q + _U1] = one if ea else zero
            pad[km + un + q + _U1] = one if eb else zero
    else:
        for c in range(ucc):
            for q in range(half):
                xa = q + q
                xb = xa + _U1
                va = np.float32(imf[ib + xa * ucc + c])
                vb = np.float32(imf[ib + xb * ucc + c])
                pad[c * pp + q + _U1] = va if lf[lb + xa] == lab else zero
                pad[c * pp + un + q + _U1] = vb if lf[lb + xb] == lab else zero
        for q in range(half):
            xa = q + q
            xb = xa + _U1
            pad[km + q + _U1] = one if lf[lb + xa] == lab else zero
            pad[km + un + q + _U1] = one if lf[lb + xb] == lab else zero
    if vary:
        for q in range(half):
            xa = q + q
            xb = xa + _U1
            ea = lf[lb + xa] == lab
            eb = lf[lb + xb] == lab
            ua = _inv_sq(np.float32(uf[sb + xa]))
            ub = _inv_sq(np.float32(uf[sb + xb]))
            va = _inv_sq(np.float32(vf[sb + xa]))
            vb = _inv_sq(np.float32(vf[sb + xb]))
            pad[ku + q + _U1] = ua if ea else zero
            pad[ku + un + q + _U1] = ub if eb else zero
            pad[kv + q + _U1] = va if ea else zero
            pad[kv + un + q + _U1] = vb if eb else zero
    if w & 1:  # the last texel, x = w - 1 = 2 half, goes to E[half + 1]
        xa = half + half
        ea = lf[lb + xa] == lab
        h1 = half + _U1
        for c in range(ucc):
            pad[c * pp + h1] = np.float32(imf[ib + xa * ucc + c]) if ea else zero
        pad[km + h1] = one if ea else zero
        if vary:
            pad[ku + h1] = _inv_sq(np.float32(uf[sb + xa])) if ea else zero
            pad[kv + h1] = _inv_sq(np.float32(vf[sb + xa])) if ea else zero


@numba.njit(**_INLINE)
def _next_row(sf, sb, w: int, kk: int, pad, pe: int, tm: bool) -> None:
    """One row of a level (``w`` texels of ``kk`` channels at flat offset ``sb``) into the
    even/odd planes of ``pad`` (as :func:`_first_row`; ``tm``: ``kk`` is a constant)."""
    ukk = uint64(kk)
    pp = uint64(2 * pe)
    un = uint64(pe)
    half = uint64(w // 2)
    if tm:
        for q in range(half):
            xa = q + q
            xb = xa + _U1
            for k in range(ukk):
                pad[k * pp + q + _U1] = sf[sb + xa * ukk + k]
                pad[k * pp + un + q + _U1] = sf[sb + xb * ukk + k]
    else:
        for k in range(ukk):
            for q in range(half):
                xa = q + q
                xb = xa + _U1
                pad[k * pp + q + _U1] = sf[sb + xa * ukk + k]
                pad[k * pp + un + q + _U1] = sf[sb + xb * ukk + k]
    if w & 1:
        xa = half + half
        for k in range(ukk):
            pad[k * pp + half + _U1] = sf[sb + xa * ukk + k]


@numba.njit(**_INLINE)
def _row_pass(pad, pe: int, kk: int, w2: int, ring, o: int, pr: int) -> None:
    """Low-pass and decimate along x: ``ring[o + k pr + i]``, taps at texels 2i-2 .. 2i+1
    (``E[i], O[i], E[i+1], O[i+1]`` of plane ``k``, :func:`_first_row`'s layout)."""
    uw2 = uint64(w2)
    for k in range(kk):
        e = uint64(2 * k * pe)
        od = e + uint64(pe)
        d = uint64(o + k * pr)
        for i in range(uw2):
            ring[d + i] = _F0 * (pad[e + i] + pad[od + i + _U1]) + _F1 * (pad[od + i] + pad[e + i + _U1])


@numba.njit(**_INLINE)
def _col_pass(ring, j: int, kk: int, w2: int, pr: int, tmp, of, tm: bool) -> None:
    """Output row ``j`` of the flat ``(h2, w2, kk)`` level ``of`` from the row-filtered rows
    ``2j-1 .. 2j+2`` (ring slot of row ``y``: ``(y + 1) & 3``), through the planes of ``tmp``
    (``tm``: ``kk`` is a constant)."""
    n = kk * pr
    ra = uint64(((2 * j) & 3) * n)
    rb = uint64(((2 * j + 1) & 3) * n)
    rc = uint64(((2 * j + 2) & 3) * n)
    rd = uint64(((2 * j + 3) & 3) * n)
    ukk = uint64(kk)
    uw2 = uint64(w2)
    upr = uint64(pr)
    ob = uint64(j * kk * w2)
    for k in range(ukk):
        e0 = k * upr
        for i in range(uw2):
            e = e0 + i
            tmp[e] = _F0 * (ring[ra + e] + ring[rd + e]) + _F1 * (ring[rb + e] + ring[rc + e])
    if tm:
        for i in range(uw2):
            for k in range(ukk):
                of[ob + i * ukk + k] = tmp[k * upr + i]
    else:
        for k in range(ukk):
            for i in range(uw2):
                of[ob + i * ukk + k] = tmp[k * upr + i]


@numba.njit(**_INLINE)
def _col_pass_any(ring, j: int, kk: int, w2: int, pr: int, tmp, of) -> None:
    """:func:`_col_pass` with ``kk`` a constant in the common cases."""
    if kk == 4:
        _col_pass(ring, j, 4, w2, pr, tmp, of, True)
    elif kk == 2:
        _col_pass(ring, j, 2, w2, pr, tmp, of, True)
    elif kk == 6:
        _col_pass(ring, j, 6, w2, pr, tmp, of, True)
    else:
        _col_pass(ring, j, kk, w2, pr, tmp, of, False)


@numba.njit(**_JIT)
def _first_band(imf, iw: int, lf, lw: int, labv, uf, vf, sw: int, y0: int, h: int, x0: int, w: int, cc: int,
                vary: int, ja: int, jb: int, of) -> None:
    """Rows ``ja .. jb-1`` of level 1 (flat ``of``), from fine rows ``2 ja - 2 .. 2 jb - 1`` of the box
    (the loop's ``y`` is the fine row + 1: one zero row in front, as the columns)."""
    kk = cc + 1 + 2 * vary
    w2 = coarse_size(w)
    pe = _plane(w2 + 1)
    pr = _plane(w2)
    pad = np.zeros(2 * kk * pe, dtype=np.float32)
    ring = np.empty(4 * kk * pr, dtype=np.float32)
    tmp = np.empty(kk * pr, dtype=np.float32)
    for y in range(2 * ja - 1, 2 * jb + 1):
        o = ((y + 1) & 3) * kk * pr
        if y < 1 or y > h:
            ring[o:o + kk * pr] = 0.0
        else:
            yy = y0 + y - 1
            ib = uint64((yy * iw + x0) * cc)
            lb = uint64(yy * lw + x0)
            sb = uint64(yy * sw + x0)
            if cc == 3 and vary == 0:
                _first_row(imf, ib, lf, lb, labv, uf, vf, sb, w, 3, 0, pad, pe, True)
            elif cc == 3 and vary == 1:
                _first_row(imf, ib, lf, lb, labv, uf, vf, sb, w, 3, 1, pad, pe, True)
            elif cc == 1 and vary == 0:
                _first_row(imf, ib, lf, lb, labv, uf, vf, sb, w, 1, 0, pad, pe, True)
            elif cc == 1 and vary == 1:
                _first_row(imf, ib, lf, lb, labv, uf, vf, sb, w, 1, 1, pad, pe, True)
            else:
                _first_row(imf, ib, lf, lb, labv, uf, vf, sb, w, cc, vary, pad, pe, False)
            _row_pass(pad, pe, kk, w2, ring, o, pr)
        if y >= 2 * ja + 2 and (y & 1) == 0:
            _col_pass_any(ring, y // 2 - 1, kk, w2, pr, tmp, of)


@numba.njit(**_PARALLEL)
def down_first(img, labels, lab: int, y0: int, y1: int, x0: int, x1: int, su, sv, vary: int):
    """Level 1 of chart ``lab`` in the box ``[y0, y1) x [x0, x1)``: (h2, w2, C + 1 + 2 vary) float32.

    Channels: ``f m`` (C), ``m``, then when ``vary`` ``m / su^2`` and ``m / sv^2`` (``su``, ``sv``
    the (H, W) spacings, mm per texel; :func:`_inv_sq`).
    """
    h = y1 - y0
    w = x1 - x0
    cc = img.shape[2]
    kk = cc + 1 + 2 * vary
    h2 = coarse_size(h)
    w2 = coarse_size(w)
    out = np.empty((h2, w2, kk), dtype=np.float32)
    labv, representable = _label_as(labels, lab)
    if not representable:  # no texel carries this label
        out[:] = 0.0
        return out
    imf = np.ascontiguousarray(img).reshape(-1)
    lf = np.ascontiguousarray(labels).reshape(-1)
    if vary:
        uf = np.ascontiguousarray(su).reshape(-1)
        vf = np.ascontiguousarray(sv).reshape(-1)
        sw = su.shape[1]
    else:  # not read
        uf = np.ascontiguousarray(su[:1, :1]).reshape(-1)
        vf = uf
        sw = 0
    of = out.reshape(-1)
    iw = img.shape[1]
    lw = labels.shape[1]
    nb = _n_bands(h2)
    for band in numba.prange(nb):
        _first_band(imf, iw, lf, lw, labv, uf, vf, sw, y0, h, x0, w, cc, vary,
                    band * h2 // nb, (band + 1) * h2 // nb, of)
    return out


@numba.njit(**_JIT)
def _next_band(sf, h: int, w: int, kk: int, ja: int, jb: int, of) -> None:
    """Rows ``ja .. jb-1`` of the next level (flat ``of``), from rows ``2 ja - 2 .. 2 jb - 1`` of ``sf``
    (as :func:`_first_band`)."""
    w2 = coarse_size(w)
    pe = _plane(w2 + 1)
    pr = _plane(w2)
    pad = np.zeros(2 * kk * pe, dtype=np.float32)
    ring = np.empty(4 * kk * pr, dtype=np.float32)
    tmp = np.empty(kk * pr, dtype=np.float32)
    for y in range(2 * ja - 1, 2 * jb + 1):
        o = ((y + 1) & 3) * kk * pr
        if y < 1 or y > h:
            ring[o:o + kk * pr] = 0.0
        else:
            sb = uint64((y - 1) * w * kk)
            if kk == 4:
                _next_row(sf, sb, w, 4, pad, pe, True)
            elif kk == 2:
                _next_row(sf, sb, w, 2, pad, pe, True)
            elif kk == 6:
                _next_row(sf, sb, w, 6, pad, pe, True)
            else:
                _next_row(sf, sb, w, kk, pad, pe, False)
            _row_pass(pad, pe, kk, w2, ring, o, pr)
        if y >= 2 * ja + 2 and (y & 1) == 0:
            _col_pass_any(ring, y // 2 - 1, kk, w2, pr, tmp, of)


@numba.njit(**_PARALLEL)
def down_next(src):
    """The next level of a pyramid level (h, w, K): (h2, w2, K) float32 (zero beyond the edges)."""
    h, w, kk = src.shape
    h2 = coarse_size(h)
    w2 = coarse_size(w)
    out = np.empty((h2, w2, kk), dtype=np.float32)
    sf = np.ascontiguousarray(src).reshape(-1)
    of = out.reshape(-1)
    nb = _n_bands(h2)
    for band in numba.prange(nb):
        _next_band(sf, h, w, kk, band * h2 // nb, (band + 1) * h2 // nb, of)
    return out


@numba.njit(**_INLINE)
def _coarse_planes(cf, cb, wc: int, kk: int, crow, pc: int, tm: bool) -> None:
    """A coarse row (``wc`` texels of ``kk`` channels at flat offset ``cb``) into the planes of
    ``crow`` (stride ``pc``), each followed by a zero (the right neighbour beyond the edge)."""
    ukk = uint64(kk)
    upc = uint64(pc)
    uwc = uint64(wc)
    if tm:
        for i in range(uwc):
            for k in range(ukk):
                crow[k * upc + i] = cf[cb + i * ukk + k]
    else:
        for k in range(ukk):
            for i in range(uwc):
                crow[k * upc + i] = cf[cb + i * ukk + k]
    for k in range(ukk):
        crow[k * upc + uwc] = 0.0


@numba.njit(**_INLINE)
def _expand(crow, s, d, xs, i0: int, ni: int, dd: int, aw, bw) -> None:
    """``xs[d + x_0 + i dd + r] = aw[r] crow[s + i0 + i] + bw[r] crow[s + i0 + i + 1]`` for the
    interior coarse intervals ``i0 .. i0 + ni - 1`` (``dd`` a constant power of 2; ``x_0 =
    i0 dd - dd/2 + 1``, the first fine texel of interval ``i0``: :func:`interval_start`)."""
    udd = uint64(dd)
    base = d + uint64(i0 * dd - dd // 2 + 1)
    for i in range(uint64(ni)):
        ca = crow[s + uint64(i0) + i]
        cb = crow[s + uint64(i0) + i + _U1]
        for r in range(udd):
            xs[base + i * udd + r] = aw[r] * ca + bw[r] * cb


@numba.njit(**_INLINE)
def _coarse_row_x(cf, cb, wc: int, kk: int, crow, pc: int, ia, wa, wb, w: int, xs, o: int, px: int,
                  factor: int, i0: int, ni: int, aw, bw) -> None:
    """A coarse row interpolated along x to the box's fine columns: plane ``k`` at ``xs[o + k px]``.

    The border columns use the tables (``ia``, ``wa``, ``wb``); for a power-of-2 factor the
    ``ni`` interior coarse intervals from ``i0`` on use their ``factor`` phase weights (``aw``,
    ``bw``: the tables' numbers).
    """
    if kk == 4:
        _coarse_planes(cf, cb, wc, 4, crow, pc, True)
    elif kk == 2:
        _coarse_planes(cf, cb, wc, 2, crow, pc, True)
    else:
        _coarse_planes(cf, cb, wc, kk, crow, pc, False)
    if factor == 2 or factor == 4 or factor == 8 or factor == 16:
        xr0 = min(interval_start(i0, factor), w)
        xr1 = max(xr0, interval_start(i0, factor) + ni * factor)
    else:
        xr0 = 0
        xr1 = 0
    for k in range(uint64(kk)):
        s = k * uint64(pc)
        d = uint64(o) + k * uint64(px)
        for x in range(uint64(xr0)):
            i = s + ia[x]
            xs[d + x] = wa[x] * crow[i] + wb[x] * crow[i + _U1]
        for x in range(uint64(xr1), uint64(w)):
            i = s + ia[x]
            xs[d + x] = wa[x] * crow[i] + wb[x] * crow[i + _U1]
        if factor == 2:
            _expand(crow, s, d, xs, i0, ni, 2, aw, bw)
        elif factor == 4:
            _expand(crow, s, d, xs, i0, ni, 4, aw, bw)
        elif factor == 8:
            _expand(crow, s, d, xs, i0, ni, 8, aw, bw)
        elif factor == 16:
            _expand(crow, s, d, xs, i0, ni, 16, aw, bw)


@numba.njit(**_INLINE)
def _fine_run(xs, oa, ob, ya, yb, inv, px: int, xa: int, xb: int, of, obase, cout: int, ch, gg: int,
              whole: bool) -> None:
    """``of[obase + x cout + ch[g]] = (ya XA_g + yb XB_g) inv`` for ``xa <= x < xb`` (``XA``,
    ``XB``: the x-interpolated coarse rows at ``xs[oa]``, ``xs[ob]``); ``whole``: ``ch`` is
    ``0 .. cout-1`` with ``cout`` a constant (one contiguous store per texel)."""
    uc = uint64(cout)
    upx = uint64(px)
    if whole:
        for x in range(uint64(xa), uint64(xb)):
            t = inv[x]
            for g in range(uc):
                e = g * upx + x
                of[obase + x * uc + g] = (ya * xs[oa + e] + yb * xs[ob + e]) * t
    else:
        for g in range(gg):
            cg = ch[g]
            e0 = uint64(g) * upx
            for x in range(uint64(xa), uint64(xb)):
                of[obase + x * uc + cg] = (ya * xs[oa + e0 + x] + yb * xs[ob + e0 + x]) * inv[x]


@numba.njit(**_INLINE)
def _fine_run_any(xs, oa, ob, ya, yb, inv, px: int, xa: int, xb: int, of, obase, cout: int, ch, gg: int,
                  whole: bool) -> None:
    """:func:`_fine_run` with ``cout`` a constant for whole-texel stores of 3 or 1 channels."""
    if whole and cout == 3:
        _fine_run(xs, oa, ob, ya, yb, inv, px, xa, xb, of, obase, 3, ch, 3, True)
    elif whole and cout == 1:
        _fine_run(xs, oa, ob, ya, yb, inv, px, xa, xb, of, obase, 1, ch, 1, True)
    else:
        _fine_run(xs, oa, ob, ya, yb, inv, px, xa, xb, of, obase, cout, ch, gg, False)


@numba.njit(**_JIT)
def _up_band(cf, hc: int, wc: int, kk: int, factor: int, lf, lw: int, labv, y0: int, x0: int, w: int,
             ya0: int, ya1: int, ia, wa, wb, i0: int, ni: int, aw, bw, ch, whole: bool, srf, sw: int, scc: int, of,
             ow: int, cout: int) -> None:
    """Fine rows ``ya0 .. ya1-1`` of the box (see :func:`upsample`)."""
    gg = kk - 1
    off = origin(factor)
    inv = 1.0 / factor
    pc = _plane(wc + 1)
    px = _plane(w)
    crow = np.empty(kk * pc, dtype=np.float32)
    xs = np.empty(2 * kk * px, dtype=np.float32)  # two x-interpolated coarse rows, slot = row parity
    have = np.full(2, -1, dtype=np.int64)
    den = np.empty(w, dtype=np.float32)
    rden = np.empty(w, dtype=np.float32)
    uw = uint64(w)
    for y in range(ya0, ya1):
        uy = (y - off) * inv
        iy = int(np.floor(uy))
        fy = uy - iy
        ya = np.float32(1.0 - fy) if iy >= 0 else np.float32(0.0)
        yb = np.float32(fy) if iy + 1 < hc else np.float32(0.0)
        ra = min(max(iy, 0), hc - 1)
        rb = min(max(iy + 1, 0), hc - 1)
        yy = y0 + y
        lb = uint64(yy * lw + x0)
        nchart = 0
        for x in range(uw):
            nchart += 1 if lf[lb + x] == labv else 0
        if nchart == 0:  # (the per-texel pyramid: most rows hold no texel of a rare level)
            continue
        for r in (ra, rb):
            if have[r & 1] != r:
                _coarse_row_x(cf, uint64(r * wc * kk), wc, kk, crow, pc, ia, wa, wb, w, xs, (r & 1) * kk * px, px,
                              factor, i0, ni, aw, bw)
                have[r & 1] = r
        oa = uint64((ra & 1) * kk * px)
        ob = uint64((rb & 1) * kk * px)
        # den, 1 / den, how many chart texels with den not positive
        da = oa + uint64(gg * px)
        db = ob + uint64(gg * px)
        nbad = 0
        for x in range(uw):
            dv = ya * xs[da + x] + yb * xs[db + x]
            den[x] = dv
            rden[x] = np.float32(1.0) / dv
            nbad += 1 if (lf[lb + x] == labv and not dv >= _DEN_MIN) else 0
        obase = uint64((yy * ow + x0) * cout)
        if nbad == 0:  # the runs of the chart's texels (one run: the whole row)
            x = 0
            while x < w:
                if nchart == w:
                    xa = 0
                    x = w
                elif lf[lb + uint64(x)] != labv:
                    x += 1
                    continue
                else:
                    xa = x
                    while x < w and lf[lb + uint64(x)] == labv:
                        x += 1
                _fine_run_any(xs, oa, ob, ya, yb, rden, px, xa, x, of, obase, cout, ch, gg, whole)
        else:  # texel by texel: the interpolated value, or ``src`` where den is not positive
            sbase = uint64((yy * sw + x0) * scc)
            usc = uint64(scc)
            uco = uint64(cout)
            upx = uint64(px)
            for x in range(uw):
                if lf[lb + x] == labv:
                    if den[x] >= _DEN_MIN:
                        for g in range(gg):
                            e = uint64(g) * upx + x
                            of[obase + x * uco + ch[g]] = (ya * xs[oa + e] + yb * xs[ob + e]) * rden[x]
                    else:
                        for g in range(gg):
                            of[obase + x * uco + ch[g]] = srf[sbase + x * usc + ch[g]]


@numba.njit(**_PARALLEL)
def upsample(coarse, factor: int, labels, lab: int, y0: int, y1: int, x0: int, x1: int, chans, src, out) -> None:
    """Bilinear ``N / D`` from ``coarse (hc, wc, G + 1)`` (G numerators, then D) to chart ``lab``'s texels.

    Writes ``out[y, x, chans[g]]`` for the chart's texels in the box; a texel
    whose interpolated D is not positive keeps ``src``. Separable: each coarse
    row is interpolated along x once (while the fine rows use it), then each
    fine row blends its two coarse rows.
    """
    hc, wc, kk = coarse.shape
    gg = kk - 1
    h = y1 - y0
    w = x1 - x0
    cout = out.shape[2]
    labv, representable = _label_as(labels, lab)
    if not representable or h <= 0 or w <= 0:
        return
    off = origin(factor)
    inv = 1.0 / factor
    # along x: the two coarse columns and weights of every fine column (0 beyond the edges)
    ia = np.empty(w, dtype=np.uint64)
    wa = np.empty(w, dtype=np.float32)
    wb = np.empty(w, dtype=np.float32)
    for x in range(w):
        ux = (x - off) * inv
        ix = int(np.floor(ux))
        fx = ux - ix
        wa[x] = 1.0 - fx
        wb[x] = fx
        if ix < 0:  # left of coarse column 0: only column 0 (weight fx), no column -1
            ix = 0
            wa[x] = fx
            wb[x] = 0.0
        if ix + 1 >= wc:
            wb[x] = 0.0
            if ix >= wc:
                ix = wc - 1
                wa[x] = 0.0
        ia[x] = ix
    # power-of-2 factor: the interior coarse intervals i0 .. i0 + ni - 1, whose fine texels
    # interval_start(i) + r (r < D) are all in the box, with both neighbours in the level
    i0 = 0 if factor <= 2 else 1
    ni = 0
    if factor >= 2:
        ni = max(0, min(wc - 1 - i0, (w - 1 - factor // 2) // factor - i0 + 1))
    aw = np.empty(max(factor, 1), dtype=np.float32)
    bw = np.empty(max(factor, 1), dtype=np.float32)
    if ni > 0:
        for r in range(factor):
            aw[r] = wa[interval_start(i0, factor) + r]
            bw[r] = wb[interval_start(i0, factor) + r]
    ch = np.empty(gg, dtype=np.uint64)
    whole = gg == cout
    for g in range(gg):
        c = chans[g] if chans[g] >= 0 else chans[g] + cout
        ch[g] = c
        whole = whole and c == g
    cf = np.ascontiguousarray(coarse).reshape(-1)
    lf = np.ascontiguousarray(labels).reshape(-1)
    srf = np.ascontiguousarray(src).reshape(-1)
    oc = np.ascontiguousarray(out)  # ``out`` itself unless it is not C-contiguous
    of = oc.reshape(-1)
    lw = labels.shape[1]
    ow = out.shape[1]
    sw = src.shape[1]
    scc = src.shape[2]
    nb = _n_bands(h)
    for band in numba.prange(nb):
        _up_band(cf, hc, wc, kk, factor, lf, lw, labv, y0, x0, w, band * h // nb, (band + 1) * h // nb,
                 ia, wa, wb, i0, ni, aw, bw, ch, whole, srf, sw, scc, of, ow, cout)
    if not out.flags.c_contiguous:
        out[:, :, :] = oc


def coarse_spacing(level, cc: int, sigma_mm: float, factor: int, out: tuple | None = None):
    """(U, V) spacing (mm per coarse texel, float32 (h, w)) of a ``vary`` level for a blur of ``sigma_mm``,
    and their ranges ((min, max) of U, of V) over the texels with weight (inf, inf where none).

    Per coarse texel the mean inverse squared spacing ``level[..., cc + 1 + a] / level[..., cc]``
    gives the fine variance ``s^2 = sigma_mm^2 mean(1 / spacing^2)`` texels^2; the coarse blur
    must add ``sqrt(s^2 - K(D)) / D`` coarse texels (module docstring), i.e. a coarse spacing of
    ``sigma_mm D / sqrt(s^2 - K)`` (``s^2 - K`` floored at 1e-6). A texel with no weight takes
    the spacings of the nearest texel with weight in its row (the coarse blur convolves the whole
    box: its row pass there sets what the column pass reads beside the chart, as
    :func:`skinbake.diffusion.chart_borders.chart_input` does at full resolution), in a row with
    none the largest spacings of the level (the narrowest kernel), so the ranges hold every texel.
    ``out``: two float32 buffers of at least h w values to fill (a stack reuses them).
    """
    h, w = level.shape[:2]
    if out is None:
        out_u, out_v = np.empty((h, w), dtype=np.float32), np.empty((h, w), dtype=np.float32)
    else:
        out_u, out_v = (b.reshape(-1)[: h * w].reshape(h, w) for b in out)
    ranges = _coarse_spacing(level, cc, sigma_mm, factor, out_u, out_v)
    return out_u, out_v, ranges


@numba.njit(**_PARALLEL)
def _coarse_spacing(level, cc: int, sigma_mm: float, factor: int, out_u, out_v):
    h, w, kk = level.shape
    ext = np.float32((5.0 * factor * factor - 2.0) / 12.0)  # extra_variance(factor)
    s2 = np.float32(sigma_mm * sigma_mm)
    num = np.float32(sigma_mm * factor)
    floor = np.float32(1e-6)
    one = np.float32(1.0)
    zero = np.float32(0.0)
    # per row: the range of the bit patterns (positive floats are ordered as their bits, and an
    # integer min / max vectorises where a float one does not)
    bits = np.empty((h, 5), dtype=np.int32)  # and whether the row has a texel with weight
    lf = level.reshape(-1)
    ukk = uint64(kk)
    for y in numba.prange(h):
        _spacing_row(lf, y, w, ukk, cc, ext, s2, num, floor, one, zero, out_u, out_v, bits)
    top = np.int32(2139095040)  # the bits of +inf
    lo_u, hi_u, lo_v, hi_v = top, np.int32(0), top, np.int32(0)
    anyw = 0
    for y in range(h):
        anyw += bits[y, 4]
        lo_u = min(lo_u, bits[y, 0])
        hi_u = max(hi_u, bits[y, 1])
        lo_v = min(lo_v, bits[y, 2])
        hi_v = max(hi_v, bits[y, 3])
    if anyw == 0:  # no texel with weight
        hi_u = hi_v = top
    fb = np.array([lo_u, hi_u, lo_v, hi_v], dtype=np.int32).view(np.float32)
    if anyw > 0:
        for y in numba.prange(h):
            _fill_row(lf, y, w, ukk, cc, bits[y, 4] > 0, fb[1], fb[3], out_u, out_v)
    return (float(fb[0]), float(fb[1])), (float(fb[2]), float(fb[3]))


@numba.njit(**_JIT)
def _fill_row(lf, y: int, w: int, ukk, cc: int, weighted: bool, top_u, top_v, out_u, out_v) -> None:
    """Row ``y`` of :func:`coarse_spacing`'s texels with no weight: the spacings of the nearest
    texel with weight in the row (the left one on a tie), or ``top_u``, ``top_v`` if none. (The rule
    of :func:`skinbake.diffusion.chart_borders.row_nearest`, read from the level's weight channel:
    calling that kernel through a ``weight > 0`` mask instead took coarse_spacing from 0.13-0.15 to
    0.17-0.21 s per stack of the scanned head at 4096^2, Dec 25 2026.)"""
    row = uint64(y) * uint64(w)
    zero = np.float32(0.0)
    if not weighted:
        for x in range(w):
            out_u[y, x] = top_u
            out_v[y, x] = top_v
        return
    last = -1  # the last texel with weight to the left
    x = 0
    while x < w:
        if lf[(row + uint64(x)) * ukk + uint64(cc)] > zero:
            last = x
            x += 1
            continue
        e = x  # a gap x .. e - 1 of texels with no weight
        while e < w and not lf[(row + uint64(e)) * ukk + uint64(cc)] > zero:
            e += 1
        for g in range(x, e):
            src = last if last >= 0 and (e >= w or g - last <= e - g) else e
            out_u[y, g] = out_u[y, src]
            out_v[y, g] = out_v[y, src]
        x = e


@numba.njit(**_JIT)
def _spacing_row(lf, y: int, w: int, ukk, cc: int, ext, s2, num, floor, one, zero, out_u, out_v, bits) -> None:
    """Row ``y`` of :func:`coarse_spacing` (a function of its own: the prange body holds no
    conditionally assigned variable)."""
    row = uint64(y) * uint64(w)
    bu = out_u[y].view(np.int32)
    bv = out_v[y].view(np.int32)
    top = np.int32(2139095040)
    lo_u, hi_u, lo_v, hi_v = top, np.int32(0), top, np.int32(0)
    npos = 0
    for x in range(uint64(w)):
        b = (row + x) * ukk + uint64(cc)
        den = lf[b]
        pos = den > zero
        rd = one / den if pos else zero
        su = num / np.sqrt(max(s2 * lf[b + _U1] * rd - ext, floor))
        sv = num / np.sqrt(max(s2 * lf[b + _U2] * rd - ext, floor))
        out_u[y, x] = su if pos else one
        out_v[y, x] = sv if pos else one
        npos += 1 if pos else 0
    for x in range(w):
        pos = lf[(row + uint64(x)) * ukk + uint64(cc)] > zero
        iu = bu[x]
        iv = bv[x]
        lo_u = min(lo_u, iu if pos else top)
        hi_u = max(hi_u, iu if pos else np.int32(0))
        lo_v = min(lo_v, iv if pos else top)
        hi_v = max(hi_v, iv if pos else np.int32(0))
    bits[y, 0] = lo_u
    bits[y, 1] = hi_u
    bits[y, 2] = lo_v
    bits[y, 3] = hi_v
    bits[y, 4] = 1 if npos > 0 else 0


#: Levels of the per-texel choice: factor 2^l for l = 0 .. LEVELS - 1 (up to MAX_FACTOR).
LEVELS: int = 5
assert 2 ** (LEVELS - 1) == MAX_FACTOR
assert LEVELS == 5  # _level_of and _code_rows write the five levels' thresholds out


def level_thresholds(sigma_mm: float, cmin: float, smax: float) -> tuple[np.ndarray, np.ndarray]:
    """Spacing thresholds (float32 (LEVELS,)) of the per-texel level choice for a blur of ``sigma_mm``.

    Level ``l`` (``D = 2^l``) keeps the coarse sigma of an axis of spacing ``a`` (mm per fine texel),
    ``sqrt((sigma_mm / a)^2 - K(D)) / D`` (module docstring), at least ``cmin`` where
    ``a <= sigma_mm / sqrt(K(D) + cmin^2 D^2)`` (``thr_n``; level 0 always) and at most ``smax``
    where ``a >= sigma_mm / sqrt(K(D) + smax^2 D^2)`` (``thr_w``). Both decrease with ``l``.
    """
    d = 2.0 ** np.arange(LEVELS)
    k = np.where(d > 1, (5.0 * d * d - 2.0) / 12.0, 0.0)
    with np.errstate(divide="ignore"):
        thr_n = sigma_mm / np.sqrt(k + cmin * cmin * d * d)
        thr_w = sigma_mm / np.sqrt(k + smax * smax * d * d) if np.isfinite(smax) else np.zeros(LEVELS)
    thr_n[0] = np.inf
    return thr_n.astype(np.float32), thr_w.astype(np.float32)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sum_parts(part, extra):
    """(counts, promoted, capped) from the per-band partial counts of the level kernels."""
    counts = part[0].copy()
    for b in range(1, part.shape[0]):
        counts += part[b]
    return counts, extra[:, 0].sum(), extra[:, 1].sum()


def texel_levels(u, v, mask, labels, nlab: int, sigma_mm: float, cmin: float, smax: float):
    """Per chart, how many texels take each pyramid level, for a blur of ``sigma_mm``.

    A texel's level ``l`` (factor ``D = 2^l``) is the coarsest at which its narrow-axis sigma
    ``sigma_mm / max(u, v)`` keeps the coarse sigma ``sqrt(s^2 - K(D)) / D >= cmin``
    (:func:`level_for`, per texel instead of per chart), raised where needed until its wide-axis
    coarse sigma ``sqrt((sigma_mm / min(u, v))^2 - K(D)) / D`` is at most ``smax`` (the coarse
    kernel's widest; "promoted": the narrow axis then gets a coarse sigma below ``cmin``, with the
    pyramid's lower accuracy there, and variance ``max(s^2, K(D))`` where ``s^2 < K(D)``: the
    coarse variance is floored at 0, :func:`coarse_spacing`). A texel no level fits ("capped")
    takes the coarsest, and its wide axis the coarse kernel's widest.
    u, v : (H, W) spacings (mm per texel; (1, 1): uniform); labels (H, W) int32 1..nlab in the mask.
    Returns (counts (nlab + 1, LEVELS) int64, promoted, capped): :func:`texel_codes`' counts (the
    blur plans on a subsampled grid, where the codes it also makes cost little).
    """
    _, _, counts, promoted, capped = texel_codes(u, v, mask, labels, nlab, sigma_mm, cmin, smax)
    return counts, promoted, capped


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _texel_codes(u, v, mask, labels, nlab: int, thr_n, thr_w, force, nb: int, code, zero):
    h, w = mask.shape
    vu = u.shape[0] == h and u.shape[1] == w
    vv = v.shape[0] == h and v.shape[1] == w
    nb = max(1, min(h, nb))
    hist = np.zeros((nb, 8 * (nlab + 1)), dtype=np.int64)
    extra = np.zeros((nb, 2), dtype=np.int64)
    forced = bool((force >= 0).any())
    force32 = force.astype(np.int32)
    for b in numba.prange(nb):
        _code_rows(u, v, vu, vv, mask, labels, thr_n, thr_w, force32, forced, b * h // nb, (b + 1) * h // nb,
                   code, zero, hist[b], extra[b])
    part = hist.reshape(nb, nlab + 1, 8)[:, :, :LEVELS].copy()
    counts, promoted, capped = _sum_parts(part, extra)
    return code, zero, counts, promoted, capped


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_FASTMATH, inline="always")
def _level_of(a, b, n1, n2, n3, n4, w0, w1, w2, w3, w4):
    """(level, promoted, capped) of a texel with spacings ``a``, ``b`` (:func:`texel_levels`' rule):
    ``ln`` levels keep the narrow axis' coarse sigma >= cmin (``max(a, b) <= thr_n[l]``), the wide
    axis' exceeds smax at ``lw`` of them (``min(a, b) < thr_w[l]``; :func:`level_thresholds`),
    branch-free so that a loop over texels vectorises."""
    one = np.int32(1)
    zero = np.int32(0)
    top = np.int32(LEVELS - 1)
    hi = a if a >= b else b
    lo = b if a >= b else a
    ln = (one if hi <= n1 else zero) + (one if hi <= n2 else zero) + (one if hi <= n3 else zero) \
        + (one if hi <= n4 else zero)
    lw = (one if lo < w0 else zero) + (one if lo < w1 else zero) + (one if lo < w2 else zero) \
        + (one if lo < w3 else zero) + (one if lo < w4 else zero)
    cap = lw > top
    lwc = top if cap else lw
    return (lwc if lwc > ln else ln), lwc > ln, cap


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=_FASTMATH)
def _code_rows(u, v, vu: bool, vv: bool, mask, labels, thr_n, thr_w, force, forced: bool, ya: int, yb: int, code,
               zero, hist, extra) -> None:
    """Rows ``ya .. yb-1`` of :func:`texel_codes` (a function of its own: the prange body holds no
    conditionally assigned variable). Per row: the codes in a loop that vectorises
    (:func:`_level_of`), then the counts per code from the row's runs (a chart's texels of one
    level come in runs), where the charts with a level imposed (``forced``) take it."""
    w = mask.shape[1]
    ur = np.empty(w, dtype=np.float32)
    vr = np.empty(w, dtype=np.float32)
    if not vu:
        ur[:] = u[0, 0]
    if not vv:
        vr[:] = v[0, 0]
    n1, n2, n3, n4 = thr_n[1], thr_n[2], thr_n[3], thr_n[4]
    w0, w1, w2, w3, w4 = thr_w[0], thr_w[1], thr_w[2], thr_w[3], thr_w[4]
    for y in range(ya, yb):
        if vu:
            ur[:] = u[y]
        if vv:
            vr[:] = v[y]
        crow = code[y]
        zrow = zero[y]
        mrow = mask[y]
        lrow = labels[y]
        nprom = 0
        ncap = 0
        for x in range(w):
            lev, prom, cap = _level_of(ur[x], vr[x], n1, n2, n3, n4, w0, w1, w2, w3, w4)
            inside = mrow[x]
            crow[x] = lrow[x] * 8 + lev if inside else np.int32(-1)
            zrow[x] = inside and lev == 0
            nprom += 1 if inside and prom else 0
            ncap += 1 if inside and cap else 0
        x = 0
        while x < w:  # run by run
            c = crow[x]
            e = x + 1
            while e < w and crow[e] == c:
                e += 1
            if c >= 0:
                lab = c >> 3
                fl = force[lab] if forced else -1
                if fl >= 0:  # the chart's own level, not the texels'
                    for j in range(x, e):
                        lev, prom, cap = _level_of(ur[j], vr[j], n1, n2, n3, n4, w0, w1, w2, w3, w4)
                        nprom -= 1 if prom else 0
                        ncap -= 1 if cap else 0
                        crow[j] = lab * 8 + fl
                        zrow[j] = fl == 0
                    c = lab * 8 + fl
                hist[c] += e - x
            x = e
        extra[0] += nprom
        extra[1] += ncap


def texel_codes(u, v, mask, labels, nlab: int, sigma_mm: float, cmin: float, smax: float,
                force: np.ndarray | None = None, out: tuple | None = None):
    """The levels of :func:`texel_levels` per texel, in one pass.

    force : (nlab + 1,) int64, a level imposed on every texel of a chart (-1: per texel).
    out : (code, zero) buffers of the results' shapes and types to fill (a stack reuses them:
        a new 84 MB pair at 4096^2 costs more in first touches than the pass itself).
    Returns (code (H, W) int32 = ``label * 8 + level`` (-1 outside the mask; :func:`upsample`
    writes the texels of one code), level 0 (H, W) bool, counts (nlab + 1, LEVELS), promoted, capped).
    """
    thr_n, thr_w = level_thresholds(sigma_mm, cmin, smax)
    if force is None:
        force = np.full(nlab + 1, -1, dtype=np.int64)
    if out is None:
        out = (np.empty(mask.shape, dtype=np.int32), np.empty(mask.shape, dtype=np.bool_))
    return _texel_codes(u, v, mask, labels, nlab, thr_n, thr_w, np.asarray(force, dtype=np.int64),
                        4 * numba.get_num_threads(), out[0], out[1])


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _needs_rows(code, base: int, y0: int, ya: int, yb: int, x0: int, x1: int, hc: int, wc: int, ixs, need) -> None:
    """Rows ``ya .. yb-1`` of :func:`coarse_needs`, run by run: the fine texels ``xa .. xb-1`` of one
    code along a row read the coarse columns ``ix(xa) .. ix(xb - 1) + 1`` (``ix`` grows with x)
    of the rows ``iy``, ``iy + 1`` (a function of its own: the prange body holds no conditionally
    assigned variable)."""
    for y in range(ya, yb):
        x = x0
        while x < x1:
            c = code[y, x]
            e = x + 1
            while e < x1 and code[y, e] == c:
                e += 1
            lev = c - base
            if lev >= 1 and lev < LEVELS:
                d = 1 << lev
                # floor((y - y0 + (D - 1) / 2) / D) in integers (:func:`origin`)
                iy = (2 * (y - y0) + d - 1) >> (lev + 1)
                ia = max(ixs[lev, x - x0], 0)
                ib = min(ixs[lev, e - 1 - x0] + 2, wc)
                for ry in range(max(iy, 0), min(iy + 2, hc)):
                    for rx in range(ia, ib):
                        need[lev, ry, rx] = True
            x = e


def coarse_needs(code, lab: int, y0: int, y1: int, x0: int, x1: int, hc: int, wc: int,
                 out: np.ndarray | None = None) -> np.ndarray:
    """Which coarse texels each level's upsampling reads: (LEVELS, hc, wc) bool, level ``l`` in the
    top-left (hc_l, wc_l) of its plane (``hc``, ``wc``: level 1's size); ``out``: a buffer of
    at least that many bools to fill (a stack reuses one).

    Fine texel ``x`` of the box (code ``lab * 8 + l``) interpolates coarse columns ``floor(u)``
    and ``floor(u) + 1`` at ``u = (x + (D - 1) / 2) / D`` (:func:`upsample`), likewise rows.
    Row bands of at least 2 MAX_FACTOR rows, the even ones and then the odd ones in parallel:
    two bands that run at once never touch the same coarse row.
    """
    n = LEVELS * hc * wc
    need = np.zeros((LEVELS, hc, wc), dtype=np.bool_) if out is None else out.reshape(-1)[:n].reshape(LEVELS, hc, wc)
    if out is not None:
        need.fill(False)
    _coarse_needs(code, lab, y0, y1, x0, x1, hc, wc, need)
    return need


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _coarse_needs(code, lab: int, y0: int, y1: int, x0: int, x1: int, hc: int, wc: int, need) -> None:
    ixs = np.empty((LEVELS, max(x1 - x0, 1)), dtype=np.int64)
    for lev in range(LEVELS):
        d = 1 << lev
        for x in range(x1 - x0):
            ixs[lev, x] = (2 * x + d - 1) >> (lev + 1)
    h = y1 - y0
    nb = max(1, min(h // (2 * MAX_FACTOR), 64))
    for parity in range(2):
        for b in numba.prange((nb + 1 - parity) // 2):
            band = 2 * b + parity
            _needs_rows(code, lab * 8, y0, y0 + band * h // nb, y0 + (band + 1) * h // nb, x0, x1, hc, wc, ixs,
                        need)
