"""Pass ``profile``: the character's diffusion profile and its six-Gaussian fit, as JSON.

Serves no effect itself: the LUT and blur passes ``need`` it. Output
``profile.json`` (and its manifest ``data``) has the contract keys:

| key | meaning |
| --- | --- |
| model | profile model name |
| variances_mm2 | K lists [r, g, b] of Gaussian variances, ascending |
| weights_rgb | K lists [r, g, b]: blend weights of the blurred maps |
| fit_relative_error_rgb | relative L2 error of the fit of ``2 pi r R(r)`` |
| total_reflectance_rgb | the profile's 2D integral as configured (its albedo) |
| radial_mm, profile_rgb, fit_rgb | R(r) of the normalised profile and of the fit |

The fit is of the *normalised* profile (each channel divided by its total
reflectance), so each channel's weights sum to about 1 and the albedo map
carries the colour; ``normalization`` in the JSON says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.pipeline.pass_api import BakePass, Output

NORMALIZATION = ("profile_rgb, fit_rgb and weights_rgb describe the profile divided by total_reflectance_rgb "
                 "per channel (each channel integrates to 1 over the plane); multiply by the albedo map, not by "
                 "total_reflectance_rgb")


def profile_record(cfg: dict[str, Any]) -> dict[str, Any]:
    """The JSON record of the profile ``[profile]`` describes (pure: no I/O)."""
    from skinbake.profiles import fit_for_config, make_profile

    profile = make_profile(cfg)
    fit = fit_for_config(profile, cfg)
    norm = profile.normalized()
    lo, hi = norm.scales_mm()
    radial = np.geomspace(max(lo, 1e-3 * hi), hi, 64)
    return {
        "model": profile.model,
        "parameters": profile.parameters(),
        "variances_mm2": fit.variances_mm2.tolist(),
        "weights_rgb": fit.weights_rgb.tolist(),
        "fit_relative_error_rgb": fit.relative_error_rgb.tolist(),
        "fit_variances": cfg.get("fit_variances", "deon2007"),
        "total_reflectance_rgb": profile.total_reflectance_rgb.tolist(),
        "delta_rgb": norm.delta_rgb.tolist(),
        "radial_mm": radial.tolist(),
        "profile_rgb": norm.reflectance(radial).tolist(),
        "fit_rgb": fit.as_profile().reflectance(radial).tolist(),
        "units": {"variances_mm2": "mm^2", "radial_mm": "mm", "profile_rgb": "1/mm^2"},
        "normalization": NORMALIZATION,
    }


def checked_profile(ctx, pass_name: str):
    """The character's profile, for a pass that ``needs`` the profile pass.

    Returns ``(cfg, profile)``: the ``[profile]`` section as a dict and the
    built profile. Raises PipelineError when ``profile.json`` (the upstream
    output the cache tracks) disagrees with the config, so a LUT can never be
    baked from a different profile than the blur weights.
    """
    from skinbake.errors import PipelineError
    from skinbake.profiles import make_profile

    cfg = ctx.config.profile.model_dump(mode="json")
    profile = make_profile(cfg)
    recorded = ctx.load("profile")
    if not np.allclose(recorded["total_reflectance_rgb"], profile.total_reflectance_rgb, rtol=1e-9, atol=1e-12):
        raise PipelineError(f"{pass_name}: profile.json does not match the [profile] config "
                            f"(total reflectance {recorded['total_reflectance_rgb']} vs "
                            f"{profile.total_reflectance_rgb.tolist()}); rebake the profile pass")
    return cfg, profile


#: A channel whose sum-of-Gaussians fit keeps less of the profile's energy than this is warned about
#: (the default Burley profile keeps 92-98 %, the dipole presets 91-100 %); validate's SB-BLR-001
#: uses the same bound (1 - WEIGHT_SUM_TOL).
MIN_FIT_ENERGY = 0.8

#: Below this, the fit does not represent the profile at all (a 1e6 mm^2 Gaussian keeps 2e-5 with the
#: fixed variances): the blur pass refuses it, since the shader's per-channel normalisation would
#: scale up whatever sliver was fitted and present it as the profile.
MIN_FIT_ENERGY_BLUR = 0.05


def fit_energy_warning(record: dict[str, Any]) -> str | None:
    """The warning for a fit that misses most of the profile in some channel, or None."""
    kept = np.asarray(record["weights_rgb"], dtype=np.float64).sum(axis=0)
    low = [i for i in range(3) if not kept[i] >= MIN_FIT_ENERGY]
    if not low:
        return None
    v = np.asarray(record["variances_mm2"], dtype=np.float64)
    shown = ", ".join(f"{'rgb'[i]} {100 * kept[i]:.3g} %" for i in low)
    return (f"the {len(v)}-Gaussian fit (fit_variances = {record['fit_variances']!r}, variances "
            f"{v.min():.3g} to {v.max():.3g} mm^2) keeps only {shown} of the profile's energy: the profile "
            "is wider or narrower than those Gaussians reach; set [profile] fit_variances = \"free\"")


def _run(ctx) -> None:
    record = profile_record(ctx.config.profile.model_dump(mode="json"))
    warning = fit_energy_warning(record)
    if warning:
        ctx.warn(warning)
    ctx.write_json("profile", record, data=record)


PASS = BakePass(
    output_keys=frozenset(),
    name="profile",
    version=1,
    description="diffusion profile, total reflectance and its sum-of-Gaussians fit (blend weights)",
    run=_run,
    outputs=(Output("profile", "profile.json", kind="json", encoding="none", units="1/mm^2",
                    description="diffusion profile and six-Gaussian fit"),),
    params=lambda config: {"profile": config.profile.model_dump(mode="json")},
)
