"""Wide Gaussians at reduced resolution: binomial pyramid, coarse recursive blur, bilinear upsampling.

A Gaussian of many texels is band-limited, so it can be computed on a grid
decimated by ``D = 2^L`` (Burt and Adelson 1983, "The Laplacian pyramid as
a compact image code", IEEE Trans. Commun. 31(4), sec. II: repeated
low-pass filtering and decimation by 2; the Gaussian of variance ``s^2`` is
then the coarse Gaussian of variance ``s^2 / D^2`` plus the pyramid's own
filtering). One level here:

- low-pass: the binomial kernel ``[1 3 3 1] / 8`` along each axis, centred
  between two texels, so coarse texel ``i`` of level ``L`` sits at fine
  position ``u = i D + (D - 1) / 2`` (the box-filter alignment); the kernel
  has variance 3/4 (in the level's texels^2) and a triple zero at the
  level's Nyquist frequency, so what aliases into the pass band of the
  coarse Gaussian is attenuated by ``(pi f)^3``;
- decimation by 2.

Upsampling is bilinear from level ``L`` straight to the fine texel
(``u = (x - (D - 1)/2) / D``), which adds a variance ``D^2 phi (1 - phi)``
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

Stretch: the log spacing is carried through the pyramid (weighted by ``m``)
and the coarse spacing is set per coarse texel so that its local coarse
sigma is ``sqrt((sigma_mm / spacing)^2 - K) / D``.

This module holds the numba kernels; :mod:`skinbake.diffusion.blur` chooses
``D`` per chart and map (:func:`level_for`).
"""

from __future__ import annotations

import numba
import numpy as np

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


def level_for(sigma_texels_min: float) -> int:
    """Largest factor D (power of 2, <= MAX_FACTOR) keeping the coarse sigma >= COARSE_MIN_SIGMA; 1: no pyramid."""
    factor = 1
    while factor < MAX_FACTOR:
        nxt = 2 * factor
        if not sigma_texels_min**2 - extra_variance(nxt) >= (COARSE_MIN_SIGMA * nxt) ** 2:
            break
        factor = nxt
    return factor


def coarse_size(n: int) -> int:
    """Coarse samples covering ``n`` fine ones (every fine texel has its two bilinear neighbours)."""
    return (n + 2) // 2


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def down_first(img, labels, lab: int, y0: int, y1: int, x0: int, x1: int, lsu, lsv, vary: int):
    """Level 1 of chart ``lab`` in the box ``[y0, y1) x [x0, x1)``: (h2, w2, C + 1 + 2 vary) float32.

    Channels: ``f m`` (C), ``m``, then when ``vary`` ``log(spacing_u) m`` and ``log(spacing_v) m``.
    """
    h = y1 - y0
    w = x1 - x0
    cc = img.shape[2]
    kk = cc + 1 + 2 * vary
    h2 = (h + 2) // 2
    w2 = (w + 2) // 2
    tmp = np.zeros((h, w2, kk), dtype=np.float32)
    for y in numba.prange(h):
        acc = np.empty(kk, dtype=np.float64)
        for i in range(w2):
            acc[:] = 0.0
            for t in range(4):
                x = 2 * i - 1 + t
                if x < 0 or x >= w or labels[y0 + y, x0 + x] != lab:
                    continue
                wt = _W0 if (t == 0 or t == 3) else _W1
                for c in range(cc):
                    acc[c] += wt * img[y0 + y, x0 + x, c]
                acc[cc] += wt
                if vary:
                    acc[cc + 1] += wt * lsu[y0 + y, x0 + x]
                    acc[cc + 2] += wt * lsv[y0 + y, x0 + x]
            for k in range(kk):
                tmp[y, i, k] = acc[k]
    return _down_cols(tmp, h2)


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _down_cols(tmp, h2: int):
    h, w2, kk = tmp.shape
    out = np.zeros((h2, w2, kk), dtype=np.float32)
    for j in numba.prange(h2):
        for t in range(4):
            y = 2 * j - 1 + t
            if y < 0 or y >= h:
                continue
            wt = _W0 if (t == 0 or t == 3) else _W1
            for i in range(w2):
                for k in range(kk):
                    out[j, i, k] += wt * tmp[y, i, k]
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def down_next(src):
    """The next level of a pyramid level (h, w, K): (h2, w2, K) float32 (zero beyond the edges)."""
    h, w, kk = src.shape
    w2 = (w + 2) // 2
    tmp = np.zeros((h, w2, kk), dtype=np.float32)
    for y in numba.prange(h):
        for i in range(w2):
            for t in range(4):
                x = 2 * i - 1 + t
                if x < 0 or x >= w:
                    continue
                wt = _W0 if (t == 0 or t == 3) else _W1
                for k in range(kk):
                    tmp[y, i, k] += wt * src[y, x, k]
    return _down_cols(tmp, (h + 2) // 2)


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def upsample(coarse, factor: int, labels, lab: int, y0: int, y1: int, x0: int, x1: int, chans, src, out) -> None:
    """Bilinear ``N / D`` from ``coarse (hc, wc, G + 1)`` (G numerators, then D) to chart ``lab``'s texels.

    Writes ``out[y, x, chans[g]]`` for the chart's texels in the box; a texel
    whose interpolated D is not positive keeps ``src``. Separable: each fine
    row first blends its two coarse rows, then two taps along x.
    """
    hc, wc, kk = coarse.shape
    gg = kk - 1
    w = x1 - x0
    off = 0.5 * (factor - 1)
    inv = 1.0 / factor
    # along x: the two coarse columns and weights of every fine column (0 beyond the edges)
    ia = np.empty(w, dtype=np.int64)
    wa = np.empty(w, dtype=np.float32)
    wb = np.empty(w, dtype=np.float32)
    for x in range(w):
        ux = (x - off) * inv
        ix = int(np.floor(ux))
        fx = ux - ix
        ia[x] = ix
        wa[x] = 1.0 - fx
        wb[x] = fx
        if ix < 0:
            ia[x] = 0
            wa[x] = 0.0
        if ix + 1 >= wc:
            wb[x] = 0.0
            if ix >= wc:
                ia[x] = wc - 1
                wa[x] = 0.0
    for y in numba.prange(y1 - y0):
        uy = (y - off) * inv
        iy = int(np.floor(uy))
        fy = uy - iy
        ya = 1.0 - fy if iy >= 0 else 0.0
        yb = fy if iy + 1 < hc else 0.0
        ra = min(max(iy, 0), hc - 1)
        rb = min(max(iy + 1, 0), hc - 1)
        row = np.empty((wc + 1, kk), dtype=np.float32)  # the two coarse rows blended (+ a zero column)
        for i in range(wc):
            for k in range(kk):
                row[i, k] = ya * coarse[ra, i, k] + yb * coarse[rb, i, k]
        for k in range(kk):
            row[wc, k] = 0.0
        lrow = labels[y0 + y]
        for x in range(w):
            if lrow[x0 + x] != lab:
                continue
            i = ia[x]
            a = wa[x]
            b = wb[x]
            den = a * row[i, gg] + b * row[i + 1, gg]
            if den > 1e-30:
                scale = 1.0 / den
                for g in range(gg):
                    out[y0 + y, x0 + x, chans[g]] = (a * row[i, g] + b * row[i + 1, g]) * scale
            else:
                for g in range(gg):
                    out[y0 + y, x0 + x, chans[g]] = src[y0 + y, x0 + x, chans[g]]
