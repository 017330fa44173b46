"""Drivers of the 1D kernels over an (H, W, C) image: one pass along rows or columns.

A 2D Gaussian is the product of two 1D Gaussians, so a blur is a pass along
texel rows (U, with the stretch along U) followed by a pass along columns (V).
Both passes give the kernels the same block layout, ``x (N, J)`` filtered
along axis 0 with ``J = L C`` contiguous lanes (``L`` lines of ``C``
channels), so their inner loops run over contiguous memory:

- columns: a block of ``COL_BLOCK`` image columns is already in that layout;
- rows: a block of ``ROW_BLOCK`` image rows is transposed into a buffer that
  stays in cache, filtered, and transposed back.

Blocks are processed in parallel (numba ``prange``) for images of at least
:data:`PARALLEL_MIN_TEXELS` texels. A block wholly inside the
mask at uniform stretch takes :func:`skinbake.diffusion.full_lines.full_uniform_block`
(no per-texel mask or coefficient work, one shared denominator).
"""

from __future__ import annotations

import numba
import numpy as np

from skinbake.diffusion.fir_truncated import fir_block
from skinbake.diffusion.full_lines import full_uniform_block, uniform_lanes
from skinbake.diffusion.iir_young_van_vliet import iir_block

ROW_BLOCK = 64
COL_BLOCK = 64

#: Images smaller than this run on one thread (a parallel launch costs more than it saves).
PARALLEL_MIN_TEXELS = 512 * 512

MODE_IIR = 0
MODE_FIR = 1


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _block(mode: int, x, m, cc: int, vary: int, lsp, lsig, coef, mult, truncate: float, table, out) -> None:
    full = True
    nn, ll = m.shape
    for n in range(nn):
        for l in range(ll):
            if not m[n, l]:
                full = False
                break
        if not full:
            break
    if full and not vary:
        full_uniform_block(mode, x, cc, lsp[0, 0], lsig, coef, mult, truncate, table, out)
    elif mode == MODE_IIR:
        iir_block(x, m, cc, full, vary, lsp, lsig, coef, mult, table, out)
    else:
        fir_block(x, m, cc, full, vary, lsp, lsig, truncate, table, out)


