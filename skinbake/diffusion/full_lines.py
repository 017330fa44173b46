"""Fast path of the 1D kernels for a block wholly inside the mask at uniform stretch.

The same filters as :func:`skinbake.diffusion.iir_young_van_vliet.iir_block`
and :func:`skinbake.diffusion.fir_truncated.fir_block` (same coefficients,
same Triggs-Sdika run-end start, same normalised convolution at the line
ends, same small-sigma discrete Gaussian), specialised to the case every
line of the block is one run spanning the whole block with one sigma per
channel. Then

- the denominator of the normalised convolution (the recursion applied to
  the run's indicator) is the same for every line: it is computed once per
  channel, as a 1D array;
- the recursion has no per-texel mask or coefficient work: each step is a
  loop over the contiguous lanes of one channel, which the compiler
  vectorises (SIMD over lines).

Layout: ``x (N, J)``, filtered along axis 0, lanes ``j = c L + l`` (channel
``c`` of line ``l``), as in :mod:`skinbake.diffusion.separable`.
"""

from __future__ import annotations

import numba
import numpy as np

from skinbake.diffusion.discrete_gaussian import SIGMA_SWITCH_TEXELS, TABLE_RADIUS
from skinbake.diffusion.fir_truncated import half_kernel, local_sigma
from skinbake.diffusion.iir_young_van_vliet import _lerp, _position

MODE_IIR = 0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _end_state(sr, si, cu, wr, wi) -> None:
    """Backward start for every lane from the forward states (Triggs and Sdika 2006 eq. 3 in parallel
    form, as :func:`skinbake.diffusion.iir_young_van_vliet._run_end_state`)."""
    nsec, ll = sr.shape
    for j in range(ll):
        for k in range(nsec):
            pk = complex(cu[k, 0], cu[k, 1])
            rk = complex(cu[k, 2], cu[k, 3])
            tot = 0j
            for m in range(nsec):
                pm = complex(cu[m, 0], cu[m, 1])
                sm = complex(sr[m, j], si[m, j])
                tot += sm * pm / (1.0 - pk * pm)
                if cu[m, 1] != 0.0:
                    tot += (sm * pm).conjugate() / (1.0 - pk * pm.conjugate())
            w = rk * tot
            wr[k, j] = w.real
            wi[k, j] = w.imag
    for k in range(nsec):
        for j in range(ll):
            sr[k, j] = wr[k, j]
            si[k, j] = wi[k, j]


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _sweep(src, dst, sr, si, cu, mult, acc, scale: float) -> None:
    """One step of all sections on the L lanes of the row views ``src``, ``dst``:
    ``s_k = r_k src + p_k s_k``, ``dst = scale sum_k mult_k Re s_k`` (1D views, so the lane
    loops have non-negative indices and vectorise)."""
    nsec = sr.shape[0]
    ll = acc.shape[0]
    for j in range(ll):
        acc[j] = 0.0
    for k in range(nsec):
        pr = cu[k, 0]
        pi = cu[k, 1]
        rr = cu[k, 2]
        ri = cu[k, 3]
        mk = mult[k]
        a_k = sr[k]
        b_k = si[k]
        for j in range(ll):
            xv = src[j]
            a = a_k[j]
            b = b_k[j]
            re = rr * xv + pr * a - pi * b
            im = ri * xv + pr * b + pi * a
            a_k[j] = re
            b_k[j] = im
            acc[j] += mk * re
    for j in range(ll):
        dst[j] = acc[j] * scale


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _iir_lanes(x, j0: int, ll: int, cu, mult, out) -> None:
    nn = x.shape[0]
    nsec = cu.shape[0]
    sr = np.zeros((nsec, ll), dtype=np.float64)
    si = np.zeros((nsec, ll), dtype=np.float64)
    wr = np.empty((nsec, ll), dtype=np.float64)
    wi = np.empty((nsec, ll), dtype=np.float64)
    acc = np.empty(ll, dtype=np.float64)
    row = np.empty(ll, dtype=np.float32)
    # the denominator: the same recursion on the indicator of the line (all ones)
    one = np.ones(1, dtype=np.float32)
    dr = np.zeros((nsec, 1), dtype=np.float64)
    di = np.zeros((nsec, 1), dtype=np.float64)
    dwr = np.empty((nsec, 1), dtype=np.float64)
    dwi = np.empty((nsec, 1), dtype=np.float64)
    den = np.empty((nn, 1), dtype=np.float32)
    da = np.empty(1, dtype=np.float64)
    for n in range(nn):
        _sweep(one, den[n], dr, di, cu, mult, da, 1.0)
    _end_state(dr, di, cu, dwr, dwi)
    for n in range(nn - 1, -1, -1):
        one[0] = den[n, 0]
        _sweep(one, den[n], dr, di, cu, mult, da, 1.0)
    # numerator, forward then backward (Young and van Vliet 1995 eqs. 9a, 9b)
    for n in range(nn):
        _sweep(x[n, j0 : j0 + ll], out[n, j0 : j0 + ll], sr, si, cu, mult, acc, 1.0)
    _end_state(sr, si, cu, wr, wi)
    for n in range(nn - 1, -1, -1):
        orow = out[n, j0 : j0 + ll]
        for j in range(ll):
            row[j] = orow[j]
        d = den[n, 0]
        if d > 1e-30:
            _sweep(row, orow, sr, si, cu, mult, acc, 1.0 / d)
        else:  # pragma: no cover - the indicator's response is positive inside a run
            _sweep(row, orow, sr, si, cu, mult, acc, 0.0)
            xr = x[n, j0 : j0 + ll]
            for j in range(ll):
                orow[j] = xr[j]


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath=True)
def _fir_lanes(x, j0: int, ll: int, w, r: int, out) -> None:
    """Symmetric FIR with half kernel ``w[0..r]``, normalised by the weights inside the line."""
    nn = x.shape[0]
    acc = np.empty(ll, dtype=np.float64)
    tot = w[0]
    for k in range(1, r + 1):
        tot += 2.0 * w[k]
    w0 = w[0]
    for n in range(nn):
        xr = x[n, j0 : j0 + ll]
        for j in range(ll):
            acc[j] = w0 * xr[j]
        used = w0
        if n >= r and n + r < nn:
            for k in range(1, r + 1):
                wk = w[k]
                xa = x[n + k, j0 : j0 + ll]
                xb = x[n - k, j0 : j0 + ll]
                for j in range(ll):
                    acc[j] += wk * (xa[j] + xb[j])
            used = tot
        else:
            for k in range(1, r + 1):
                wk = w[k]
                if n + k < nn:
                    used += wk
                    xa = x[n + k, j0 : j0 + ll]
                    for j in range(ll):
                        acc[j] += wk * xa[j]
                if n - k >= 0:
                    used += wk
                    xb = x[n - k, j0 : j0 + ll]
                    for j in range(ll):
                        acc[j] += wk * xb[j]
        inv = 1.0 / used
        orow = out[n, j0 : j0 + ll]
        for j in range(ll):
            orow[j] = acc[j] * inv


