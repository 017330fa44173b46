"""Recursive (IIR) Gaussian of Young and van Vliet, chart-aware and stretch-corrected.

Method: Young and van Vliet 1995, "Recursive implementation of the Gaussian
filter", Signal Processing 44(2), eqs. (9a, 9b): a causal all-pole filter of
order K followed by the same filter run backwards,

    u[n] = B x[n] - a1 u[n-1] - .. - aK u[n-K]          (9a)
    v[n] = B u[n] - a1 v[n+1] - .. - aK v[n+K]          (9b)

Cost per texel is constant, whatever sigma ("cost independent of sigma").

Coefficients: the pole design of van Vliet, Young and Verbeek 1998,
"Recursive Gaussian derivative filters", ICPR, table 1 (order 3:
``d = 1.41650 +- 1.00829 i, 1.86543``; orders 4 and 5 as tabulated by
Getreuer), each pole scaled as ``d^(1/q)`` with ``q`` solved so that the
filter's variance is exactly ``sigma^2`` (the variance of the
forward-backward cascade is ``sum_k 2 d_k / (d_k - 1)^2``; Getreuer 2013,
"A survey of Gaussian convolution algorithms", IPOL 3, section 5.2).

Form: eq. (9) is evaluated in parallel (partial-fraction) form, K
first-order complex sections ``s_k[n] = r_k x[n] + p_k s_k[n-1]`` summed
(:func:`vyv_sections`). It is the same filter; unlike the direct form it
stays bounded when the coefficients change from texel to texel (a stretch
map is piecewise constant per triangle, with jumps at edges and 0 or inf at
degenerate ones), where the direct form of eq. (9) overshoots by orders of
magnitude. The sections are tabulated against log(sigma) and interpolated
per texel, so a stretch-corrected blur costs a table lookup per texel.

Boundaries: Triggs and Sdika 2006, "Boundary conditions for Young-van Vliet
recursive filtering", IEEE TSP 54(6), eq. (3): the backward filter's start at
the end of a run follows from the forward state, so the zero extension beyond
a run's end is exact instead of truncated; in parallel form the relation is
closed (:func:`_run_end_state`) and evaluated in float64 from the forward
states.

Chart safety: each contiguous run of chart texels along the line is filtered
on its own (state reset to zero at every texel outside the mask, i.e. zero
extension), and the same recursion applied to the run's indicator gives the
denominator of a normalised convolution (Knutsson and Westin 1993): a
constant stays constant up to the border and nothing outside the run leaks
in.

Stretch: the local width ``sigma_mm / spacing_mm[n]`` sets the sections at
texel ``n`` in both directions (spatially varying recursive filtering).

Small sigma: below :data:`SIGMA_SWITCH_TEXELS` a low-order recursion is a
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
TABLE_SIZE = 8192


def vyv_variance(q: np.ndarray, order: int = 3) -> np.ndarray:
    """Variance (texels^2) of the forward-backward filter with poles ``d^(1/q)``.

    Getreuer 2013 sec. 5.2: ``sum_k 2 d_k / (d_k - 1)^2`` for the scaled poles.
    """
    d = POLES_VYV[order][None, :] ** (1.0 / np.asarray(q, dtype=np.float64)[:, None])
    return np.real(np.sum(2.0 * d / (d - 1.0) ** 2, axis=1))


def vyv_poles(sigma: np.ndarray, order: int = 3) -> np.ndarray:
    """(n, K) complex z-plane poles ``p_k = d_k^(-1/q)`` with ``q`` such that the variance is sigma^2.

    ``q`` is found by bisection on log q (:func:`vyv_variance` grows monotonically with q).
    """
    sigma = np.asarray(sigma, dtype=np.float64).reshape(-1)
    target = sigma**2
    lo = np.full_like(sigma, -8.0)
    hi = np.full_like(sigma, 14.0)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        big = vyv_variance(np.exp(mid), order) > target
        hi = np.where(big, mid, hi)
        lo = np.where(big, lo, mid)
    q = np.exp(0.5 * (lo + hi))
    return 1.0 / POLES_VYV[order][None, :] ** (1.0 / q[:, None])


def vyv_sections(sigma: np.ndarray, order: int = 3) -> np.ndarray:
    """Parallel-form coefficients for each sigma (texels): float64 (n, S, 4) rows ``(Re p, Im p, Re r, Im r)``.

    The causal filter of eq. (9a), ``B / prod_k (1 - p_k z^-1)`` with
    ``B = prod_k (1 - p_k)`` (unit gain at DC), is expanded in partial fractions
    ``sum_k r_k / (1 - p_k z^-1)``, ``r_k = B / prod_(j != k) (1 - p_j / p_k)``: K
    first-order sections ``s_k[n] = r_k x[n] + p_k s_k[n-1]``, output
    ``sum_k s_k[n]``. Complex-conjugate pairs give conjugate states, so one
    section per pair is kept (its real part counted twice, see
    :func:`section_multiplicity`); the S sections are the pairs (Im p > 0) then
    the real poles. The parallel form is used because it stays bounded when
    the coefficients change from texel to texel (a stretch map is piecewise
    constant per triangle), which the direct form of eq. (9) does not.
    """
    p = vyv_poles(sigma, order)  # (n, K)
    kk = p.shape[1]
    b = np.prod(1.0 - p, axis=1)
    ratio = p[:, :, None] / p[:, None, :]  # [n, j, k] = p_j / p_k
    fac = np.where(np.eye(kk, dtype=bool)[None], 1.0, 1.0 - ratio)
    r = b[:, None] / np.prod(fac, axis=1)  # r_k = B / prod_(j != k) (1 - p_j / p_k)
    d = POLES_VYV[order]
    keep = [k for k in range(kk) if d[k].imag > 0] + [k for k in range(kk) if d[k].imag == 0]
    pk = p[:, keep]
    rk = r[:, keep]
    cplx = np.array([d[k].imag > 0 for k in keep])
    out = np.stack([pk.real, np.where(cplx, pk.imag, 0.0), rk.real, np.where(cplx, rk.imag, 0.0)], axis=2)
    return np.ascontiguousarray(out, dtype=np.float64)


def section_multiplicity(order: int) -> np.ndarray:
    """(S,) 2 for a section standing for a conjugate pair, 1 for a real pole."""
    d = POLES_VYV[order]
    pairs = int(np.sum(d.imag > 0))
    return np.array([2.0] * pairs + [1.0] * (len(d) - 2 * pairs))


_TABLES: dict[int, np.ndarray] = {}


def coefficient_table(order: int = 3) -> np.ndarray:
    """(TABLE_SIZE, S, 4) :func:`vyv_sections` at log-spaced sigmas, TABLE_SIGMA_LO..TABLE_SIGMA_HI."""
    if order not in POLES_VYV:
        from skinbake.errors import ParameterError

        raise ParameterError(f"recursive Gaussian order must be one of 3, 4, 5; got {order!r}")
    if order not in _TABLES:
        sig = np.exp(np.linspace(np.log(TABLE_SIGMA_LO), np.log(TABLE_SIGMA_HI), TABLE_SIZE))
        _TABLES[order] = np.ascontiguousarray(vyv_sections(sig, order))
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
def _lerp(coef, i: int, f: float, sec: int, q: int) -> float:
    return (1.0 - f) * coef[i, sec, q] + f * coef[i + 1, sec, q]


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_k3(src, srow: int, dst, n: int, sr, si, cf, scale, scaled: bool) -> None:
    """Order 3 (one conjugate pair + one real pole), all lanes of one row."""
    for j in range(dst.shape[1]):
        xv = src[srow, j]
        a = sr[0, j]
        b = si[0, j]
        pr = cf[0, 0, j]
        pi = cf[0, 1, j]
        re0 = cf[0, 2, j] * xv + pr * a - pi * b
        im0 = cf[0, 3, j] * xv + pr * b + pi * a
        re1 = cf[1, 2, j] * xv + cf[1, 0, j] * sr[1, j]
        sr[0, j] = re0
        si[0, j] = im0
        sr[1, j] = re1
        y = 2.0 * re0 + re1
        dst[n, j] = y * scale[j] if scaled else y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_k5(src, srow: int, dst, n: int, sr, si, cf, scale, scaled: bool) -> None:
    """Order 5 (two conjugate pairs + one real pole), all lanes of one row."""
    for j in range(dst.shape[1]):
        xv = src[srow, j]
        a0 = sr[0, j]
        b0 = si[0, j]
        a1 = sr[1, j]
        b1 = si[1, j]
        re0 = cf[0, 2, j] * xv + cf[0, 0, j] * a0 - cf[0, 1, j] * b0
        im0 = cf[0, 3, j] * xv + cf[0, 0, j] * b0 + cf[0, 1, j] * a0
        re1 = cf[1, 2, j] * xv + cf[1, 0, j] * a1 - cf[1, 1, j] * b1
        im1 = cf[1, 3, j] * xv + cf[1, 0, j] * b1 + cf[1, 1, j] * a1
        re2 = cf[2, 2, j] * xv + cf[2, 0, j] * sr[2, j]
        sr[0, j] = re0
        si[0, j] = im0
        sr[1, j] = re1
        si[1, j] = im1
        sr[2, j] = re2
        y = 2.0 * (re0 + re1) + re2
        dst[n, j] = y * scale[j] if scaled else y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_k3_uniform(src, srow: int, dst, n: int, sr, si, cu, scale, scale_s: float, how: int) -> None:
    """:func:`_step_k3` with the same coefficients ``cu (S, 4)`` in every lane; ``how``: 0 none,
    1 scalar scale, 2 per-lane scale."""
    pr = cu[0, 0]
    pi = cu[0, 1]
    rr = cu[0, 2]
    ri = cu[0, 3]
    p1 = cu[1, 0]
    r1 = cu[1, 2]
    for j in range(dst.shape[1]):
        xv = src[srow, j]
        a = sr[0, j]
        b = si[0, j]
        re0 = rr * xv + pr * a - pi * b
        im0 = ri * xv + pr * b + pi * a
        re1 = r1 * xv + p1 * sr[1, j]
        sr[0, j] = re0
        si[0, j] = im0
        sr[1, j] = re1
        y = 2.0 * re0 + re1
        if how == 1:
            y *= scale_s
        elif how == 2:
            y *= scale[j]
        dst[n, j] = y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_k5_uniform(src, srow: int, dst, n: int, sr, si, cu, scale, scale_s: float, how: int) -> None:
    """:func:`_step_k5` with the same coefficients in every lane (see :func:`_step_k3_uniform`)."""
    pr0 = cu[0, 0]
    pi0 = cu[0, 1]
    rr0 = cu[0, 2]
    ri0 = cu[0, 3]
    pr1 = cu[1, 0]
    pi1 = cu[1, 1]
    rr1 = cu[1, 2]
    ri1 = cu[1, 3]
    p2 = cu[2, 0]
    r2 = cu[2, 2]
    for j in range(dst.shape[1]):
        xv = src[srow, j]
        a0 = sr[0, j]
        b0 = si[0, j]
        a1 = sr[1, j]
        b1 = si[1, j]
        re0 = rr0 * xv + pr0 * a0 - pi0 * b0
        im0 = ri0 * xv + pr0 * b0 + pi0 * a0
        re1 = rr1 * xv + pr1 * a1 - pi1 * b1
        im1 = ri1 * xv + pr1 * b1 + pi1 * a1
        re2 = r2 * xv + p2 * sr[2, j]
        sr[0, j] = re0
        si[0, j] = im0
        sr[1, j] = re1
        si[1, j] = im1
        sr[2, j] = re2
        y = 2.0 * (re0 + re1) + re2
        if how == 1:
            y *= scale_s
        elif how == 2:
            y *= scale[j]
        dst[n, j] = y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_lines_k3(src, srow: int, dst, n: int, sr, si, cl, cc: int, dinv, scaled: bool) -> None:
    """Order 3 with one coefficient set per line ``cl (S, 4, L)`` shared by its ``cc`` channels
    (lanes ``j = c L + l``: the inner loop over lines is contiguous)."""
    ll = cl.shape[2]
    for c in range(cc):
        for l in range(ll):
            j = c * ll + l
            xv = src[srow, j]
            a = sr[0, j]
            b = si[0, j]
            pr = cl[0, 0, l]
            pi = cl[0, 1, l]
            re0 = cl[0, 2, l] * xv + pr * a - pi * b
            im0 = cl[0, 3, l] * xv + pr * b + pi * a
            re1 = cl[1, 2, l] * xv + cl[1, 0, l] * sr[1, j]
            sr[0, j] = re0
            si[0, j] = im0
            sr[1, j] = re1
            y = 2.0 * re0 + re1
            dst[n, j] = y * dinv[l] if scaled else y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_lines_k5(src, srow: int, dst, n: int, sr, si, cl, cc: int, dinv, scaled: bool) -> None:
    """Order 5 with one coefficient set per line (see :func:`_step_lines_k3`)."""
    ll = cl.shape[2]
    for c in range(cc):
        for l in range(ll):
            j = c * ll + l
            xv = src[srow, j]
            a0 = sr[0, j]
            b0 = si[0, j]
            a1 = sr[1, j]
            b1 = si[1, j]
            pr0 = cl[0, 0, l]
            pi0 = cl[0, 1, l]
            pr1 = cl[1, 0, l]
            pi1 = cl[1, 1, l]
            re0 = cl[0, 2, l] * xv + pr0 * a0 - pi0 * b0
            im0 = cl[0, 3, l] * xv + pr0 * b0 + pi0 * a0
            re1 = cl[1, 2, l] * xv + pr1 * a1 - pi1 * b1
            im1 = cl[1, 3, l] * xv + pr1 * b1 + pi1 * a1
            re2 = cl[2, 2, l] * xv + cl[2, 0, l] * sr[2, j]
            sr[0, j] = re0
            si[0, j] = im0
            sr[1, j] = re1
            si[1, j] = im1
            sr[2, j] = re2
            y = 2.0 * (re0 + re1) + re2
            dst[n, j] = y * dinv[l] if scaled else y


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _step_lines(src, srow: int, dst, n: int, sr, si, cl, cc: int, dinv, scaled: bool) -> None:
    """All sections with one coefficient set per line ``cl (S, 4, L)`` shared by its ``cc``
    channels (stretch-corrected, same sigma in every channel); output scaled by ``dinv[l]``."""
    nsec = sr.shape[0]
    if nsec == 2:
        _step_lines_k3(src, srow, dst, n, sr, si, cl, cc, dinv, scaled)
        return
    if nsec == 3 and cl[1, 1, 0] != 0.0:
        _step_lines_k5(src, srow, dst, n, sr, si, cl, cc, dinv, scaled)
        return
    ll = cl.shape[2]
    for l in range(ll):
        g = dinv[l] if scaled else 1.0
        for c in range(cc):
            j = c * ll + l
            xv = src[srow, j]
            acc = 0.0
            for k in range(nsec):
                a = sr[k, j]
                b = si[k, j]
                re = cl[k, 2, l] * xv + cl[k, 0, l] * a - cl[k, 1, l] * b
                im = cl[k, 3, l] * xv + cl[k, 0, l] * b + cl[k, 1, l] * a
                sr[k, j] = re
                si[k, j] = im
                acc += re if cl[k, 1, l] == 0.0 else 2.0 * re
            dst[n, j] = acc * g


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sections_step(src, srow: int, dst, n: int, sr, si, cf, mult, scale, scaled: bool) -> None:
    """All sections, all lanes of one row: ``s = r x + p s`` (complex), ``dst = sum_k mult_k Re s_k``.

    sr, si : (S, J) float64 states (real, imaginary); cf : (S, 4, J) lane coefficients;
    the output is scaled by ``scale`` (the normalisation) when ``scaled``.
    """
    if sr.shape[0] == 2:
        _step_k3(src, srow, dst, n, sr, si, cf, scale, scaled)
    elif sr.shape[0] == 3 and mult[1] == 2.0:
        _step_k5(src, srow, dst, n, sr, si, cf, scale, scaled)
    else:  # order 4: two conjugate pairs
        for j in range(dst.shape[1]):
            xv = src[srow, j]
            acc = 0.0
            for k in range(sr.shape[0]):
                a = sr[k, j]
                b = si[k, j]
                re = cf[k, 2, j] * xv + cf[k, 0, j] * a - cf[k, 1, j] * b
                im = cf[k, 3, j] * xv + cf[k, 0, j] * b + cf[k, 1, j] * a
                sr[k, j] = re
                si[k, j] = im
                acc += mult[k] * re
            dst[n, j] = acc * scale[j] if scaled else acc


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _run_end_state(sr, si, cf, j: int, wr, wi) -> None:
    """Backward start ``w_k[e+1] = r_k sum_m s_m[e] p_m / (1 - p_k p_m)`` over all K poles (zero input beyond e).

    The sum runs over every pole, conjugates included (each kept section stands
    for itself and, when complex, its conjugate). Derivation: beyond the run end
    the forward output is ``u[e+j] = sum_m s_m[e] p_m^j``, and a backward section
    ``w_k[n] = r_k u[n] + p_k w_k[n+1]`` started from zero far away has
    ``w_k[e+1] = sum_(j>=1) r_k p_k^(j-1) u[e+j]``; this is the generalisation of
    Triggs and Sdika 2006 eq. (3) to the parallel form.
    """
    _run_end_state_line(sr, si, cf, j, j, wr, wi)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _run_end_state_line(sr, si, cl, j: int, l: int, wr, wi) -> None:
    """:func:`_run_end_state` for lane ``j`` with the coefficients of line ``l``."""
    nsec = sr.shape[0]
    for k in range(nsec):
        pk = complex(cl[k, 0, l], cl[k, 1, l])
        rk = complex(cl[k, 2, l], cl[k, 3, l])
        tot = 0j
        for m in range(nsec):
            pm = complex(cl[m, 0, l], cl[m, 1, l])
            sm = complex(sr[m, j], si[m, j])
            tot += sm * pm / (1.0 - pk * pm)
            if cl[m, 1, l] != 0.0:
                tot += (sm * pm).conjugate() / (1.0 - pk * pm.conjugate())
        w = rk * tot
        wr[k] = w.real
        wi[k] = w.imag


@numba.njit(cache=True, nogil=True, error_model="numpy")
def iir_block(x, m, cc: int, full: bool, vary: int, lsp, lsig, coef, mult, table, out) -> None:
    """One 1D recursive pass along axis 0 of a block (layout as :func:`fir_truncated.fir_block`).

    x : (N, J) float32; m : (N, L) bool; full : the whole block is inside the
    mask; lsp : (N, L) log(mm per texel) (``[0, 0]`` only when ``vary == 0``);
    lsig : (C,) log(sigma_mm); coef : :func:`coefficient_table`; mult :
    :func:`section_multiplicity`; table : discrete Gaussian table; out : (N, J)
    float32, not aliasing ``x``.

    Lanes: numerators ``j = l C + c``; denominators (the same recursion on the
    run's indicator) one per line, or one per channel when the channels'
    sigmas differ; a uniform block inside the mask needs a single line of them.
    """
    nn, jj = x.shape
    ll = jj // cc
    nsec = coef.shape[1]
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
    cf = np.empty((nsec, 4, jj), dtype=np.float64)
    cfd = np.empty((nsec, 4, jd), dtype=np.float64)
    sr = np.zeros((nsec, jj), dtype=np.float64)
    si = np.zeros((nsec, jj), dtype=np.float64)
    dr = np.zeros((nsec, jd), dtype=np.float64)
    di = np.zeros((nsec, jd), dtype=np.float64)
    ones = np.ones((1, jd), dtype=np.float32)
    row = np.empty((1, jj), dtype=np.float32)
    rowd = np.empty((1, jd), dtype=np.float32)
    den = np.empty((nn, jd), dtype=np.float32)
    dinv = np.empty(jd, dtype=np.float64)
    scale = np.empty(jj, dtype=np.float64)
    wr = np.empty(nsec, dtype=np.float64)
    wi = np.empty(nsec, dtype=np.float64)
    wk = np.zeros((cc, TABLE_RADIUS + 2), dtype=np.float64)
    rk = np.zeros(cc, dtype=np.int64)
    small = np.zeros(cc, dtype=np.bool_)
    w = np.empty(TABLE_RADIUS + 2, dtype=np.float64)
    uniform = not vary and same and (nsec == 2 or (nsec == 3 and mult[1] == 2.0))
    cu = np.empty((nsec, 4), dtype=np.float64)  # the lane-independent coefficients (uniform)
    if not vary:
        for c in range(cc):
            e = min(lsig[c] - lsp[0, 0], log_cap)
            if not e >= log_switch:  # small sigma (or none): exact discrete Gaussian FIR
                small[c] = True
                sg = np.exp(e) if e == e else 0.0
                rk[c] = half_kernel(sg * sg, 4.0, table, wk[c])
            i0, f0 = _position(e)
            for k in range(nsec):
                for q in range(4):
                    v = _lerp(coef, i0, f0, k, q)
                    cu[k, q] = v
                    for l in range(ll):
                        cf[k, q, c * ll + l] = v
                    if c < cd:
                        for l in range(nlines_d):
                            cfd[k, q, c * nlines_d + l] = v
    # per-texel fix-ups: small-sigma FIR texels (where the stretch varies: wherever the
    # narrowest local sigma of the block is below the switch)
    fixups = small.any()
    if vary:
        lmax = -np.inf
        for n in range(nn):
            for l in range(ll):
                if (full or m[n, l]) and lsp[n, l] > lmax:
                    lmax = lsp[n, l]
        for c in range(cc):
            if not lsig[c] - lmax >= log_switch:
                fixups = True
    # run ends per line, so the forward sweep can keep each run's backward start
    cnt = np.zeros(ll, dtype=np.int64)
    maxr = 1
    if not full:
        for l in range(ll):
            k = 0
            for n in range(nn):
                if m[n, l] and (n == nn - 1 or not m[n + 1, l]):
                    k += 1
            maxr = max(maxr, k)
    tails = np.empty((maxr, nsec, 2, jj), dtype=np.float64)
    tails_d = np.empty((maxr, nsec, 2, jd), dtype=np.float64)
    for sweep in range(2):
        backward = sweep == 1
        sr[:, :] = 0.0
        si[:, :] = 0.0
        dr[:, :] = 0.0
        di[:, :] = 0.0
        for i in range(nn):
            n = nn - 1 - i if backward else i
            if vary:
                # sections at the local sigma_mm / spacing of each line
                # (nearest table row: sigma steps of 0.14 %, below the stretch map's own accuracy)
                for l in range(ll):
                    for c in range(cd):
                        i0, f0 = _position(min(lsig[c] - lsp[n, l], log_cap))
                        if f0 >= 0.5:
                            i0 += 1
                        for k in range(nsec):
                            for q in range(4):
                                v = coef[i0, k, q]
                                cfd[k, q, c * nlines_d + l] = v
                                if not same:
                                    cf[k, q, c * ll + l] = v
            # Does this row need per-line work (texels outside the mask, run ends)?
            clean = n < nn - 1
            if clean and not full:
                for l in range(ll):
                    if not (m[n, l] and m[n + 1, l]):
                        clean = False
                        break
            if not clean:
                for l in range(ll):
                    if not (full or m[n, l]):
                        # lanes outside the mask restart from zero (zero extension)
                        for k in range(nsec):
                            for c in range(cc):
                                sr[k, c * ll + l] = 0.0
                                si[k, c * ll + l] = 0.0
                            if not one_line:
                                for c in range(cd):
                                    dr[k, c * nlines_d + l] = 0.0
                                    di[k, c * nlines_d + l] = 0.0
                        continue
                    if backward and (n == nn - 1 or not m[n + 1, l]):
                        # run end: the backward start saved by the forward sweep
                        cnt[l] -= 1
                        for k in range(nsec):
                            for c in range(cc):
                                sr[k, c * ll + l] = tails[cnt[l], k, 0, c * ll + l]
                                si[k, c * ll + l] = tails[cnt[l], k, 1, c * ll + l]
                            if not (one_line and l > 0):
                                for c in range(cd):
                                    dr[k, c * nlines_d + l] = tails_d[cnt[l], k, 0, c * nlines_d + l]
                                    di[k, c * nlines_d + l] = tails_d[cnt[l], k, 1, c * nlines_d + l]
            if backward:
                # the backward step reads row n and overwrites it: from a copy, so the
                # compiler's overlap check passes and the lane loops run vectorised
                for j in range(jj):
                    row[0, j] = out[n, j]
                for j in range(jd):
                    rowd[0, j] = den[n, j]
                _sections_step(rowd, 0, den, n, dr, di, cfd, mult, scale, False)
                # normalised convolution: numerator * (1 / denominator), fused in the step
                for j in range(jd):
                    d = den[n, j]
                    dinv[j] = 1.0 / d if d > 1e-30 else 0.0
                if vary and same:
                    _step_lines(row, 0, out, n, sr, si, cfd, cc, dinv, True)
                    continue_tail = True
                elif uniform:
                    if one_line:
                        if nsec == 2:
                            _step_k3_uniform(row, 0, out, n, sr, si, cu, scale, dinv[0], 1)
                        else:
                            _step_k5_uniform(row, 0, out, n, sr, si, cu, scale, dinv[0], 1)
                        continue_tail = True
                    else:
                        for l in range(ll):
                            for c in range(cc):
                                scale[c * ll + l] = dinv[l]
                        if nsec == 2:
                            _step_k3_uniform(row, 0, out, n, sr, si, cu, scale, 1.0, 2)
                        else:
                            _step_k5_uniform(row, 0, out, n, sr, si, cu, scale, 1.0, 2)
                        continue_tail = True
                else:
                    continue_tail = False
                if continue_tail:
                    pass
                elif one_line and same:
                    scale[:] = dinv[0]
                elif same:
                    for l in range(ll):
                        for c in range(cc):
                            scale[c * ll + l] = dinv[l]
                else:
                    for l in range(ll):
                        for c in range(cc):
                            scale[c * ll + l] = dinv[c * nlines_d + (0 if one_line else l)]
                if not continue_tail:
                    _sections_step(row, 0, out, n, sr, si, cf, mult, scale, True)
            else:
                if vary and same:
                    _step_lines(x, n, out, n, sr, si, cfd, cc, dinv, False)
                elif uniform:
                    if nsec == 2:
                        _step_k3_uniform(x, n, out, n, sr, si, cu, scale, 1.0, 0)
                    else:
                        _step_k5_uniform(x, n, out, n, sr, si, cu, scale, 1.0, 0)
                else:
                    _sections_step(x, n, out, n, sr, si, cf, mult, scale, False)
                _sections_step(ones, 0, den, n, dr, di, cfd, mult, scale, False)
                if not clean:
                    # run ends: keep the exact zero-extension start of the backward pass
                    for l in range(ll):
                        if not ((full or m[n, l]) and (n == nn - 1 or not m[n + 1, l])):
                            continue
                        for c in range(cc):
                            if vary and same:
                                _run_end_state_line(sr, si, cfd, c * ll + l, l, wr, wi)
                            else:
                                _run_end_state(sr, si, cf, c * ll + l, wr, wi)
                            for k in range(nsec):
                                tails[cnt[l], k, 0, c * ll + l] = wr[k]
                                tails[cnt[l], k, 1, c * ll + l] = wi[k]
                        if not (one_line and l > 0):
                            for c in range(cd):
                                _run_end_state(dr, di, cfd, c * nlines_d + l, wr, wi)
                                for k in range(nsec):
                                    tails_d[cnt[l], k, 0, c * nlines_d + l] = wr[k]
                                    tails_d[cnt[l], k, 1, c * nlines_d + l] = wi[k]
                        cnt[l] += 1
            if clean and not fixups:
                continue
            for l in range(ll):
                if not (full or m[n, l]):
                    for c in range(cc):
                        out[n, c * ll + l] = x[n, c * ll + l] if backward else 0.0
                        for k in range(nsec):
                            sr[k, c * ll + l] = 0.0
                            si[k, c * ll + l] = 0.0
                    if not one_line:
                        for c in range(cd):
                            den[n, c * nlines_d + l] = 0.0
                            for k in range(nsec):
                                dr[k, c * nlines_d + l] = 0.0
                                di[k, c * nlines_d + l] = 0.0
                    continue
                if not backward:
                    continue
                r_prev = -1
                for c in range(cc):
                    j = c * ll + l
                    if vary:
                        e = lsig[c] - lsp[n, l]
                        if not e >= log_switch:
                            if c == 0 or lsig[c] != lsig[c - 1] or r_prev < 0:  # one kernel per sigma
                                sg = np.exp(e) if e == e else 0.0
                                r_prev = half_kernel(sg * sg, 4.0, table, w)
                            out[n, j] = fir_value(x, m, cc, n, l, c, w, r_prev)
                            continue
                        r_prev = -1
                    elif small[c]:
                        out[n, j] = fir_value(x, m, cc, n, l, c, wk[c], rk[c])
                        continue
                    if not (den[n, (0 if same else c) * nlines_d + (0 if one_line else l)] > 1e-30):
                        out[n, j] = x[n, j]
