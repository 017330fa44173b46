"""Pass ``diffuse_blur``: the six blurred diffuse maps of texture-space diffusion.

Effect ``texture_space_diffusion`` (d'Eon and Luebke 2007, GPU Gems 3 ch. 14,
section 14.4). Input: ``textures.irradiance`` when declared, else the albedo
(decoded from sRGB to linear by the runner before any filtering), resampled to
``output.resolution`` when its size differs; a grey input (1 channel, or 2 with
alpha) is repeated to RGB, and of 3 or more channels the first three are RGB
(:data:`GREY_CHANNELS`). Each map ``i`` is that image
blurred by the i-th Gaussian of the ``profile`` output's fit, per channel
(``variances_mm2[i]`` = [r, g, b] in mm^2), converted to texels by the
``stretch`` map and restricted to the ``chart_mask`` charts
(:func:`skinbake.diffusion.blur.blur_stack`), then padded by
``output.padding_px`` texels beyond the charts.

Outputs ``diffuse_blur_1`` .. ``diffuse_blur_6`` (one per Gaussian of the fit),
linear, in ``output.color_format``; their ``units`` are ``"reflectance"`` when
blurred from the albedo and ``"irradiance (linear, as the input)"`` when blurred
from ``textures.irradiance`` (which may be HDR, so it is not range-checked).
Manifest ``data`` and image metadata of each map: its Gaussian's variance and
sigma per channel and the shader weights per channel: the profile JSON's fit
weights divided by their sum per channel
(:func:`skinbake.shading.texture_space.normalized_weights`; the blurred map is
the albedo, a reflectance already, so a uniform map must stay uniform), the
same numbers as the generated shader constants; the shader computes
``diffuse = sum_i weights_rgb[i] * diffuse_blur_i`` per channel. The fit's own
weights and their sums (the energy a six-Gaussian fit keeps: under 1 where it
misses part of a Burley or dipole profile) are recorded beside them.

Settings ``[diffuse_blur]``: ``quality`` (blur quality level, see
``skinbake bench blur``; ``"sheared"``: the shear-aware reference of
:mod:`skinbake.diffusion.fir_sheared`, at full resolution, which also reads
the mesh), ``incremental`` (compose each map from the
previous one) and ``pack``: ``"none"`` (the six RGB maps) or ``"rgba"``
(five textures ``diffuse_blur_packed_1`` .. ``_5`` instead: maps 1-5 in RGB,
map 6 in the alpha of the first three; :mod:`skinbake.diffusion.packing`).
A packed texture's manifest data records ``packing`` (the layout), its
``channels`` and ``held_maps`` (per map it holds: variances, sigmas, weights).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from skinbake.diffusion import SHEARED_QUALITY
from skinbake.pipeline import effects as fx
from skinbake.passes.profile import MIN_FIT_ENERGY_BLUR
from skinbake.pipeline.pass_api import BakePass, Output
from skinbake.shading.texture_space import normalized_weights

#: Maps written: one per Gaussian of the profile's fit (the published fit has six).
MAP_COUNT = 6


class DiffuseBlurSettings(BaseModel):
    """``[diffuse_blur]`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    quality: Literal["draft", "default", "high", "reference", "sheared"] = Field(
        "default", description="blur quality level (time vs error: skinbake bench blur); sheared: the shear-aware "
                               "reference (full resolution, slow: for UV layouts whose U and V are not "
                               "perpendicular on the surface, validate's SB-MSH-021)")
    incremental: bool = Field(False, description="blur map i from map i-1 by the variance difference")
    pack: Literal["none", "rgba"] = Field(
        "none", description="none: six RGB maps; rgba: five textures, map 6 in the alpha of the first three")


def _config_settings(config) -> DiffuseBlurSettings:
    """The config's ``[diffuse_blur]`` section, or its defaults (a run reads its own: :func:`_settings`)."""
    return config.section("diffuse_blur") or DiffuseBlurSettings()


def _settings(ctx) -> DiffuseBlurSettings:
    s = ctx.settings
    return s if isinstance(s, DiffuseBlurSettings) else DiffuseBlurSettings()


#: Channel counts of the blurred input read as grey (the first channel repeated to RGB): 1 (grey) and
#: 2 (grey + alpha). From 3 channels on, the first three are RGB (an alpha, or an EXR's further
#: channels, are ignored). Validate's SB-TEX-002 takes the accepted counts from here.
GREY_CHANNELS: tuple[int, ...] = (1, 2)

#: ``units`` of the blurred maps, by the texture they blur (:func:`blur_source`).
UNITS_BY_SOURCE: dict[str, str] = {
    "albedo": "reflectance",
    "irradiance": "irradiance (linear, as the input)",
}


def blur_source(config) -> str:
    """The texture key the pass blurs: ``irradiance`` when declared, else ``albedo``."""
    return "irradiance" if config.texture_config("irradiance") is not None else "albedo"


def _outputs(config) -> tuple[Output, ...]:
    fmt = config.output.color_format
    s = _config_settings(config)
    units = UNITS_BY_SOURCE[blur_source(config)]
    if s.pack == "rgba":
        from skinbake.diffusion.packing import PACKED_NAMES, channel_names

        return tuple(
            Output(name, f"diffusion/{name}", "image", encoding="linear", units=units,
                   description="packed blurred maps " + ", ".join(channel_names(k)) + " (linear)", format=fmt)
            for k, name in enumerate(PACKED_NAMES)
        )
    return tuple(
        Output(f"diffuse_blur_{i}", f"diffusion/diffuse_blur_{i}", "image", encoding="linear", units=units,
               description=f"input blurred by Gaussian {i} of the profile fit (linear)", format=fmt)
        for i in range(1, MAP_COUNT + 1)
    )


def _params(config) -> dict[str, Any]:
    s = _config_settings(config)
    params = {"quality": s.quality, "incremental": s.incremental, "size": list(config.output.size),
              "padding_px": config.output.padding_px, "color_format": config.output.color_format}
    if s.pack != "none":  # (absent when not packed: the key of an unpacked bake is what it was)
        params["pack"] = s.pack
    return params


#: Albedo values this far outside [0, 1] give a warning (validate's SB-TEX-007 tolerance).
ALBEDO_TOL: float = 1e-3


def _warn_texels(ctx, key: str, img: np.ndarray, bad: np.ndarray, what: str, where: str, why: str) -> None:
    """A warning counting the texels of ``bad`` (H, W, C) and naming the first (validate: SB-TEX-007)."""
    if bad.any():
        y, x, c = np.argwhere(bad)[0]
        ctx.warn(f"{ctx.config.texture_path(key)}: {what} has {int(bad.any(axis=2).sum())} texel(s) {where} "
                 f"(first: {float(img[y, x, c]):.4g} at texel (x={x}, y={y}) channel {c}): {why} "
                 "(validate: SB-TEX-007)")


def _input_rgb(ctx) -> tuple[np.ndarray, str]:
    key = blur_source(ctx.config)
    img = np.asarray(ctx.texture(key), dtype=np.float32)
    if img.ndim == 2:
        img = img[..., None]
    if img.shape[2] in GREY_CHANNELS:
        img = np.repeat(img[..., :1], 3, axis=2)
    img = img[..., :3]
    # (finite: the runner's texture loader rejects a non-finite texel, naming the file and the texel)
    if key == "albedo":  # a reflectance: [0, 1]
        _warn_texels(ctx, key, img, (img < -ALBEDO_TOL) | (img > 1.0 + ALBEDO_TOL),
                     "textures.albedo, decoded to linear,", "outside [0, 1]",
                     "an albedo reflects at most the light it receives; blurred as given")
    else:  # light received: >= 0 (HDR allowed)
        _warn_texels(ctx, key, img, img < -ALBEDO_TOL, f"textures.{key}", "below 0",
                     "light received is not negative; blurred as given, so the blurred maps hold negative "
                     "values too")
    fmt = ctx.config.output.color_format
    top = float(img.max()) if img.size else 0.0
    if fmt.startswith("png") and top > 1.0 + ALBEDO_TOL:
        # a PNG stores [0, 1]: the blurred maps of an HDR input would be clipped, silently darker
        from skinbake.errors import InputError

        raise InputError(f"{ctx.config.texture_path(key)}: textures.{key} has values up to {top:.4g}, but "
                         f"output.color_format = {fmt!r} stores [0, 1] (the blurred maps would be clipped): "
                         "use exr-half or exr-float")
    return img, key


def _run(ctx) -> None:
    from skinbake.diffusion.blur import blur_stack, method_for
    from skinbake.errors import InputError, PipelineError
    from skinbake.texture.padding import ChartPadding
    from skinbake.texture.sampling import enlargement_warning

    s = _settings(ctx)
    width, height = ctx.resolution()
    profile = ctx.load("profile")
    variances = np.asarray(profile["variances_mm2"], dtype=np.float64)
    fit_weights = np.asarray(profile["weights_rgb"], dtype=np.float64)
    if variances.shape != (MAP_COUNT, 3) or fit_weights.shape != (MAP_COUNT, 3):
        raise PipelineError(f"profile output: expected {MAP_COUNT} Gaussians with [r, g, b] variances and weights; "
                            f"got variances {variances.shape}, weights {fit_weights.shape}")
    sums = fit_weights.sum(axis=0)
    if not (sums >= MIN_FIT_ENERGY_BLUR).all():  # (normalising would present a sliver as the profile)
        c = int(np.argmin(sums >= MIN_FIT_ENERGY_BLUR))
        raise PipelineError(f"profile.json: the sum-of-Gaussians fit keeps {100 * sums[c]:.2g} % of channel "
                            f"{'rgb'[c]}'s energy (under {100 * MIN_FIT_ENERGY_BLUR:g} %: the profile is wider or "
                            "narrower than its Gaussians reach); set [profile] fit_variances = \"free\"")
    # the weights the shader uses (shading.texture_space.normalized_weights: each channel's fit
    # divided by its sum, so a uniform map stays uniform; the generated constants are the same)
    weights = normalized_weights(fit_weights)
    stretch = np.asarray(ctx.load("stretch"), dtype=np.float32)[..., :2]
    mask = np.asarray(ctx.load("chart_mask"))[..., 0] > 0.5
    if stretch.shape[:2] != (height, width) or mask.shape != (height, width):
        raise PipelineError(f"stretch {stretch.shape[:2]} / chart_mask {mask.shape} do not match the output size "
                            f"{height}x{width}: rerun the stretch pass")
    image, key = _input_rgb(ctx)
    source_size = [int(image.shape[1]), int(image.shape[0])]
    if image.shape[:2] != (height, width):
        note = enlargement_warning(key, (image.shape[1], image.shape[0]), (width, height))
        if note:
            ctx.warn(note)
        from skinbake.texture.resize import resize

        image = resize(image, width, height)  # (axis by axis: area along a shrinking axis, bilinear along a growing one)
    if not mask.any():
        raise InputError(f"the chart mask (output chart_mask of the stretch pass) is empty at {width}x{height}: no "
                         "triangle's UVs cover a texel centre (UVs outside [0, 1] or degenerate: skinbake validate "
                         "names the mesh's UV problems); nothing to blur")
    level_stats: list = []
    shear = None
    if s.quality == SHEARED_QUALITY:  # (the mesh's slope per texel: skinbake.diffusion.fir_sheared)
        from skinbake.diffusion.fir_sheared import mesh_shear

        shear = mesh_shear(ctx.mesh(), mask)
    blurs = blur_stack(image, variances, stretch, mask, quality=s.quality, incremental=s.incremental,
                       stats=level_stats, shear=shear)
    inside = stretch[mask]
    common = {
        "source": f"textures.{key}",
        "source_size": source_size,
        "quality": s.quality,
        "method": "fir_sheared" if s.quality == SHEARED_QUALITY else method_for(s.quality),
        "incremental": s.incremental,
        "maps": MAP_COUNT,
        "combine": "diffuse = sum_i weights_rgb[i] * diffuse_blur_i, per channel (weights_rgb: the profile "
                   "fit's weights divided by their sum per channel, as in the generated shader constants)" + (
            " (maps 1-5: RGB of diffuse_blur_packed_1..5; map 6: the alpha of diffuse_blur_packed_1..3)"
            if s.pack == "rgba" else ""),
        "weights_rgb_all": weights.tolist(),
        "fit_weights_rgb_all": fit_weights.tolist(),
        "fit_weight_sums_rgb": fit_weights.sum(axis=0).tolist(),  # the energy the six-Gaussian fit keeps
        "variances_mm2_all": variances.tolist(),
        "median_mm_per_texel_uv": np.median(inside, axis=0).tolist(),
        "padding_px": ctx.config.output.padding_px,
    }
    def map_data(i: int) -> dict[str, Any]:
        return {
            "index": i,
            "variance_mm2_rgb": variances[i - 1].tolist(),
            "sigma_mm_rgb": np.sqrt(np.maximum(variances[i - 1], 0.0)).tolist(),
            "weights_rgb": weights[i - 1].tolist(),
            # where the stretch varies, the pyramid level of each texel (skinbake.diffusion.pyramid.
            # texel_levels): texels per level D = 1, 2, 4, 8, 16, and the texels whose stretch is so
            # anisotropic that their narrow axis was blurred below the level's coarse minimum
            # (promoted) or whose wide axis no level fits (capped at the kernel's widest)
            "pyramid_texels_per_level": [[float(g[0]), [int(c) for c in g[1]]] for g in level_stats[i - 1]],
            "anisotropic_texels_promoted": int(sum(g[2] for g in level_stats[i - 1])),
            "anisotropic_texels_capped": int(sum(g[3] for g in level_stats[i - 1])),
        }

    pad = ChartPadding.of(mask, ctx.config.output.padding_px)  # (one source search for every map)
    if s.pack == "rgba":
        from skinbake.diffusion import packing

        for i in range(MAP_COUNT):  # padded in place of the unpadded (one more map in memory at a time)
            blurs[i] = pad.apply(blurs[i])
        record = packing.layout_record()
        for k, name in enumerate(packing.PACKED_NAMES):
            tex = packing.pack_texture(blurs, k)
            data = dict(common)
            data.update({"packing": record, "channels": packing.channel_names(k),
                         "held_maps": [map_data(m) for m in packing.held_maps(k)]})
            ctx.write_image(name, tex, data=data)
            del tex
        return
    for i, blurred in enumerate(blurs, start=1):
        padded = pad.apply(blurred)
        data = dict(common)
        data.update(map_data(i))
        ctx.write_image(f"diffuse_blur_{i}", padded, data=data)


def _check(config) -> None:
    """Six blurred maps need a six-Gaussian fit (the layout, the packing and the shaders are six maps)."""
    from skinbake.errors import ConfigError

    n = config.profile.model_dump().get("n_gaussians", MAP_COUNT)
    if n != MAP_COUNT:
        raise ConfigError(f"{config.file}: key 'profile.n_gaussians': texture-space diffusion bakes "
                          f"{MAP_COUNT} blurred maps, one per Gaussian of the fit; got n_gaussians = {n!r} "
                          f"(use {MAP_COUNT}, or leave texture_space_diffusion out of the scene)",
                          file=config.file, key="profile.n_gaussians")


#: Peak bytes per output texel at the reference level (its full-resolution FIR keeps more per map;
#: skinbake.pipeline.memory), above the other levels' 190.
REFERENCE_BYTES_PER_TEXEL = 255


def _memory_for(config) -> float:
    """The pass's peak bytes per output texel at the config's quality level."""
    quality = _config_settings(config).quality
    return REFERENCE_BYTES_PER_TEXEL if quality == "reference" else PASS.memory_bytes_per_texel


PASS = BakePass(
    memory_bytes_per_texel=190,  # its 4096^2 peak with a margin (skinbake.pipeline.memory)
    memory_for=_memory_for,
    output_keys=frozenset({"resolution", "padding_px", "color_format"}),
    name="diffuse_blur",
    version=10,  # 2: wide Gaussians on a pyramid; 3: quality levels are the fused FIR (new values);
    # 4: varying stretch takes pyramid levels per texel where a chart has outliers (new values);
    # 5: weights_rgb are the shader's (normalised per channel; the fit's as fit_weights_rgb_all);
    # 6: maps blurred from textures.irradiance have units "irradiance (linear, as the input)", not
    # "reflectance" (the manifest and image metadata of a cached bake would keep the old label);
    # 7: the pyramid's first texels of a chart keep their full weight (new values near chart borders);
    # 8: full-resolution texels near a chart's border are the 2D normalised convolution (chart_borders);
    # 9: the input is resized axis by axis (texture.resize: a shrinking axis is area-averaged);
    # 10: the pyramid's coarse blurs convolve the chart's whole box (new values beside concave
    # borders), and the reference levels redo wide-sigma border texels (chart_borders.redo_wide_borders)
    description="six blurred diffuse maps (per-channel Gaussians in mm, stretch-corrected, chart-safe)",
    run=_run,
    outputs=_outputs,
    effects=frozenset({fx.TEXTURE_SPACE_DIFFUSION}),
    reads=("albedo",),
    optional_reads=("irradiance",),
    # (an albedo beside an irradiance map is not read; the mesh only by the shear-aware level)
    reads_for=lambda config: (blur_source(config),) + (
        ("mesh",) if _config_settings(config).quality == SHEARED_QUALITY else ()),
    needs=("stretch", "profile"),
    params=_params,
    settings=DiffuseBlurSettings,
    check=_check,
)
