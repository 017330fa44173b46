"""Recursive (IIR) Gaussian of Young and van Vliet, chart-aware and stretch-corrected.

Method: Young and van Vliet 1995, "Recursive implementation of the Gaussian
filter", Signal Processing 44(2), eqs. (9a, 9b): a third-order causal filter
followed by the same filter run backwards,

    u[n] = B x[n] - a1 u[n-1] - a2 u[n-2] - a3 u[n-3]          (9a)
    v[n] = B u[n] - a1 v[n+1] - a2 v[n+2] - a3 v[n+3]          (9b)

Cost per texel is constant, whatever sigma ("cost independent of sigma").

Coefficients: the pole design of van Vliet, Young and Verbeek 1998,
"Recursive Gaussian derivative filters", ICPR, table 1 (third order:
``d = 1.41650 +- 1.00829 i, 1.86543``), each pole scaled as ``d^(1/q)``
with ``q`` solved so that the filter's variance is exactly ``sigma^2``
(the variance of the forward-backward cascade is ``sum_k 2 d_k / (d_k - 1)^2``;
Getreuer 2013, "A survey of Gaussian convolution algorithms", IPOL 3,
section 5.2). The coefficients are tabulated against log(sigma) and
interpolated per texel, so the local sigma of a stretch-corrected blur costs
a table lookup.

Boundaries: Triggs and Sdika 2006, "Boundary conditions for Young-van Vliet
recursive filtering", IEEE TSP 54(6), eq. (3)/(15): the backward filter's
initial state at the end of a run follows from the last three forward
outputs through a 3x3 matrix M, so the zero extension beyond a run's end is
exact instead of truncated.

Chart safety: each contiguous run of chart texels along the line is filtered
on its own (state reset to zero at every texel outside the mask, i.e. zero
extension), and the same recursion applied to the run's indicator gives the
denominator of a normalised convolution (Knutsson and Westin 1993): a
constant stays constant up to the border and nothing outside the run leaks
in.

Stretch: the local width ``sigma_mm / spacing_mm[n]`` sets the coefficients
at texel ``n`` in both directions (spatially varying recursive filtering).

Small sigma: below :data:`SIGMA_SWITCH_TEXELS` a third-order recursion is a
poor Gaussian; those texels take the discrete Gaussian FIR
(:mod:`skinbake.diffusion.fir_truncated`) instead, which is exact in variance
down to sigma = 0.
"""

from __future__ import annotations

import numba
import numpy as np

from skinbake.diffusion.discrete_gaussian import SIGMA_SWITCH_TEXELS, TABLE_RADIUS
from skinbake.diffusion.fir_truncated import COL_BLOCK, ROW_BLOCK, fir_value, half_kernel

#: Optimised unscaled poles (for q = 1) of order K = 3, 4, 5: van Vliet, Young and
#: Verbeek 1998, table 1, as tabulated in Getreuer 2013 (``gaussian_conv_vyv.c``).
POLES_VYV: dict[int, np.ndarray] = {
    3: np.array([1.41650 + 1.00829j, 1.41650 - 1.00829j, 1.86543 + 0.0j]),
    4: np.array([1.13228 + 1.28114j, 1.13228 - 1.28114j, 1.78534 + 0.46763j, 1.78534 - 0.46763j]),
    5: np.array([0.86430 + 1.45389j, 0.86430 - 1.45389j, 1.61433 + 0.83134j, 1.61433 - 0.83134j,
                 1.87504 + 0.0j]),
}

#: Range and resolution of the coefficient tables (sigma in texels).
TABLE_SIGMA_LO = 1.0
TABLE_SIGMA_HI = 65536.0
TABLE_SIZE = 2048
MAX_ORDER = 5


def vyv_variance(q: np.ndarray, order: int = 3) -> np.ndarray:
    """Variance (texels^2) of the forward-backward filter with poles ``d^(1/q)``.

    Getreuer 2013 sec. 5.2: ``sum_k 2 d_k / (d_k - 1)^2`` for the scaled poles.
    """
    d = POLES_VYV[order][None, :] ** (1.0 / np.asarray(q, dtype=np.float64)[:, None])
    return np.real(np.sum(2.0 * d / (d - 1.0) ** 2, axis=1))


