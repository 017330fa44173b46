"""Pass ``detail_normals``: the tiling detail normal map blended onto the base (effect ``detail_normals``).

base normal map -> unpack (its green convention, BC5 z when two-channel) ->
resample to the output resolution; detail normal map -> unpack -> tile
``tiling`` times; blend with the method of ``[normals] method`` (default RNM) at
the detail strength, under the optional detail mask -> pack in the output green
convention (``[normals] output_green``) in the config's data format.

Also writes the measured comparison of every blend method on the character's own
maps (``normal_comparison``, JSON; ``normal_comparison_sheet``, sRGB png8), see
:mod:`skinbake.normals.compare`; ``[normals] comparison = false`` turns it off.

Inputs that are clearly not normal maps (a colour photo, a map decoded as sRGB)
are an error; doubtful ones give a warning.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output


class NormalsSettings(BaseModel):
    """``[normals]`` section (shared by ``detail_normals`` and ``blurred_normals``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    method: str = Field("rnm", description="detail blend method: linear, overlay, partial_derivative, whiteout, "
                                           "udn, unity_basis, rnm")
    output_green: Literal["opengl", "directx"] = Field(
        "opengl", description="green convention of the written normal maps (OpenGL = green up)")
    comparison: bool = Field(True, description="measure every blend method on the character's maps")
    comparison_max_px: int = Field(1024, ge=16, le=8192, description="texels per side the comparison uses at most "
                                                                      "(a regular subsample of the output)")
    sheet_crop_px: int = Field(128, ge=16, le=1024, description="crop size shown in the comparison sheet")
    blur_profile: Literal["sum_of_gaussians", "variance_matched"] = Field(
        "sum_of_gaussians", description="blurred normals: the profile's Gaussians, or one variance-matched Gaussian")
    blur_quality: Literal["draft", "default", "high", "reference", "sheared"] = Field(
        "default", description="blurred normals: quality level of skinbake.diffusion.blur.blur_mm; sheared: the "
                               "shear-aware reference (skinbake.diffusion.fir_sheared; reads the mesh; slow)")

    @field_validator("method")
    @classmethod
    def _known_method(cls, v: str) -> str:
        from skinbake.normals.blend import BLEND_METHODS

        if v not in BLEND_METHODS:
            raise ValueError(f"unknown blend method {v!r}; valid: {', '.join(sorted(BLEND_METHODS))}")
        return v


def settings_of(config) -> NormalsSettings:
    return config.section("normals") or NormalsSettings()


def _params(config) -> dict:
    s = settings_of(config)
    return {"method": s.method, "output_green": s.output_green, "comparison": s.comparison,
            "comparison_max_px": s.comparison_max_px, "sheet_crop_px": s.sheet_crop_px}


def _outputs(config) -> tuple[Output, ...]:
    outs = [Output("detail_normals", "normals/detail_normals", "image", encoding="linear",
                   units="packed tangent-space normal (n/2 + 1/2)",
                   description="base normal map with the tiling detail blended in")]
    if settings_of(config).comparison:
        outs += [
            Output("normal_comparison", "normals/normal_comparison.json", "json", encoding="none",
                   description="angular error of every blend method against two ground truths, and timings"),
            Output("normal_comparison_sheet", "normals/normal_comparison_sheet", "image", encoding="srgb",
                   format="png8", description="crops of each method's result and error heat maps"),
        ]
    return tuple(outs)


def check_normal_map(packed: np.ndarray, what: str, green: str, encoding: str = "linear"):
    """The diagnosis of ``packed`` (a decoded texture) as a normal map
    (:func:`skinbake.normals.codec.require_normal_map`); InputError for a channel count no normal
    map has (validate: SB-TEX-002, from the same constant) or an image that is clearly not one,
    saying so when the map is declared ``encoding = 'srgb'``. The runner calls it before a first
    bake's first pass too, so such a map fails before any output is written."""
    from skinbake.errors import InputError
    from skinbake.normals.codec import require_normal_map, require_packed_channels

    try:
        require_packed_channels(packed, what)
        return require_normal_map(packed, what=what, green=green)
    except InputError as err:
        if encoding != "srgb":
            raise
        raise InputError(f"{err} (it is declared encoding = 'srgb'; normal maps store vectors and should be "
                         "'linear')", file=err.file, key=err.key) from None


def read_normal_map(ctx, key: str) -> tuple[np.ndarray, dict]:
    """Texture ``key`` unpacked to unit OpenGL normals, checked to be a normal map.

    Returns (normals (h, w, 3), diagnosis as a dict). Raises InputError for an
    image that is clearly not a normal map; warns for a doubtful one."""
    from skinbake.normals.codec import unpack_normals

    tc = ctx.config.texture_config(key)
    what = f"textures.{key} ({tc.path})"
    if tc.encoding == "srgb":
        ctx.warn(f"{what} is declared encoding = 'srgb'; normal maps store vectors and should be 'linear'")
    packed = ctx.texture(key)
    diag = check_normal_map(packed, what, tc.green, tc.encoding)
    if diag.verdict == "suspect":
        ctx.warn(f"{what}: {diag.summary()}")
    elif diag.two_channel and packed.shape[2] > 2:
        ctx.warn(f"{what}: blue channel is empty: treated as a two-channel (BC5-style) map, z reconstructed")
    return unpack_normals(packed, green=tc.green), {
        "verdict": diag.verdict, "mean_z": diag.mean_z, "off_unit_fraction": diag.off_unit_fraction,
        "below_horizon_fraction": diag.below_horizon_fraction, "empty_fraction": diag.empty_fraction,
        "two_channel": diag.two_channel, "problems": list(diag.problems)}


def _mask(ctx, size: tuple[int, int]) -> np.ndarray | None:
    """The detail mask (first channel, [0, 1]) at the output resolution, or None."""
    tc = ctx.config.textures.detail_normal
    if not tc.mask:
        return None
    from skinbake.texture.resize import resize

    m = np.asarray(ctx.texture("detail_normal.mask"), dtype=np.float32)[..., 0]
    w, h = size
    if m.shape != (h, w):
        m = resize(m, w, h)
    out = (m < -1e-3) | (m > 1.0 + 1e-3)
    if out.any():
        y, x = np.argwhere(out)[0]
        ctx.warn(f"{ctx.config.path(tc.mask)}: textures.detail_normal.mask has {int(out.sum())} "
                 f"texel(s) outside [0, 1] at the output resolution (first: {float(m[y, x]):.4g} at texel (x={x}, "
                 f"y={y})): clamped (validate: SB-TEX-007)")
    return np.clip(m, 0.0, 1.0)


def _run(ctx) -> None:
    from skinbake.normals.blend import BLEND_METHODS, blend_normals, detail_at_strength
    from skinbake.normals.codec import pack_normals
    from skinbake.normals.compare import compare_methods, render_comparison_sheet
    from skinbake.normals.tiling import resample_normals, tile_detail, tiling_note
    from skinbake.texture.sampling import enlargement_warning

    s: NormalsSettings = ctx.settings or NormalsSettings()
    size = ctx.resolution()
    dcfg = ctx.config.textures.detail_normal
    base_raw, base_diag = read_normal_map(ctx, "normal")
    detail_raw, detail_diag = read_normal_map(ctx, "detail_normal")
    note = enlargement_warning("normal", (base_raw.shape[1], base_raw.shape[0]), size)
    if note:
        ctx.warn(note)
    note = tiling_note(dcfg.tiling, size)
    if note:
        ctx.warn(note)
    base = resample_normals(base_raw, size)
    detail = tile_detail(detail_raw, dcfg.tiling, size)
    mask = _mask(ctx, size)
    blended = blend_normals(base, detail, s.method, strength=dcfg.strength, mask=mask)
    ctx.write_image(
        "detail_normals",
        pack_normals(blended, green=s.output_green),
        data={
            "method": s.method,
            "method_source": BLEND_METHODS[s.method].source,
            "green": s.output_green,
            "packing": "n * 0.5 + 0.5, unit length before encoding",
            "tiling": dcfg.tiling,
            "strength": dcfg.strength,
            "strength_rule": "tangent-plane slope scaled by strength, renormalised",
            "masked": mask is not None,
        },
    )
    if not s.comparison:
        return
    w, h = size
    stride = max(1, int(np.ceil(max(w, h) / s.comparison_max_px)))
    cmp = compare_methods(
        base[::stride, ::stride],
        detail_at_strength(detail, dcfg.strength)[::stride, ::stride],
        source=f"{ctx.config.name}'s normal maps",
    )
    report = cmp.to_json()
    report.update({
        "character": ctx.config.name,
        "chosen_method": s.method,
        "stride": stride,
        "tiling": dcfg.tiling,
        "strength": dcfg.strength,
        "mask_note": "the comparison measures the blend without the detail mask",
        "inputs": {"normal": base_diag, "detail_normal": detail_diag},
    })
    summary = {m["method"]: {t: e["mean_deg"] for t, e in m["errors"].items()} for m in report["methods"]}
    ctx.write_json("normal_comparison", report, data={"mean_error_deg": summary})
    ctx.write_image("normal_comparison_sheet", render_comparison_sheet(cmp, crop_px=s.sheet_crop_px),
                    data={"source": cmp.source})


PASS = BakePass(
    memory_bytes_per_texel=75,  # its 4096^2 peak with a margin (skinbake.pipeline.memory)
    output_keys=frozenset({"resolution"}),
    name="detail_normals",
    version=2,  # 2: base and detail maps prefiltered along each axis by its own ratio; the mask resized
    # axis by axis (texture.resize)
    description="tiling detail normal map blended onto the base normal map, with a measured method comparison",
    run=_run,
    outputs=_outputs,
    effects=frozenset({fx.DETAIL_NORMALS}),
    reads=("normal", "detail_normal"),
    params=_params,
    settings=NormalsSettings,
    section="normals",
)
