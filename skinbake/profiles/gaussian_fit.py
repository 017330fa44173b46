"""Fit a sum of Gaussians to any diffusion profile (non-negative least squares).

d'Eon and Luebke 2007 (GPU Gems 3, ch. 14) fit a sum of
Gaussians to a multipole profile by minimising the error of ``r R(r)``, the
profile weighted by the circumference it acts on. The same here: for fixed
variances ``v_i`` and per channel, the weights ``w_i >= 0`` minimise the error
in the *energy per unit radius* actually seen by the 2D integral::

    E(w) = int_0^rmax (2 pi r [R(r) - sum_i w_i G(v_i, r)])^2 dr,
    G(v, r) = exp(-r^2 / 2v) / (2 pi v)

discretised with composite Gauss-Legendre nodes ``r_k`` and weights ``q_k``
(rows scaled by ``sqrt(q_k)``) and solved with ``scipy.optimize.nnls``. The
reported relative error is ``sqrt(E(w) / int (2 pi r R)^2 dr)`` per channel.

By default the variances are the six of the published skin fit (GPU Gems 3,
ch. 14), so the weights are the blend weights of the six blurred diffuse
maps. ``free_variances=True`` also optimises the variances (shared by the
three channels, because each blurred map is one blur of an RGB image):
variable projection, Levenberg-Marquardt over ``log v`` with the NNLS weights
solved inside.

Which profile is fitted: the caller decides; the profile pass fits the
*normalised* profile (each channel integrating to 1), so the weights of a
channel sum to about 1 and the albedo map carries the colour.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np

from skinbake.errors import ParameterError
from skinbake.profiles._base import DiffusionProfile
from skinbake.profiles.deon2007 import DEON2007_VARIANCES_MM2, SumOfGaussians


@dataclass(frozen=True)
class GaussianFit:
    """The result of :func:`fit_sum_of_gaussians`.

    variances_mm2 : (K, 3) ascending per channel (equal across channels)
    weights_rgb : (K, 3) >= 0
    relative_error_rgb : (3,) relative L2 error of ``2 pi r R(r)``
    """

    variances_mm2: np.ndarray
    weights_rgb: np.ndarray
    relative_error_rgb: np.ndarray

    def as_profile(self) -> SumOfGaussians:
        return SumOfGaussians(self.variances_mm2, self.weights_rgb)


def _nodes(lo: float, hi: float, panels_per_octave: int = 4, order: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes/weights on [0, hi], geometric panels from lo (one panel [0, lo])."""
    n = max(2, int(np.ceil(np.log2(hi / lo) * panels_per_octave)))
    edges = np.concatenate([[0.0], np.geomspace(lo, hi, n + 1)])
    xi, wi = np.polynomial.legendre.leggauss(order)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    r = (mid[:, None] + half[:, None] * xi[None, :]).ravel()
    q = (half[:, None] * wi[None, :]).ravel()
    return r, q


def _design(r: np.ndarray, variances: np.ndarray) -> np.ndarray:
    """``2 pi r G(v_i, r)`` for each node and variance: (N, K)."""
    v = variances[None, :]
    return r[:, None] * np.exp(-np.square(r)[:, None] / (2.0 * v)) / v


def _count(name: str, value) -> int:
    """``value`` as an int >= 1 (a Python or NumPy integer, not a bool), else a ParameterError naming ``name``
    (3.5 Gaussians would otherwise reach np.geomspace as a float count)."""
    try:
        k = operator.index(value)
    except TypeError:
        k = None
    if k is None or isinstance(value, (bool, np.bool_)) or k < 1:
        raise ParameterError(f"{name}: expected an integer >= 1, got {value!r}")
    return int(k)


def fit_sum_of_gaussians(
    profile: DiffusionProfile,
    variances_mm2: "np.ndarray | tuple[float, ...] | None" = None,
    *,
    free_variances: bool = False,
    n_gaussians: int = 6,
) -> GaussianFit:
    """Non-negative weights (and optionally variances) of a sum of Gaussians fitting ``profile``.

    variances_mm2 : (K,) fixed variances, default the six of the GPU Gems 3 ch. 14 skin fit
        (the start point when ``free_variances``).
    free_variances : also optimise the K variances (shared by the channels).
    n_gaussians : K when ``free_variances`` and no variances are given.

    The zero-width part of the profile (``delta_rgb``) is fitted by the
    narrowest Gaussian (added to its weight).
    """
    n_gaussians = _count("n_gaussians", n_gaussians)
    if variances_mm2 is None:
        if free_variances and n_gaussians != len(DEON2007_VARIANCES_MM2):
            lo_s, hi_s = profile.scales_mm()
            variances_mm2 = np.geomspace(max(lo_s, 1e-3) ** 2, (hi_s / 7.0) ** 2, n_gaussians)
        else:
            variances_mm2 = DEON2007_VARIANCES_MM2
    v0 = np.sort(np.asarray(variances_mm2, dtype=np.float64))
    if v0.ndim != 1 or v0.size < 1 or not np.isfinite(v0).all() or (v0 <= 0).any():
        got = np.asarray(variances_mm2).tolist()
        raise ParameterError(f"variances_mm2: expected positive finite variances, got {got}")
    lo, hi = profile.scales_mm()
    lo = min(lo, float(np.sqrt(v0.min())) / 8.0)
    hi = max(hi, float(np.sqrt(v0.max())) * 7.0)
    from scipy import optimize  # imported here: keeps `import skinbake.profiles` light

    r, q = _nodes(lo, hi)
    sq = np.sqrt(q)
    target = 2.0 * np.pi * r[:, None] * profile.reflectance(r)           # (N, 3) energy per unit radius
    rows = sq[:, None] * target
    norm2 = np.sum(rows**2, axis=0)

    def solve(variances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = sq[:, None] * _design(r, variances)
        scale = np.linalg.norm(a, axis=0)
        scale = np.where(scale > 0, scale, 1.0)
        w = np.zeros((variances.size, 3))
        res = np.zeros(3)
        for c in range(3):
            x, rn = optimize.nnls(a / scale, rows[:, c], maxiter=50 * variances.size)
            w[:, c] = x / scale
            res[c] = rn
        return w, res

    v = v0
    if free_variances:
        def residual(logv: np.ndarray) -> np.ndarray:
            vv = np.exp(logv)
            w, _ = solve(vv)
            a = sq[:, None] * _design(r, vv)
            return ((a @ w - rows) / np.sqrt(np.maximum(norm2, 1e-300))).ravel()

        sol = optimize.least_squares(residual, np.log(v0), method="lm", max_nfev=400)
        v = np.sort(np.exp(sol.x))
    w, res = solve(v)
    w[0] += profile.delta_rgb
    rel = np.where(norm2 > 0, res / np.sqrt(np.maximum(norm2, 1e-300)), 0.0)
    return GaussianFit(np.repeat(v[:, None], 3, axis=1), w, rel)
