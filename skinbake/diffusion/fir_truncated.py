"""Truncated separable FIR Gaussian, chart-aware and stretch-corrected (one 1D pass).

Direct convolution with a Gaussian truncated at ``truncate`` sigmas (the
classic separable blur; GPU Gems 3 ch. 14, d'Eon and Luebke 2007, section
14.4.2, where "each separable pass scales its tap step by the local stretch").
Here the stretch is applied the equivalent way round: the kernel of output
texel ``n`` has the local width ``sigma_texels = sigma_mm / spacing_mm[n]``
(gather form), with taps at whole texels.

Kernel weights:

- ``sigma_texels < SIGMA_SWITCH_TEXELS``: Lindeberg's discrete Gaussian
  (:mod:`skinbake.diffusion.discrete_gaussian`), exact variance even below one
  texel, interpolated from a table in ``t = sigma^2``;
- otherwise the sampled Gaussian ``exp(-k^2 / (2 sigma^2))``.

Chart safety (normalised convolution, Knutsson and Westin 1993, "Normalized
and differential convolution", CVPR): only taps on the same contiguous run of
chart texels as the output texel contribute, and the result is divided by the
sum of the weights used, so a constant stays constant up to the chart border
and nothing outside the mask (background, or another chart across a gap of
one texel or more) leaks in. Texels outside the mask are copied unchanged.

Cost is proportional to sigma: this is the accurate, slow level.

Array layout of a block: the filter runs along axis 0 of ``x (N, L, C)``;
``L`` independent lines are processed together so the inner loop is
contiguous in memory.
"""

from __future__ import annotations

import numba
import numpy as np

from skinbake.diffusion.discrete_gaussian import SIGMA_SWITCH_TEXELS, TABLE_DT, TABLE_RADIUS

ROW_BLOCK = 16
COL_BLOCK = 32


@numba.njit(cache=True, nogil=True)
def half_kernel(t: float, truncate: float, table: np.ndarray, out: np.ndarray) -> int:
    """Fill ``out[0..R]`` with the unnormalised half kernel for variance ``t`` (texels^2); return R."""
    nmax = out.shape[0] - 1
    if t < SIGMA_SWITCH_TEXELS * SIGMA_SWITCH_TEXELS:
        # Lindeberg 1990 eq. (19), linearly interpolated in t (exact variance, unit sum).
        pos = t / TABLE_DT
        i = int(pos)
        f = pos - i
        r = min(TABLE_RADIUS, nmax)
        for k in range(r + 1):
            out[k] = (1.0 - f) * table[i, k] + f * table[i + 1, k]
        return r
    sigma = np.sqrt(t)
    r = min(int(np.ceil(truncate * sigma)), nmax)
    inv2t = 0.5 / t
    for k in range(r + 1):
        out[k] = np.exp(-k * k * inv2t)  # sampled Gaussian G(k) up to its constant
    return r


@numba.njit(cache=True, nogil=True)
def fir_value(x, m, n: int, l: int, c: int, w: np.ndarray, r: int) -> float:
    """Normalised convolution at texel ``(n, l)`` channel ``c`` over its contiguous chart run."""
    nn = x.shape[0]
    num = w[0] * x[n, l, c]
    den = w[0]
    for k in range(1, r + 1):
        j = n + k
        if j >= nn or not m[j, l]:
            break
        num += w[k] * x[j, l, c]
        den += w[k]
    for k in range(1, r + 1):
        j = n - k
        if j < 0 or not m[j, l]:
            break
        num += w[k] * x[j, l, c]
        den += w[k]
    return num / den


@numba.njit(cache=True, nogil=True)
def fir_block(x, m, sp, vary: int, sigma_mm, truncate: float, table, out) -> None:
    """One 1D FIR pass along axis 0 of a block.

    x : (N, L, C) float32 input; m : (N, L) bool chart mask; sp : (N, L) mm per
    texel along the axis (read at ``[0, 0]`` when ``vary == 0``); sigma_mm : (C,)
    float64; out : (N, L, C) float32 (must not alias ``x``).
    """
    nn, ll, cc = x.shape
    rmax = nn + TABLE_RADIUS + 1
    w = np.empty(rmax + 1, dtype=np.float64)
    if vary == 0:
        # One kernel per channel for the whole block.
        kern = np.zeros((cc, rmax + 1), dtype=np.float64)
        rad = np.zeros(cc, dtype=np.int64)
        s0 = sp[0, 0]
        for c in range(cc):
            st = sigma_mm[c] / s0 if s0 > 0.0 else np.inf
            st = min(st, 2.0 * nn + 1.0)
            rad[c] = half_kernel(st * st, truncate, table, kern[c])
        for n in range(nn):
            for l in range(ll):
                if not m[n, l]:
                    for c in range(cc):
                        out[n, l, c] = x[n, l, c]
                    continue
                for c in range(cc):
                    out[n, l, c] = fir_value(x, m, n, l, c, kern[c], rad[c])
        return
    for n in range(nn):
        for l in range(ll):
            if not m[n, l]:
                for c in range(cc):
                    out[n, l, c] = x[n, l, c]
                continue
            s = sp[n, l]
            for c in range(cc):
                st = sigma_mm[c] / s if s > 0.0 else np.inf
                st = min(st, 2.0 * nn + 1.0)
                r = half_kernel(st * st, truncate, table, w)
                out[n, l, c] = fir_value(x, m, n, l, c, w, r)


@numba.njit(cache=True, nogil=True, parallel=True)
def fir_rows(src, mask, sp, vary: int, sigma_mm, truncate: float, table, dst) -> None:
    """Horizontal pass (along axis 1 of (H, W, C)); row blocks are transposed in cache."""
    hh, ww, cc = src.shape
    nblocks = (hh + ROW_BLOCK - 1) // ROW_BLOCK
    for b in numba.prange(nblocks):
        y0 = b * ROW_BLOCK
        y1 = min(hh, y0 + ROW_BLOCK)
        ll = y1 - y0
        xb = np.empty((ww, ll, cc), dtype=np.float32)
        ob = np.empty((ww, ll, cc), dtype=np.float32)
        mb = np.empty((ww, ll), dtype=np.bool_)
        spb = np.empty((ww if vary else 1, ll if vary else 1), dtype=np.float32)
        for r in range(ll):
            for xx in range(ww):
                mb[xx, r] = mask[y0 + r, xx]
                for c in range(cc):
                    xb[xx, r, c] = src[y0 + r, xx, c]
        if vary:
            for r in range(ll):
                for xx in range(ww):
                    spb[xx, r] = sp[y0 + r, xx]
        else:
            spb[0, 0] = sp[0, 0]
        fir_block(xb, mb, spb, vary, sigma_mm, truncate, table, ob)
        for r in range(ll):
            for xx in range(ww):
                for c in range(cc):
                    dst[y0 + r, xx, c] = ob[xx, r, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def fir_cols(src, mask, sp, vary: int, sigma_mm, truncate: float, table, dst) -> None:
    """Vertical pass (along axis 0 of (H, W, C)) on column blocks, in place in memory order."""
    hh, ww, cc = src.shape
    nblocks = (ww + COL_BLOCK - 1) // COL_BLOCK
    for b in numba.prange(nblocks):
        x0 = b * COL_BLOCK
        x1 = min(ww, x0 + COL_BLOCK)
        spb = sp[:, x0:x1] if vary else sp[0:1, 0:1]
        fir_block(src[:, x0:x1, :], mask[:, x0:x1], spb, vary, sigma_mm, truncate, table, dst[:, x0:x1, :])