def vyv_coefficients(sigma: np.ndarray, order: int = 3) -> np.ndarray:
    """Filter rows for each sigma (texels, > 0): float64 (n, 1 + K + K*K).

    Row layout: ``B, a1..aK`` of eq. (9) with
    ``1 + a1 z^-1 + ... + aK z^-K = prod_k (1 - p_k z^-1)``, ``p_k = d_k^(-1/q)``
    (z-plane poles, |p| < 1) and ``B = prod_k (1 - p_k)`` (unit gain at DC), ``q``
    found by bisection on log q so that :func:`vyv_variance` equals sigma^2; then
    the K x K right-boundary matrix ``M`` (row-major) with
    ``(v[e], .., v[e+K-1]) = M (u[e], u[e-1], .., u[e-K+1])`` for a run ending at
    ``e`` and zero input beyond it. ``M`` generalises Triggs and Sdika 2006 eq. (3)
    to any order: beyond ``e`` the forward output is the homogeneous solution
    ``u[e+j] = sum_k c_k p_k^j`` (``c = V^-1 u``, ``V[m, k] = p_k^-m``), and the
    backward filter maps each decaying mode ``p_k^j`` to
    ``B / prod_i (1 - p_i p_k) p_k^j``.
    """
    sigma = np.asarray(sigma, dtype=np.float64).reshape(-1)
    poles = POLES_VYV[order]
    kk = len(poles)
    target = sigma**2
    lo = np.full_like(sigma, -8.0)
    hi = np.full_like(sigma, 14.0)
    for _ in range(80):  # variance grows monotonically with q
        mid = 0.5 * (lo + hi)
        big = vyv_variance(np.exp(mid), order) > target
        hi = np.where(big, mid, hi)
        lo = np.where(big, lo, mid)
    q = np.exp(0.5 * (lo + hi))
    out = np.zeros((len(sigma), 1 + kk + kk * kk), dtype=np.float64)
    j = np.arange(kk)
    for i in range(len(sigma)):
        p = 1.0 / poles ** (1.0 / q[i])
        poly = np.real(np.poly(p))  # [1, a1, .., aK]
        b = np.real(np.prod(1.0 - p))
        out[i, 0] = b
        out[i, 1 : 1 + kk] = poly[1:]
        vander = p[None, :] ** (-j[:, None])  # V[m, k] = p_k^-m
        gamma = b / np.prod(1.0 - p[:, None] * p[None, :], axis=0)
        prop = p[None, :] ** j[:, None]  # P[j, k] = p_k^j
        mat = prop @ np.diag(gamma) @ np.linalg.inv(vander)
        out[i, 1 + kk :] = np.real(mat).reshape(-1)
    return out


_TABLES: dict[int, np.ndarray] = {}


def coefficient_table(order: int = 3) -> np.ndarray:
    """Rows of :func:`vyv_coefficients` at log-spaced sigmas, TABLE_SIGMA_LO..TABLE_SIGMA_HI."""
    if order not in POLES_VYV:
        from skinbake.errors import ParameterError

        raise ParameterError(f"recursive Gaussian order must be one of 3, 4, 5; got {order!r}")
    if order not in _TABLES:
        sig = np.exp(np.linspace(np.log(TABLE_SIGMA_LO), np.log(TABLE_SIGMA_HI), TABLE_SIZE))
        _TABLES[order] = vyv_coefficients(sig, order)
    return _TABLES[order]


@numba.njit(cache=True, nogil=True, inline="always")
def _lookup(sigma: float, coef, out) -> None:
    """Coefficient row for ``sigma`` (texels), linear in log(sigma) between table rows."""
    s = min(max(sigma, TABLE_SIGMA_LO), TABLE_SIGMA_HI)
    pos = (np.log(s) - np.log(TABLE_SIGMA_LO)) * ((TABLE_SIZE - 1) / (np.log(TABLE_SIGMA_HI) - np.log(TABLE_SIGMA_LO)))
    i = min(int(pos), TABLE_SIZE - 2)
    f = pos - i
    for k in range(coef.shape[1]):
        out[k] = (1.0 - f) * coef[i, k] + f * coef[i + 1, k]