#: Sub-blocks of the fast path (lines inside the mask, uniform stretch, one sigma): its buffers
#: (line length x lanes, float32) stay in a core's L2 cache.
FAST_ROWS = 16
FAST_LANES = 192


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fast(vary: int, lsig, mask, y0: int, y1: int, x0: int, x1: int) -> bool:
    """Uniform stretch, one sigma for every channel and the box wholly inside the mask."""
    if vary:
        return False
    for c in range(1, lsig.shape[0]):
        if lsig[c] != lsig[0]:
            return False
    for y in range(y0, y1):
        for x in range(x0, x1):
            if not mask[y, x]:
                return False
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _rows_fast(y0: int, y1: int, mode: int, src, lsp0: float, lsig0: float, coef, mult, truncate, table, dst):
    """Rows ``y0 .. y1`` on the fast path: transposed into an (W, rows C) buffer (lane order free)."""
    hh, ww, cc = src.shape
    for r0 in range(y0, y1, FAST_ROWS):
        r1 = min(y1, r0 + FAST_ROWS)
        jj = (r1 - r0) * cc
        xb = np.empty((ww, jj), dtype=np.float32)
        ob = np.empty((ww, jj), dtype=np.float32)
        for xx in range(ww):
            for r in range(r1 - r0):
                for c in range(cc):
                    xb[xx, r * cc + c] = src[r0 + r, xx, c]
        uniform_lanes(mode, xb, 0, jj, lsig0, lsp0, coef, mult, truncate, table, ob)
        for r in range(r1 - r0):
            for xx in range(ww):
                for c in range(cc):
                    dst[r0 + r, xx, c] = ob[xx, r * cc + c]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _rows_block(b: int, mode: int, src, mask, lsp, vary: int, lsig, coef, mult, truncate: float, table, dst) -> None:
    """Row block ``b``: transpose ROW_BLOCK rows into a contiguous buffer, filter, transpose back."""
    hh, ww, cc = src.shape
    y0 = b * ROW_BLOCK
    y1 = min(hh, y0 + ROW_BLOCK)
    if _fast(vary, lsig, mask, y0, y1, 0, ww):
        _rows_fast(y0, y1, mode, src, lsp[0, 0], lsig[0], coef, mult, truncate, table, dst)
        return
    ll = y1 - y0
    xb = np.empty((ww, ll * cc), dtype=np.float32)
    ob = np.empty((ww, ll * cc), dtype=np.float32)
    mb = np.empty((ww, ll), dtype=np.bool_)
    lb = np.empty((ww if vary else 1, ll if vary else 1), dtype=np.float32)
    for r in range(ll):
        for xx in range(ww):
            mb[xx, r] = mask[y0 + r, xx]
            for c in range(cc):
                xb[xx, c * ll + r] = src[y0 + r, xx, c]
    if vary:
        for r in range(ll):
            for xx in range(ww):
                lb[xx, r] = lsp[y0 + r, xx]
    else:
        lb[0, 0] = lsp[0, 0]
    _block(mode, xb, mb, cc, vary, lb, lsig, coef, mult, truncate, table, ob)
    for r in range(ll):
        for xx in range(ww):
            for c in range(cc):
                dst[y0 + r, xx, c] = ob[xx, c * ll + r]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cols_block(b: int, mode: int, src, mask, lsp, vary: int, lsig, coef, mult, truncate: float, table, dst) -> None:
    """Column block ``b``: copied to contiguous buffers (the kernels vectorise only on contiguous rows)."""
    hh, ww, cc = src.shape
    x0 = b * COL_BLOCK
    x1 = min(ww, x0 + COL_BLOCK)
    if _fast(vary, lsig, mask, 0, hh, x0, x1):
        # filtered in place of the image's own (H, W C) rows: contiguous lanes, no copies
        s2 = src.reshape((hh, ww * cc))
        d2 = dst.reshape((hh, ww * cc))
        for j0 in range(x0 * cc, x1 * cc, FAST_LANES):
            uniform_lanes(mode, s2, j0, min(FAST_LANES, x1 * cc - j0), lsig[0], lsp[0, 0], coef, mult, truncate,
                          table, d2)
        return
    ll = x1 - x0
    jn = ll * cc
    xb = np.empty((hh, jn), dtype=np.float32)
    ob = np.empty((hh, jn), dtype=np.float32)
    mb = np.empty((hh, ll), dtype=np.bool_)
    for y in range(hh):
        for l in range(ll):
            mb[y, l] = mask[y, x0 + l]
            for c in range(cc):
                xb[y, c * ll + l] = src[y, x0 + l, c]
    lb = np.ascontiguousarray(lsp[:, x0:x1]) if vary else lsp[0:1, 0:1].copy()
    _block(mode, xb, mb, cc, vary, lb, lsig, coef, mult, truncate, table, ob)
    for y in range(hh):
        for l in range(ll):
            for c in range(cc):
                dst[y, x0 + l, c] = ob[y, c * ll + l]


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _rows_parallel(mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst) -> None:
    for b in numba.prange((src.shape[0] + ROW_BLOCK - 1) // ROW_BLOCK):
        _rows_block(b, mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _rows_serial(mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst) -> None:
    for b in range((src.shape[0] + ROW_BLOCK - 1) // ROW_BLOCK):
        _rows_block(b, mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst)


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _cols_parallel(mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst) -> None:
    for b in numba.prange((src.shape[1] + COL_BLOCK - 1) // COL_BLOCK):
        _cols_block(b, mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cols_serial(mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst) -> None:
    for b in range((src.shape[1] + COL_BLOCK - 1) // COL_BLOCK):
        _cols_block(b, mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst)


def pass_rows(mode: int, src, mask, lsp, vary: int, lsig, coef, mult, truncate: float, table, dst) -> None:
    """Filter along axis 1 of ``src (H, W, C)`` into ``dst``; ``lsp`` (H, W) or (1, 1) log mm/texel."""
    run = _rows_parallel if src.shape[0] * src.shape[1] >= PARALLEL_MIN_TEXELS else _rows_serial
    run(mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst)


def pass_cols(mode: int, src, mask, lsp, vary: int, lsig, coef, mult, truncate: float, table, dst) -> None:
    """Filter along axis 0 of ``src (H, W, C)`` into ``dst``."""
    run = _cols_parallel if src.shape[0] * src.shape[1] >= PARALLEL_MIN_TEXELS else _cols_serial
    run(mode, src, mask, lsp, vary, lsig, coef, mult, truncate, table, dst)
