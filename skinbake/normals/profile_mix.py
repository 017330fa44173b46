"""The per-channel mix of blurred normal fields and its renormalisation, in one pass.

For channel ``c`` the blurred normal is (d'Eon and Luebke 2007, GPU Gems 3 ch. 14, the diffusion
profile as a sum of Gaussians; :mod:`skinbake.normals.blurred`)

    n_c = normalize( sum_k p_ck B_k ),    p_ck = sum_(i: sigma_ic = s_k) w_ic / sum_i w_ic

with ``B_k`` the normal field blurred at the k-th distinct width ``s_k``. Non-finite components of
the sum are taken as 0; a texel outside the chart mask, or whose sum is shorter than
:data:`MIN_LENGTH` (opposite normals cancelling), keeps its input normal.

One numba pass over the texels, row by row in parallel, reads each blurred field once and writes
the three results: numpy's stack of the K fields, its einsum contraction and the three
renormalisations took 1.5 + 3.7 + 1.6 s for K = 6 at 4096^2 (Dec 25 2026, the 2-core machine),
and the stack alone is a copy of all K fields.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

#: A mixed vector shorter than this keeps the input normal (it has no direction).
MIN_LENGTH = 1e-6


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _row(fields, p, n_row, m_row, y: int, acc, out, c: int) -> None:
    w = m_row.shape[0]
    acc[:] = np.float32(0.0)
    for k in range(len(fields)):
        pk = p[c, k]
        src = fields[k][y]
        for x in range(w):
            acc[x, 0] += pk * src[x, 0]
            acc[x, 1] += pk * src[x, 1]
            acc[x, 2] += pk * src[x, 2]
    dst = out[c, y]
    for x in range(w):
        a0 = acc[x, 0] if np.isfinite(acc[x, 0]) else np.float32(0.0)
        a1 = acc[x, 1] if np.isfinite(acc[x, 1]) else np.float32(0.0)
        a2 = acc[x, 2] if np.isfinite(acc[x, 2]) else np.float32(0.0)
        length = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        if m_row[x] and length > MIN_LENGTH:
            inv = np.float32(1.0) / length
            dst[x, 0] = a0 * inv
            dst[x, 1] = a1 * inv
            dst[x, 2] = a2 * inv
        else:
            dst[x, 0] = n_row[x, 0]
            dst[x, 1] = n_row[x, 1]
            dst[x, 2] = n_row[x, 2]


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _mix(fields, p, n, m, out) -> None:
    h, w = m.shape
    nc = p.shape[0]
    for y in prange(h):
        acc = np.empty((w, 3), dtype=np.float32)
        for c in range(nc):
            _row(fields, p, n[y], m[y], y, acc, out, c)


def mix_normalised(fields: list[np.ndarray], p: np.ndarray, normals: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``(C, H, W, 3)`` float32: per channel ``c`` the unit vector of ``sum_k p[c, k] fields[k]``
    (module docstring), ``normals[y, x]`` where ``mask`` is False or the sum has no direction.

    fields : K arrays (H, W, 3) float32 (the blurred fields, one per distinct width)
    p : (C, K) weights; normals : (H, W, 3) float32 unit vectors; mask : (H, W) bool
    """
    h, w = mask.shape
    fs = tuple(np.ascontiguousarray(f, dtype=np.float32) for f in fields)
    if not fs or any(f.shape != (h, w, 3) for f in fs):
        raise ValueError(f"fields must be K >= 1 arrays of shape {(h, w, 3)}")
    p32 = np.ascontiguousarray(p, dtype=np.float32)
    if p32.ndim != 2 or p32.shape[1] != len(fs):
        raise ValueError(f"p must be (C, {len(fs)}); got {p32.shape}")
    out = np.empty((p32.shape[0], h, w, 3), dtype=np.float32)
    _mix(fs, p32, np.ascontiguousarray(normals, dtype=np.float32), np.ascontiguousarray(mask, dtype=np.bool_), out)
    return out
