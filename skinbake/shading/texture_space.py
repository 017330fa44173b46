"""Texture-space diffusion recombination: ``diffuse = sum_i w_i blur_i`` per channel.

d'Eon and Luebke 2007, "Advanced techniques for realistic real-time skin
rendering" (GPU Gems 3, ch. 14), section 14.4.2 and eq. (14-3): the profile is
``R(r) = sum_i w_i G(v_i, r)``, so convolving a map with ``R`` is the weighted
sum of its convolutions with each Gaussian: the blurred maps recombined with
the profile's per-channel weights.

The diffusion pass blurs the albedo (a reflectance already), so the weights
that preserve a uniform map are the profile's weights divided by their sum per
channel (the profile's *shape*); :func:`normalized_weights` computes those, and
both the preview and the generated shader constants use them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skinbake.errors import ParameterError


def normalized_weights(weights_rgb: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """Per-channel weights divided by their channel sum: (M, 3) float64, columns sum to 1.

    weights_rgb : (M, 3) non-negative weights (M blurred maps, RGB). A channel
    whose weights sum to 0 (or are non-finite) gets all its weight on map 0,
    the narrowest, which stands in for the unblurred map (REFERENCE 1.1).
    """
    w = np.asarray(weights_rgb, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 3 or w.shape[0] == 0:
        raise ParameterError(f"weights_rgb must be (M, 3) with M >= 1; got shape {w.shape}")
    w = np.where(np.isfinite(w), np.maximum(w, 0.0), 0.0)
    total = w.sum(axis=0)
    out = np.zeros_like(w)
    ok = total > 0
    out[:, ok] = w[:, ok] / total[ok]
    out[0, ~ok] = 1.0
    return out


def recombine_blurs(blurs: Sequence[np.ndarray], weights_rgb: np.ndarray) -> np.ndarray:
    """``sum_i w_i blur_i`` per channel (GPU Gems 3 eq. 14-3).

    blurs : M arrays of the same shape (..., 3), linear values.
    weights_rgb : (M, 3) weights, used as given (pass :func:`normalized_weights`
        of the profile weights to preserve a uniform map).
    Returns float64 array of the blurs' shape.
    """
    w = np.asarray(weights_rgb, dtype=np.float64)
    if len(blurs) == 0 or w.shape != (len(blurs), 3):
        raise ParameterError(f"need one (3,) weight row per blurred map: {len(blurs)} maps, weights {w.shape}")
    first = np.asarray(blurs[0])
    out = np.zeros(first.shape[:-1] + (3,), dtype=np.float64)
    for i, b in enumerate(blurs):
        b = np.asarray(b, dtype=np.float64)
        if b.shape[:-1] != first.shape[:-1] or b.shape[-1] < 3:
            raise ParameterError(f"blurred map {i + 1} has shape {b.shape}; expected {first.shape[:-1] + (3,)}")
        out += b[..., :3] * w[i]
    return out
