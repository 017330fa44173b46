"""Texel-centre axes of the LUT images and the argument checks they share.

Column ``x`` of a ``W``-wide LUT samples ``u = (x + 0.5) / W``; row ``y`` of an
``H``-high LUT samples ``v = 1 - (y + 0.5) / H`` (row 0 is the top, ``v = 0``
the bottom, the convention of mesh textures). A shader samples at ``(u, v)``
with clamp addressing and gets exactly the tabulated value at texel centres.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.errors import ParameterError

MAX_LUT_SIZE = 16384


def check_size(size: Any) -> tuple[int, int]:
    """``(W, H)`` as ints in 1..16384, else ParameterError."""
    try:
        w, h = (int(size), int(size)) if np.isscalar(size) else (int(size[0]), int(size[1]))
        ok = all(float(d) == int(d) for d in (np.atleast_1d(size)))
    except (TypeError, ValueError, IndexError):
        raise ParameterError(f"size: expected (width, height) in texels, got {size!r}") from None
    if not ok or not (1 <= w <= MAX_LUT_SIZE and 1 <= h <= MAX_LUT_SIZE):
        raise ParameterError(f"size: each dimension must be an integer 1..{MAX_LUT_SIZE}, got {size!r}")
    return w, h


def check_range(name: str, value: Any, *, lo_min: float, allow_equal: bool = False) -> tuple[float, float]:
    """``(lo, hi)`` finite, ``lo >= lo_min`` and ``hi > lo`` (an empty range is an error)."""
    try:
        lo, hi = (float(value[0]), float(value[1]))
        if len(value) != 2:
            raise ValueError
    except (TypeError, ValueError, IndexError):
        raise ParameterError(f"{name}: expected (lo, hi), got {value!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ParameterError(f"{name}: bounds must be finite, got ({lo:g}, {hi:g})")
    if lo < lo_min:
        raise ParameterError(f"{name}: lower bound must be >= {lo_min:g}, got {lo:g}")
    if hi < lo or (hi == lo and not allow_equal):
        raise ParameterError(f"{name}: empty range ({lo:g}, {hi:g}); expected lo < hi")
    return lo, hi


def u_centres(width: int) -> np.ndarray:
    """``u = (x + 0.5) / W`` for x = 0..W-1."""
    return (np.arange(width) + 0.5) / width


def v_centres(height: int) -> np.ndarray:
    """``v = 1 - (y + 0.5) / H`` for y = 0..H-1 (row 0 = top = v near 1)."""
    return 1.0 - (np.arange(height) + 0.5) / height
