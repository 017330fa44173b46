"""Fused two-pass FIR Gaussian over row bands: the fast kernel of the default blur level.

The filter is the one of :mod:`skinbake.diffusion.fir_truncated` (direct
separable convolution, d'Eon and Luebke 2007, GPU Gems 3 ch. 14, sec. 14.4.2),
reorganised for speed:

- both 1D passes in one sweep (as a separable filter engine with a ring of
  intermediate rows, e.g. OpenCV's ``FilterEngine``): each band of image rows
  is filtered along U into a ring buffer of ``2 R + 1`` rows, and each output
  row is filtered along V from the ring as soon as its rows are there, so the
  intermediate image never goes to memory;
- channel-planar rows (a planar, zero-padded copy of the image is made once
  per stack, :func:`planar`), so every inner loop is contiguous and
  vectorises (SIMD over texels);
- symmetric taps summed in pairs, ``w_k (x[n - k] + x[n + k])``, four taps per
  loop.

Kernel weights, per output texel ``n`` at local width ``sigma = sigma_mm / spacing[n]`` texels:

- ``sigma < switch`` (:data:`~skinbake.diffusion.discrete_gaussian.SIGMA_SWITCH_TEXELS` unless the
  call says otherwise: the pyramid's coarse blurs take
  :data:`~skinbake.diffusion.discrete_gaussian.COARSE_SWITCH_TEXELS`): Lindeberg's discrete Gaussian (1990, eq. 19;
  :mod:`skinbake.diffusion.discrete_gaussian`), exact variance even below one
  texel, computed per texel by Miller's recurrence (:func:`_discrete`), taps
  up to the radius of the :mod:`~skinbake.diffusion.discrete_gaussian` table;
- otherwise the sampled Gaussian ``w_k = q^(k^2)``, ``q = exp(-1 / (2 sigma^2))``,
  built by the recurrence ``w_k = w_(k-1) q^(2k - 1)`` (two products per tap,
  vectorised over texels), ``q`` from a degree-7 Taylor polynomial of
  ``exp(-z)`` on ``z <= 1 / (2 switch^2) <= 0.32`` (truncation
  error < z^8 / 8! < 3e-9; 2e-12 at the default switch); taps ``k <= ceil(truncate sigma)`` (as
  :func:`skinbake.diffusion.fir_truncated.half_kernel`). Where a chunk of a row
  holds no discrete-Gaussian texel and its taps stay inside the chart, the
  recurrence runs inside the tap loop (:func:`_gen_sym3`: three channels of one
  sigma share each weight), so no weight rows go to memory (with the integer
  range reduction of :func:`_setup`: one 4.3-texel blur of a smoothly stretched
  4096^2 RGB image, one thread, 0.52 s -> 0.46 s).

With ``active`` texels (the pyramid's full-resolution texels of a real UV
layout), a chunk's radius is the largest of the texels whose result is used
(:func:`_setup`'s ``care``): a texel whose sigma is capped does not widen it.
Such calls also take narrower chunks (:data:`ACT_CHUNK` texels instead of
:data:`CHUNK`), so that a chunk's radius follows a varying stretch closer:
the active calls of the scanned head's stack at 4096^2, timed call by call
(best of 5, alternating; two runs), took 2.16 / 2.09 s in chunks of 256,
2.10 / 2.03 s in 64 and 1.98 / 1.92 s in 128 (32: 2.51 s, where the
per-chunk set-up dominates). Within a chunk, each pass computes only the run
from its first to its last texel that is read (along V: the active texels;
along U: the texels within the V radius of one, :func:`reach_and_chunks`), so a
chart border or a sliver's few active texels no longer cost whole chunks; with
the sliding-window count of :func:`reach_and_chunks` (6 ms at 4096^2 against
47 ms for a last-active-row scan down and up plus a chunk pass), the call with
no texel active went from 57 to 23 ms, and the scanned head's six-map stack
took 0.91x the time of whole chunks (best of 3, alternating, Dec 24 2026;
0.91x for the uniform stack on its mask).

The taps are half of such a call, not most of it: the scanned head's
Gaussian 3 (0.432 mm, 13.5 M active texels at 4096^2, the call alone, best
of 3, Dec 17 2026) took 0.26 / 0.31 / 0.35 / 0.40 s at truncate 2 / 3 / 4 /
5, 0.26 s with one constant spacing in every texel (per-texel weights, no
variation) and 0.18 s with the (1, 1) uniform kernel; Gaussian 2 (0.22 mm,
mostly discrete-Gaussian texels, whose Miller weights do not depend on the
truncation) 0.41 / 0.47 / 0.47 / 0.48 s, against 0.29 and 0.17 s. So
limiting each tap's loop to the texels whose own radius reaches it (exact:
the others' weight there is 0; it cuts the head stack's tap-texels from
2.1 G to 1.4 G, estimated in numpy from approximate per-texel radii) did not pay: bit-identical, but the
per-chunk span set-up cost more than the taps saved (the six head calls
0.25 / 0.36 / 0.40 / 0.30 / 0.15 / 0.06 s against 0.22 / 0.32 / 0.34 /
0.25 / 0.14 / 0.06 s; the stack 3.37 s against 3.20 s). Not kept.

Chart safety and borders: normalised convolution over each contiguous run of
chart texels along the line (Knutsson and Westin 1993), exactly as
:func:`skinbake.diffusion.fir_truncated.fir_block`: only taps on the output
texel's own run contribute (run extents to the left / right, above / below)
and the sum is divided by the weights used. Texels outside the mask are
returned unchanged. Lines whose taps all lie inside the run take the
symmetric loop; the others an extent-limited loop.

The caller keeps every local sigma at most :func:`max_sigma_texels` (the
pyramid takes wider blurs to a coarser grid; :func:`fits`).
"""

from __future__ import annotations

import math
import threading

import numba
import numpy as np
from numba import prange, uint64

from skinbake.diffusion.discrete_gaussian import SIGMA_SWITCH_TEXELS, TABLE_DT, TABLE_RADIUS

#: Largest tap radius (texels); with the 4-sigma truncation the widest local sigma is 16 texels.
MAX_RADIUS: int = 64

#: Texels per chunk of a row (the per-texel weight arrays of one chunk stay in L1/L2).
CHUNK: int = 256

#: Texels per chunk of a call with ``active`` texels (<= CHUNK; module docstring): a chunk's radius is
#: its widest needed texel's, so narrower chunks follow a varying stretch closer.
ACT_CHUNK: int = 128

#: Offset of the full-window weight sums in a weight buffer (after MAX_RADIUS + 4 tap rows: the
#: four-tap sweeps of :func:`_weights` may write three rows past the radius).
DEN: int = (MAX_RADIUS + 4) * CHUNK

#: Zero padding on both sides of each planar row (>= MAX_RADIUS; also breaks 4 KiB-multiple strides).
PAD: int = MAX_RADIUS + 8

#: Output rows filtered along V per chunk sweep (the ring holds 2 R + this many rows).
ROWS_PER_GROUP: int = 8

#: Start order of Miller's backward recurrence, ``floor(MILLER_A + MILLER_B sqrt(t))``: 3 to 6 orders
#: above the radius of every table row (float32 result within 1e-7 of scipy's ive, largest
#: intermediate < 1e-6, over 1e-4 <= t < 4; fitted to the radii at TABLE_TAIL).
MILLER_A: float = 5.75
MILLER_B: float = 5.25

#: Rows I_0 .. I_N of the recurrence scratch: the highest start order, floor(MILLER_A + 2 MILLER_B) = 16, + 1.
MILLER_ROWS: int = 17

#: Below this t (texels^2) the discrete Gaussian is taken as the identity (neighbour weight < 5e-5).
TINY_T: float = 1e-4

#: Relative weight below which discrete-Gaussian taps are dropped (the radius of each table row;
#: float32 resolves 6e-8 of the centre tap).
TABLE_TAIL = 1e-7

_SW2 = SIGMA_SWITCH_TEXELS * SIGMA_SWITCH_TEXELS

#: Smallest ``switch`` (texels) a call may take: the sampled Gaussian's ``q = exp(-1 / (2 sigma^2))``
#: comes from :func:`_exp_neg`, whose degree-7 polynomial is within z^8 / 8! < 3e-9 of exp(-z) for
#: z <= 1 / (2 MIN_SWITCH_TEXELS^2) = 0.32.
MIN_SWITCH_TEXELS: float = 1.25

#: LLVM fast-math flags of :func:`_setup`, the one kernel that reads the spacings: reassociation,
#: contraction and cheap reciprocals, but not "no NaN / no inf": +inf spacing (no blur) and NaN
#: spacing outside the mask are legitimate inputs, and under those flags an infinite operand is
#: undefined (a vectorised 0.25 / inf^2 came out NaN). Every later kernel sees finite values only
#: and takes all the flags.
_FASTMATH = {"contract", "reassoc", "nsz", "arcp", "afn"}


