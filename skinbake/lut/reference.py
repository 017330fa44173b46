"""Independent evaluations of the LUT integrals, for tests and ``skinbake bench lut``.

- :func:`ring_reference`, :func:`penumbra_reference`: adaptive Gauss-Kronrod
  (``scipy.integrate.quad_vec``, GK21, tolerance 1e-12) of the integrals *as
  written* (with ``saturate`` / the clamped smoothstep inside the integrand),
  one row at a time. No cos/sin splitting and no cumulative sums: a different
  computation from :mod:`.penner2011` / :mod:`.penumbra`. Breakpoints at the
  kinks are passed as ``points`` so it converges in reasonable time.
- :func:`ring_midpoint_numpy`, :func:`penumbra_midpoint_numpy`: the
  straightforward vectorised numpy implementation a user would write (the
  FaceWorks generator's midpoint rule over arc length, whole (H, W, N) array
  at once), the speed baseline.
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

from skinbake.lut.penner2011 import _chord_angle, check_curvature, check_nl
from skinbake.lut.penumbra import sharpened_shadow, smoothstep_inverse
from skinbake.lut._quadrature import profile_breakpoints
from skinbake.profiles._base import DiffusionProfile


def ring_reference(profile: DiffusionProfile, nl, curvature_per_mm, *, tol: float = 1e-12) -> np.ndarray:
    """``(K, W, 3)``: the Penner ring integral (line-spread weight, ring-normalised) by adaptive quadrature."""
    nl = check_nl(nl)
    kappa = check_curvature(curvature_per_mm)
    prof = profile.normalized()
    delta = prof.delta_rgb
    theta = np.arccos(nl)
    lam = np.maximum(nl, 0.0)
    lo, hi = prof.scales_mm()
    s_pts = profile_breakpoints(lo, hi, 2, prof.kinks_mm())
    out = np.empty((kappa.size, nl.size, 3))
    for j, k in enumerate(kappa):
        if k == 0:
            out[j] = lam[:, None]
            continue

        def f(x: float, k: float = k) -> np.ndarray:
            w = prof.line_spread(2.0 * np.sin(0.5 * x) / k) / k                      # P(d) r dx
            lit = np.maximum(np.cos(theta - x), 0.0) + np.maximum(np.cos(theta + x), 0.0)
            return np.concatenate([(lit[:, None] * w).ravel(), 2.0 * w])

        pts = np.concatenate([np.abs(np.pi / 2 - theta), np.pi - np.abs(np.pi / 2 - theta), k * s_pts,
                              _chord_angle(k * s_pts)])
        pts = np.unique(pts[(pts > 0) & (pts < np.pi)])
        val, _ = integrate.quad_vec(f, 0.0, np.pi, epsabs=tol, epsrel=tol, points=pts, limit=200000)
        num = val[:-3].reshape(nl.size, 3) + delta * lam[:, None]
        den = val[-3:] + delta
        out[j] = np.where(den > 0, num / np.where(den > 0, den, 1.0), lam[:, None])
    return np.clip(out, 0.0, 1.0)


def ring_midpoint_numpy(profile: DiffusionProfile, nl, curvature_per_mm, *, samples: int = 200,
                        clip_mm: float | None = None) -> np.ndarray:
    """``(K, W, 3)``: midpoint rule over arc length ``|s| <= min(pi r, clip)``, all texels at once."""
    nl = check_nl(nl)
    kappa = check_curvature(curvature_per_mm)
    prof = profile.normalized()
    theta = np.arccos(nl)
    clip_mm = prof.scales_mm()[1] if clip_mm is None else clip_mm
    safe_k = np.where(kappa > 0, kappa, 1.0)
    half = np.where(kappa > 0, np.minimum(np.pi / safe_k, clip_mm), clip_mm)        # (K,)
    s = (-1.0 + (2.0 * np.arange(samples) + 1.0) / samples)[None, :] * half[:, None]  # (K, N)
    x = s * kappa[:, None]
    chord = np.where(kappa[:, None] > 0, 2.0 * np.sin(0.5 * x) / safe_k[:, None], np.abs(s))
    w = prof.line_spread(chord)                                                     # (K, N, 3)
    lit = np.maximum(np.cos(theta[None, :, None] + x[:, None, :]), 0.0)            # (K, W, N)
    num = np.einsum("kwn,knc->kwc", lit, w)
    den = w.sum(axis=1)[:, None, :]
    return np.clip(np.where(den > 0, num / np.where(den > 0, den, 1.0), np.maximum(nl, 0)[None, :, None]), 0, 1)


def penumbra_reference(profile: DiffusionProfile, shadow, width_mm, *, sharpening: float = 1.0,
                       tol: float = 1e-12) -> np.ndarray:
    """``(K, W, 3)``: the scattered penumbra ``int shadow(t) P(t) dt`` by adaptive quadrature."""
    shadow = np.atleast_1d(np.asarray(shadow, dtype=np.float64))
    width = np.atleast_1d(np.asarray(width_mm, dtype=np.float64))
    prof = profile.normalized()
    delta = prof.delta_rgb
    q = smoothstep_inverse(shadow)
    lo, hi = prof.scales_mm()
    s_pts = profile_breakpoints(lo, hi, 2, prof.kinks_mm())
    out = np.empty((width.size, shadow.size, 3))
    for j, wmm in enumerate(width):
        length = wmm / sharpening
        t_lo = wmm * (0.5 - q) - 0.5 * length

        def f(t: float) -> np.ndarray:
            sh = sharpened_shadow((t - t_lo) / length)
            return (sh[:, None] * prof.line_spread(t)).ravel()

        pts = np.concatenate([t_lo, t_lo + length, s_pts, -s_pts, [0.0]])
        pts = np.unique(pts[(pts > -hi) & (pts < hi)])
        val, _ = integrate.quad_vec(f, -hi, hi, epsabs=tol, epsrel=tol, points=pts, limit=200000)
        mass, _ = integrate.quad_vec(lambda t: prof.line_spread(t), -hi, hi, epsabs=tol, epsrel=tol,
                                     points=np.unique(np.concatenate([s_pts, -s_pts, [0.0]])))
        tail = np.maximum(1.0 - delta - mass, 0.0) / 2.0
        sh_hi = sharpened_shadow((hi - t_lo) / length)[:, None]
        sh_lo = sharpened_shadow((-hi - t_lo) / length)[:, None]
        sh0 = sharpened_shadow((0.0 - t_lo) / length)[:, None]
        out[j] = val.reshape(shadow.size, 3) + tail * (sh_hi + sh_lo) + delta * sh0
    return np.clip(out, 0.0, 1.0)


def penumbra_midpoint_numpy(profile: DiffusionProfile, shadow, width_mm, *, sharpening: float = 1.0,
                            samples: int = 200) -> np.ndarray:
    """``(K, W, 3)``: midpoint rule over ``|t| <= profile extent`` (FaceWorks' shadow generator, vectorised)."""
    shadow = np.atleast_1d(np.asarray(shadow, dtype=np.float64))
    width = np.atleast_1d(np.asarray(width_mm, dtype=np.float64))
    prof = profile.normalized()
    hi = prof.scales_mm()[1]
    t = (-1.0 + (2.0 * np.arange(samples) + 1.0) / samples) * hi
    w = prof.line_spread(t) * (2.0 * hi / samples)                        # (N, 3)
    q = smoothstep_inverse(shadow)
    length = width[:, None, None] / sharpening
    t_lo = width[:, None, None] * (0.5 - q[None, :, None]) - 0.5 * length
    sh = sharpened_shadow((t[None, None, :] - t_lo) / length)            # (K, W, N)
    return np.clip(np.einsum("kwn,nc->kwc", sh, w), 0.0, 1.0)
