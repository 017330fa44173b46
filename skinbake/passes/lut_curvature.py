"""Pass ``lut_curvature``: the pre-integrated skin curvature LUT (Penner and Borshukov 2011).

Serves ``preintegrated_skin``. Needs ``profile`` and builds the LUT from the
same ``[profile]`` config through :func:`skinbake.profiles.make_profile`
(checking that the total reflectance agrees with ``profile.json``).
Settings: section ``[lut]`` (:class:`LutSettings`).

Outputs (linear, RGB): ``lut_curvature`` in ``output.data_format`` (EXR half
by default), ``lut_curvature_png16`` (16-bit PNG) and, with
``faceworks_delta = true``, ``lut_curvature_delta8`` (8-bit PNG,
``E = 2 (D - sat(N.L)) + 0.5``). Manifest ``data`` records the axes.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output

Quality = Literal["draft", "default", "high", "reference"]

AXES = ("columns x: u = (x + 0.5) / W, N.L = 2u - 1; rows y: v = 1 - (y + 0.5) / H (v = 0 is the bottom row), "
        "curvature_per_mm = lo + v (hi - lo); sample at (N.L * 0.5 + 0.5, (curvature - lo) / (hi - lo)) "
        "with clamp addressing")
NORMALIZATION = ("ring integral of sat(cos) weighted by the profile's line spread at chord distance, divided by "
                 "the ring integral of the weight alone (Penner and Borshukov 2011); the profile is first divided "
                 "by its total reflectance per channel, so curvature 0 gives sat(N.L) and values lie in [0, 1]")

#: Largest curvature a LUT may cover (1/mm): a radius of a micrometre (1e300 overflowed in the
#: quadrature and the curvature map's mapping).
MAX_CURVATURE_PER_MM: float = 1e3


class LutSettings(BaseModel):
    """``[lut]``: the curvature LUT."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    curvature_range_per_mm: tuple[float, float] = Field(
        (0.01, 1.0), description="curvature 1/mm at v = 0 and v = 1 (default: radii 100 mm to 1 mm)")
    size: tuple[int, int] = Field((256, 256), description="LUT (width, height) in texels")
    quality: Quality = Field("default", description="quadrature level (see skinbake bench lut)")
    faceworks_delta: bool = Field(False, description="also write the FaceWorks 8-bit delta encoding")

    @field_validator("curvature_range_per_mm")
    @classmethod
    def _range(cls, v: tuple[float, float]) -> tuple[float, float]:
        lo, hi = v
        if not (0 <= lo < hi <= MAX_CURVATURE_PER_MM):
            raise ValueError(f"expected 0 <= lo < hi <= {MAX_CURVATURE_PER_MM:g} (1/mm), got {list(v)}")
        return v

    @field_validator("size")
    @classmethod
    def _size(cls, v: tuple[int, int]) -> tuple[int, int]:
        if any(d < 1 or d > 16384 for d in v):
            raise ValueError(f"each dimension must be 1..16384, got {list(v)}")
        return v


def settings_of(config) -> LutSettings:
    s = config.section("lut") if config is not None else None
    return s if isinstance(s, LutSettings) else LutSettings()


def _outputs(config) -> tuple[Output, ...]:
    outs = [
        Output("lut_curvature", "lut_curvature", units="ratio to irradiance",
               description="pre-integrated diffuse D(N.L, curvature), linear RGB"),
        Output("lut_curvature_png16", "lut_curvature_png16", units="ratio to irradiance", format="png16",
               description="the same LUT as 16-bit PNG"),
    ]
    if settings_of(config).faceworks_delta:
        outs.append(Output("lut_curvature_delta8", "lut_curvature_delta8", units="encoded delta", format="png8",
                           description="FaceWorks delta encoding clamp(2 (D - sat(N.L)) + 0.5), 8-bit"))
    return tuple(outs)


def lut_data(settings: LutSettings, profile_cfg: dict[str, Any], model: str) -> dict[str, Any]:
    lo, hi = settings.curvature_range_per_mm
    return {
        "curvature_range_per_mm": [lo, hi],
        "radius_range_mm": [1.0 / hi, (1.0 / lo) if lo > 0 else None],
        "nl_range": [-1.0, 1.0],
        "axes": AXES,
        "size": list(settings.size),
        "normalization": NORMALIZATION,
        "quality": settings.quality,
        "storage": "direct",
        "encoding": "linear",
        "channels": "rgb",
        "profile_model": model,
        "profile": profile_cfg,
    }


def _run(ctx) -> None:
    from skinbake.lut import curvature_lut, curvature_lut_axes, encode_delta
    from skinbake.passes.profile import checked_profile

    s = ctx.settings if isinstance(ctx.settings, LutSettings) else LutSettings()
    cfg, profile = checked_profile(ctx, "lut_curvature")
    lut = curvature_lut(profile, s.size, s.curvature_range_per_mm, quality=s.quality)
    data = lut_data(s, cfg, profile.model)
    ctx.write_image("lut_curvature", lut, data=data)
    ctx.write_image("lut_curvature_png16", lut, data=data)
    if s.faceworks_delta:
        nl, _ = curvature_lut_axes(s.size, s.curvature_range_per_mm)
        enc, clipped = encode_delta(lut, nl)
        if clipped > 0:
            ctx.warn(f"FaceWorks delta encoding clipped {100 * clipped:.2f} % of texels (|D - sat(N.L)| > 0.25)")
        ctx.write_image("lut_curvature_delta8", enc, data={
            **data, "storage": "faceworks_delta", "clipped_fraction": clipped,
            "encoding_formula": "E = clamp(2 (D - sat(N.L)) + 0.5, 0, 1); decode D = sat(N.L) + (E - 0.5) / 2"})


PASS = BakePass(
    output_keys=frozenset(),
    name="lut_curvature",
    version=2,  # 2: a tabulated profile's quadrature breaks at its radii (profiles.tabulated)
    description="pre-integrated skin curvature LUT (Penner and Borshukov 2011)",
    run=_run,
    outputs=_outputs,
    effects=frozenset({fx.PREINTEGRATED_SKIN}),
    needs=("profile",),
    params=lambda config: {"profile": config.profile.model_dump(mode="json")},
    settings=LutSettings,
    section="lut",
)