def max_sigma_texels(truncate: float) -> float:
    """The widest local sigma (texels) this kernel takes at ``truncate`` sigmas (radius ceil(truncate sigma))."""
    return (MAX_RADIUS - 1) / truncate


def fits(sigma_max_texels: float, truncate: float) -> bool:
    """Whether a blur whose widest local sigma is ``sigma_max_texels`` fits the tap radius."""
    return bool(np.isfinite(sigma_max_texels)) and sigma_max_texels <= max_sigma_texels(truncate)


def table_radii(table: np.ndarray) -> np.ndarray:
    """Per row of the discrete-Gaussian table, the last tap above ``TABLE_TAIL`` of the centre in it or
    any earlier row (int64)."""
    keep = table > TABLE_TAIL * table[:, :1]
    idx = np.arange(table.shape[1])[None, :]
    # running maximum: a row's entry bounds the radius of every row before it
    return np.maximum.accumulate(np.where(keep, idx, 0).max(axis=1)).astype(np.int64)


def planar(img: np.ndarray, chans: np.ndarray | None = None) -> np.ndarray:
    """(C, H, W + 2 PAD) float32 copy of the channels ``chans`` (all by default) of ``img (H, W, K)``,
    zero beyond each row's ends."""
    h, w, k = img.shape
    chans = np.arange(k, dtype=np.int64) if chans is None else np.asarray(chans, dtype=np.int64)
    out = np.empty((chans.shape[0], h, w + 2 * PAD), dtype=np.float32)
    _to_planar(img, chans, out)
    return out


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _to_planar(img, chans, out) -> None:
    h, w, _ = img.shape
    cc = chans.shape[0]
    for y in prange(h):
        for c in range(cc):
            ci = chans[c]
            for x in range(PAD):
                out[c, y, x] = 0.0
                out[c, y, PAD + w + x] = 0.0
            for x in range(w):
                out[c, y, PAD + x] = img[y, x, ci]


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def vertical_extents(mask, cap: int):
    """(up, down) int8 (H, W): texels of the same column run above / below each texel, capped at
    ``cap`` (<= 127; the FIR's MAX_RADIUS + 1 = 65); -1 outside the mask."""
    if cap > 127:
        raise ValueError("vertical_extents: cap must be <= 127 (int8)")
    h, w = mask.shape
    up = np.empty((h, w), dtype=np.int8)
    down = np.empty((h, w), dtype=np.int8)
    nb = (w + 255) // 256
    for b in prange(nb):
        x0 = b * 256
        x1 = min(w, x0 + 256)
        for x in range(x0, x1):
            up[0, x] = 0 if mask[0, x] else -1
        for y in range(1, h):
            for x in range(x0, x1):
                if mask[y, x]:
                    up[y, x] = min(up[y - 1, x] + 1, cap)
                else:
                    up[y, x] = -1
        for x in range(x0, x1):
            down[h - 1, x] = 0 if mask[h - 1, x] else -1
        for y in range(h - 2, -1, -1):
            for x in range(x0, x1):
                if mask[y, x]:
                    down[y, x] = min(down[y + 1, x] + 1, cap)
                else:
                    down[y, x] = -1
    return up, down


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _exp_neg(z):
    """exp(-z) for 0 <= z <= 0.32 (:data:`MIN_SWITCH_TEXELS`): Taylor polynomial of degree 7 (error < z^8 / 8!)."""
    return 1.0 - z * (1.0 - z * (0.5 - z * (1.0 / 6.0 - z * (1.0 / 24.0 - z * (1.0 / 120.0 - z * (
        1.0 / 720.0 - z * (1.0 / 5040.0)))))))


#: Sections of the (6 CHUNK,) per-texel scratch ``st`` used by the sampled-Gaussian kernels (section 0
#: holds t = sigma_texels^2): q, q^2 (:func:`_setup`), then the running w_(k-1), the full-window sum
#: and q^(2k - 1) (:func:`_sampled`, :func:`_gen_sym1`, :func:`_gen_sym3`).
_S_Q = 1
_S_Q2 = 2
_S_W = 3
_S_D = 4
_S_TQ = 5


