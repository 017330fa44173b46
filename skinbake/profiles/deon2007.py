"""Sum-of-Gaussians diffusion profile (d'Eon and Luebke 2007).

d'Eon, E. and Luebke, D., "Advanced Techniques for Realistic Real-Time Skin
Rendering", GPU Gems 3, chapter 14, 2007: the six-Gaussian fit of a
three-layer skin profile (its table of variances and RGB weights, reproduced
in shared/docs/REFERENCE.md section 1.1).

Per channel ``R(r) = sum_i w_i G(v_i, r)`` with the 2D-normalised Gaussian
``G(v, r) = exp(-r^2 / (2 v)) / (2 pi v)`` (GPU Gems 3, ch. 14).
Because each ``G`` integrates to 1 over the plane, the total reflectance is
``sum_i w_i``. Integrated across a line, a 2D Gaussian becomes the
1D-normalised Gaussian of the same variance,
``P(t) = sum_i w_i exp(-t^2 / (2 v_i)) / sqrt(2 pi v_i)`` (the form NVIDIA
FaceWorks integrates around its ring).

| input | shape | range |
| --- | --- | --- |
| variances_mm2 | (K,) or (K, 3) | >= 0 (0 = a zero-width term) |
| weights_rgb | (K, 3) | >= 0 |
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.errors import ParameterError
from skinbake.profiles._base import DiffusionProfile, check_range, numbers, safe_ratio

#: GPU Gems 3 ch. 14, six-Gaussian skin fit: variances (mm^2) of the six Gaussians of the skin fit.
DEON2007_VARIANCES_MM2: tuple[float, ...] = (0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41)

#: GPU Gems 3 ch. 14, six-Gaussian skin fit: weights [r, g, b] of each Gaussian (each column sums to 1).
DEON2007_WEIGHTS_RGB: tuple[tuple[float, float, float], ...] = (
    (0.233, 0.455, 0.649),
    (0.100, 0.336, 0.344),
    (0.118, 0.198, 0.000),
    (0.113, 0.007, 0.007),
    (0.358, 0.004, 0.000),
    (0.078, 0.000, 0.000),
)

PRESETS: dict[str, dict[str, Any]] = {
    "deon2007": {"variances_mm2": list(DEON2007_VARIANCES_MM2), "weights_rgb": [list(w) for w in DEON2007_WEIGHTS_RGB]},
}
DEFAULT_PRESET = "deon2007"


class SumOfGaussians(DiffusionProfile):
    """``R(r) = sum_i w_i exp(-r^2 / 2 v_i) / (2 pi v_i)`` per channel (GPU Gems 3, ch. 14)."""

    model = "sum_of_gaussians"

    def __init__(self, variances_mm2: Any, weights_rgb: Any, *, preset: str | None = None):
        v = numbers("variances_mm2", variances_mm2, "K numbers or K lists of 3 numbers (mm^2)")
        w = numbers("weights_rgb", weights_rgb, "K lists of 3 numbers [r, g, b]")
        if v.ndim == 1:
            v = np.repeat(v[:, None], 3, axis=1)
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 1:
            raise ParameterError(f"variances_mm2: expected K numbers or K lists of 3, got shape {v.shape}")
        if w.shape != v.shape:
            raise ParameterError(f"weights_rgb: expected {v.shape[0]} lists of 3 numbers (one per variance), "
                                 f"got shape {w.shape}")
        check_range("variances_mm2", v, lo=0.0)
        check_range("weights_rgb", w, lo=0.0)
        self.variances_mm2 = v
        self.weights_rgb = w
        self.preset = preset

    # zero-variance terms are deltas: they are reported in delta_rgb, not in R or P
    @property
    def _continuous(self) -> np.ndarray:
        return self.variances_mm2 > 0

    def reflectance(self, radius_mm):
        r2 = np.square(np.asarray(radius_mm, dtype=np.float64))[..., None]
        out = np.zeros(r2.shape[:-1] + (3,))
        for v, w, keep in zip(self.variances_mm2, self.weights_rgb, self._continuous):
            vs = np.where(keep, v, 1.0)
            out += np.where(keep, w, 0.0) * np.exp(-r2 / (2.0 * vs)) / (2.0 * np.pi * vs)  # sum of 2D-normalised Gaussians
        return out

    def line_spread(self, offset_mm):
        t2 = np.square(np.asarray(offset_mm, dtype=np.float64))
        keep = self._continuous
        if np.all(self.variances_mm2 == self.variances_mm2[:, :1]):
            # variances shared by the channels: one exp per term, then a (K, 3) matrix product
            v = self.variances_mm2[:, 0]
            terms = keep.any(axis=1)
            v, w = v[terms], np.where(keep, self.weights_rgb, 0.0)[terms]
            if v.size == 0:
                return np.zeros(t2.shape + (3,))
            # 1D normalisation 1/sqrt(2 pi v) folded into the weights
            return np.exp(t2[..., None] * (-0.5 / v)) @ (w / np.sqrt(2.0 * np.pi * v)[:, None])
        out = np.zeros(t2.shape + (3,))
        for v, w, k in zip(self.variances_mm2, self.weights_rgb, keep):
            vs = np.where(k, v, 1.0)
            out += np.where(k, w, 0.0) * np.exp(-t2[..., None] / (2.0 * vs)) / np.sqrt(2.0 * np.pi * vs)
        return out

    @property
    def total_reflectance_rgb(self) -> np.ndarray:
        return self.weights_rgb.sum(axis=0)

    @property
    def delta_rgb(self) -> np.ndarray:
        return np.where(self._continuous, 0.0, self.weights_rgb).sum(axis=0)

    def normalized(self) -> "SumOfGaussians":
        total = self.total_reflectance_rgb
        if (total <= 0).any():
            c = "rgb"[int(np.argmax(total <= 0))]
            raise ParameterError(f"weights_rgb: channel {c} has total weight 0; cannot normalise the profile")
        return SumOfGaussians(self.variances_mm2, safe_ratio(self.weights_rgb, total[None, :]), preset=self.preset)

    def scales_mm(self) -> tuple[float, float]:
        used = self.variances_mm2[(self.weights_rgb > 0) & self._continuous]
        if used.size == 0:
            return (1e-3, 1e-2)
        sigma = np.sqrt(used)
        # beyond 7 sigma of the widest term less than 1e-11 of its mass is left
        return (float(sigma.min()) / 8.0, float(sigma.max()) * 7.0)

    def parameters(self) -> dict[str, Any]:
        return {"preset": self.preset, "variances_mm2": self.variances_mm2.tolist(),
                "weights_rgb": self.weights_rgb.tolist()}


def make(cfg: dict[str, Any]) -> SumOfGaussians:
    """From a ``[profile]`` section: a ``preset`` or ``variances_mm2`` + ``weights_rgb``."""
    preset = cfg.get("preset")
    given = {k: cfg[k] for k in ("variances_mm2", "weights_rgb") if k in cfg}
    if preset is None and not given:
        preset = DEFAULT_PRESET
    base: dict[str, Any] = {}
    if preset is not None:
        if preset not in PRESETS:
            raise ParameterError(f"preset: unknown sum_of_gaussians preset {preset!r}; valid: {', '.join(PRESETS)}")
        base = dict(PRESETS[preset])
    base.update(given)
    missing = [k for k in ("variances_mm2", "weights_rgb") if k not in base]
    if missing:
        raise ParameterError(f"{missing[0]}: required for sum_of_gaussians without a preset")
    return SumOfGaussians(base["variances_mm2"], base["weights_rgb"], preset=preset if not given else None)


KEYS = ("variances_mm2", "weights_rgb")
