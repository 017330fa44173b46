"""Dipole diffusion profile (Jensen, Marschner, Levoy and Hanrahan 2001).

Jensen, H. W., Marschner, S. R., Levoy, M. and Hanrahan, P., "A Practical
Model for Subsurface Light Transport", SIGGRAPH 2001: the dipole diffuse
reflectance ``R_d(r)``, its total diffuse reflectance ``R_d`` and the
measured skin coefficients (as tabulated in pbrt's medium table;
shared/docs/REFERENCE.md section 1.3).

Per channel, from the reduced scattering ``sigma_s'`` and absorption
``sigma_a`` (1/mm) and the relative index of refraction ``eta``::

    sigma_t' = sigma_a + sigma_s'        alpha' = sigma_s' / sigma_t'
    sigma_tr = sqrt(3 sigma_a sigma_t')                         (effective transport)
    F_dr = -1.440/eta^2 + 0.710/eta + 0.668 + 0.0636 eta        (diffuse Fresnel fit)
    A = (1 + F_dr) / (1 - F_dr)
    z_r = 1 / sigma_t'      z_v = z_r (1 + 4 A / 3)             (real and virtual source depths)
    d_r = sqrt(r^2 + z_r^2) d_v = sqrt(r^2 + z_v^2)
    R(r) = alpha'/(4 pi) [z_r (sigma_tr d_r + 1) e^(-sigma_tr d_r) / d_r^3
                        + z_v (sigma_tr d_v + 1) e^(-sigma_tr d_v) / d_v^3]   (dipole R_d(r))

Its 2D integral (the paper's total diffuse reflectance) is
``R_d = alpha'/2 (1 + e^(-4/3 A sqrt(3 (1 - alpha')))) e^(-sqrt(3 (1 - alpha')))``.

Line spread (derived here): with ``rho^2 = t^2 + z^2``,
``int (s d + 1) e^(-s d) / d^3 dy = 2 s K_1(s rho) / rho`` (differentiate
``int e^(-s d)/d dy = 2 K_0(s rho)`` with respect to rho), so
``P(t) = alpha'/(4 pi) [2 z_r s K_1(s rho_r)/rho_r + 2 z_v s K_1(s rho_v)/rho_v]``,
``s = sigma_tr``; at ``sigma_a = 0`` (``s = 0``) ``s K_1(s rho) -> 1 / rho``.

| input | shape | range |
| --- | --- | --- |
| sigma_a_per_mm | (3,) | 0 .. 1e4 (0 allowed: no absorption, R_d = 1) |
| sigma_s_prime_per_mm | (3,) | 0 .. 1e4, sigma_a + sigma_s' > 0 |
| eta | scalar | 1.0 .. 3.0 |
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.errors import ParameterError
from skinbake.profiles._base import DiffusionProfile, as_rgb, number, safe_ratio

#: Jensen et al. 2001, measured skin (via pbrt's medium table): sigma_s' and sigma_a in 1/mm (R, G, B).
PRESETS: dict[str, dict[str, Any]] = {
    "skin1": {"sigma_s_prime_per_mm": [0.74, 0.88, 1.01], "sigma_a_per_mm": [0.032, 0.17, 0.48], "eta": 1.3},
    "skin2": {"sigma_s_prime_per_mm": [1.09, 1.59, 1.79], "sigma_a_per_mm": [0.013, 0.070, 0.145], "eta": 1.3},
}
DEFAULT_PRESET = "skin1"
KEYS = ("sigma_a_per_mm", "sigma_s_prime_per_mm", "eta")


def diffuse_fresnel(eta: float) -> float:
    """``F_dr``, the diffuse Fresnel reflectance (Jensen et al. 2001, after Egan and Hilgeman)."""
    return -1.440 / eta**2 + 0.710 / eta + 0.668 + 0.0636 * eta


def _s_k1(s: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """``s K_1(s rho)``, with its limit ``1 / rho`` at ``s = 0`` (rho > 0)."""
    x = s * rho
    small = x < 1e-300
    from scipy import special  # imported here: keeps `import skinbake.profiles` light
    k1 = special.k1(np.where(small, 1.0, x))
    return np.where(small, 1.0 / rho, s * k1)


#: Largest absorption or reduced scattering coefficient (1/mm): a mean free path of 0.1 um, far
#: past any tissue (1e300 overflowed inside scipy: "array must not contain infs or NaNs").
MAX_COEFFICIENT_PER_MM = 1e4


class Dipole(DiffusionProfile):
    """The dipole ``R_d(r)`` of Jensen et al. 2001, per RGB channel."""

    model = "dipole"

    def __init__(self, sigma_a_per_mm: Any, sigma_s_prime_per_mm: Any, eta: float = 1.3, *,
                 preset: str | None = None, amplitude_rgb: Any = None):
        self.sigma_a = as_rgb("sigma_a_per_mm", sigma_a_per_mm, lo=0.0, hi=MAX_COEFFICIENT_PER_MM)
        self.sigma_s_prime = as_rgb("sigma_s_prime_per_mm", sigma_s_prime_per_mm, lo=0.0, hi=MAX_COEFFICIENT_PER_MM)
        eta = number("eta", eta, "a relative index of refraction in [1, 3]")
        if not (1.0 <= eta <= 3.0):
            raise ParameterError(f"eta: relative index of refraction must be in [1, 3], got {eta:g}")
        self.eta = eta
        self.preset = preset
        sigma_t = self.sigma_a + self.sigma_s_prime
        if (sigma_t <= 0).any():
            c = "rgb"[int(np.argmax(sigma_t <= 0))]
            raise ParameterError(f"sigma_a_per_mm, sigma_s_prime_per_mm: channel {c} has sigma_a + sigma_s' = 0 "
                                 "(no interaction); expected > 0")
        self.sigma_t_prime = sigma_t
        self.alpha_prime = self.sigma_s_prime / sigma_t
        self.sigma_tr = np.sqrt(3.0 * self.sigma_a * sigma_t)
        a = (1.0 + diffuse_fresnel(eta)) / (1.0 - diffuse_fresnel(eta))
        self.z_r = 1.0 / sigma_t
        self.z_v = self.z_r * (1.0 + 4.0 * a / 3.0)
        # alpha'/(4 pi) of R_d(r); normalized() replaces it so each channel integrates to 1
        self.amplitude = (self.alpha_prime if amplitude_rgb is None else np.asarray(amplitude_rgb, float)) / (4 * np.pi)

    def _shape_total(self) -> np.ndarray:
        # 2D integral of R_d(r) without alpha'/(4 pi): 2 pi (e^(-s z_r) + e^(-s z_v))
        return 2.0 * np.pi * (np.exp(-self.sigma_tr * self.z_r) + np.exp(-self.sigma_tr * self.z_v))

    def reflectance(self, radius_mm):
        r2 = np.square(np.asarray(radius_mm, dtype=np.float64))[..., None]
        s = self.sigma_tr
        d_r = np.sqrt(r2 + self.z_r**2)
        d_v = np.sqrt(r2 + self.z_v**2)
        return self.amplitude * (self.z_r * (s * d_r + 1.0) * np.exp(-s * d_r) / d_r**3
                                 + self.z_v * (s * d_v + 1.0) * np.exp(-s * d_v) / d_v**3)  # dipole R_d(r)

    def line_spread(self, offset_mm):
        t2 = np.square(np.asarray(offset_mm, dtype=np.float64))[..., None]
        rho_r = np.sqrt(t2 + self.z_r**2)
        rho_v = np.sqrt(t2 + self.z_v**2)
        s = self.sigma_tr
        return self.amplitude * 2.0 * (self.z_r * _s_k1(s, rho_r) / rho_r + self.z_v * _s_k1(s, rho_v) / rho_v)

    @property
    def total_reflectance_rgb(self) -> np.ndarray:
        return self.amplitude * self._shape_total()

    def total_reflectance_closed_form(self) -> np.ndarray:
        """``R_d`` as printed in Jensen et al. 2001 (for tests against the integral)."""
        a = (1.0 + diffuse_fresnel(self.eta)) / (1.0 - diffuse_fresnel(self.eta))
        root = np.sqrt(3.0 * (1.0 - self.alpha_prime))
        return self.alpha_prime / 2.0 * (1.0 + np.exp(-4.0 / 3.0 * a * root)) * np.exp(-root)

    def normalized(self) -> "Dipole":
        amp = 4 * np.pi * safe_ratio(np.ones(3), self._shape_total())
        return Dipole(self.sigma_a, self.sigma_s_prime, self.eta, preset=self.preset, amplitude_rgb=amp)

    @property
    def diffuse_mean_free_path_mm(self) -> np.ndarray:
        """``1 / sigma_tr`` (infinite where sigma_a = 0), the length Christensen and Burley call ``l_d``."""
        return safe_ratio(np.ones(3), self.sigma_tr, fallback=np.inf)

    def scales_mm(self) -> tuple[float, float]:
        lo = float(self.z_r.min()) / 20.0
        s = self.sigma_tr
        # e^(-s t) tail: 30 / s leaves < 1e-11; with no absorption the tail is ~ 1/t^2: cap it
        hi_ch = np.where(s > 0, 30.0 / np.where(s > 0, s, 1.0), 1e4 * self.z_v)
        hi = float(min(hi_ch.max(), 1e4 * self.z_v.max()))
        return (lo, max(hi, 10 * lo))

    def parameters(self) -> dict[str, Any]:
        return {"preset": self.preset, "sigma_a_per_mm": self.sigma_a.tolist(),
                "sigma_s_prime_per_mm": self.sigma_s_prime.tolist(), "eta": self.eta}


def make(cfg: dict[str, Any]) -> Dipole:
    """From a ``[profile]`` section: a ``preset`` (skin1, skin2) and/or explicit coefficients."""
    preset = cfg.get("preset")
    given = {k: cfg[k] for k in KEYS if k in cfg}
    if preset is None and not {"sigma_a_per_mm", "sigma_s_prime_per_mm"} <= set(given):
        preset = preset or (DEFAULT_PRESET if not given else None)
    base: dict[str, Any] = {"eta": 1.3}
    if preset is not None:
        if preset not in PRESETS:
            raise ParameterError(f"preset: unknown dipole preset {preset!r}; valid: {', '.join(PRESETS)}")
        base.update(PRESETS[preset])
    base.update(given)
    for k in ("sigma_a_per_mm", "sigma_s_prime_per_mm"):
        if k not in base:
            raise ParameterError(f"{k}: required for the dipole without a preset")
    return Dipole(base["sigma_a_per_mm"], base["sigma_s_prime_per_mm"], base["eta"],
                  preset=preset if not given else None)
