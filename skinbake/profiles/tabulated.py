"""A profile given as samples, e.g. measured data.

``R(r)`` is piecewise linear between the given radii and 0 outside them (below
the first radius too: start the table at r = 0 for a profile that is not 0 at
its centre). Everything else follows exactly from that interpolant:

- total reflectance: per segment ``[r0, r1]`` with ``R = a + b r``,
  ``int 2 pi r (a + b r) dr = 2 pi (a (r1^2 - r0^2)/2 + b (r1^3 - r0^3)/3)``;
- line spread ``P(t) = 2 int_0^inf R(sqrt(t^2 + y^2)) dy``: with
  ``y_j = sqrt(max(r_j^2 - t^2, 0))`` and ``m_j = max(r_j, |t|)``,
  ``int (a + b sqrt(t^2 + y^2)) dy = a y + b/2 (y m + t^2 ln(y + m))``
  between ``y_0`` and ``y_1``. The steps of ``R`` at the first radius (from 0)
  and the last (to 0) are discs, whose line spread ``2 J sqrt(c^2 - t^2)`` is
  added in closed form; the rest of ``P`` is evaluated exactly on a dense grid
  once (nodes clustered below each radius, where slope changes leave milder
  kinks, and below the first radius when it is not 0) and interpolated
  linearly: 6e-7 to 3e-5 of its peak on a tester's tables of 2 to 200 radii,
  starting at 0 or not (2.9e-2 before the steps were split off), and up to
  2e-4 for a table whose segments are far narrower than its distance from the
  centre (a 0.05 mm ramp 2 mm out; Dec 2026).

| input | shape | range |
| --- | --- | --- |
| radius_mm | (N,) | 0 .. 1e4, strictly increasing, N >= 2 |
| reflectance_rgb | (N, 3) | >= 0 (1/mm^2) |
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.errors import ParameterError
from skinbake.profiles._base import DiffusionProfile, check_range, numbers, safe_ratio

KEYS = ("radius_mm", "reflectance_rgb")

#: Interpolation nodes of P(t) per table segment: clustered geometrically towards its outer radius, and
#: uniform across it (module docstring).
KINK_NODES = 128
SEGMENT_NODES = 32
PRESETS: dict[str, dict[str, Any]] = {}


def _segment_line_spread(t: np.ndarray, r: np.ndarray, value: np.ndarray) -> np.ndarray:
    """Exact ``P(t)`` of the piecewise-linear profile, ``t`` (M,) -> (M, 3)."""
    t = np.abs(t)[:, None]                                  # (M, 1)
    r0, r1 = r[:-1][None, :], r[1:][None, :]                # (1, S)
    v0, v1 = value[:-1], value[1:]                          # (S, 3)
    slope = (v1 - v0) / (r[1:] - r[:-1])[:, None]           # b per segment
    icpt = v0 - slope * r[:-1, None]                        # a per segment
    y0 = np.sqrt(np.maximum(r0**2 - t**2, 0.0))
    y1 = np.sqrt(np.maximum(r1**2 - t**2, 0.0))
    m0, m1 = np.maximum(r0, t), np.maximum(r1, t)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.where(t > 0, np.log(np.maximum(y1 + m1, 1e-300)) - np.log(np.maximum(y0 + m0, 1e-300)), 0.0)
    i0 = y1 - y0                                            # int dy
    i1 = 0.5 * (y1 * m1 - y0 * m0 + t**2 * logs)            # int sqrt(t^2 + y^2) dy
    return 2.0 * (i0[..., None] * icpt[None] + i1[..., None] * slope[None]).sum(axis=1)


#: Largest tabulated radius (mm): ten metres (1e300 overflowed in the quadrature's grid).
MAX_RADIUS_MM = 1e4


class Tabulated(DiffusionProfile):
    """Piecewise-linear ``R(r)`` through samples, 0 outside the first and last radius."""

    model = "tabulated"

    def __init__(self, radius_mm: Any, reflectance_rgb: Any):
        r = numbers("radius_mm", radius_mm, "a list of at least 2 radii in mm")
        v = numbers("reflectance_rgb", reflectance_rgb, "one list of 3 numbers [r, g, b] per radius (1/mm^2)")
        if r.ndim != 1 or r.size < 2:
            raise ParameterError(f"radius_mm: expected at least 2 radii, got {np.shape(radius_mm)}")
        check_range("radius_mm", r, lo=0.0, hi=MAX_RADIUS_MM)
        if (np.diff(r) <= 0).any():
            i = int(np.argmax(np.diff(r) <= 0))
            raise ParameterError(f"radius_mm: radii must increase strictly; r[{i}] = {r[i]:g}, r[{i+1}] = {r[i+1]:g}")
        if v.ndim == 1 and v.size == r.size:
            v = np.repeat(v[:, None], 3, axis=1)
        if v.shape != (r.size, 3):
            raise ParameterError(f"reflectance_rgb: expected {r.size} lists of 3 numbers, got shape {v.shape}")
        check_range("reflectance_rgb", v, lo=0.0)
        self.radius_mm, self.values = r, v
        ext = r[-1]
        # the steps of R at the first and last radius (from and to 0) give P(t) square-root kinks of
        # the profile's own size: their part, 2 J sqrt(c^2 - t^2) (a disc of radius c and height J), is
        # added in closed form; the rest has only the milder kinks of slope changes below each radius,
        # which nodes clustered geometrically there resolve
        self._steps = ((float(ext), v[-1].copy()), (float(r[0]), -v[0].copy()))
        rr = np.concatenate([[0.0], r]) if r[0] > 0 else r  # (a table starting above 0: below r[0] too)
        gap = np.diff(rr)[:, None]
        kinks = np.concatenate([
            (rr[1:, None] - gap * np.geomspace(1e-8, 1.0, KINK_NODES)[None, :]).ravel(),  # towards each radius
            (rr[:-1, None] + gap * np.linspace(0.0, 1.0, SEGMENT_NODES, endpoint=False)[None, :]).ravel()])
        self._grid = np.unique(np.concatenate([r, np.linspace(0.0, ext, 2049), ext * np.geomspace(1e-6, 1.0, 512),
                                               kinks]))
        self._p = _segment_line_spread(self._grid, r, v) - self._step_part(self._grid)

    def _step_part(self, t: np.ndarray) -> np.ndarray:
        """``sum_c 2 J_c sqrt(max(c^2 - t^2, 0))`` over the two steps, ``(M,) -> (M, 3)``."""
        out = np.zeros(np.shape(t) + (3,))
        for c, jump in self._steps:
            out += 2.0 * np.sqrt(np.maximum(c * c - np.square(t), 0.0))[..., None] * jump
        return out

    def reflectance(self, radius_mm):
        rr = np.asarray(radius_mm, dtype=np.float64)
        out = np.stack([np.interp(rr, self.radius_mm, self.values[:, c], left=0.0, right=0.0) for c in range(3)], axis=-1)
        return out

    def line_spread(self, offset_mm):
        t = np.abs(np.asarray(offset_mm, dtype=np.float64))
        smooth = np.stack([np.interp(t, self._grid, self._p[:, c], right=0.0) for c in range(3)], axis=-1)
        return np.maximum(smooth + self._step_part(t), 0.0)

    def line_spread_exact(self, offset_mm) -> np.ndarray:
        """``P(t)`` from the closed form (no interpolation), ``(M,) -> (M, 3)``."""
        return _segment_line_spread(np.atleast_1d(np.asarray(offset_mm, float)), self.radius_mm, self.values)

    @property
    def total_reflectance_rgb(self) -> np.ndarray:
        r0, r1 = self.radius_mm[:-1], self.radius_mm[1:]
        v0, v1 = self.values[:-1], self.values[1:]
        b = (v1 - v0) / (r1 - r0)[:, None]
        a = v0 - b * r0[:, None]
        seg = a * ((r1**2 - r0**2) / 2)[:, None] + b * ((r1**3 - r0**3) / 3)[:, None]
        return 2.0 * np.pi * seg.sum(axis=0)

    def normalized(self) -> "Tabulated":
        total = self.total_reflectance_rgb
        if (total <= 0).any():
            c = "rgb"[int(np.argmax(total <= 0))]
            raise ParameterError(f"reflectance_rgb: channel {c} integrates to 0; cannot normalise the profile")
        return Tabulated(self.radius_mm, safe_ratio(self.values, total[None, :]))

    def scales_mm(self) -> tuple[float, float]:
        pos = self.radius_mm[self.radius_mm > 0]
        step = float(np.diff(self.radius_mm).min())
        return (min(float(pos.min()), step) / 4.0, float(self.radius_mm[-1]))

    def kinks_mm(self) -> np.ndarray:
        """The tabulated radii: ``P(t)`` has a square-root kink below each (module docstring)."""
        return self.radius_mm[self.radius_mm > 0].copy()

    def parameters(self) -> dict[str, Any]:
        return {"radius_mm": self.radius_mm.tolist(), "reflectance_rgb": self.values.tolist()}


def make(cfg: dict[str, Any]) -> Tabulated:
    """From a ``[profile]`` section with ``radius_mm`` and ``reflectance_rgb``."""
    if cfg.get("preset") is not None:
        raise ParameterError(f"preset: the tabulated model has no presets, got {cfg['preset']!r}")
    for k in KEYS:
        if k not in cfg:
            raise ParameterError(f"{k}: required for a tabulated profile")
    return Tabulated(cfg["radius_mm"], cfg["reflectance_rgb"])
