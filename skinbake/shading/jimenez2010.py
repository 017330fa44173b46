"""Translucency through thin parts from local thickness.

Jimenez, Whelan, Sundstedt and Gutierrez 2010, "Real-time realistic skin
translucency" (IEEE Computer Graphics and Applications 30(4)), section 3:
light entering the back side at distance ``d`` through the skin leaves the
front side with the profile integrated over the exit plane,

    T(d) = int_plane R(sqrt(r^2 + d^2)) dA.

For a sum of normalised 2D Gaussians ``G(v, r) = exp(-r^2 / (2v)) / (2 pi v)``
(REFERENCE.md 1.1) each term integrates in closed form:
``int_0^inf exp(-(r^2 + d^2) / (2v)) / (2 pi v) 2 pi r dr = exp(-d^2 / (2v))``, so

    T(d) = sum_i w_i exp(-d^2 / (2 v_i))                            (eq. T)

per channel. The light reaching the back is weighted by the wrapped cosine
with the reversed normal, ``sat(0.3 + dot(-N, L))``, as in Jimenez's
SeparableSSS reference code (``SSSSTransmittance``). The distance ``d`` is the
baked local thickness, the inverted-normal ambient-occlusion thickness of
Barré-Brisebois and Bouchard 2011 ("Approximating translucency for a fast,
cheap and convincing subsurface scattering look", GDC; Frostbite), in place
of Jimenez's shadow-map depth: no shadow map is needed, at the cost of ignoring
the actual light path length.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError

#: Wrap offset of the back-lighting cosine (Jimenez's SeparableSSS code).
BACK_WRAP = 0.3


def transmittance(thickness_mm: np.ndarray, variances_mm2: np.ndarray, weights_rgb: np.ndarray) -> np.ndarray:
    """``T(d)`` of eq. T per channel: (N, 3) float64 in [0, sum w].

    thickness_mm : (N,) distance through the skin, >= 0 (negative clamps to 0,
        non-finite counts as infinitely thick, T = 0).
    variances_mm2 : (M, 3) or (M,) Gaussian variances in mm^2 (> 0).
    weights_rgb : (M, 3) weights.
    """
    v = np.asarray(variances_mm2, dtype=np.float64)
    w = np.asarray(weights_rgb, dtype=np.float64)
    if v.ndim == 1:
        v = np.repeat(v[:, None], 3, axis=1)
    if v.shape != w.shape or v.ndim != 2 or v.shape[1] != 3:
        raise ParameterError(f"variances {v.shape} and weights {w.shape} must both be (M, 3)")
    if not (v > 0).all():
        raise ParameterError(f"Gaussian variances must be > 0 mm^2; got {v.min()}")
    d = np.asarray(thickness_mm, dtype=np.float64).reshape(-1)
    d = np.where(np.isfinite(d), np.maximum(d, 0.0), np.inf)
    d2 = (d * d)[:, None, None]
    return np.einsum("mc,nmc->nc", w, np.exp(-d2 / (2.0 * v[None])))  # eq. T


def translucency(
    normal: np.ndarray,
    to_light: np.ndarray,
    thickness_mm: np.ndarray,
    variances_mm2: np.ndarray,
    weights_rgb: np.ndarray,
) -> np.ndarray:
    """Transmitted light factor (N, 3): ``T(d) sat(0.3 + dot(-N, L))``."""
    n = np.atleast_2d(np.asarray(normal, dtype=np.float64))
    lt = np.broadcast_to(np.asarray(to_light, dtype=np.float64), n.shape)
    back = np.clip(BACK_WRAP - np.einsum("ij,ij->i", n, lt), 0.0, 1.0)
    return transmittance(thickness_mm, variances_mm2, weights_rgb) * back[:, None]
