"""Independent integrals of a profile by adaptive quadrature (scipy.integrate.quad)."""

from __future__ import annotations

import numpy as np
from scipy import integrate


def total_2d(profile, channel: int, upper_mm: float) -> float:
    """``int_0^upper 2 pi r R(r) dr`` with breakpoints spread over the profile's scales."""
    lo, hi = profile.scales_mm()
    pts = np.geomspace(max(lo, 1e-9), min(hi, upper_mm) * 0.999, 12)
    f = lambda r: 2 * np.pi * r * profile.reflectance(r)[channel]  # noqa: E731
    return integrate.quad(f, 0.0, upper_mm, points=pts, limit=800, epsabs=1e-13, epsrel=1e-11)[0]


def projection(profile, channel: int, t_mm: float, upper_mm: float) -> float:
    """``2 int_0^upper R(sqrt(t^2 + y^2)) dy``: the line spread from R by quadrature."""
    lo, hi = profile.scales_mm()
    pts = np.geomspace(max(lo, 1e-9), min(hi, upper_mm) * 0.999, 12)
    f = lambda y: 2 * profile.reflectance(np.hypot(t_mm, y))[channel]  # noqa: E731
    return integrate.quad(f, 0.0, upper_mm, points=pts, limit=800, epsabs=1e-13, epsrel=1e-11)[0]
