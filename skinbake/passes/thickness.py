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
``polarity``, ``seed``, ``sampling`` (``texel``: rays from texels;
``vertex``: rays from every welded vertex, interpolated, much faster),
``texel_step`` and ``sample_spacing_mm``.

Texel sampling casts rays from every ``texel_step``-th texel along U and V and
interpolates the texels between them bilinearly from the samples of their own
chart (:mod:`skinbake.texture.subgrid`; a chart part narrower than the step gets
its own rays). ``texel_step = "auto"`` (default) takes the largest power of two
up to 16 whose step on the surface, at the median texel, stays within
``sample_spacing_mm`` (default 1 mm); where that step's samples would lie more than
``REFINE_SLACK`` (4) times ``sample_spacing_mm`` apart on the surface (the step times the texel's
widest mm per texel: a stretched chart), the texels take a finer lattice, step / 2 down to 1, that
keeps within it, with rays at its texels around them (:func:`texel_thickness`). The scanned head at
2048^2 takes step 4 (0.98 mm at the median texel) and refines 2.3 % of its texels (90,081): 275,078
texels with rays instead of 240,356; ``skinbake bake --only thickness --force`` took 7.0 and 7.5 s
against 6.7 s before (one run; the pass alone not timed). At 1024^2 the refined texels'
mean / p95 / p99 error went 0.229 / 0.612 / 2.43 -> 0.187 / 0.523 / 0.83 mm, all texels' p99 0.998 ->
0.974 mm, in 1.06-1.10x the time (:data:`REFINE_SLACK`; ``skinbake bench thickness``'s ``2+ref`` row: 4.10 s against 3.85).
A texel short of some of its step's corners in its chart (between a chart's last lattice line and its
edge: at a UV seam, where both sides would otherwise extrapolate, each its own way) takes the finer
lattices too, down to its own rays. On the head at 1024^2 (64 rays, against every texel at 256; the
same seeds; the texels short of a corner of another chart or past the image) those texels' p95 / p99
error went 1.41 / 4.51 -> 0.62 / 0.90 mm at step 2 (0.4 % of the texels), 2.17 / 7.14 -> 0.59 / 1.14
mm at step 4 (1.0 %), 2.96 / 9.56 -> 0.69 / 4.00 mm at step 8 (2.2 %); rays from 2.5 % more texels at 2048^2 (281,953 against 275,078), 10.7 % more at 4096^2
(307,893 against 278,037; ``skinbake bake --only thickness --force`` 11.1 and 11.2 s against 9.7 and
10.3 s, alternating; Dec 25 2026).
The 64-ray estimate is noisy and the
interpolation averages that noise: on the scanned head (``skinbake bench thickness``, against every texel at 256
rays, Dec 25 2026), at 1024^2 (0.49 mm per texel) every texel at 64 rays had
mean / p95 / p99 error 0.25 / 0.73 / 1.10 mm in 13.1 s, every 2nd (0.98 mm)
0.20 / 0.60 / 1.00 mm in 3.3 s, every 4th (1.95 mm) 0.22 / 0.62 / 1.50 mm in
0.88 s, every 8th (3.9 mm) 0.29 / 0.80 / 3.47 mm; at 512^2 (0.98 mm per texel,
against 1024 rays; a script doing the same before the surface test, which
changed the 1024^2 table by at most 0.01 mm) every texel 0.24 / 0.70 / 1.06 and
every 2nd 0.21 / 0.61 / 1.34 mm. At 1 mm no column is worse than rays from every texel; a bake of the
head at 2048^2 took 57 s of thickness with every texel.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output

Quality = Literal["draft", "default", "high", "reference"]

#: Auto texel_step: a texel whose step's samples lie further apart on the surface (its widest axis) than
#: this many times sample_spacing_mm takes a finer lattice (module docstring). On the head at 1024^2
#: (1 mm), refining beyond 2 / 3 / 4 mm took 16.6 / 6.8 / 2.4 % of the texels and 1.62 / 1.26 / 1.10x
#: the time; those texels' mean error went 0.194 -> 0.213, 0.200 -> 0.204, 0.229 -> 0.187 mm and
#: their p99 1.19 -> 0.98, 1.44 -> 0.80, 2.43 -> 0.83 mm: below about 3 mm the interpolation averages
#: the rays' noise more than it loses, so only 4 pays on every figure (Dec 25 2026).
REFINE_SLACK: float = 4.0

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
        "texel", description="cast rays from texels (every texel_step-th), or from every vertex and interpolate")
    texel_step: int | Literal["auto"] = Field(
        "auto", description="texel sampling: rays from every n-th texel along U and V, the texels between "
                            "interpolated within their chart (1 = every texel); auto: the largest power of two "
                            "up to 16 whose step on the surface stays within sample_spacing_mm at the median "
                            "texel, refined where a stretched chart's samples would lie more than 4 times that apart")
    sample_spacing_mm: float = Field(1.0, gt=0.0, le=100.0,
                                     description="auto texel_step: the largest sample spacing on the surface (mm)")
    seed: int = Field(0, ge=0, description="rotation of the ray pattern per sample (deterministic)")
    weld_tolerance_mm: float = Field(1e-3, gt=0.0, le=1.0, description="positions closer than this are welded")

    @field_validator("texel_step")
    @classmethod
    def _step(cls, v):
        if v != "auto" and not 1 <= v <= 64:
            raise ValueError(f"expected an integer 1..64 or 'auto', got {v!r}")
        return v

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