@numba.njit(cache=True, nogil=True, error_model="numpy")
def uniform_lanes(mode: int, x, j0: int, ll: int, lsig: float, lsp0: float, coef, mult, truncate: float,
                  table, out) -> None:
    """Lanes ``j0 .. j0 + ll`` of ``x (N, J)``, one sigma ``exp(lsig - lsp0)`` texels, into ``out``.

    mode : 0 recursive (sigmas below the switch: discrete Gaussian FIR), 1 FIR at ``truncate`` sigmas.
    ``out`` may not alias ``x``.
    """
    nn = x.shape[0]
    log_cap = np.log(2.0 * nn + 1.0)
    e = min(lsig - lsp0, log_cap)
    if mode == MODE_IIR and e >= np.log(SIGMA_SWITCH_TEXELS):
        cu = np.empty((coef.shape[1], 4), dtype=np.float64)
        i0, f0 = _position(e)
        for k in range(coef.shape[1]):
            for q in range(4):
                cu[k, q] = _lerp(coef, i0, f0, k, q)
        _iir_lanes(x, j0, ll, cu, mult, out)
    else:
        w = np.empty(nn + TABLE_RADIUS + 2, dtype=np.float64)
        st = local_sigma(lsig, lsp0, 2.0 * nn + 1.0)
        r = half_kernel(st * st, 4.0 if mode == MODE_IIR else truncate, table, w)
        _fir_lanes(x, j0, ll, w, r, out)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def full_uniform_block(mode: int, x, cc: int, lsp0: float, lsig, coef, mult, truncate: float, table, out) -> None:
    """One 1D pass of a channel-planar block inside the mask at uniform spacing ``exp(lsp0)``."""
    ll = x.shape[1] // cc
    for c in range(cc):
        uniform_lanes(mode, x, c * ll, ll, lsig[c], lsp0, coef, mult, truncate, table, out)
