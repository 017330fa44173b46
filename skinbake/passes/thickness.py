"""Pass ``thickness``: local thickness per texel for translucency (effect ``translucency``).

mesh (mm) -> weld (one normal per position, seams invisible) -> UV raster ->
surface point and interpolated normal per covered texel -> cosine-distributed
rays into the mesh through Embree (:mod:`skinbake.geometry.thickness`) ->
chart padding.

Outputs:

- ``thickness_mm`` (EXR float, 1 channel, mm): mean exit depth of the rays,
  saturating at ``max_distance_mm`` (a slab of thickness T < max reads T);
- ``thickness_map`` (1 channel, [0, 1]): normalised by ``max_distance_mm``,
  polarity ``bright_thin`` (``1 - t / D``, the Frostbite translucency
  convention, default) or ``bright_thick`` (``t / D``, Substance's
  convention); the polarity is recorded in the manifest ``data``.

Settings ``[thickness]``: ``quality`` (rays per texel: draft 16, default 64,
high 256, reference 1024) or an explicit ``rays``, ``max_distance_mm``,
``polarity``, ``seed``, ``sampling`` (``texel``: rays from every texel;
``vertex``: rays from every welded vertex, interpolated, much faster).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output

Quality = Literal["draft", "default", "high", "reference"]

#: Above this fraction of texels at max_distance_mm (no back surface found), the pass warns.
SATURATED_WARN_FRACTION = 0.5


class ThicknessSettings(BaseModel):
    """``[thickness]`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    quality: Quality = Field("default", description="rays per sample: draft 16, default 64, high 256, "
                                                    "reference 1024 (see skinbake bench thickness)")
    rays: int | None = Field(None, ge=1, le=65536, description="explicit rays per sample (overrides quality)")
    max_distance_mm: float = Field(50.0, gt=0.0, le=10000.0, description="thickness saturates at this depth (mm)")
    polarity: Literal["bright_thin", "bright_thick"] = Field(
        "bright_thin", description="thickness_map: bright = thin (1 - t/D) or bright = thick (t/D)")
    sampling: Literal["texel", "vertex"] = Field(
        "texel", description="cast rays from every texel, or from every vertex and interpolate")
    seed: int = Field(0, ge=0, description="rotation of the ray pattern per sample (deterministic)")
    weld_tolerance_mm: float = Field(1e-3, gt=0.0, le=1.0, description="positions closer than this are welded")

    @property
    def resolved_rays(self) -> int:
        from skinbake.geometry.thickness import QUALITY_RAYS

        return QUALITY_RAYS[self.quality] if self.rays is None else int(self.rays)


def settings_of(config) -> ThicknessSettings:
    s = config.section("thickness") if config is not None else None
    return s if isinstance(s, ThicknessSettings) else ThicknessSettings()


def _params(config) -> dict[str, Any]:
    s = settings_of(config)
    return {**s.model_dump(mode="json"), "resolved_rays": s.resolved_rays,
            "mm_per_unit": config.mesh.mm_per_unit, "padding_px": config.output.padding_px,
            "resolution": list(config.output.size)}


def normalise(thickness_mm: np.ndarray, max_distance_mm: float, polarity: str) -> np.ndarray:
    """Thickness (mm) -> [0, 1]: ``t / D`` (bright_thick) or ``1 - t / D`` (bright_thin)."""
    x = np.clip(np.asarray(thickness_mm, dtype=np.float64) / max_distance_mm, 0.0, 1.0)
    return 1.0 - x if polarity == "bright_thin" else x


OUTPUTS = (
    Output("thickness_mm", "thickness/thickness_mm", units="mm", format="exr-float",
           description="local thickness per texel (mean ray exit depth), padded"),
    Output("thickness_map", "thickness/thickness_map", units="normalised thickness [0, 1]",
           description="thickness normalised by max_distance_mm, polarity in data, padded"),
)


def _run(ctx) -> None:
    from skinbake.errors import InputError
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.geometry.seams import check_weld_damage
    from skinbake.geometry.thickness import RayScene, local_thickness_mm, raster_surface_points
    from skinbake.texture.padding import pad_charts
    from skinbake.texture.raster import rasterize_uv

    s: ThicknessSettings = ctx.settings if isinstance(ctx.settings, ThicknessSettings) else ThicknessSettings()
    rays = s.resolved_rays
    d_mm = s.max_distance_mm
    mesh = ctx.mesh()
    if mesh.uv is None:
        raise InputError(f"{mesh.source}: the thickness map needs UVs")
    welded = mesh.weld(s.weld_tolerance_mm)
    check_weld_damage(mesh.positions_mm, mesh.faces, welded.vertex_to_position, welded.positions_mm,
                      s.weld_tolerance_mm, f"{ctx.config.file}: key 'thickness.weld_tolerance_mm'")
    scene = RayScene(welded.positions_mm, welded.faces)
    normals_p = vertex_normals(welded.positions_mm, welded.faces)
    w, h = ctx.resolution()
    raster = rasterize_uv(mesh.corner_uv, w, h)
    mask = raster.mask
    if not mask.any():
        raise InputError(f"{mesh.source}: no triangle covers a texel at {w}x{h} (UVs outside [0, 1]?)")
    corner_pos = welded.positions_mm[welded.faces]
    corner_nrm = normals_p[welded.faces]
    if s.sampling == "vertex":
        bar = ctx.progress(len(welded.positions_mm), "thickness (vertices)")
        t_pos = local_thickness_mm(welded.positions_mm, welded.faces, welded.positions_mm, normals_p, rays=rays,
                                   max_distance_mm=d_mm, seed=s.seed, scene=scene, progress=bar.advance)
        t_map = raster.interpolate(t_pos[welded.faces], fill=d_mm)
        samples = len(t_pos)
    else:
        points, normals = raster_surface_points(raster.face, raster.bary, corner_pos, corner_nrm)
        bar = ctx.progress(len(points), "thickness (texels)")
        t_tex = local_thickness_mm(welded.positions_mm, welded.faces, points, normals, rays=rays,
                                   max_distance_mm=d_mm, seed=s.seed, scene=scene, progress=bar.advance)
        t_map = np.full((h, w), d_mm, dtype=np.float32)
        t_map[mask] = t_tex
        samples = len(t_tex)
    t_map = pad_charts(t_map, mask, ctx.config.output.padding_px, fill=d_mm)
    n_map = normalise(t_map, d_mm, s.polarity).astype(np.float32)
    inside = t_map[mask]
    common = {
        "method": "mean exit depth of cosine-distributed rays cast along the inverted normal (Embree); "
                  "a slab of thickness T < max_distance_mm reads T, a sphere of radius R reads R",
        "rays_per_sample": rays,
        "quality": s.quality if s.rays is None else "custom",
        "sampling": s.sampling,
        "samples": int(samples),
        "max_distance_mm": d_mm,
        "padding_px": ctx.config.output.padding_px,
        "median_mm": float(np.median(inside)),
        "fraction_saturated": float((inside >= d_mm * (1 - 1e-6)).mean()),
    }
    if common["fraction_saturated"] > SATURATED_WARN_FRACTION:
        ctx.warn(f"{100 * common['fraction_saturated']:.0f} % of the texels found no surface behind them within "
                 f"max_distance_mm = {d_mm:g}: they read as thick (opaque to translucency); the mesh is open there "
                 "(one sheet, no back) or max_distance_mm is too small")
    ctx.write_image("thickness_mm", t_map[..., None].astype(np.float32),
                    data={**common, "units": "mm", "outside_charts": d_mm})
    ctx.write_image("thickness_map", n_map[..., None],
                    data={**common, "polarity": s.polarity,
                          "polarity_text": "bright = thin" if s.polarity == "bright_thin" else "bright = thick",
                          "formula": ("1 - clamp(t / max_distance_mm, 0, 1)" if s.polarity == "bright_thin"
                                      else "clamp(t / max_distance_mm, 0, 1)"),
                          "outside_charts": float(normalise(np.array(d_mm), d_mm, s.polarity))})


PASS = BakePass(
    output_keys=frozenset({"resolution", "padding_px"}),
    name="thickness",
    version=3,  # 2: seam copies welded by a radius test (geometry.seams.group_coincident), as mesh_fix;
    # 3: a weld tolerance that makes real faces degenerate is an error (geometry.seams.check_weld_damage)
    description="local thickness per texel (mm and normalised) by inverted-normal ray casting",
    run=_run,
    outputs=OUTPUTS,
    effects=frozenset({fx.TRANSLUCENCY}),
    reads=("mesh",),
    params=_params,
    settings=ThicknessSettings,
)