def texel_spacing_mm(mesh, raster) -> float:
    """Median over the covered texels of their face's mm per texel, ``sqrt(area per texel)`` (the
    geometric mean of the two axes' spacings; area per texel ``|dP/du x dP/dv| / (W H)``,
    :mod:`skinbake.diffusion.stretch`)."""
    from skinbake.diffusion.stretch import face_jacobians

    h, w = raster.face.shape
    jac = face_jacobians(mesh.positions_mm[mesh.faces], mesh.corner_uv)
    per_face = np.sqrt(np.linalg.norm(np.cross(jac[:, :, 0], jac[:, :, 1]), axis=1) / (w * h))
    vals = per_face[raster.face[raster.mask]]
    vals = vals[np.isfinite(vals)]
    return float(np.median(vals)) if vals.size else float("nan")


def texel_step(s: ThicknessSettings, mesh, raster) -> int:
    """``s.texel_step``, or for "auto" :func:`skinbake.texture.subgrid.auto_step` of the median texel
    spacing (:func:`texel_spacing_mm`) and ``s.sample_spacing_mm``."""
    from skinbake.texture.subgrid import auto_step

    if s.texel_step != "auto":
        return int(s.texel_step)
    return auto_step(texel_spacing_mm(mesh, raster), s.sample_spacing_mm)


def texel_charts(mesh, welded, raster) -> np.ndarray:
    """(H, W) int64: per covered texel, its 4-connected component of covered texels and its face's UV
    chart (:func:`skinbake.geometry.uv_charts.uv_charts`) as one label, -1 elsewhere: texels that
    touch in the texture but belong to different charts get different labels."""
    from scipy import ndimage

    from skinbake.geometry.uv_charts import uv_charts

    face_chart = uv_charts(mesh, welded.vertex_to_position).astype(np.int64)
    comp, _ = ndimage.label(raster.mask)
    out = np.full(raster.mask.shape, -1, dtype=np.int64)
    cov = raster.mask
    out[cov] = comp[cov].astype(np.int64) * (int(face_chart.max()) + 1) + face_chart[raster.face[cov]]
    return out


class TexelThickness(NamedTuple):
    """What :func:`texel_thickness` made."""

    values: np.ndarray  #: (H, W) float64 mm, ``max_distance_mm`` outside the charts
    samples: int  #: texels with their own rays
    interpolated: int  #: texels interpolated from lattice samples
    refined: int  #: texels of stretched charts given a finer lattice (``refine_mm``)
    edge: np.ndarray  #: (H, W) bool: texels short of some corners of the ``step`` lattice, completed from finer ones