@numba.njit(cache=True, nogil=True)
def iir_block(x, m, sp, vary: int, sigma_mm, coef, table, out) -> None:
    """One 1D recursive pass along axis 0 of a block (layout as :func:`fir_truncated.fir_block`).

    x : (N, L, C) float32; m : (N, L) bool; sp : (N, L) float32 mm per texel
    (``[0, 0]`` only when ``vary == 0``); sigma_mm : (C,) float64;
    coef : :func:`coefficient_table` of order K; table : discrete Gaussian table;
    out : (N, L, C) float32, not aliasing ``x``.
    """
    nn, ll, cc = x.shape
    ncoef = coef.shape[1]
    kk = 3 if ncoef == 13 else (4 if ncoef == 21 else 5)
    # Channels with the same sigma share one denominator lane (lane cc).
    same = True
    for c in range(1, cc):
        if sigma_mm[c] != sigma_mm[0]:
            same = False
    cd = 1 if same else cc
    nl = cc + cd  # lanes: numerators then denominators
    fw = np.empty((nn, ll, cd), dtype=np.float32)  # forward denominators
    st = np.zeros((ll, nl, MAX_ORDER), dtype=np.float64)  # history y[n-1], .., y[n-K]
    co = np.empty((nl, ncoef), dtype=np.float64)
    tmp = np.empty(ncoef, dtype=np.float64)
    uu = np.empty(MAX_ORDER, dtype=np.float64)
    w = np.empty(TABLE_RADIUS + 2, dtype=np.float64)
    capped = 2.0 * nn + 1.0
    if vary == 0:
        s0 = sp[0, 0]
        for c in range(nl):
            ch = c if c < cc else (0 if same else c - cc)
            sg = min(sigma_mm[ch] / s0 if s0 > 0.0 else np.inf, capped)
            _lookup(sg, coef, tmp)
            for k in range(ncoef):
                co[c, k] = tmp[k]
    for sweep in range(2):
        backward = sweep == 1
        for i in range(nn):
            n = nn - 1 - i if backward else i
            for l in range(ll):
                if not m[n, l]:
                    for c in range(cc):
                        out[n, l, c] = x[n, l, c] if backward else 0.0
                    for c in range(nl):
                        for k in range(kk):
                            st[l, c, k] = 0.0
                    continue
                s = sp[n, l] if vary else sp[0, 0]
                if vary:
                    for c in range(nl):
                        ch = c if c < cc else (0 if same else c - cc)
                        if ch == 0 or not same:
                            sg = min(sigma_mm[ch] / s if s > 0.0 else np.inf, capped)
                            _lookup(sg, coef, tmp)
                        for k in range(ncoef):
                            co[c, k] = tmp[k]
                run_end = backward and (n == nn - 1 or not m[n + 1, l])
                for c in range(nl):
                    # input of this lane: image (forward), forward output (backward)
                    if c < cc:
                        xin = out[n, l, c] if backward else x[n, l, c]
                    else:
                        xin = fw[n, l, c - cc] if backward else 1.0
                    if run_end:
                        # right boundary: (v[e], .., v[e+K-1]) = M (u[e], .., u[e-K+1])
                        okp = True
                        for k in range(kk):
                            j = n - k
                            okp = okp and j >= 0 and m[j, l]
                            if okp:
                                uu[k] = (out[j, l, c] if c < cc else fw[j, l, c - cc])
                            else:
                                uu[k] = 0.0
                        for r in range(kk):
                            acc = 0.0
                            for k in range(kk):
                                acc += co[c, 1 + kk + r * kk + k] * uu[k]
                            st[l, c, r] = acc
                        y = st[l, c, 0]
                    else:
                        # eq. (9a) / (9b)
                        y = co[c, 0] * xin
                        for k in range(kk):
                            y -= co[c, 1 + k] * st[l, c, k]
                        for k in range(kk - 1, 0, -1):
                            st[l, c, k] = st[l, c, k - 1]
                        st[l, c, 0] = y
                    if not backward:
                        if c < cc:
                            out[n, l, c] = y
                        else:
                            fw[n, l, c - cc] = y
                if backward:
                    for c in range(cc):
                        dval = st[l, cc + (0 if same else c), 0]
                        sg = sigma_mm[c] / s if s > 0.0 else np.inf
                        if sg < SIGMA_SWITCH_TEXELS:
                            r = half_kernel(sg * sg, 4.0, table, w)
                            out[n, l, c] = fir_value(x, m, n, l, c, w, r)
                        elif dval > 1e-30:
                            out[n, l, c] = st[l, c, 0] / dval
                        else:
                            out[n, l, c] = x[n, l, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def iir_rows(src, mask, sp, vary: int, sigma_mm, coef, table, dst) -> None:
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
        iir_block(xb, mb, spb, vary, sigma_mm, coef, table, ob)
        for r in range(ll):
            for xx in range(ww):
                for c in range(cc):
                    dst[y0 + r, xx, c] = ob[xx, r, c]


@numba.njit(cache=True, nogil=True, parallel=True)
def iir_cols(src, mask, sp, vary: int, sigma_mm, coef, table, dst) -> None:
    """Vertical pass (along axis 0 of (H, W, C)) on column blocks."""
    hh, ww, cc = src.shape
    nblocks = (ww + COL_BLOCK - 1) // COL_BLOCK
    for b in numba.prange(nblocks):
        x0 = b * COL_BLOCK
        x1 = min(ww, x0 + COL_BLOCK)
        spb = sp[:, x0:x1] if vary else sp[0:1, 0:1]
        iir_block(src[:, x0:x1, :], mask[:, x0:x1], spb, vary, sigma_mm, coef, table, dst[:, x0:x1, :])
