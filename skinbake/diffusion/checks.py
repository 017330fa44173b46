"""Whole-image checks of the blur's inputs and outputs, in parallel (numba).

Every blurred map is checked before it leaves :mod:`skinbake.diffusion.blur`
("no NaN or Inf ever reaches an output"); at 4096^2 RGB a numpy reduction
over the map costs ~30 ms; this parallel scan of the exponent bits is several times faster.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _bad_count(bits, nb: int) -> int:
    """Number of the ``nb`` segments holding a float32 bit pattern with an all-ones exponent (inf or
    NaN; IEEE 754): the largest masked exponent per segment, an integer max, so the scan vectorises."""
    n = bits.shape[0]
    step = (n + nb - 1) // nb
    bad = 0
    for b in prange(nb):
        seg = bits[min(n, b * step):min(n, (b + 1) * step)]
        m = np.uint32(0)
        for i in range(seg.shape[0]):
            m = max(m, seg[i] & np.uint32(0x7F800000))
        bad += 1 if m == np.uint32(0x7F800000) else 0
    return bad


def all_finite(a: np.ndarray) -> bool:
    """No NaN or inf in the float array ``a`` (any shape)."""
    flat = np.ascontiguousarray(a).reshape(-1)
    if flat.size < 1 << 16 or flat.dtype != np.float32:
        return bool(np.isfinite(flat).all())
    return _bad_count(flat.view(np.uint32), 4 * numba.get_num_threads()) == 0
