"""Diffusion profiles: one module per published model, one registry, one entry function.

| model | module | source |
| --- | --- | --- |
| sum_of_gaussians | :mod:`.deon2007` | d'Eon and Luebke 2007 (GPU Gems 3 ch. 14), default |
| normalized_diffusion | :mod:`.burley2015` | Christensen and Burley 2015 |
| dipole | :mod:`.jensen2001` | Jensen et al. 2001 |
| tabulated | :mod:`.tabulated` | samples (measured data) |

``make_profile(cfg)`` takes the ``[profile]`` config section as a dict
(``model``, ``preset`` and the model's own keys) and returns a
:class:`DiffusionProfile`; ``validate_profile_config(cfg)`` raises
:class:`~skinbake.errors.ParameterError` naming the bad key. Keys every model
accepts besides its own: ``fit_variances`` (``"deon2007"``, the six published
variances, or ``"free"``) and ``n_gaussians`` (for ``"free"``), which choose
how the profile pass fits the six blurred-map weights.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from skinbake.errors import ParameterError, check_choice
from skinbake.profiles import burley2015, deon2007, jensen2001, tabulated
from skinbake.profiles._base import DiffusionProfile
from skinbake.profiles.gaussian_fit import GaussianFit, fit_sum_of_gaussians

#: model name -> module with ``make(cfg)``, ``KEYS`` and presets.
PROFILE_MODELS: dict[str, ModuleType] = {
    "sum_of_gaussians": deon2007,
    "normalized_diffusion": burley2015,
    "dipole": jensen2001,
    "tabulated": tabulated,
}
DEFAULT_MODEL = "sum_of_gaussians"

#: keys of ``[profile]`` that every model accepts.
COMMON_KEYS = ("model", "preset", "fit_variances", "n_gaussians")
FIT_VARIANCES = ("deon2007", "free")


def presets(model: str) -> tuple[str, ...]:
    """Preset names of ``model`` (unknown model -> ParameterError listing the valid ones)."""
    mod = PROFILE_MODELS[check_choice("profile model", model, PROFILE_MODELS)]
    names = getattr(mod, "PRESET_NAMES", None) or tuple(getattr(mod, "PRESETS", {}))
    return tuple(names)


def profile_names() -> list[str]:
    """Every ``MODEL`` and ``MODEL:PRESET`` name, for help texts and error messages."""
    out: list[str] = []
    for model in PROFILE_MODELS:
        out.append(model)
        out.extend(f"{model}:{p}" for p in presets(model))
    return out


def parse_profile_name(name: str) -> dict[str, Any]:
    """``"MODEL"`` or ``"MODEL:PRESET"`` -> a ``[profile]`` dict (``"MODEL:"``, an empty preset, is an
    error listing the model's presets)."""
    model, colon, preset = name.partition(":")
    if model not in PROFILE_MODELS:
        raise ParameterError(f"unknown profile {name!r}; valid: {', '.join(profile_names())}")
    cfg: dict[str, Any] = {"model": model}
    if colon and not preset:
        valid = [f"{model}:{p}" for p in presets(model)]
        choices = f"valid: {model}, {', '.join(valid)}" if valid else f"valid: {model} (it has no presets)"
        raise ParameterError(f"empty preset in profile {name!r}; {choices}")
    if preset:
        if preset not in presets(model):
            raise ParameterError(f"unknown profile {name!r}; valid: {', '.join(profile_names())}")
        cfg["preset"] = preset
    return cfg


def make_profile(cfg: dict[str, Any] | None = None) -> DiffusionProfile:
    """The profile a ``[profile]`` section describes (default: the d'Eon and Luebke 2007 skin fit)."""
    cfg = dict(cfg or {})
    model = cfg.get("model") or DEFAULT_MODEL
    if not isinstance(model, str) or model not in PROFILE_MODELS:
        raise ParameterError(f"model: unknown profile model {model!r}; valid: {', '.join(PROFILE_MODELS)}")
    mod = PROFILE_MODELS[model]
    allowed = set(COMMON_KEYS) | set(mod.KEYS)
    unknown = sorted(set(cfg) - allowed)
    if unknown:
        raise ParameterError(f"{unknown[0]}: unknown key for profile model {model!r}; "
                             f"valid: {', '.join(sorted(allowed))}")
    fit = cfg.get("fit_variances", "deon2007")
    if fit not in FIT_VARIANCES:
        raise ParameterError(f"fit_variances: expected one of {', '.join(FIT_VARIANCES)}, got {fit!r}")
    n = cfg.get("n_gaussians", 6)
    if isinstance(n, bool) or not isinstance(n, int) or not (1 <= n <= 16):
        raise ParameterError(f"n_gaussians: expected an integer 1..16, got {n!r}")
    if n != 6 and fit != "free":  # the fit would silently keep the six published variances
        raise ParameterError(f"n_gaussians: {n} needs fit_variances = \"free\"; the published variances "
                             "(fit_variances = \"deon2007\", the default) are six")
    model_cfg = {k: v for k, v in cfg.items() if k not in ("model", "fit_variances", "n_gaussians")}
    return mod.make(model_cfg)


def validate_profile_config(cfg: dict[str, Any]) -> None:
    """Raise :class:`ParameterError` (naming the key) if ``cfg`` does not describe a valid profile:
    one that can be made and normalised (a channel of total reflectance 0 cannot; it used to pass
    the config check and fail in the bake's profile pass)."""
    make_profile(cfg).normalized()


def fit_for_config(profile: DiffusionProfile, cfg: dict[str, Any] | None = None) -> GaussianFit:
    """The sum-of-Gaussians fit of the *normalised* ``profile`` that ``[profile]`` asks for."""
    cfg = cfg or {}
    free = cfg.get("fit_variances", "deon2007") == "free"
    return fit_sum_of_gaussians(profile.normalized(), free_variances=free, n_gaussians=int(cfg.get("n_gaussians", 6)))


__all__ = [
    "COMMON_KEYS",
    "DEFAULT_MODEL",
    "DiffusionProfile",
    "GaussianFit",
    "PROFILE_MODELS",
    "fit_for_config",
    "fit_sum_of_gaussians",
    "make_profile",
    "parse_profile_name",
    "presets",
    "profile_names",
    "validate_profile_config",
]

