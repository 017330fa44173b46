"""Pass ``lut_penumbra``: the pre-integrated shadow-penumbra LUT (Penner and Borshukov 2011).

Serves ``soft_shadows``. Needs ``profile`` and builds the LUT from the same
``[profile]`` config. Settings: section ``[penumbra]`` (:class:`PenumbraSettings`).
Outputs (linear, RGB): ``lut_penumbra`` in ``output.data_format`` and
``lut_penumbra_png16``. Manifest ``data`` records the axes and ranges.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from skinbake.lut.penumbra import MAX_SHARPENING
from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output

Quality = Literal["draft", "default", "high", "reference"]

NORMALIZATION = ("shadow(t) = smoothstep(clamp(sharpening (q - 1/2) + 1/2 + sharpening t / w)) with "
                 "q = smoothstep^-1(shadow value), convolved with the profile's line spread; the profile is "
                 "divided by its total reflectance per channel, so a zero-width profile gives the sharpened shadow")
#: What exact_ends adds to NORMALIZATION (skinbake.lut.penumbra.exact_ends_map).
EXACT_ENDS = ("; each row and channel then mapped affinely, (D - D(0)) / (D(1) - D(0)), so that the shadow "
              "values 0 and 1 give exactly 0 and 1, and the first and last columns (read by a shadow value of 0 "
              "or 1 under clamp addressing) set to 0 and 1")


#: Penumbra widths a LUT may cover (mm): a micrometre to ten metres (1e-300 .. 1e300 overflowed
#: inside the quadrature and reached the writer as a non-finite texel).
WIDTH_LIMITS_MM: tuple[float, float] = (1e-3, 1e4)


class PenumbraSettings(BaseModel):
    """``[penumbra]``: the shadow-penumbra LUT."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    width_range_mm: tuple[float, float] = Field((8.0, 100.0), description="penumbra widths (mm) covered")
    v_axis: Literal["inverse_width", "width"] = Field(
        "inverse_width", description="rows linear in 1/width (as FaceWorks) or in width")
    sharpening: float = Field(10.0, ge=1.0, le=MAX_SHARPENING,
                              description="true penumbra = filter penumbra / sharpening (FaceWorks: 10)")
    size: tuple[int, int] = Field((256, 256), description="LUT (width, height) in texels")
    quality: Quality = Field("default", description="quadrature level (see skinbake bench lut)")
    exact_ends: bool = Field(True, description="map each row so that the shadow values 0 and 1 give exactly 0 and 1 "
                             "(a lit texel outside any penumbra keeps its light; false: the integral as it is)")

    @field_validator("width_range_mm")
    @classmethod
    def _range(cls, v: tuple[float, float]) -> tuple[float, float]:
        lo, hi = v
        if not (WIDTH_LIMITS_MM[0] <= lo < hi <= WIDTH_LIMITS_MM[1]):
            raise ValueError(f"expected {WIDTH_LIMITS_MM[0]:g} <= lo < hi <= {WIDTH_LIMITS_MM[1]:g} (mm), got {list(v)}")
        return v

    @field_validator("size")
    @classmethod
    def _size(cls, v: tuple[int, int]) -> tuple[int, int]:
        if any(d < 1 or d > 16384 for d in v):
            raise ValueError(f"each dimension must be 1..16384, got {list(v)}")
        return v


def penumbra_data(s: PenumbraSettings, profile_cfg: dict[str, Any], model: str) -> dict[str, Any]:
    lo, hi = s.width_range_mm
    if s.v_axis == "inverse_width":
        v_text = f"1/width_mm = {1 / hi:g} + v ({1 / lo:g} - {1 / hi:g})"
    else:
        v_text = f"width_mm = {lo:g} + v ({hi:g} - {lo:g})"
    return {
        "width_range_mm": [lo, hi],
        "inverse_width_range_per_mm": [1.0 / hi, 1.0 / lo],
        "v_axis": s.v_axis,
        "shadow_range": [0.0, 1.0],
        "sharpening": s.sharpening,
        "axes": ("columns x: u = (x + 0.5) / W = unscattered shadow value; rows y: v = 1 - (y + 0.5) / H "
                 f"(v = 0 is the bottom row), {v_text}; clamp addressing"),
        "size": list(s.size),
        "normalization": NORMALIZATION + (EXACT_ENDS if s.exact_ends else ""),
        "exact_ends": s.exact_ends,
        "quality": s.quality,
        "storage": "direct",
        "encoding": "linear",
        "channels": "rgb",
        "profile_model": model,
        "profile": profile_cfg,
    }


def _run(ctx) -> None:
    from skinbake.lut import penumbra_lut
    from skinbake.passes.profile import checked_profile

    s = ctx.settings if isinstance(ctx.settings, PenumbraSettings) else PenumbraSettings()
    cfg, profile = checked_profile(ctx, "lut_penumbra")
    lut = penumbra_lut(profile, s.size, s.width_range_mm, v_axis=s.v_axis, sharpening=s.sharpening,
                       quality=s.quality, exact_ends=s.exact_ends)
    data = penumbra_data(s, cfg, profile.model)
    ctx.write_image("lut_penumbra", lut, data=data)
    ctx.write_image("lut_penumbra_png16", lut, data=data)


PASS = BakePass(
    output_keys=frozenset(),
    name="lut_penumbra",
    version=2,
    description="pre-integrated shadow-penumbra LUT (Penner and Borshukov 2011, FaceWorks axes)",
    run=_run,
    outputs=(
        Output("lut_penumbra", "lut_penumbra", units="shadow (ratio)",
               description="scattered shadow across a penumbra, linear RGB"),
        Output("lut_penumbra_png16", "lut_penumbra_png16", units="shadow (ratio)", format="png16",
               description="the same LUT as 16-bit PNG"),
    ),
    effects=frozenset({fx.SOFT_SHADOWS}),
    needs=("profile",),
    params=lambda config: {"profile": config.profile.model_dump(mode="json")},
    settings=PenumbraSettings,
    section="penumbra",
)
