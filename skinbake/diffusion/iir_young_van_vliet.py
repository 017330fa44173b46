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
from skinbake.diffusion.fir_truncated import fir_value, half_kernel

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
    ``(v[e+1], .., v[e+K]) = M (u[e], u[e-1], .., u[e-K+1])`` for a run ending at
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
        prop = p[None, :] ** (j[:, None] + 1)  # P[j, k] = p_k^(j+1)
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


_LOG_LO = float(np.log(TABLE_SIGMA_LO))
_POS_SCALE = float((TABLE_SIZE - 1) / (np.log(TABLE_SIGMA_HI) - np.log(TABLE_SIGMA_LO)))


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _position(log_sigma: float):
    """Table row and fraction for log(sigma texels), clamped to the table (linear in log sigma)."""
    pos = (log_sigma - _LOG_LO) * _POS_SCALE
    if not pos > 0.0:  # also NaN (no usable width): the narrowest row
        pos = 0.0
    if pos > TABLE_SIZE - 1.000001:
        pos = TABLE_SIZE - 1.000001
    i = int(pos)
    return i, pos - i


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lerp(coef, i: int, f: float, q: int) -> float:
    return (1.0 - f) * coef[i, q] + f * coef[i + 1, q]


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step3(src, srow: int, dst, n: int, st, cf, i: int) -> None:
    """One step of eq. (9a)/(9b), order 3, for every lane of a row (ring buffer slot i % 3).

    Reads ``src[srow]``, writes ``dst[n]`` and the newest state.
    """
    s1 = st[(i + 2) % 3]
    s2 = st[(i + 1) % 3]
    s3 = st[i % 3]
    for j in range(dst.shape[1]):
        y = cf[0, j] * src[srow, j] - cf[1, j] * s1[j] - cf[2, j] * s2[j] - cf[3, j] * s3[j]
        s3[j] = y
        dst[n, j] = y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step5(src, srow: int, dst, n: int, st, cf, i: int) -> None:
    """One step of eq. (9a)/(9b), order 5 (ring buffer slot i % 5)."""
    s1 = st[(i + 4) % 5]
    s2 = st[(i + 3) % 5]
    s3 = st[(i + 2) % 5]
    s4 = st[(i + 1) % 5]
    s5 = st[i % 5]
    for j in range(dst.shape[1]):
        y = (cf[0, j] * src[srow, j] - cf[1, j] * s1[j] - cf[2, j] * s2[j] - cf[3, j] * s3[j]
             - cf[4, j] * s4[j] - cf[5, j] * s5[j])
        s5[j] = y
        dst[n, j] = y


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _step(kk: int, src, srow: int, dst, n: int, st, cf, i: int) -> None:
    if kk == 3:
        _step3(src, srow, dst, n, st, cf, i)
    else:
        _step5(src, srow, dst, n, st, cf, i)


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step3_scaled(src, srow: int, dst, n: int, st, cf, i: int, scale) -> None:
    """:func:`_step3` writing ``y * scale[j]`` (the normalisation) while the state keeps ``y``."""
    s1 = st[(i + 2) % 3]
    s2 = st[(i + 1) % 3]
    s3 = st[i % 3]
    for j in range(dst.shape[1]):
        y = cf[0, j] * src[srow, j] - cf[1, j] * s1[j] - cf[2, j] * s2[j] - cf[3, j] * s3[j]
        s3[j] = y
        dst[n, j] = y * scale[j]


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step5_scaled(src, srow: int, dst, n: int, st, cf, i: int, scale) -> None:
    """:func:`_step5` writing ``y * scale[j]``."""
    s1 = st[(i + 4) % 5]
    s2 = st[(i + 3) % 5]
    s3 = st[(i + 2) % 5]
    s4 = st[(i + 1) % 5]
    s5 = st[i % 5]
    for j in range(dst.shape[1]):
        y = (cf[0, j] * src[srow, j] - cf[1, j] * s1[j] - cf[2, j] * s2[j] - cf[3, j] * s3[j]
             - cf[4, j] * s4[j] - cf[5, j] * s5[j])
        s5[j] = y
        dst[n, j] = y * scale[j]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def iir_block(x, m, cc: int, full: bool, vary: int, lsp, lsig, coef, table, out) -> None:
    """One 1D recursive pass along axis 0 of a block (layout as :func:`fir_truncated.fir_block`).

    x : (N, J) float32; m : (N, L) bool; full : the whole block is inside the
    mask; lsp : (N, L) log(mm per texel) (``[0, 0]`` only when ``vary == 0``);
    lsig : (C,) log(sigma_mm); coef : :func:`coefficient_table` of order 3 or 5;
    table : discrete Gaussian table; out : (N, J) float32, not aliasing ``x``.

    Lanes: numerators ``j = l C + c``; denominators (the same recursion on the
    run's indicator) one per line, or one per channel when the channels'
    sigmas differ; a uniform block inside the mask needs a single line of them.
    """
    nn, jj = x.shape
    ll = jj // cc
    ncoef = coef.shape[1]
    kk = 3 if ncoef == 13 else 5
    log_cap = np.log(2.0 * nn + 1.0)
    log_switch = np.log(SIGMA_SWITCH_TEXELS)
    same = True
    for c in range(1, cc):
        if lsig[c] != lsig[0]:
            same = False
    cd = 1 if same else cc
    one_line = full and not vary  # every line has the same denominator
    nlines_d = 1 if one_line else ll
    jd = nlines_d * cd
    cf = np.empty((kk + 1, jj), dtype=np.float64)
    cfd = np.empty((kk + 1, jd), dtype=np.float64)
    st = np.zeros((kk, jj), dtype=np.float64)
    sd = np.zeros((kk, jd), dtype=np.float64)
    ones = np.ones((1, jd), dtype=np.float32)
    den = np.empty((nn, jd), dtype=np.float32)
    dinv = np.empty(jd, dtype=np.float64)
    scale = np.empty(jj, dtype=np.float64)
    mat = np.empty((cc, kk * kk), dtype=np.float64)  # right-boundary matrix per channel
    lsc = np.empty(cc, dtype=np.float64)  # log local sigma per channel (uniform case)
    wk = np.zeros((cc, TABLE_RADIUS + 2), dtype=np.float64)
    rk = np.zeros(cc, dtype=np.int64)
    small = np.zeros(cc, dtype=np.bool_)
    w = np.empty(TABLE_RADIUS + 2, dtype=np.float64)
    if not vary:
        for c in range(cc):
            e = min(lsig[c] - lsp[0, 0], log_cap)
            lsc[c] = e
            if not e >= log_switch:  # small sigma (or none): exact discrete Gaussian FIR
                small[c] = True
                sg = np.exp(e) if e == e else 0.0
                rk[c] = half_kernel(sg * sg, 4.0, table, wk[c])
            i0, f0 = _position(e)
            for q in range(kk + 1):
                v = _lerp(coef, i0, f0, q)
                for l in range(ll):
                    cf[q, l * cc + c] = v
                if c < cd:
                    for l in range(nlines_d):
                        cfd[q, l * cd + c] = v
            for q in range(kk * kk):
                mat[c, q] = _lerp(coef, i0, f0, 1 + kk + q)
    # per-texel fix-ups: small-sigma FIR texels (anywhere when the stretch varies)
    fixups = vary != 0 or small.any()
    for sweep in range(2):
        backward = sweep == 1
        st[:, :] = 0.0
        sd[:, :] = 0.0
        for i in range(nn):
            n = nn - 1 - i if backward else i
            if vary:
                # eq. (9) coefficients at the local sigma_mm / spacing of each line
                for l in range(ll):
                    for c in range(cd):
                        e = min(lsig[c] - lsp[n, l], log_cap)
                        i0, f0 = _position(e)
                        for q in range(kk + 1):
                            v = _lerp(coef, i0, f0, q)
                            cfd[q, l * cd + c] = v
                            if same:
                                for c2 in range(cc):
                                    cf[q, l * cc + c2] = v
                            else:
                                cf[q, l * cc + c] = v
            # Does this row need per-line work (texels outside the mask, run ends)?
            clean = True
            if not full:
                for l in range(ll):
                    if not m[n, l]:
                        clean = False
                        break
            if backward and clean:
                if n == nn - 1:
                    clean = False
                elif not full:
                    for l in range(ll):
                        if not m[n + 1, l]:
                            clean = False
                            break
            if not clean:
                # Lanes outside the mask restart from zero; at a run end e the
                # backward history is the exact zero-extension state
                # (v[e+1], .., v[e+K]) = M (u[e], .., u[e-K+1]) (Triggs and Sdika 2006).
                for l in range(ll):
                    if not (full or m[n, l]):
                        for q in range(kk):
                            for c in range(cc):
                                st[q, l * cc + c] = 0.0
                            for c in range(cd):
                                sd[q, l * cd + c] = 0.0
                        continue
                    if not (backward and (n == nn - 1 or not m[n + 1, l])):
                        continue
                    for lane in range(cc + cd):
                        isd = lane >= cc
                        if isd and one_line and l > 0:
                            continue
                        c = lane - cc if isd else lane
                        j = l * cd + c if isd else l * cc + c
                        ch = c if (isd and not same) or not isd else 0
                        if vary:
                            i0, f0 = _position(min(lsig[ch] - lsp[n, l], log_cap))
                        for r in range(kk):
                            acc = 0.0
                            ok = True
                            for q in range(kk):
                                p = n - q
                                ok = ok and p >= 0 and (full or m[p, l])
                                if ok:
                                    mq = _lerp(coef, i0, f0, 1 + kk + r * kk + q) if vary else mat[ch, r * kk + q]
                                    acc += mq * (den[p, j] if isd else out[p, j])
                            # v[n + 1 + r] is the history read as k = r + 1 at this step
                            slot = (i + kk - 1 - r) % kk
                            if isd:
                                sd[slot, j] = acc
                            else:
                                st[slot, j] = acc
            if backward:
                _step(kk, den, n, den, n, sd, cfd, i)
                # normalised convolution: numerator * (1 / denominator), fused in the step
                for j in range(jd):
                    d = den[n, j]
                    dinv[j] = 1.0 / d if d > 1e-30 else 0.0
                if one_line and same:
                    scale[:] = dinv[0]
                elif same:
                    for l in range(ll):
                        for c in range(cc):
                            scale[l * cc + c] = dinv[l]
                else:
                    for l in range(ll):
                        base = 0 if one_line else l * cc
                        for c in range(cc):
                            scale[l * cc + c] = dinv[base + c]
                if kk == 3:
                    _step3_scaled(out, n, out, n, st, cf, i, scale)
                else:
                    _step5_scaled(out, n, out, n, st, cf, i, scale)
            else:
                _step(kk, x, n, out, n, st, cf, i)
                _step(kk, ones, 0, den, n, sd, cfd, i)
            if clean and not fixups:
                continue
            for l in range(ll):
                if not (full or m[n, l]):
                    for c in range(cc):
                        out[n, l * cc + c] = x[n, l * cc + c] if backward else 0.0
                        st[i % kk, l * cc + c] = 0.0
                    for c in range(cd):
                        if not one_line:
                            den[n, l * cd + c] = 0.0
                            sd[i % kk, l * cd + c] = 0.0
                    continue
                if not backward:
                    continue
                base = 0 if one_line else l * cd
                for c in range(cc):
                    j = l * cc + c
                    if vary:
                        e = lsig[c] - lsp[n, l]
                        if not e >= log_switch:
                            sg = np.exp(e) if e == e else 0.0
                            r = half_kernel(sg * sg, 4.0, table, w)
                            out[n, j] = fir_value(x, m, cc, n, l, c, w, r)
                            continue
                    elif small[c]:
                        out[n, j] = fir_value(x, m, cc, n, l, c, wk[c], rk[c])
                        continue
                    if not (den[n, base + (0 if same else c)] > 1e-30):
                        out[n, j] = x[n, j]