@numba.njit(cache=True, nogil=True, fastmath=_FASTMATH, error_model="numpy")
def _setup(sp, s0: int, m: int, uniform: int, s2: float, truncate: float, sw2: float, tab_r, st, care,
           usecare: bool):
    """Per texel ``sp[s0 + j]`` (or ``sp[0]`` if ``uniform``), j < m: ``t = sigma_texels^2`` into ``st``
    section 0 and, unless every t is below the switch, the sampled Gaussian's ``q``, ``q^2``
    (sections ``_S_Q``, ``_S_Q2``). Returns (R, any t below the switch, every t below it); R is
    the largest radius of the chunk's texels.

    ``usecare``: only the texels with ``care[s0 + j]`` (flat bool) count; the others' t is
    clamped into their range (their result is not used: it only has to stay finite), so that a
    texel the caller does not need neither widens the chunk's radius nor changes its kernel type.
    """
    um = uint64(m)
    us0 = uint64(s0)
    ch = uint64(CHUNK)
    o_q = uint64(_S_Q) * ch
    o_q2 = uint64(_S_Q2) * ch
    sw2 = np.float32(sw2)
    s2f = np.float32(s2)
    tcap = np.float32(((MAX_RADIUS - 1) / truncate) ** 2)  # max_sigma_texels^2
    for j in range(um):
        u = sp[0] if uniform else sp[us0 + j]
        # sigma_texels^2, at most tcap (only texels the caller does not read are ever capped: see
        # fir_fused's ``active``); u = inf: 0 (no blur). u <= 0 or NaN only occurs outside the mask
        # (the caller sends a chart with zero spacing to the recursive filter): 0 there too
        t = min(s2f / (u * u), tcap) if u > np.float32(0.0) else np.float32(0.0)
        st[j] = t
    # the range of t by an integer reduction over its bits: t >= 0 and finite, so the bit patterns
    # are ordered as the values (LLVM vectorises an integer min / max reduction, not a float one)
    ti = st.view(np.int32)
    bmax = np.int32(0)
    bmin = np.int32(2147483647)
    if usecare:
        for j in range(um):
            b = ti[j]
            c = care[us0 + j]
            bmax = max(bmax, b if c else np.int32(0))
            bmin = min(bmin, b if c else np.int32(2147483647))
        bmin = min(bmin, bmax)  # (no texel to care about: t = 0 for all)
    else:
        for j in range(um):
            b = ti[j]
            bmax = max(bmax, b)
            bmin = min(bmin, b)
    ti[o_q] = bmax  # back to float through the scratch (o_q is written below)
    tmax = st[o_q]
    ti[o_q] = bmin
    tmin = st[o_q]
    if usecare:
        for j in range(um):
            st[j] = min(max(st[j], tmin), tmax)
    rr = 0
    if tmax >= sw2:
        rr = min(MAX_RADIUS, int(math.ceil(truncate * math.sqrt(tmax))))
    anysmall = tmin < sw2
    allsmall = tmax < sw2
    nrow = tab_r.shape[0]
    if anysmall:  # the discrete-Gaussian texels' table radius (tab_r is a running maximum)
        top = int(min(tmax, sw2) / TABLE_DT) + 1
        rr = min(MAX_RADIUS, max(rr, tab_r[min(top, nrow - 1)]))
    if not allsmall:
        for j in range(um):
            z = np.float32(0.5) / max(st[j], sw2)
            q = _exp_neg(z)
            st[o_q + j] = q
            st[o_q2 + j] = q * q
    return rr, anysmall, allsmall


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _tap_state(st, um) -> None:
    """Start the sampled Gaussian's recurrence: ``w_0 = 1``, the full-window sum 1, ``q^(2k - 1) = q``."""
    ch = uint64(CHUNK)
    o_q = uint64(_S_Q) * ch
    o_w = uint64(_S_W) * ch
    o_d = uint64(_S_D) * ch
    o_x = uint64(_S_TQ) * ch
    for j in range(um):
        st[o_w + j] = 1.0
        st[o_d + j] = 1.0
        st[o_x + j] = st[o_q + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _sampled(st, um, rr: int, truncate: float, wt) -> None:
    """The sampled Gaussian's half kernels ``w_k = q^(k^2)`` of :func:`_setup`'s texels into ``wt``
    (rows k = 0..R, and the full-window sum ``w_0 + 2 sum_k w_k`` at ``wt[DEN + j]``)."""
    ch = uint64(CHUNK)
    o_q2 = uint64(_S_Q2) * ch
    o_w = uint64(_S_W) * ch
    o_d = uint64(_S_D) * ch
    o_x = uint64(_S_TQ) * ch
    dn = uint64(DEN)
    thr = np.float32(math.exp(-0.5 * truncate * truncate))
    _tap_state(st, um)
    for j in range(um):
        wt[j] = 1.0
    # four taps per sweep (the state stays in registers in between); a tap past every texel's
    # radius is 0, so the rows up to rr + 3 it may write are harmless (wt has MAX_RADIUS + 4 rows)
    for k in range(1, rr + 1, 4):
        o1 = uint64(k) * ch
        o2 = o1 + ch
        o3 = o2 + ch
        o4 = o3 + ch
        for j in range(um):
            wp = st[o_w + j]
            tq = st[o_x + j]
            qq = st[o_q2 + j]
            live = wp >= thr  # tap k kept while k - 1 <= truncate sigma: k <= ceil(truncate sigma)
            nw = wp * tq
            w1 = nw if live else np.float32(0.0)
            wp = nw if live else wp
            tq = tq * qq if live else tq
            live = wp >= thr
            nw = wp * tq
            w2 = nw if live else np.float32(0.0)
            wp = nw if live else wp
            tq = tq * qq if live else tq
            live = wp >= thr
            nw = wp * tq
            w3 = nw if live else np.float32(0.0)
            wp = nw if live else wp
            tq = tq * qq if live else tq
            live = wp >= thr
            nw = wp * tq
            w4 = nw if live else np.float32(0.0)
            wt[o1 + j] = w1
            wt[o2 + j] = w2
            wt[o3 + j] = w3
            wt[o4 + j] = w4
            st[o_d + j] += np.float32(2.0) * ((w1 + w2) + (w3 + w4))
            st[o_w + j] = nw if live else wp
            st[o_x + j] = tq * qq if live else tq
    for j in range(um):
        wt[dn + j] = st[o_d + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _weights(sp, s0: int, m: int, uniform: int, s2: float, truncate: float, sw2: float, tab_r, wt, st, sr) -> int:
    """Half kernels of the ``m`` texels whose spacing is ``sp[s0 + j]`` (or ``sp[0]`` if ``uniform``).

    Writes ``wt[k * CHUNK + j]`` (k = 0..R, unnormalised, zero beyond each texel's own radius)
    and the full-window sum ``w_0 + 2 sum_k w_k`` at ``wt[DEN + j]``; returns R, the largest
    radius. ``tab_r``: :func:`table_radii`; ``st`` (6 CHUNK,) and ``sr`` (MILLER_ROWS CHUNK,)
    float32 scratch. The loops over texels are branch-free and touch few arrays, so they vectorise.
    """
    rr, anysmall, allsmall = _setup(sp, s0, m, uniform, s2, truncate, sw2, tab_r, st, sp, False)
    _fill(st, sr, uint64(m), rr, anysmall, allsmall, truncate, sw2, wt)
    return rr


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _fill(st, sr, um, rr: int, anysmall: bool, allsmall: bool, truncate: float, sw2: float, wt) -> None:
    """The half kernels of :func:`_setup`'s texels into ``wt`` (see :func:`_weights`)."""
    if not allsmall:
        _sampled(st, um, rr, truncate, wt)
    if anysmall:
        _discrete(st, sr, um, min(rr, TABLE_RADIUS), rr, allsmall, sw2, wt)


#: Sections of the (6 CHUNK,) per-texel scratch ``st`` used by :func:`_discrete` (section 0 holds t).
_S_START = 1  # the start order N
_S_RATIO = 2  # 2 / t, then the sum of the weights kept
_S_SUM = 3  # the sum of I_n over n >= 1, then its normalising factor
_S_PREV = 4  # I_(n+1)
_S_CUR = 5  # I_n


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _miller_sweep(st, sr, n: int, steps: int, um) -> None:
    """``steps`` (1 or 4) steps of Miller's recurrence from order ``n`` down, for the texels of ``st``.

    Step ``n`` makes ``I_(n-1) = I_(n+1) + (2 n / t) I_n``, plus the start value 1e-30 where
    ``n - 1`` is a texel's start order; each ``I_(n-1)`` goes to row ``n - 1`` of ``sr`` and
    (``n - 1 >= 1``) into the running sum. The state ``I_(n+1)``, ``I_n`` stays in registers
    across the steps of one sweep. (One loop over texels touching two arrays at constant offsets,
    in a function of its own: LLVM vectorises it here, not when it is inlined into the caller.)
    """
    ch = uint64(CHUNK)
    o_n = uint64(_S_START) * ch
    o_c = uint64(_S_RATIO) * ch
    o_s = uint64(_S_SUM) * ch
    o_p = uint64(_S_PREV) * ch
    o_q = uint64(_S_CUR) * ch
    zero = np.float32(0.0)
    one = np.float32(1.0)
    eps = np.float32(1e-30)
    fa = np.float32(n)
    o1 = uint64(n - 1) * ch
    if steps == 4:
        fb = np.float32(n - 1)
        fc = np.float32(n - 2)
        fd = np.float32(n - 3)
        fe = np.float32(n - 4)
        o2 = o1 - ch
        o3 = o2 - ch
        o4 = o3 - ch
        last = zero if n == 4 else one  # I_0 is not in the sum
        for j in range(um):
            p = st[o_p + j]
            q = st[o_q + j]
            c = st[o_c + j]
            s = st[o_n + j]
            r1 = p + fa * c * q + (eps if s == fb else zero)
            r2 = q + fb * c * r1 + (eps if s == fc else zero)
            r3 = r1 + fc * c * r2 + (eps if s == fd else zero)
            r4 = r2 + fd * c * r3 + (eps if s == fe else zero)
            sr[o1 + j] = r1
            sr[o2 + j] = r2
            sr[o3 + j] = r3
            sr[o4 + j] = r4
            st[o_s + j] += (r1 + r2) + (r3 + last * r4)
            st[o_p + j] = r3
            st[o_q + j] = r4
    else:
        fb = np.float32(n - 1)
        last = zero if n == 1 else one
        for j in range(um):
            p = st[o_p + j]
            q = st[o_q + j]
            r1 = p + fa * st[o_c + j] * q + (eps if st[o_n + j] == fb else zero)
            sr[o1 + j] = r1
            st[o_s + j] += last * r1
            st[o_p + j] = q
            st[o_q + j] = r1


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _discrete(st, sr, um, kt: int, rr: int, allsmall: bool, sw2: float, wt) -> None:
    """Lindeberg's discrete Gaussian ``T(n; t) = exp(-t) I_n(t)`` (1990, eq. 19) for the texels with
    ``t = st[j] < sw2`` (the call's switch squared), taps ``n = 0..kt``, into ``wt`` (and 0 for ``kt < n <= rr``).

    ``I_n(t)`` by Miller's backward recurrence ``I_(n-1) = I_(n+1) + (2 n / t) I_n`` (Abramowitz and
    Stegun 1964, 9.6.26; downwards is the stable direction), started at each texel's own
    ``N = floor(MILLER_A + MILLER_B sqrt(t))`` (3 to 6 orders above its radius) with
    ``I_(N+1) = 0``, ``I_N = 1e-30`` (so float32 neither overflows nor underflows for
    t >= TINY_T) and normalised by ``I_0 + 2 sum_n I_n = exp(t)`` (A&S 9.6.37): within 1e-7 of
    scipy's ``ive``. Texels with ``t < TINY_T`` take the identity (the first neighbour's weight
    would be t / 2 < 5e-5). The normalised convolution divides by the weights' sum.
    ``st`` (6 CHUNK,) per-texel scratch (sections ``_S_*``), ``sr`` (MILLER_ROWS CHUNK,) the rows I_n.
    """
    ch = uint64(CHUNK)
    o_n = uint64(_S_START) * ch
    o_c = uint64(_S_RATIO) * ch
    o_s = uint64(_S_SUM) * ch
    o_p = uint64(_S_PREV) * ch
    o_q = uint64(_S_CUR) * ch
    sw2 = np.float32(sw2)
    tiny = np.float32(TINY_T)
    zero = np.float32(0.0)
    dn = uint64(DEN)
    for j in range(um):  # per-texel start order
        t = st[j]
        n0 = np.float32(math.floor(np.float32(MILLER_A) + np.float32(MILLER_B) * math.sqrt(t)))
        st[o_n + j] = n0 if (t < sw2 and t >= tiny) else np.float32(-1.0)
        st[o_c + j] = np.float32(2.0) / max(t, tiny)
        st[o_s + j] = zero
        st[o_p + j] = zero
        st[o_q + j] = zero
    top = 0
    for j in range(um):
        top = max(top, int(st[o_n + j]))
    n = top + 1
    while n >= 4:
        _miller_sweep(st, sr, n, 4, um)
        n -= 4
    while n >= 1:
        _miller_sweep(st, sr, n, 1, um)
        n -= 1
    for k in range(top + 1, kt + 1):  # above every start order I_n is 0 (rows 0..top were written)
        o = uint64(k) * ch
        for j in range(um):
            sr[o + j] = zero
    for j in range(um):
        st[o_s + j] = np.float32(1.0) / (sr[j] + np.float32(2.0) * st[o_s + j]) if st[o_n + j] >= 0 else zero
        st[o_c + j] = zero  # now the sum of the weights kept
    for k in range(kt + 1):
        o = uint64(k) * ch
        two = np.float32(1.0 if k == 0 else 2.0)
        idv = np.float32(1.0 if k == 0 else 0.0)
        for j in range(um):
            t = st[j]
            small = allsmall or t < sw2
            w = sr[o + j] * st[o_s + j]
            w = w if t >= tiny else idv
            st[o_c + j] += two * w if small else zero
            wt[o + j] = w if small else wt[o + j]
    for k in range(kt + 1, rr + 1):
        o = uint64(k) * ch
        for j in range(um):
            wt[o + j] = zero if (allsmall or st[j] < sw2) else wt[o + j]
    for j in range(um):
        wt[dn + j] = st[o_c + j] if (allsmall or st[j] < sw2) else wt[dn + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _sym_scalar(dst, d0, src, b0, pp, pm, w, r: int, m) -> None:
    """``dst[d0 + j] = w_0 src[b0 + j] + sum_k w_k (src[pp_k + j] + src[pm_k + j])`` (normalised ``w``).

    ``pp[k]``, ``pm[k]``: uint64 positions of taps +k and -k for ``j = 0``."""
    w0 = w[0]
    for j in range(m):
        dst[d0 + j] = w0 * src[b0 + j]
    k = 1
    while k + 3 <= r:
        p1 = pp[k]
        m1 = pm[k]
        p2 = pp[k + 1]
        m2 = pm[k + 1]
        p3 = pp[k + 2]
        m3 = pm[k + 2]
        p4 = pp[k + 3]
        m4 = pm[k + 3]
        w1 = w[k]
        w2 = w[k + 1]
        w3 = w[k + 2]
        w4 = w[k + 3]
        for j in range(m):
            dst[d0 + j] += (w1 * (src[p1 + j] + src[m1 + j]) + w2 * (src[p2 + j] + src[m2 + j])
                            + w3 * (src[p3 + j] + src[m3 + j]) + w4 * (src[p4 + j] + src[m4 + j]))
        k += 4
    while k <= r:
        p1 = pp[k]
        m1 = pm[k]
        w1 = w[k]
        for j in range(m):
            dst[d0 + j] += w1 * (src[p1 + j] + src[m1 + j])
        k += 1


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _sym_vector(dst, d0, src, b0, pp, pm, wt, r: int, m) -> None:
    """As :func:`_sym_scalar` with per-texel weights ``wt[k * CHUNK + j]``, divided by ``wt[DEN + j]``."""
    for j in range(m):
        dst[d0 + j] = wt[j] * src[b0 + j]
    ch = uint64(CHUNK)
    k = 1
    while k + 3 <= r:
        p1 = pp[k]
        m1 = pm[k]
        p2 = pp[k + 1]
        m2 = pm[k + 1]
        p3 = pp[k + 2]
        m3 = pm[k + 2]
        p4 = pp[k + 3]
        m4 = pm[k + 3]
        o1 = uint64(k) * ch
        o2 = o1 + ch
        o3 = o2 + ch
        o4 = o3 + ch
        for j in range(m):
            dst[d0 + j] += (wt[o1 + j] * (src[p1 + j] + src[m1 + j]) + wt[o2 + j] * (src[p2 + j] + src[m2 + j])
                            + wt[o3 + j] * (src[p3 + j] + src[m3 + j]) + wt[o4 + j] * (src[p4 + j] + src[m4 + j]))
        k += 4
    while k <= r:
        p1 = pp[k]
        m1 = pm[k]
        o1 = uint64(k) * ch
        for j in range(m):
            dst[d0 + j] += wt[o1 + j] * (src[p1 + j] + src[m1 + j])
        k += 1
    dn = uint64(DEN)
    for j in range(m):
        dst[d0 + j] = dst[d0 + j] / wt[dn + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _gen_step(wp, tq, qq, thr):
    """One step of the sampled Gaussian's recurrence (see :func:`_sampled`): (w_k, w_k or w_(k-1)
    once past the texel's radius, the next q^(2k - 1))."""
    live = wp >= thr
    nw = wp * tq
    return (nw if live else np.float32(0.0)), (nw if live else wp), (tq * qq if live else tq)


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _gen_sym1(dst, d0, src, b0, pp, pm, st, r: int, m, thr) -> None:
    """As :func:`_sym_vector` with the sampled-Gaussian weights of :func:`_setup`'s texels generated
    on the fly (the recurrence of :func:`_sampled`, same weights): no weight rows go to memory."""
    ch = uint64(CHUNK)
    o_q2 = uint64(_S_Q2) * ch
    o_w = uint64(_S_W) * ch
    o_d = uint64(_S_D) * ch
    o_x = uint64(_S_TQ) * ch
    _tap_state(st, m)
    for j in range(m):
        dst[d0 + j] = src[b0 + j]
    k = 1
    while k + 3 <= r:
        p1 = pp[k]
        m1 = pm[k]
        p2 = pp[k + 1]
        m2 = pm[k + 1]
        p3 = pp[k + 2]
        m3 = pm[k + 2]
        p4 = pp[k + 3]
        m4 = pm[k + 3]
        for j in range(m):
            qq = st[o_q2 + j]
            w1, wp, tq = _gen_step(st[o_w + j], st[o_x + j], qq, thr)
            w2, wp, tq = _gen_step(wp, tq, qq, thr)
            w3, wp, tq = _gen_step(wp, tq, qq, thr)
            w4, wp, tq = _gen_step(wp, tq, qq, thr)
            dst[d0 + j] += (w1 * (src[p1 + j] + src[m1 + j]) + w2 * (src[p2 + j] + src[m2 + j])
                            + w3 * (src[p3 + j] + src[m3 + j]) + w4 * (src[p4 + j] + src[m4 + j]))
            st[o_d + j] += np.float32(2.0) * ((w1 + w2) + (w3 + w4))
            st[o_w + j] = wp
            st[o_x + j] = tq
        k += 4
    while k <= r:
        p1 = pp[k]
        m1 = pm[k]
        for j in range(m):
            w1, wp, tq = _gen_step(st[o_w + j], st[o_x + j], st[o_q2 + j], thr)
            dst[d0 + j] += w1 * (src[p1 + j] + src[m1 + j])
            st[o_d + j] += np.float32(2.0) * w1
            st[o_w + j] = wp
            st[o_x + j] = tq
        k += 1
    for j in range(m):
        dst[d0 + j] = dst[d0 + j] / st[o_d + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _gen_sym3(dst, d0, dstep, src, b0, sstep, pp, pm, st, r: int, m, thr) -> None:
    """:func:`_gen_sym1` for three channels of one sigma at once (planes ``sstep`` apart in ``src``,
    ``dstep`` in ``dst``): each weight is generated once and used three times."""
    ch = uint64(CHUNK)
    o_q2 = uint64(_S_Q2) * ch
    o_w = uint64(_S_W) * ch
    o_d = uint64(_S_D) * ch
    o_x = uint64(_S_TQ) * ch
    da = d0
    db = d0 + dstep
    dc = db + dstep
    sb = sstep
    sc = sstep + sstep
    _tap_state(st, m)
    for j in range(m):
        dst[da + j] = src[b0 + j]
        dst[db + j] = src[b0 + sb + j]
        dst[dc + j] = src[b0 + sc + j]
    k = 1
    while k + 1 <= r:
        p1 = pp[k]
        m1 = pm[k]
        p2 = pp[k + 1]
        m2 = pm[k + 1]
        for j in range(m):
            qq = st[o_q2 + j]
            w1, wp, tq = _gen_step(st[o_w + j], st[o_x + j], qq, thr)
            w2, wp, tq = _gen_step(wp, tq, qq, thr)
            dst[da + j] += w1 * (src[p1 + j] + src[m1 + j]) + w2 * (src[p2 + j] + src[m2 + j])
            dst[db + j] += (w1 * (src[p1 + sb + j] + src[m1 + sb + j])
                            + w2 * (src[p2 + sb + j] + src[m2 + sb + j]))
            dst[dc + j] += (w1 * (src[p1 + sc + j] + src[m1 + sc + j])
                            + w2 * (src[p2 + sc + j] + src[m2 + sc + j]))
            st[o_d + j] += np.float32(2.0) * (w1 + w2)
            st[o_w + j] = wp
            st[o_x + j] = tq
        k += 2
    while k <= r:
        p1 = pp[k]
        m1 = pm[k]
        for j in range(m):
            w1, wp, tq = _gen_step(st[o_w + j], st[o_x + j], st[o_q2 + j], thr)
            dst[da + j] += w1 * (src[p1 + j] + src[m1 + j])
            dst[db + j] += w1 * (src[p1 + sb + j] + src[m1 + sb + j])
            dst[dc + j] += w1 * (src[p1 + sc + j] + src[m1 + sc + j])
            st[o_d + j] += np.float32(2.0) * w1
            st[o_w + j] = wp
            st[o_x + j] = tq
        k += 1
    for j in range(m):
        inv = np.float32(1.0) / st[o_d + j]
        dst[da + j] = dst[da + j] * inv
        dst[db + j] = dst[db + j] * inv
        dst[dc + j] = dst[dc + j] * inv


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _asym(dst, d0, src, b0, pp, pm, wt, lo, hi, r: int, m, acc, plain: int) -> None:
    """Extent-limited taps: ``-k`` only where ``k <= lo[j]``, ``+k`` only where ``k <= hi[j]``, divided
    by the weights used (normalised convolution) or, when ``plain``, by the full window's
    ``wt[DEN + j]`` (the taps beyond the run count as zeros: a plain convolution).

    ``lo[j] < 0`` (outside the mask) leaves ``dst = src`` (the centre weight alone)."""
    for j in range(m):
        dst[d0 + j] = wt[j] * src[b0 + j]
        acc[j] = wt[j]
    ch = uint64(CHUNK)
    for k in range(1, r + 1):
        p1 = pp[k]
        m1 = pm[k]
        o1 = uint64(k) * ch
        for j in range(m):
            wk = wt[o1 + j]
            wl = wk if k <= lo[j] else np.float32(0.0)
            wr = wk if k <= hi[j] else np.float32(0.0)
            dst[d0 + j] += wl * src[m1 + j] + wr * src[p1 + j]
            acc[j] += wl + wr
    dn = uint64(DEN)
    for j in range(m):
        if plain and lo[j] >= 0:
            dst[d0 + j] = dst[d0 + j] / wt[dn + j]
        else:
            dst[d0 + j] = dst[d0 + j] / acc[j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _broadcast(w, r: int, m: int, wt) -> None:
    """A uniform half kernel ``w`` (normalised: its full window sums to 1) into the per-texel layout of
    :func:`_weights`."""
    for k in range(r + 1):
        wk = w[k]
        for j in range(m):
            wt[k * CHUNK + j] = wk
    for j in range(m):
        wt[DEN + j] = np.float32(1.0)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _row_extents(mask, y: int, w: int, lo, hi) -> int:
    """Run extents left / right of each texel of row ``y`` (-1 outside); returns the in-mask count."""
    n = 0
    run = -1
    for x in range(w):
        if mask[y, x]:
            run += 1
            lo[x] = run
            n += 1
        else:
            run = -1
            lo[x] = -1
    run = -1
    for x in range(w - 1, -1, -1):
        if mask[y, x]:
            run += 1
            hi[x] = run
        else:
            run = -1
            hi[x] = -1
    return n


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def uniform_kernel(spacing: float, s2: float, truncate: float, tab_r, sw2: float = _SW2):
    """(normalised half kernel (MAX_RADIUS + 1,) float32, radius) at one spacing, as :func:`_weights`."""
    sp = np.full(1, spacing, dtype=np.float32)
    wt = np.zeros(DEN + CHUNK, dtype=np.float32)
    st = np.empty(6 * CHUNK, dtype=np.float32)
    sr = np.empty(MILLER_ROWS * CHUNK, dtype=np.float32)
    r = _weights(sp, 0, 1, 1, s2, truncate, sw2, tab_r, wt, st, sr)
    w = np.zeros(MAX_RADIUS + 1, dtype=np.float32)
    d = 0.0
    for k in range(r + 1):
        d += wt[k * CHUNK] * (1.0 if k == 0 else 2.0)
    for k in range(r + 1):
        w[k] = wt[k * CHUNK] / d
    return w, r


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _interleave(dst, d0, acc, cc: int, m) -> None:
    """``dst[d0 + j C + c] = acc[c CHUNK + j]``, with constant strides for C = 1, 3, 4 (vectorised)."""
    ch = uint64(CHUNK)
    if cc == 3:
        for j in range(m):
            dst[d0 + uint64(3) * j] = acc[j]
            dst[d0 + uint64(3) * j + uint64(1)] = acc[ch + j]
            dst[d0 + uint64(3) * j + uint64(2)] = acc[uint64(2) * ch + j]
    elif cc == 4:
        for j in range(m):
            dst[d0 + uint64(4) * j] = acc[j]
            dst[d0 + uint64(4) * j + uint64(1)] = acc[ch + j]
            dst[d0 + uint64(4) * j + uint64(2)] = acc[uint64(2) * ch + j]
            dst[d0 + uint64(4) * j + uint64(3)] = acc[uint64(3) * ch + j]
    elif cc == 1:
        for j in range(m):
            dst[d0 + j] = acc[j]
    else:
        ucc = uint64(cc)
        for c in range(cc):
            for j in range(m):
                dst[d0 + ucc * j + uint64(c)] = acc[uint64(c) * ch + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _put_active(dst, d0, oc: int, ochans, dense: bool, ratio: bool, acc, cc: int, act, a0, m) -> None:
    """An active call's chunk run into ``out``: for the texels ``j < m`` with ``act[a0 + j]``,
    ``dst[d0 + j oc + ochans[c]] = acc[c CHUNK + j]``, c < C; with ``ratio``, ``acc[c CHUNK + j]``
    divided by the last channel's ``acc[(C - 1) CHUNK + j]`` (where that is above 1e-30), c < C - 1.

    A run whose texels are all active, with ``ochans`` = 0 .. C - 1 and ``oc`` = C (``dense``), is
    written as :func:`_interleave` (vectorised); the others channel by channel. (One texel at a
    time with the channel loop inside: a smooth stretch field's 4.3-texel blur at 4096^2 with every
    texel active took 0.33-0.38 s against 0.30-0.31 s written so, best of 7-9; on the scanned head's
    stack the gain was within the machine's noise.)"""
    every = not ratio
    for j in range(m):
        every = every and act[a0 + j]
    if dense and every:
        _interleave(dst, d0, acc, cc, m)
        return
    uoc = uint64(oc)
    ch = uint64(CHUNK)
    dc = uint64(cc - 1) * ch
    tiny = np.float32(1e-30)
    for c in range(cc - 1 if ratio else cc):
        o = d0 + uint64(ochans[c])
        a = uint64(c) * ch
        for j in range(m):
            if ratio:
                den = acc[dc + j]
                if act[a0 + j] and den > tiny:
                    dst[o + uoc * j] = acc[a + j] / den
            elif act[a0 + j]:
                dst[o + uoc * j] = acc[a + j]


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy", inline="always")
def _chunk_kernel(sp, s0: int, m: int, s2: float, truncate: float, sw2: float, tab_r, wt, st, sr, lazy, g: int, care,
                  usecare: bool) -> int:
    """:func:`_setup` for one chunk and sigma group ``g``; the weight rows are filled (:func:`_fill`)
    only where a texel takes the discrete Gaussian, else ``lazy[g]`` is set: the symmetric loops
    generate the weights on the fly. Returns the chunk's radius."""
    rr, anysmall, allsmall = _setup(sp, s0, m, 0, s2, truncate, sw2, tab_r, st, care, usecare)
    lazy[g] = not anysmall
    if anysmall:
        _fill(st, sr, uint64(m), rr, anysmall, allsmall, truncate, sw2, wt)
    return rr


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _span(flags, base: int, x0: int, m: int) -> tuple[int, int]:
    """(first x, count) of the smallest run of texels ``x0 .. x0 + m - 1`` of a row holding every one
    whose ``flags[base + x]`` is set; count 0 when none is."""
    a = 0
    while a < m and not flags[base + x0 + a]:
        a += 1
    if a == m:
        return x0, 0
    b = m
    while not flags[base + x0 + b - 1]:
        b -= 1
    return x0 + a, b - a


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _band(y0: int, y1: int, src, out, img, chans, mask, full: int, up, down, su, vu: int, sv, vv: int,
          groups, fuse, gs2, wu, ru, wvu, rvu, rvmax: int, truncate: float, sw2: float, tab_r, act, need, rc, ochans,
          place, achunk: int, plain: int) -> None:
    """Output rows ``y0 .. y1`` (see the module docstring).

    src (C, H, W + 2 PAD) planar input; out (H, W, C); img (H, W, K) with the
    channels ``chans`` (C,) filtered; su, sv flat spacings ((H W,) when
    ``vu`` / ``vv``, else unused); groups (C,) channel -> sigma group; fuse (C,) 3 where channels
    c .. c + 2 share a group (filtered together where the weights are generated on the fly), else 1;
    gs2 (G,) sigma_mm^2;
    wu, wvu (G, MAX_RADIUS + 1) uniform kernels along U / V with radii ru, rvu;
    rvmax the largest V radius (ring of 2 rvmax + 1 rows).
    act (H, W) bool, need (H, W) bool and rc (H, chunks) uint8 (:func:`reach_and_chunks` of
    ``act``), ochans (C,): with an ``act`` of shape (H, W), only its texels are
    computed and written, to ``out[..., ochans[c]]`` (``out`` (H', W', K), the texel (y, x) at
    (y + place[0], x + place[1]); ``place[2]``: the ratio of each channel to the last one instead,
    which is not written, where the last is above 1e-30), and a chunk's radius is
    the largest of its texels in ``act`` (pass along V) or ``need`` (along U: the texels the pass
    along V reads); (1, 1): every texel, ``out`` (H, W, C).
    """
    cc, hh, rs = src.shape
    ww = rs - 2 * PAD
    ng = gs2.shape[0]
    nslot = 2 * rvmax + ROWS_PER_GROUP
    # (allocated here: a ring from one buffer shared by the bands ran 10% slower, cache placement)
    ring = np.zeros(nslot * cc * rs, dtype=np.float32)
    flat_src = src.reshape(-1)
    flat_out = out.reshape(-1)
    flat_img = img.reshape(-1)
    ic = img.shape[2]
    useact = act.shape[0] == hh and act.shape[1] == ww and act.shape[0] * act.shape[1] > 1
    cw = achunk if useact else CHUNK  # texels per chunk (rc's columns with active texels)
    flat_act = act.reshape(-1)
    flat_need = need.reshape(-1)
    oc = out.shape[2]
    ow = out.shape[1]
    oy = place[0]
    ox = place[1]
    ratio = place[2] != 0
    dense = oc == cc  # out's channels are the filtered ones in order: whole active runs interleave
    for c in range(cc):
        dense = dense and ochans[c] == c
    wsz = DEN + CHUNK
    wt = np.zeros(ng * wsz, dtype=np.float32)
    ssz = 6 * CHUNK
    st = np.empty(ng * ssz, dtype=np.float32)  # per group: the kernels' per-texel state (_setup)
    sr = np.empty(MILLER_ROWS * CHUNK, dtype=np.float32)
    wrk = np.empty(CHUNK, dtype=np.float32)
    lazy = np.zeros(ng, dtype=np.bool_)  # per group: sampled weights generated on the fly (no rows in wt)
    thr = np.float32(math.exp(-0.5 * truncate * truncate))
    acc = np.empty(cc * CHUNK, dtype=np.float32)
    lo = np.empty(ww, dtype=np.int32)
    hi = np.empty(ww, dtype=np.int32)
    vlo = np.empty(CHUNK, dtype=np.int32)
    vhi = np.empty(CHUNK, dtype=np.int32)
    rad = np.zeros(ng, dtype=np.int64)
    pp = np.empty(MAX_RADIUS + 1, dtype=np.uint64)
    pm = np.empty(MAX_RADIUS + 1, dtype=np.uint64)
    anyrow = np.empty(ROWS_PER_GROUP, dtype=np.bool_)
    plane = uint64(rs)
    cplane = uint64(rs) * uint64(hh)
    slot = uint64(cc * rs)
    nxt = max(0, y0 - rvmax)
    for yg in range(y0, y1, ROWS_PER_GROUP):
        ye = min(y1, yg + ROWS_PER_GROUP)
        last = min(hh - 1, ye - 1 + rvmax)
        # --- pass along U into the ring, rows up to the group's last + R ------------------
        while nxt <= last:
            yy = nxt
            nxt += 1
            if useact:
                needed = False
                for ci in range(rc.shape[1]):
                    if rc[yy, ci] & 2:
                        needed = True
                        break
                if not needed:
                    continue  # no active texel within rvmax rows: never read
            if not full:
                if _row_extents(mask, yy, ww, lo, hi) == 0:
                    continue  # no chart texel: never read with a non-zero weight
            sbase = uint64(PAD) + uint64(yy) * plane
            rbase = uint64(yy % nslot) * slot + uint64(PAD)
            for xc in range(0, ww, cw):
                x0 = xc
                m = min(cw, ww - xc)
                if useact:
                    if not rc[yy, xc // cw] & 2:
                        continue
                    x0, m = _span(flat_need, yy * ww, xc, m)  # only the texels the pass along V reads
                    if m == 0:
                        continue
                um = uint64(m)
                for g in range(ng):
                    if vu:
                        rad[g] = _chunk_kernel(su, yy * ww + x0, m, gs2[g], truncate, sw2, tab_r, wt[g * wsz:],
                                               st[g * ssz:], sr, lazy, g, flat_need, useact)
                    else:
                        rad[g] = ru[g]
                inner = True
                for g in range(ng):
                    r = rad[g]
                    if full:
                        if x0 < r or x0 + m + r > ww:
                            inner = False
                    else:
                        for j in range(m):
                            if lo[x0 + j] < r or hi[x0 + j] < r:
                                inner = False
                                break
                if full and not inner:
                    for j in range(m):
                        lo[x0 + j] = x0 + j
                        hi[x0 + j] = ww - 1 - x0 - j
                c = 0
                while c < cc:
                    g = groups[c]
                    r = rad[g]
                    nc = 1
                    b0 = sbase + uint64(c) * cplane + uint64(x0)
                    d0 = rbase + uint64(c) * plane + uint64(x0)
                    for k in range(r + 1):
                        pp[k] = b0 + uint64(k)
                        pm[k] = b0 - uint64(k)
                    if inner:
                        if not vu:
                            _sym_scalar(ring, d0, flat_src, b0, pp, pm, wu[g], r, um)
                        elif not lazy[g]:
                            _sym_vector(ring, d0, flat_src, b0, pp, pm, wt[g * wsz:], r, um)
                        elif fuse[c] == 3:
                            _gen_sym3(ring, d0, plane, flat_src, b0, cplane, pp, pm, st[g * ssz:], r, um, thr)
                            nc = 3
                        else:
                            _gen_sym1(ring, d0, flat_src, b0, pp, pm, st[g * ssz:], r, um, thr)
                    else:
                        if not vu:
                            _broadcast(wu[g], r, m, wt[g * wsz:])
                        elif lazy[g]:  # the extent-limited loop reads weight rows
                            _sampled(st[g * ssz:], um, r, truncate, wt[g * wsz:])
                            lazy[g] = False
                        _asym(ring, d0, flat_src, b0, pp, pm, wt[g * wsz:], lo[x0:], hi[x0:], r, um, wrk, plain)
                    c += nc
        # --- pass along V from the ring, the group's rows chunk by chunk (the chunk's ring
        # window stays in L1 across the rows) ------------------------------------------------
        for y in range(yg, ye):
            anyrow[y - yg] = True
            if useact:
                anyrow[y - yg] = False
                for ci in range(rc.shape[1]):
                    if rc[y, ci] & 1:
                        anyrow[y - yg] = True
                        break
            elif not full:
                anyrow[y - yg] = False
                for x in range(ww):
                    if mask[y, x]:
                        anyrow[y - yg] = True
                        break
                if not anyrow[y - yg]:
                    obase = y * ww * cc
                    ibase = y * ww * ic
                    for j in range(ww):
                        for c in range(cc):
                            flat_out[obase + j * cc + c] = flat_img[ibase + j * ic + chans[c]]
        for xc in range(0, ww, cw):
            for y in range(yg, ye):
                if not anyrow[y - yg]:
                    continue
                x0 = xc
                m = min(cw, ww - xc)
                if useact:
                    if not rc[y, xc // cw] & 1:
                        continue
                    x0, m = _span(flat_act, y * ww, xc, m)  # only the active texels
                    if m == 0:
                        continue
                um = uint64(m)
                rmax = 0
                for g in range(ng):
                    if vv:
                        rad[g] = _chunk_kernel(sv, y * ww + x0, m, gs2[g], truncate, sw2, tab_r, wt[g * wsz:],
                                               st[g * ssz:], sr, lazy, g, flat_act, useact)
                    else:
                        rad[g] = rvu[g]
                    rmax = max(rmax, rad[g])
                if full:
                    inner = y >= rmax and y + rmax < hh
                    if not inner:
                        for j in range(m):
                            vlo[j] = y
                            vhi[j] = hh - 1 - y
                else:
                    inner = True
                    for j in range(m):
                        vlo[j] = up[y, x0 + j]
                        vhi[j] = down[y, x0 + j]
                        if vlo[j] < rmax or vhi[j] < rmax:
                            inner = False
                c = 0
                while c < cc:
                    g = groups[c]
                    r = rad[g]
                    nc = 1
                    coff = uint64(c) * plane + uint64(PAD + x0)
                    b0 = uint64(y % nslot) * slot + coff
                    for k in range(r + 1):
                        pp[k] = uint64((y + k) % nslot) * slot + coff
                        pm[k] = uint64((y - k + nslot * (MAX_RADIUS + 1)) % nslot) * slot + coff
                    a0 = uint64(c * CHUNK)
                    if inner:
                        if not vv:
                            _sym_scalar(acc, a0, ring, b0, pp, pm, wvu[g], r, um)
                        elif not lazy[g]:
                            _sym_vector(acc, a0, ring, b0, pp, pm, wt[g * wsz:], r, um)
                        elif fuse[c] == 3:
                            _gen_sym3(acc, a0, uint64(CHUNK), ring, b0, plane, pp, pm, st[g * ssz:], r, um, thr)
                            nc = 3
                        else:
                            _gen_sym1(acc, a0, ring, b0, pp, pm, st[g * ssz:], r, um, thr)
                    else:
                        if not vv:
                            _broadcast(wvu[g], r, m, wt[g * wsz:])
                        elif lazy[g]:  # the extent-limited loop reads weight rows
                            _sampled(st[g * ssz:], um, r, truncate, wt[g * wsz:])
                            lazy[g] = False
                        _asym(acc, a0, ring, b0, pp, pm, wt[g * wsz:], vlo, vhi, r, um, wrk, plain)
                    c += nc
                # interleave into the output row; texels outside the mask keep the input
                ob = (y * ww + x0) * cc
                if useact:
                    ab = ((y + oy) * ow + x0 + ox) * oc  # (ratio: the chart borders' N / D, exact_at)
                    _put_active(flat_out, uint64(ab), oc, ochans, dense, ratio, acc, cc, flat_act,
                                uint64(y * ww + x0), um)
                elif full:
                    _interleave(flat_out, uint64(ob), acc, cc, um)
                else:
                    ib = (y * ww + x0) * ic
                    for j in range(m):
                        if mask[y, x0 + j]:
                            for c in range(cc):
                                flat_out[ob + j * cc + c] = acc[c * CHUNK + j]
                        else:
                            for c in range(cc):
                                flat_out[ob + j * cc + c] = flat_img[ib + j * ic + chans[c]]


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _bands_parallel(nb: int, src, out, img, chans, mask, full, up, down, su, vu, sv, vv, groups, fuse, gs2, wu, ru,
                    wvu, rvu, rvmax, truncate, sw2, tab_r, act, need, rc, ochans, place, cw, plain) -> None:
    hh = src.shape[1]
    step = (hh + nb - 1) // nb
    for b in prange(nb):
        _band(b * step, min(hh, (b + 1) * step), src, out, img, chans, mask, full, up, down, su, vu, sv, vv, groups,
              fuse, gs2, wu, ru, wvu, rvu, rvmax, truncate, sw2, tab_r, act, need, rc, ochans, place, cw, plain)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _bands_serial(nb: int, src, out, img, chans, mask, full, up, down, su, vu, sv, vv, groups, fuse, gs2, wu, ru,
                  wvu, rvu, rvmax, truncate, sw2, tab_r, act, need, rc, ochans, place, cw, plain) -> None:
    _band(0, src.shape[1], src, out, img, chans, mask, full, up, down, su, vu, sv, vv, groups, fuse, gs2, wu, ru, wvu,
          rvu, rvmax, truncate, sw2, tab_r, act, need, rc, ochans, place, cw, plain)


#: Images smaller than this run on one thread.
PARALLEL_MIN_TEXELS = 256 * 256

#: Row bands per thread (load balance against the ring's halo rows recomputed per band).
BANDS_PER_THREAD = 2


def _axis_radius(s_max_t: float, s_min_t: float, truncate: float, tab_r: np.ndarray,
                 switch: float = SIGMA_SWITCH_TEXELS) -> int:
    """An upper bound of the radii :func:`_weights` returns for local sigmas in [s_min_t, s_max_t]
    (the sampled Gaussian from ``switch`` texels up)."""
    r = 0
    if s_max_t >= switch:
        r = int(np.ceil(truncate * s_max_t))
    if s_min_t < switch:
        top = min(s_max_t, switch) ** 2 / TABLE_DT
        r = max(r, int(tab_r[: min(int(top) + 2, tab_r.shape[0])].max()))
    return min(r, MAX_RADIUS)


def reach_and_chunks(act: np.ndarray, reach: int, cw: int, need: np.ndarray) -> np.ndarray:
    """The texels and chunks an ``active`` call computes: ``need`` (H, W) bool set where a texel of
    ``act`` (H, W) bool lies within ``reach`` rows in the same column (the texels whose pass along U
    the pass along V of an active texel reads); returns (H, chunks of ``cw`` texels) uint8, bit 0
    where the row's chunk holds an active texel (its pass along V runs), bit 1 where it holds a
    ``need`` texel (its pass along U runs)."""
    h, w = act.shape
    rc = np.zeros((h, (w + cw - 1) // cw), dtype=np.uint8)
    _reach_and_chunks(act.view(np.uint8), int(reach), int(cw), need.view(np.uint8), rc)
    return rc


@numba.njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _reach_and_chunks(act, reach: int, cw: int, need, rc) -> None:
    """:func:`reach_and_chunks` in blocks of whole chunks (about 256 columns), one pass down each:
    per column, the count of active texels in the window of rows ``y - reach .. y + reach``
    (uint8: at most 2 MAX_RADIUS + 1 = 129), slid by one row (the row ``reach`` below comes in,
    the one ``reach + 1`` above goes out), so that each row is a few vectorised byte operations
    (the last active row per column, in int32, scanned down and up again, took 34 ms at 4096^2
    with two threads)."""
    h, w = act.shape
    per = max(1, 256 // cw) * cw
    nb = (w + per - 1) // per
    for b in prange(nb):
        _reach_block(act, h, w, reach, cw, b * per, min(w, b * per + per), need, rc)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _reach_block(act, h: int, w: int, reach: int, cw: int, x0: int, x1: int, need, rc) -> None:
    """Columns ``x0 .. x1 - 1`` (whole chunks) of :func:`_reach_and_chunks` (flat arrays and unsigned
    offsets, so that the loops over columns vectorise)."""
    n = uint64(x1 - x0)
    uw = uint64(w)
    fa = act.reshape(-1)
    fn = need.reshape(-1)
    cnt = np.zeros(x1 - x0, dtype=np.uint8)
    one = np.uint8(1)
    zero = np.uint8(0)
    for y in range(min(reach, h)):
        base = uint64(y) * uw + uint64(x0)
        for i in range(n):
            cnt[i] = cnt[i] + fa[base + i]
    for y in range(h):
        if y + reach < h:
            base = uint64(y + reach) * uw + uint64(x0)
            for i in range(n):
                cnt[i] = cnt[i] + fa[base + i]
        if y - reach - 1 >= 0:
            base = uint64(y - reach - 1) * uw + uint64(x0)
            for i in range(n):
                cnt[i] = cnt[i] - fa[base + i]
        base = uint64(y) * uw + uint64(x0)
        for i in range(n):
            fn[base + i] = one if cnt[i] != zero else zero
        for xc in range(x0, x1, cw):
            ua = uint64(y) * uw + uint64(xc)
            m = uint64(min(x1, xc + cw) - xc)
            a = zero
            g = zero
            for i in range(m):
                a |= fa[ua + i]
                g |= fn[ua + i]
            rc[y, xc // cw] = a | (g << one)


def fir_fused(img: np.ndarray, sigma_mm: np.ndarray, su: np.ndarray, sv: np.ndarray, mask: np.ndarray,
              truncate: float = 4.0, *, src: np.ndarray | None = None, extents: tuple | None = None,
              full: bool | None = None, extremes: tuple | None = None,
              chans: np.ndarray | None = None, active: np.ndarray | None = None,
              out: np.ndarray | None = None, clamp: bool = False,
              out_chans: np.ndarray | None = None, achunk: int = ACT_CHUNK, plain: bool = False,
              out_at: tuple[int, int] = (0, 0), ratio: bool = False,
              switch: float = SIGMA_SWITCH_TEXELS) -> np.ndarray:
    """Chart-safe Gaussian of ``sigma_mm`` (C,) per channel: pass along U (``su``) then V (``sv``).

    img : (H, W, K) float32 C-contiguous, finite; or None with ``src`` and ``full`` (then every
        texel is inside and only ``src`` is read: K = C its planes)
    chans : the C channels of ``img`` to blur (default all, C = K)
    su, sv : mm per texel, (1, 1) uniform or (H, W); >= 0 or +inf (no blur); every local sigma
        ``sigma_mm / spacing`` inside ``mask`` must be <= :func:`max_sigma_texels` (:func:`fits`),
        unless ``clamp``: local sigmas above it are taken as it (for texels whose result is not
        used: the caller's ``active`` texels must fit)
    active, out : (H, W) bool, a subset of ``mask``, and (H, W, K') float32: only the active texels
        are computed (the rows and chunks within reach of one) and written, to
        ``out[..., out_chans]`` (default ``chans``); the rest of ``out`` is left as it is.
        Implies ``clamp``. ``achunk``: texels per chunk of such a call (1 .. CHUNK). ``out_at``
        (y, x): ``out`` is a larger image (H', W', K') holding this one's texel (0, 0) at (y, x).
        ``ratio``: each active texel gets ``result[c] / result[C - 1]`` (where that is above 1e-30)
        in ``out[..., out_chans[c]]``, c < C - 1 (the ratio of two convolutions,
        :func:`skinbake.diffusion.chart_borders.exact_at`, without a (H, W, C) buffer for them).
    mask : (H, W) bool; texels outside are returned unchanged (not written with ``active``)
    src : :func:`planar` of ``img`` (and ``chans``) when the caller already has it (a stack reuses one)
    extents : :func:`vertical_extents` of ``mask`` (capped at MAX_RADIUS + 1), likewise
    extremes : ((min, max) of ``su``, (min, max) of ``sv``) inside ``mask``, likewise
    switch : local sigmas (texels) below it take the discrete Gaussian, the others the sampled one
        (:data:`MIN_SWITCH_TEXELS` .. SIGMA_SWITCH_TEXELS; the pyramid's coarse blurs take
        :data:`~skinbake.diffusion.discrete_gaussian.COARSE_SWITCH_TEXELS`)
    plain : a plain convolution, the texels beyond a texel's run of ``mask`` taken as zeros, instead
        of the normalised one (the pyramid's coarse blur of ``f m`` and ``m``, whose ratio is then
        the normalised convolution with the pyramid's own kernel: :mod:`.pyramid`)
    Returns (H, W, C) float32.
    """
    if img is None:
        if src is None or full is not True:
            raise ValueError("img=None needs src and full=True")
        k, h, w = src.shape[0], src.shape[1], src.shape[2] - 2 * PAD
        if h * w == 1:  # (the one-texel path below reads it)
            img = np.ascontiguousarray(src[:, :, PAD:PAD + 1].transpose(1, 2, 0), dtype=np.float32)
        else:
            img = np.zeros((1, 1, k), dtype=np.float32)  # (never read: every texel is inside)
    else:
        h, w, k = img.shape
    chans = np.arange(k, dtype=np.int64) if chans is None else np.asarray(chans, dtype=np.int64)
    if ratio and (active is None or len(chans) < 2):
        raise ValueError("ratio needs active texels and at least two channels")
    if active is not None and h * w == 1:  # one texel: the plain kernel, then the copy (or the ratio)
        res = fir_fused(img, sigma_mm, su, sv, mask, truncate, chans=chans, clamp=True, plain=plain, switch=switch)
        if active[0, 0]:
            oy, ox = int(out_at[0]), int(out_at[1])
            dst = chans if out_chans is None else np.asarray(out_chans, dtype=np.int64)
            if not ratio:
                out[oy, ox, dst] = res[0, 0]
            elif res[0, 0, -1] > 1e-30:
                out[oy, ox, dst] = res[0, 0, :-1] / res[0, 0, -1]
        return out
    if not MIN_SWITCH_TEXELS <= switch <= SIGMA_SWITCH_TEXELS:
        raise ValueError(f"switch must be {MIN_SWITCH_TEXELS} .. {SIGMA_SWITCH_TEXELS} texels; got {switch}")
    sw2 = float(switch) ** 2
    tab_r = _table_radii()
    full = bool(mask.all()) if full is None else full
    sig = np.asarray(sigma_mm, dtype=np.float64)
    uniq = sorted(set(sig.tolist()))
    groups = np.array([uniq.index(s) for s in sig], dtype=np.int64)
    gs2 = np.array([s * s for s in uniq], dtype=np.float64)
    inside = mask if not full else None
    kernels = []
    radii = []
    for a, sp in enumerate((su, sv)):
        vary = sp.shape != (1, 1)
        if vary and extremes is not None:
            lo_sp, hi_sp = extremes[a]
        elif vary:
            vals = sp[inside] if inside is not None else sp
            lo_sp, hi_sp = float(vals.min()), float(vals.max())
        else:
            lo_sp = hi_sp = float(sp[0, 0])
        ks = np.zeros((len(uniq), MAX_RADIUS + 1), dtype=np.float32)
        rs = np.zeros(len(uniq), dtype=np.int64)
        bound = 0
        for g, s in enumerate(uniq):
            with np.errstate(divide="ignore"):
                s_max_t = s / lo_sp if lo_sp > 0 else np.inf
                s_min_t = s / hi_sp if hi_sp > 0 else np.inf
            if clamp or active is not None:
                s_max_t = min(s_max_t, max_sigma_texels(truncate))
                s_min_t = min(s_min_t, s_max_t)
            elif not fits(s_max_t, truncate):
                raise ValueError(f"local sigma {s_max_t:.3g} texels exceeds the FIR radius (fits() first)")
            if not vary:
                ks[g], rs[g] = uniform_kernel(lo_sp, s * s, truncate, tab_r, sw2)
                bound = max(bound, int(rs[g]))
            else:
                bound = max(bound, _axis_radius(s_max_t, s_min_t, truncate, tab_r, switch))
        kernels.append(ks)
        radii.append(rs)
        if vary:
            radii[-1] = np.full(len(uniq), bound, dtype=np.int64)
    rvmax = int(radii[1].max())
    if src is None:
        src = planar(img, chans)
    if full:
        up = down = np.zeros((1, 1), dtype=np.int8)
    else:
        up, down = extents if extents is not None else vertical_extents(mask, MAX_RADIUS + 1)
    vu = int(su.shape != (1, 1))
    vv = int(sv.shape != (1, 1))
    fu = np.ascontiguousarray(su, dtype=np.float32).reshape(-1)
    fv = np.ascontiguousarray(sv, dtype=np.float32).reshape(-1)
    m8 = np.ascontiguousarray(mask, dtype=np.bool_)
    if active is None:
        out = np.empty((h, w, chans.shape[0]), dtype=np.float32)
        act = need = np.zeros((1, 1), dtype=np.bool_)
        rc = np.zeros((1, 1), dtype=np.uint8)
    else:
        oy, ox = int(out_at[0]), int(out_at[1])
        if out is None or out.ndim != 3 or not out.flags.c_contiguous or out.dtype != np.float32 or \
                oy < 0 or ox < 0 or out.shape[0] < oy + h or out.shape[1] < ox + w:
            raise ValueError("active needs out: (H, W, K) float32 C-contiguous (at out_at: as large as that)")
        if not 1 <= achunk <= CHUNK:
            raise ValueError(f"achunk must be 1 .. {CHUNK}; got {achunk}")
        act = np.ascontiguousarray(active, dtype=np.bool_)
        need = _scratch("need", (h, w), np.bool_)
        rc = reach_and_chunks(act, rvmax, achunk, need)
    args = (src, out, img, chans, m8, int(full), up, down, fu, vu, fv, vv, groups, _fuse(groups), gs2,
            kernels[0], radii[0],
            kernels[1], radii[1], rvmax, float(truncate), sw2, tab_r, act, need, rc,
            chans if out_chans is None else np.asarray(out_chans, dtype=np.int64),
            np.array([*(out_at if active is not None else (0, 0)), int(ratio)], dtype=np.int64), int(achunk),
            int(plain))
    if h * w >= PARALLEL_MIN_TEXELS:
        _bands_parallel(numba.get_num_threads() * BANDS_PER_THREAD, *args)
    else:
        _bands_serial(1, *args)
    return out


_LOCAL = threading.local()


def _scratch(name: str, shape: tuple, dtype) -> np.ndarray:
    """A scratch array of ``shape``, reused across calls on this thread (zero when first made, then
    whatever the last call left: the caller overwrites it). A new large array costs its first
    touch, page by page; at 4096^2 a fresh (H, W) mask per call cost as much as blurring the few
    texels of a wide map that take the full-resolution level."""
    cache = getattr(_LOCAL, "arrays", None)
    if cache is None:
        cache = _LOCAL.arrays = {}
    n = int(np.prod(shape))
    buf = cache.get((name, np.dtype(dtype).str))
    if buf is None or buf.size < n:
        buf = np.zeros(n, dtype=dtype)
        cache[(name, np.dtype(dtype).str)] = buf
    return buf[:n].reshape(shape)


def _fuse(groups: np.ndarray) -> np.ndarray:
    """(C,) int64: 3 at the first of each run of three consecutive channels of one sigma group (the
    band filters them together), 1 elsewhere."""
    fuse = np.ones(groups.shape[0], dtype=np.int64)
    c = 0
    while c + 2 < groups.shape[0]:
        if groups[c] == groups[c + 1] == groups[c + 2]:
            fuse[c] = 3
            c += 3
        else:
            c += 1
    return fuse


_TAB_R: np.ndarray | None = None


def _table_radii() -> np.ndarray:
    """:func:`table_radii` of the discrete-Gaussian table, cached."""
    global _TAB_R
    if _TAB_R is None:
        from skinbake.diffusion import discrete_gaussian as dg

        _TAB_R = table_radii(dg.table())
    return _TAB_R
