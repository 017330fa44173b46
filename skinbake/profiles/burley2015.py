"""Normalised diffusion profile (Christensen and Burley 2015).

Christensen, P. H. and Burley, B., "Approximate Reflectance Profiles for
Efficient Subsurface Scattering", Pixar Technical Memo 15-04, 2015: the
normalised diffusion profile and the three fits of its scaling factor
``s`` to the surface albedo ``A``, as coded in Unreal's
``BurleyNormalizedSSSCommon.ush``:

| fit | length it scales | ``s(A)`` |
| --- | --- | --- |
| perpendicular_mfp | mean free path l | ``1.85 - A + 7 |A - 0.8|^3`` |
| diffuse_transmission_mfp | mean free path l | ``1.9 - A + 3.5 (A - 0.8)^2`` |
| searchlight_dmfp | diffuse mean free path l_d | ``3.5 + 100 (A - 0.33)^4`` |

With ``d = length / s(A)``:
``R(r) = A (e^(-r/d) + e^(-r/(3d))) / (8 pi d r)`` (the memo's profile), whose 2D integral is
exactly ``A`` and whose radial CDF is ``1 - e^(-r/d)/4 - 3 e^(-r/(3d))/4``.
Line spread (derived here from ``int e^(-a sqrt(t^2+y^2)) / sqrt(t^2+y^2) dy
= 2 K_0(a |t|)``): ``P(t) = A (K_0(|t|/d) + K_0(|t|/(3d))) / (4 pi d)``, which
integrates to ``A`` over the line (``int K_0(a|t|) dt = pi / a``).

A length of 0 is a profile of zero width (all of ``A`` at ``r = 0``).

Presets ``skin1`` and ``skin2`` are derived, not fitted by eye: ``A`` is the
total diffuse reflectance and ``l_d = 1 / sigma_tr`` the diffuse mean free
path of the Jensen et al. 2001 dipole with the measured Skin1 / Skin2
coefficients (``eta = 1.3``), used with the searchlight fit, as Christensen
and Burley parameterise by ``l_d``.

| input | shape | range |
| --- | --- | --- |
| albedo_rgb | (3,) | 0 .. 1 |
| length_mm_rgb | (3,) | >= 0 |
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from skinbake.errors import ParameterError, check_choice
from skinbake.profiles._base import RADIUS_FLOOR_MM, DiffusionProfile, as_rgb


def s_perpendicular_mfp(albedo: np.ndarray) -> np.ndarray:
    """``s = 1.85 - A + 7 |A - 0.8|^3`` (perpendicular light, mean free path; 5.5 %)."""
    return 1.85 - albedo + 7.0 * np.abs(albedo - 0.8) ** 3


def s_diffuse_transmission_mfp(albedo: np.ndarray) -> np.ndarray:
    """``s = 1.9 - A + 3.5 (A - 0.8)^2`` (diffuse transmission at the surface, mean free path; 3.9 %)."""
    return 1.9 - albedo + 3.5 * (albedo - 0.8) ** 2


def s_searchlight_dmfp(albedo: np.ndarray) -> np.ndarray:
    """``s = 3.5 + 100 (A - 0.33)^4`` (searchlight, diffuse mean free path; 7.7 %)."""
    return 3.5 + 100.0 * (albedo - 0.33) ** 4


S_FITS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "perpendicular_mfp": s_perpendicular_mfp,
    "diffuse_transmission_mfp": s_diffuse_transmission_mfp,
    "searchlight_dmfp": s_searchlight_dmfp,
}
DEFAULT_FIT = "searchlight_dmfp"
KEYS = ("albedo_rgb", "length_mm_rgb", "s_fit")

#: Shape parameters d below this (mm) are taken as zero width, a delta: a nanometre, six orders
#: of magnitude under the texel of any map, where R(r) is all within RADIUS_FLOOR_MM-scale radii.
MIN_WIDTH_MM = 1e-9


class NormalizedDiffusion(DiffusionProfile):
    """``R(r) = A (e^(-r/d) + e^(-r/3d)) / (8 pi d r)``, ``d = length / s(A)`` (Christensen and Burley 2015)."""

    model = "normalized_diffusion"

    def __init__(self, albedo_rgb: Any, length_mm_rgb: Any, s_fit: str = DEFAULT_FIT, *,
                 preset: str | None = None, amplitude_rgb: Any = None):
        self.albedo = as_rgb("albedo_rgb", albedo_rgb, lo=0.0, hi=1.0)
        self.length_mm = as_rgb("length_mm_rgb", length_mm_rgb, lo=0.0)
        self.s_fit = check_choice("s_fit", s_fit, S_FITS)
        self.preset = preset
        # the shape depends on A through s(A); the amplitude is A unless normalised
        self.amplitude = self.albedo.copy() if amplitude_rgb is None else np.asarray(amplitude_rgb, float)
        self.d_mm = self.length_mm / S_FITS[self.s_fit](self.albedo)
        # a channel narrower than MIN_WIDTH_MM is a delta (its scales would underflow: 1e-300 mm
        # made the fit's octave count infinite)
        self._wide = self.d_mm > MIN_WIDTH_MM

    def _d(self) -> np.ndarray:
        return np.where(self._wide, self.d_mm, 1.0)

    def reflectance(self, radius_mm):
        r = np.maximum(np.asarray(radius_mm, dtype=np.float64), RADIUS_FLOOR_MM)[..., None]
        d = self._d()
        value = self.amplitude * (np.exp(-r / d) + np.exp(-r / (3.0 * d))) / (8.0 * np.pi * d * r)  # normalised diffusion R(r)
        return np.where(self._wide, value, 0.0)

    def line_spread(self, offset_mm):
        d = self._d()
        t = np.maximum(np.abs(np.asarray(offset_mm, dtype=np.float64)), RADIUS_FLOOR_MM)[..., None]
        from scipy import special  # imported here: keeps `import skinbake.profiles` light
        value = self.amplitude * (special.k0(t / d) + special.k0(t / (3.0 * d))) / (4.0 * np.pi * d)
        return np.where(self._wide, value, 0.0)

    def radial_cdf(self, radius_mm) -> np.ndarray:
        """Fraction of the reflectance within radius r: ``1 - e^(-r/d)/4 - 3 e^(-r/3d)/4``."""
        r = np.asarray(radius_mm, dtype=np.float64)[..., None]
        d = self._d()
        return np.where(self._wide, 1.0 - np.exp(-r / d) / 4.0 - 0.75 * np.exp(-r / (3.0 * d)), 1.0)

    @property
    def total_reflectance_rgb(self) -> np.ndarray:
        return self.amplitude.copy()

    @property
    def delta_rgb(self) -> np.ndarray:
        return np.where(self._wide, 0.0, self.amplitude)

    def normalized(self) -> "NormalizedDiffusion":
        return NormalizedDiffusion(self.albedo, self.length_mm, self.s_fit, preset=self.preset,
                                   amplitude_rgb=np.ones(3))

    def scales_mm(self) -> tuple[float, float]:
        d = self.d_mm[self._wide]
        if d.size == 0:
            return (1e-3, 1e-2)
        # K_0 has a log singularity at 0: start far inside; e^(-t/3d) < 1e-11 beyond 80 d
        return (float(d.min()) * 1e-7, float(d.max()) * 80.0)

    def parameters(self) -> dict[str, Any]:
        return {"preset": self.preset, "albedo_rgb": self.albedo.tolist(), "length_mm_rgb": self.length_mm.tolist(),
                "s_fit": self.s_fit, "d_mm_rgb": self.d_mm.tolist()}


def _derived_preset(name: str) -> dict[str, Any]:
    from skinbake.profiles import jensen2001

    dip = jensen2001.make({"preset": name})
    return {"albedo_rgb": dip.total_reflectance_rgb.tolist(),
            "length_mm_rgb": dip.diffuse_mean_free_path_mm.tolist(), "s_fit": "searchlight_dmfp"}


PRESET_NAMES = ("skin1", "skin2")
DEFAULT_PRESET = "skin1"


def make(cfg: dict[str, Any]) -> NormalizedDiffusion:
    """From a ``[profile]`` section: a ``preset`` and/or ``albedo_rgb``, ``length_mm_rgb``, ``s_fit``."""
    preset = cfg.get("preset")
    given = {k: cfg[k] for k in KEYS if k in cfg}
    if preset is None and not {"albedo_rgb", "length_mm_rgb"} <= set(given):
        preset = DEFAULT_PRESET if not given else None
    base: dict[str, Any] = {"s_fit": DEFAULT_FIT}
    if preset is not None:
        if preset not in PRESET_NAMES:
            raise ParameterError(f"preset: unknown normalized_diffusion preset {preset!r}; "
                                 f"valid: {', '.join(PRESET_NAMES)}")
        base.update(_derived_preset(preset))
    base.update(given)
    for k in ("albedo_rgb", "length_mm_rgb"):
        if k not in base:
            raise ParameterError(f"{k}: required for normalized_diffusion without a preset")
    if not isinstance(base["s_fit"], str):
        raise ParameterError(f"s_fit: expected one of {', '.join(S_FITS)}, got {base['s_fit']!r}")
    return NormalizedDiffusion(base["albedo_rgb"], base["length_mm_rgb"], base["s_fit"],
                               preset=preset if not given else None)