def texel_thickness(welded, scene, normals_p: np.ndarray, raster, step: int, *, rays: int, max_distance_mm: float,
                    seed: int, mesh, progress=None, refine_mm: float | None = None) -> TexelThickness:
    """Thickness (mm) of every covered texel of ``raster``: rays from each one (``step`` 1) or from
    the texels of a ``step`` grid, the others interpolated within their chart
    (:mod:`skinbake.texture.subgrid`, with its surface-distance test; a texel with no grid sample
    in its chart gets its own rays).
    A texel that lacks some of its lattice corners in its chart (between a chart's last lattice
    line and its edge, or across a gap the surface test rejects) would take the corners it has,
    extrapolating; instead it takes the next finer lattice ``step / 2`` (rays at the corners it
    weighs there, :func:`~skinbake.texture.subgrid.lattice_corners`), and so on down to its own
    rays at step 1.
    ``refine_mm``: where the grid's samples around a texel lie more than this far apart on the
    surface (``step`` times the texel's widest mm per texel), the texel takes the finest lattice
    ``step / 2, step / 4, .., 1`` that keeps within it (:func:`~skinbake.texture.subgrid.refinement_steps`),
    with rays at the corners they weigh on that lattice.
    ``progress``: ``ctx.progress`` (total, description) -> a bar with ``advance``, or None."""
    from skinbake.geometry.thickness import local_thickness_mm, raster_surface_points
    from skinbake.texture.subgrid import face_spacing_max, fill_from_grid, grid_mask, lattice_corners, refinement_steps

    mask = raster.mask
    raster_uv = mesh.corner_uv
    corner_pos = welded.positions_mm[welded.faces]
    corner_nrm = normals_p[welded.faces]

    def cast(where: np.ndarray, what: str) -> np.ndarray:
        points, normals = raster_surface_points(np.where(where, raster.face, -1), raster.bary, corner_pos,
                                                corner_nrm)
        bar = progress(len(points), what) if progress is not None else None
        return local_thickness_mm(welded.positions_mm, welded.faces, points, normals, rays=rays,
                                  max_distance_mm=max_distance_mm, seed=seed, scene=scene,
                                  progress=bar.advance if bar is not None else None)

    labels = texel_charts(mesh, welded, raster) if step > 1 else None
    todo = mask if labels is None else grid_mask(labels, step)
    out = np.full(mask.shape, float(max_distance_mm))
    out[todo] = cast(todo, "thickness (texels)" if step == 1 else f"thickness (every {step}th texel)")
    if labels is None:
        return TexelThickness(out, int(todo.sum()), 0, 0, np.zeros_like(mask))
    sampled = todo
    smax = face_spacing_max(corner_pos, raster_uv, *mask.shape[::-1])
    surface = (raster.face, raster.bary, corner_pos, smax)

    def fill(level: int, region: np.ndarray) -> np.ndarray:
        """``out`` at the texels of ``region`` without rays, from the samples of the ``level``
        lattice (computed there only); returns those of them short of some corners (extrapolated,
        for the next finer lattice)."""
        nonlocal sampled
        todo = region & ~sampled
        if not todo.any():  # (at step 1 every texel of the region has its rays)
            return todo
        filled, need, partial = fill_from_grid(out, labels, level, surface=surface, region=todo)
        if need.any():  # (a sliver narrower than the step: rays of its own)
            out[need] = cast(need, "thickness (narrow chart parts)")
            sampled = sampled | need
        keep = todo & ~need
        out[keep] = filled[keep]
        return partial & keep

    pending = fill(step, mask)
    edge = pending.copy()
    levels = refinement_steps(smax[np.maximum(raster.face, 0)], mask, step,
                              np.inf if refine_mm is None else refine_mm)
    refined = 0
    level = step // 2
    while level >= 1:
        stretched = mask & (levels <= level)
        if level == step // 2:
            refined = int(stretched.sum())
        region = stretched | pending
        if region.any():
            corners = lattice_corners(region, labels, level) & ~sampled
            if corners.any():
                out[corners] = cast(corners, f"thickness (every {level}th texel, stretched charts and chart edges)")
                sampled = sampled | corners
            pending = fill(level, region)
        level //= 2
    samples = int(sampled.sum())
    return TexelThickness(out, samples, int(mask.sum()) - samples, refined, edge)


def _run(ctx) -> None:
    from skinbake.errors import InputError
    from skinbake.geometry.curvature import vertex_normals
    from skinbake.geometry.seams import check_weld_damage
    from skinbake.geometry.thickness import RayScene, local_thickness_mm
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
    if s.sampling == "vertex":
        bar = ctx.progress(len(welded.positions_mm), "thickness (vertices)")
        t_pos = local_thickness_mm(welded.positions_mm, welded.faces, welded.positions_mm, normals_p, rays=rays,
                                   max_distance_mm=d_mm, seed=s.seed, scene=scene, progress=bar.advance)
        t_map = raster.interpolate(t_pos[welded.faces], fill=d_mm)
        samples = len(t_pos)
    else:
        step = texel_step(s, mesh, raster)
        refine = REFINE_SLACK * s.sample_spacing_mm if s.texel_step == "auto" else None
        made = texel_thickness(welded, scene, normals_p, raster, step, rays=rays, max_distance_mm=d_mm,
                               seed=s.seed, mesh=mesh, progress=ctx.progress, refine_mm=refine)
        t_map = made.values.astype(np.float32)
        samples, interpolated, refined, edge = made.samples, made.interpolated, made.refined, int(made.edge.sum())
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
        **({"texel_step": step, "texels_interpolated": interpolated, "texels_refined": refined,
            "refined_beyond_mm": refine, "texels_at_chart_edges": edge,
            "interpolation": "bilinear from the step grid's samples of the texel's own chart (renormalised); "
                             "texels short of some of their grid corners (chart edges) from finer grids, "
                             "down to their own rays; texels with no such sample have their own rays"}
           if s.sampling == "texel" else {}),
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
    memory_bytes_per_texel=57,  # its 4096^2 peak with a margin (skinbake.pipeline.memory)
    output_keys=frozenset({"resolution", "padding_px"}),
    name="thickness",
    version=7,  # 2: seam copies welded by a radius test (geometry.seams.group_coincident), as mesh_fix;
    # 3: a weld tolerance that makes real faces degenerate is an error (geometry.seams.check_weld_damage);
    # 4: texel sampling from a texel_step grid, auto by default (texture.subgrid);
    # 5: auto refines the grid where a stretched chart's samples lie over 4 sample_spacing_mm apart;
    # 6: texels short of some grid corners (chart edges) take finer grids instead of extrapolating;
    # 7: chart parts narrower than the grid keep their own rays (5 and 6 cast them, then kept max_distance_mm)
    description="local thickness per texel (mm and normalised) by inverted-normal ray casting",
    run=_run,
    outputs=OUTPUTS,
    effects=frozenset({fx.TRANSLUCENCY}),
    reads=("mesh",),
    params=_params,
    settings=ThicknessSettings,
)
