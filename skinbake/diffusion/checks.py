"""Whole-image checks of the blur's inputs and outputs, in parallel (numba): finiteness, and the
ranges of the stretch map (:func:`split_pair` per image, :func:`label_ranges` per chart); and
:func:`outside_copied`, the per-texel pyramid's output started in parallel.

Every blurred map is checked before it leaves :mod:`skinbake.diffusion.blur`
("no NaN or Inf ever reaches an output"); at 4096^2 RGB a numpy reduction
over the map costs ~30 ms; this parallel scan of the exponent bits is several times faster.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _top_exponent(bits, nb: int) -> int:
    """The largest exponent field of the float32 bit patterns ``bits`` (IEEE 754: 255 for inf or
    NaN), over ``nb`` segments in parallel: an integer max per segment, so the scan vectorises."""
    n = bits.shape[0]
    step = (n + nb - 1) // nb
    tops = np.zeros(nb, dtype=np.uint32)
    for b in prange(nb):
        seg = bits[min(n, b * step):min(n, (b + 1) * step)]
        m = np.uint32(0)
        for i in range(seg.shape[0]):
            m = max(m, seg[i] & np.uint32(0x7F800000))
        tops[b] = m
    return int(tops.max() >> np.uint32(23))


def top_exponent(a: np.ndarray) -> int:
    """The largest biased exponent of the float32 array ``a`` (any shape): 0 .. 254 for finite
    values (every ``|a| < 2^(e - 126)``), 255 if some value is inf or NaN."""
    flat = np.ascontiguousarray(a, dtype=np.float32).reshape(-1)
    if flat.size == 0:
        return 0
    if flat.size < 1 << 16:
        return int((flat.view(np.uint32) & np.uint32(0x7F800000)).max() >> np.uint32(23))
    return _top_exponent(flat.view(np.uint32), 4 * numba.get_num_threads())


def all_finite(a: np.ndarray) -> bool:
    """No NaN or inf in the float array ``a`` (any shape)."""
    flat = np.ascontiguousarray(a).reshape(-1)
    if flat.size < 1 << 16 or flat.dtype != np.float32:
        return bool(np.isfinite(flat).all())
    return top_exponent(flat) < 255


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _split_pair(st, u, v, stats) -> None:
    """``u = st[..., 0]``, ``v = st[..., 1]`` as float32, and per row ``stats[y]`` = (min u, max u,
    NaN count u, min v, max v, NaN count v) over the row (NaN left out of min and max)."""
    h, w, _ = st.shape
    for y in prange(h):
        lo_u = np.float32(np.inf)
        hi_u = np.float32(-np.inf)
        lo_v = np.float32(np.inf)
        hi_v = np.float32(-np.inf)
        nan_u = 0
        nan_v = 0
        for x in range(w):
            a = np.float32(st[y, x, 0])
            b = np.float32(st[y, x, 1])
            u[y, x] = a
            v[y, x] = b
            nan_u += 1 if a != a else 0
            nan_v += 1 if b != b else 0
            lo_u = min(lo_u, a) if a == a else lo_u
            hi_u = max(hi_u, a) if a == a else hi_u
            lo_v = min(lo_v, b) if b == b else lo_v
            hi_v = max(hi_v, b) if b == b else hi_v
        stats[y, 0] = lo_u
        stats[y, 1] = hi_u
        stats[y, 2] = nan_u
        stats[y, 3] = lo_v
        stats[y, 4] = hi_v
        stats[y, 5] = nan_v


def split_pair(st: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[float, float], tuple[float, float]]:
    """The two channels of ``st (H, W, 2)`` as C-contiguous float32 (H, W) arrays, with each one's
    (min, max) (both NaN if it holds a NaN), in one parallel pass."""
    h, w, _ = st.shape
    u = np.empty((h, w), np.float32)
    v = np.empty((h, w), np.float32)
    stats = np.empty((h, 6), np.float64)
    _split_pair(st, u, v, stats)
    ext = []
    for a in (0, 3):
        if stats[:, a + 2].any():
            ext.append((np.nan, np.nan))
        else:
            ext.append((float(stats[:, a].min()), float(stats[:, a + 1].max())))
    return u, v, ext[0], ext[1]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _range_rows(u, v, vu: bool, vv: bool, labels, ya: int, yb: int, lo, hi) -> None:
    w = labels.shape[1]
    for y in range(ya, yb):
        for x in range(w):
            lab = labels[y, x]
            if lab > 0:
                a = u[y, x] if vu else u[0, 0]
                b = v[y, x] if vv else v[0, 0]
                lo[lab] = min(lo[lab], min(a, b))
                hi[lab] = max(hi[lab], max(a, b))


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _label_ranges(u, v, labels, nlab: int, nb: int):
    h, w = labels.shape
    vu = u.shape[0] == h and u.shape[1] == w
    vv = v.shape[0] == h and v.shape[1] == w
    nb = max(1, min(h, nb))
    lo = np.full((nb, nlab + 1), np.inf)
    hi = np.full((nb, nlab + 1), -np.inf)
    for b in prange(nb):
        _range_rows(u, v, vu, vv, labels, b * h // nb, (b + 1) * h // nb, lo[b], hi[b])
    return lo, hi


def label_ranges(u: np.ndarray, v: np.ndarray, labels: np.ndarray, nlab: int) -> tuple[np.ndarray, np.ndarray]:
    """Per label ``1..nlab``: (smallest, largest) of the spacings ``u`` and ``v`` ((H, W) or (1, 1))
    over its texels, float64 (nlab,) each; one parallel pass (scipy.ndimage's labelled min and max
    take four)."""
    lo, hi = _label_ranges(u, v, labels, nlab, 4 * numba.get_num_threads())
    return lo.min(axis=0)[1:], hi.max(axis=0)[1:]


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _outside_rows(img, mask, out) -> None:
    h, w, c = img.shape
    for y in prange(h):
        for x in range(w):
            if not mask[y, x]:
                for k in range(c):
                    out[y, x, k] = img[y, x, k]


def outside_copied(img: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """A new (H, W, C) float32 array holding ``img``'s texels outside ``mask`` (the texels inside
    are left for the caller to write), filled in parallel: at 4096^2 RGB a new array's first
    touch costs more than the copy itself, and ``img.copy()`` touches it on one thread."""
    out = np.empty_like(img)
    _outside_rows(img, mask, out)
    return out


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _masked_rows(sp, mask, stats) -> None:
    h, w = sp.shape
    for y in prange(h):
        lo = np.float32(np.inf)
        hi = np.float32(-np.inf)
        bad = 0
        for x in range(w):
            a = sp[y, x]
            inside = mask[y, x]
            ok = a >= np.float32(0.0)  # False for NaN and negatives (+inf is a usable spacing)
            bad += 1 if inside and not ok else 0
            lo = min(lo, a) if inside and ok else lo
            hi = max(hi, a) if inside and ok else hi
        stats[y, 0] = lo
        stats[y, 1] = hi
        stats[y, 2] = bad


def masked_range(sp: np.ndarray, mask: np.ndarray) -> tuple[float, float, int]:
    """(smallest, largest, number of NaN or negative values) of the spacing ``sp`` (H, W) float32
    over the texels of ``mask``; min and max over its usable values (>= 0, +inf included), in one
    parallel pass (boolean indexing and comparisons took several whole-image passes)."""
    stats = np.empty((sp.shape[0], 3), dtype=np.float32)
    _masked_rows(np.ascontiguousarray(sp, dtype=np.float32), np.ascontiguousarray(mask, dtype=np.bool_), stats)
    return float(stats[:, 0].min()), float(stats[:, 1].max()), int(stats[:, 2].sum())
