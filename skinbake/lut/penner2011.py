"""Pre-integrated skin: the curvature LUT (Penner and Borshukov 2011).

Penner, E. and Borshukov, G., "Pre-Integrated Skin Shading", GPU Pro 2,
2011: the ring integral over a sphere of radius r (the chapter's
pre-integration of scattering) and its LUT generator (the appendix).

The ring integral, with ``theta = acos(N.L)`` and the distance measured
along the chord, ``d(x) = 2 r sin(x/2)``::

    D(theta, r) = int_{-pi}^{pi} sat(cos(theta + x)) P(d(x)) r dx
                  / int_{-pi}^{pi} P(d(x)) r dx

Normalisation (stated, and tested in tests/lut/test_penner2011.py):

1. The profile is first divided by its total reflectance per channel
   (:meth:`DiffusionProfile.normalized`): the LUT carries only the shape of
   the scattering; the albedo texture carries its colour.
2. The ring weight is the profile's *line spread* ``P`` (the 2D profile
   integrated across the ring's direction, a 1D-normalised Gaussian for each
   Gaussian term, as in NVIDIA FaceWorks), not the 2D profile sampled on the
   ring: light varies along the ring only, so what reaches the centre from a
   ring element is the whole strip across it. Sampling the 2D profile instead
   weights each Gaussian by ``1 / sqrt(2 pi v)`` relative to the others (the
   colour cast of some implementations) and diverges for Burley's ``1/r``.
3. The result is divided by the ring integral of the weight alone
   (Penner and Borshukov's denominator), so a uniformly lit ring gives
   exactly 1 at every curvature.

Hence ``D -> sat(N.L)`` as curvature -> 0 and for a zero-width profile,
``0 <= D <= 1``, and ``D`` is non-decreasing in N.L for a profile that
decreases with distance.

Evaluation (derived here): with ``w(x) = P(d(x))`` even in ``x``,
``cos(theta -+ x) = cos(theta) cos(x) +- sin(theta) sin(x)`` and the lit part
of the ring ``|theta + x| < pi/2`` (mod 2 pi), the numerator is a combination
of the cumulative integrals ``C(a) = int_0^a cos(x) w dx`` and
``S(a) = int_0^a sin(x) w dx`` at ``phi = asin(|N.L|)`` and ``pi - phi``::

    N.L >= 0:  N = cos(theta) [C(pi - phi) + C(phi)]          + sin(theta) [S(pi - phi) - S(phi)]
    N.L <  0:  N = cos(theta) [2 C(pi) - C(phi) - C(pi - phi)] + sin(theta) [S(pi - phi) - S(phi)]
    D = (N + kappa delta sat(N.L)) / (2 int_0^pi w dx + kappa delta)

(``delta``: the zero-width part of the profile; the common factor ``r`` of
``r dx`` is divided out, so the delta enters as ``kappa delta``), computed
for all texels of a row from one set of cumulative integrals
(:mod:`._quadrature`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.errors import ParameterError
from skinbake.lut._axes import check_range, check_size, u_centres, v_centres
from skinbake.lut._quadrature import (
    DEFAULT_QUALITY,
    cumulative_integrals,
    profile_breakpoints,
    quality_level,
)
from skinbake.profiles._base import DiffusionProfile

#: Default curvature range (1/mm): radii 100 mm to 1 mm, as NVIDIA FaceWorks' generator.
DEFAULT_CURVATURE_RANGE_PER_MM = (0.01, 1.0)

#: Row-chunk budget: elements of the (rows, nodes, 9) integrand array per chunk.
_CHUNK_ELEMENTS = 3_000_000


def check_nl(nl: Any) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(nl, dtype=np.float64))
    if arr.ndim != 1 or not np.isfinite(arr).all() or (np.abs(arr) > 1.0).any():
        raise ParameterError(f"nl: N.L values must be finite and within [-1, 1], got {np.asarray(nl).tolist()}")
    return arr


def check_curvature(curvature_per_mm: Any) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(curvature_per_mm, dtype=np.float64))
    if arr.ndim != 1 or not np.isfinite(arr).all() or (arr < 0).any():
        raise ParameterError(f"curvature_per_mm: expected finite curvatures >= 0 (1/mm), got {arr.tolist()}")
    return arr


def _chord_angle(kappa_d: np.ndarray) -> np.ndarray:
    """Ring angle ``x`` at which the chord ``2 r sin(x/2)`` reaches ``d``, given ``kappa d``
    (``pi`` where the chord never gets that long). Breakpoints go at chord distances, because
    the weight is a function of the chord."""
    half = 0.5 * np.asarray(kappa_d, dtype=np.float64)
    return np.where(half < 1.0, 2.0 * np.arcsin(np.minimum(half, 1.0)), np.pi)


def preintegrate_ring(
    profile: DiffusionProfile,
    nl: Any,
    curvature_per_mm: Any,
    *,
    quality: str = DEFAULT_QUALITY,
) -> np.ndarray:
    """``D(N.L, curvature)`` per channel for every pair: ``(K,) x (W,) -> (K, W, 3)`` float64 in [0, 1].

    profile : any diffusion profile (it is normalised here, see the module docstring).
    nl : (W,) N.L in [-1, 1].
    curvature_per_mm : (K,) curvature 1/r in 1/mm, >= 0 (0 gives exactly sat(N.L)).
    quality : a level of :data:`skinbake.lut.QUALITY_LEVELS`.
    """
    level = quality_level(quality)
    nl = check_nl(nl)
    kappa = check_curvature(curvature_per_mm)
    prof = profile.normalized()
    delta = prof.delta_rgb
    lambert = np.maximum(nl, 0.0)
    out = np.repeat(np.repeat(lambert[None, :, None], 3, axis=2), kappa.size, axis=0)
    curved = np.flatnonzero(kappa > 0)
    if curved.size == 0:
        return out
    cos_t, sin_t = nl, np.sqrt(np.maximum(1.0 - nl * nl, 0.0))
    phi = np.arcsin(np.abs(nl))
    lo, hi = prof.scales_mm()
    s_breaks = profile_breakpoints(lo, hi, level.panels_per_octave, prof.kinks_mm())
    uniform = np.linspace(0.0, np.pi, level.uniform_panels + 1)[1:-1]
    w = nl.size
    nb = 2 + 2 * w + s_breaks.size + uniform.size
    rows = max(1, _CHUNK_ELEMENTS // (9 * (nb - 1) * level.order))
    for start in range(0, curved.size, rows):
        idx = curved[start:start + rows]
        kr = kappa[idx]                                                  # (h,)
        breaks = np.concatenate([
            np.zeros((idx.size, 1)), np.full((idx.size, 1), np.pi),
            np.broadcast_to(phi, (idx.size, w)), np.broadcast_to(np.pi - phi, (idx.size, w)),
            _chord_angle(kr[:, None] * s_breaks[None, :]), np.broadcast_to(uniform, (idx.size, uniform.size)),
        ], axis=1)

        def integrand(x: np.ndarray, row: np.ndarray, kr: np.ndarray = kr) -> np.ndarray:
            f = np.empty(x.shape + (9,))
            p = f[:, 0:3]
            half_sin, half_cos = np.sin(0.5 * x), np.cos(0.5 * x)
            p[:] = prof.line_spread(2.0 * half_sin / kr[row])           # P(d), d(x) = 2 r sin(x/2)
            np.multiply(p, (1.0 - 2.0 * half_sin * half_sin)[:, None], out=f[:, 3:6])   # cos x
            np.multiply(p, (2.0 * half_sin * half_cos)[:, None], out=f[:, 6:9])         # sin x
            return f

        # where the chord exceeds the profile's extent the weight is negligible: skip those panels
        cum = cumulative_integrals(breaks, integrand, level, support=_chord_angle(kr * hi), columns=2 + 2 * w)
        mass, c_pi = cum[:, 1, 0:3], cum[:, 1, 3:6]
        c_phi, s_phi = cum[:, 2:2 + w, 3:6], cum[:, 2:2 + w, 6:9]
        c_rev, s_rev = cum[:, 2 + w:2 + 2 * w, 3:6], cum[:, 2 + w:2 + 2 * w, 6:9]
        ct, st = cos_t[None, :, None], sin_t[None, :, None]
        lit_c = np.where(ct >= 0, c_rev + c_phi, 2.0 * c_pi[:, None, :] - c_phi - c_rev)
        num = ct * lit_c + st * (s_rev - s_phi)
        kd = kr[:, None, None] * delta                                   # delta over the ring, in dx
        num = num + kd * lambert[None, :, None]
        den = 2.0 * mass[:, None, :] + kd
        d = np.where(den > 0, num / np.where(den > 0, den, 1.0), lambert[None, :, None])
        out[idx] = d
    # rounding can leave values a few ulps outside [0, 1]
    return np.clip(out, 0.0, 1.0)


def curvature_lut_axes(size: Any, curvature_range_per_mm: Any = DEFAULT_CURVATURE_RANGE_PER_MM
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre axes: ``nl (W,) = 2u - 1`` and ``curvature (H,) = lo + v (hi - lo)`` (row 0 = top)."""
    w, h = check_size(size)
    lo, hi = check_range("curvature_range_per_mm", curvature_range_per_mm, lo_min=0.0)
    return 2.0 * u_centres(w) - 1.0, lo + v_centres(h) * (hi - lo)


def curvature_lut(
    profile: DiffusionProfile,
    size: Any = (256, 256),
    curvature_range_per_mm: Any = DEFAULT_CURVATURE_RANGE_PER_MM,
    *,
    quality: str = DEFAULT_QUALITY,
) -> np.ndarray:
    """The curvature LUT image ``(H, W, 3)`` float32, linear, in [0, 1].

    Column x: ``N.L = 2 (x + 0.5) / W - 1``. Row y: ``v = 1 - (y + 0.5) / H``,
    ``curvature = lo + v (hi - lo)`` 1/mm. Shader: sample at
    ``(N.L * 0.5 + 0.5, (k - lo) / (hi - lo))`` with clamp addressing.
    """
    nl, kappa = curvature_lut_axes(size, curvature_range_per_mm)
    return preintegrate_ring(profile, nl, kappa, quality=quality).astype(np.float32)
