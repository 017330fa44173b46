"""The record each blend-method module registers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BlendMethod:
    """One detail-blending method.

    name : registry key (``"rnm"``)
    title : human name for tables
    source : where the formula comes from (paper, section, equation)
    texel : the formula for one texel, ``texel(x1, y1, z1, x2, y2, z2) -> (rx, ry, rz)``
        (unit inputs, float64, result not yet normalised): a numba function inlined
        into the shared kernel :func:`skinbake.normals.blend._kernel.blend_kernel`
    reference : plain numpy version of the formula on unit ``(..., 3)`` float64 arrays
        (no strength, no mask) -- what a user would write; the bench baseline
    keeps_flat_detail : a flat detail normal (0, 0, 1) leaves the base unchanged, in theory
    exact_for : the ground truth the method reproduces exactly (``"height"``, ``"rotation"``) or None
    """

    name: str
    title: str
    source: str
    texel: Callable[..., tuple[float, float, float]]
    reference: Callable[[np.ndarray, np.ndarray], np.ndarray]
    keeps_flat_detail: bool
    exact_for: str | None = None


def normalize_reference(v: np.ndarray) -> np.ndarray:
    """Plain numpy normalisation of ``(..., 3)`` vectors (the baseline a user writes)."""
    return v / np.linalg.norm(v, axis=-1, keepdims=True)
