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

Cost is proportional to sigma: this is the accurate, slow level (and the
exact small-sigma path of the recursive filter).

Block layout (see :mod:`skinbake.diffusion.separable`): the filter runs along
axis 0 of ``x (N, J)`` where lane ``j = c L + l`` is channel ``c`` of line
``l`` (channel-planar, so a loop over lines is contiguous); ``m (N, L)`` is
the mask of the ``L = J / C`` lines.
"""

from __future__ import annotations

import numba
import numpy as np

from skinbake.diffusion.discrete_gaussian import SIGMA_SWITCH_TEXELS, TABLE_DT, TABLE_RADIUS

#: Relative weight below which discrete-Gaussian taps are dropped.
TAIL_EPS = 1e-9


@numba.njit(cache=True, nogil=True, error_model="numpy")
def half_kernel(t: float, truncate: float, table: np.ndarray, out: np.ndarray) -> int:
    """Fill ``out[0..R]`` with the unnormalised half kernel for variance ``t`` (texels^2); return R."""
    nmax = out.shape[0] - 1
    if t < SIGMA_SWITCH_TEXELS * SIGMA_SWITCH_TEXELS:
        # Lindeberg 1990 eq. (19), linearly interpolated in t (exact variance, unit sum).
        pos = t / TABLE_DT
        i = int(pos)
        f = pos - i
        r = 0
        for k in range(min(TABLE_RADIUS, nmax) + 1):
            out[k] = (1.0 - f) * table[i, k] + f * table[i + 1, k]
            if out[k] > TAIL_EPS * out[0]:
                r = k
        return r
    sigma = np.sqrt(t)
    r = min(int(np.ceil(truncate * sigma)), nmax)
    inv2t = 0.5 / t
    for k in range(r + 1):
        out[k] = np.exp(-k * k * inv2t)  # sampled Gaussian G(k) up to its constant
    return r


@numba.njit(cache=True, nogil=True, error_model="numpy")
def fir_value(x, m, cc: int, n: int, l: int, c: int, w: np.ndarray, r: int) -> float:
    """Normalised convolution at texel ``(n, l)`` channel ``c`` over its contiguous chart run."""
    nn = x.shape[0]
    j = c * (x.shape[1] // cc) + l
    num = w[0] * x[n, j]
    den = w[0]
    for k in range(1, r + 1):
        q = n + k
        if q >= nn or not m[q, l]:
            break
        num += w[k] * x[q, j]
        den += w[k]
    for k in range(1, r + 1):
        q = n - k
        if q < 0 or not m[q, l]:
            break
        num += w[k] * x[q, j]
        den += w[k]
    return num / den


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def local_sigma(lsig: float, lsp: float, cap: float) -> float:
    """sigma_mm / spacing from their logs, in [0, cap] texels."""
    e = lsig - lsp
    if e != e:  # -inf - -inf or inf - inf: no usable width
        return 0.0
    if e > np.log(cap):
        return cap
    return np.exp(e)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def fir_block(x, m, cc: int, full: bool, vary: int, lsp, lsig, truncate: float, table, out) -> None:
    """One 1D FIR pass along axis 0 of a block.

    x : (N, J) float32 input; m : (N, L) bool chart mask; full : every texel of
    the block is inside the mask; lsp : (N, L) log(mm per texel) along the axis
    (``[0, 0]`` only when ``vary == 0``); lsig : (C,) log(sigma_mm); out :
    (N, J) float32, not aliasing ``x``.
    """
    nn, jj = x.shape
    ll = jj // cc
    cap = 2.0 * nn + 1.0
    w = np.empty(nn + TABLE_RADIUS + 2, dtype=np.float64)
    if vary:
        for n in range(nn):
            for l in range(ll):
                if not m[n, l]:
                    for c in range(cc):
                        out[n, c * ll + l] = x[n, c * ll + l]
                    continue
                r = 0
                for c in range(cc):
                    if c == 0 or lsig[c] != lsig[c - 1]:  # channels of one sigma share the kernel
                        st = local_sigma(lsig[c], lsp[n, l], cap)
                        r = half_kernel(st * st, truncate, table, w)
                    out[n, c * ll + l] = fir_value(x, m, cc, n, l, c, w, r)
        return
    # Uniform: one kernel per channel, expanded to lanes, applied with a
    # vectorisable symmetric sum wherever the whole window lies in the run.
    rad = np.zeros(cc, dtype=np.int64)
    kern = np.zeros((cc, nn + TABLE_RADIUS + 2), dtype=np.float64)
    for c in range(cc):
        st = local_sigma(lsig[c], lsp[0, 0], cap)
        rad[c] = half_kernel(st * st, truncate, table, kern[c])
    rmax = rad.max()
    kl = np.zeros((rmax + 1, jj), dtype=np.float64)
    for j in range(jj):
        c = j // ll
        tot = kern[c, 0]
        for k in range(1, rad[c] + 1):
            tot += 2.0 * kern[c, k]
        for k in range(rad[c] + 1):
            kl[k, j] = kern[c, k] / tot
    # run extent: texels of the same run above (up) and below (down) each texel
    up = np.zeros((nn, ll), dtype=np.int32)
    down = np.zeros((nn, ll), dtype=np.int32)
    if not full:
        for l in range(ll):
            for n in range(1, nn):
                if m[n, l] and m[n - 1, l]:
                    up[n, l] = up[n - 1, l] + 1
            for n in range(nn - 2, -1, -1):
                if m[n, l] and m[n + 1, l]:
                    down[n, l] = down[n + 1, l] + 1
    acc = np.empty(jj, dtype=np.float64)
    for n in range(nn):
        interior = n >= rmax and n + rmax < nn
        if interior:
            for j in range(jj):
                acc[j] = kl[0, j] * x[n, j]
            for k in range(1, rmax + 1):
                for j in range(jj):
                    acc[j] += kl[k, j] * (x[n + k, j] + x[n - k, j])
            for j in range(jj):
                out[n, j] = acc[j]
        for l in range(ll):
            if full:
                if interior:
                    continue
            elif not m[n, l]:
                for c in range(cc):
                    out[n, c * ll + l] = x[n, c * ll + l]
                continue
            elif interior and up[n, l] >= rmax and down[n, l] >= rmax:
                continue
            for c in range(cc):
                out[n, c * ll + l] = fir_value(x, m, cc, n, l, c, kern[c], rad[c])
