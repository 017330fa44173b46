"""Pass ``curvature_map``: per-texel curvature and its LUT coordinate (effect ``preintegrated_skin``).

The ``curvature`` pass's per-vertex values (:mod:`skinbake.passes.curvature`)
-> barycentric rasterisation over the corner UVs -> chart padding.

Outputs:

- ``curvature_map`` (EXR float, 1 channel, 1/mm): the raw (signed for a signed
  estimator) curvature per texel;
- ``curvature_lut_map`` (1 channel, [0, 1]): the curvature already mapped to
  the curvature LUT's v axis, ``v = clamp((|k| - lo) / (hi - lo), 0, 1)`` with
  ``(lo, hi)`` = ``[lut] curvature_range_per_mm`` (the LUT pass's declared
  range; (0.01, 1.0) when no ``[lut]`` section exists), so the shader samples
  the LUT at ``(N.L * 0.5 + 0.5, map)`` directly. The mapping and the range are
  recorded in the manifest ``data``.

Settings: ``[curvature] lut_mapping`` (and the estimate's keys, through the
``curvature`` pass it needs).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.passes.curvature import (CurvatureSettings, describe, load_vertex_curvature, lut_range_of,
                                       map_to_lut_axis, settings_of)
from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output


def _params(config) -> dict[str, Any]:
    rng, _ = lut_range_of(config)
    return {"lut_curvature_range_per_mm": list(rng), "lut_mapping": settings_of(config).lut_mapping,
            "padding_px": config.output.padding_px, "resolution": list(config.output.size)}


OUTPUTS = (
    Output("curvature_map", "curvature/curvature_map", units="1/mm", format="exr-float",
           description="curvature per texel (barycentric over corner UVs), padded"),
    Output("curvature_lut_map", "curvature/curvature_lut_map", units="LUT v coordinate [0, 1]",
           description="curvature mapped to the curvature LUT's v axis, padded"),
)


def _run(ctx) -> None:
    from skinbake.errors import InputError
    from skinbake.texture.padding import ChartPadding
    from skinbake.texture.raster import rasterize_uv

    s = settings_of(ctx.config)
    (lo, hi), range_source = lut_range_of(ctx.config)
    mesh = ctx.mesh()
    if mesh.uv is None:
        raise InputError(f"{mesh.source}: the curvature map needs UVs")
    k_vertex = load_vertex_curvature(ctx, mesh)
    w, h = ctx.resolution()
    raster = rasterize_uv(mesh.corner_uv, w, h)
    mask = raster.mask
    if not mask.any():
        raise InputError(f"{mesh.source}: no triangle covers a texel at {w}x{h} (UVs outside [0, 1]?)")
    padding = ctx.config.output.padding_px
    k_map = raster.interpolate(k_vertex[mesh.faces])
    pad = ChartPadding.of(mask, padding)
    k_map = pad.apply(k_map, fill=0.0)
    v_map = map_to_lut_axis(k_map, (lo, hi), s.lut_mapping).astype(np.float32)
    covered = pad.covered()
    v_map[~covered] = 0.0
    inside = np.abs(k_map[mask]) if s.lut_mapping == "magnitude" else np.maximum(k_map[mask], 0.0)
    common = {**describe(s), "median_radius_mm": ctx.output_data("curvature_vertex").get("median_radius_mm")}
    ctx.write_image("curvature_map", k_map[..., None].astype(np.float32),
                    data={**common, "interpolation": "barycentric over corner UVs",
                          "padding_px": padding, "outside_charts": 0.0,
                          "range_per_mm": [float(k_map[mask].min()), float(k_map[mask].max())]})
    ctx.write_image("curvature_lut_map", v_map[..., None],
                    data={**common,
                          "curvature_range_per_mm": [lo, hi],
                          "range_source": range_source,
                          "mapping": ("v = clamp((|k| - lo) / (hi - lo), 0, 1)" if s.lut_mapping == "magnitude"
                                      else "v = clamp((max(k, 0) - lo) / (hi - lo), 0, 1)"),
                          "lut_mapping": s.lut_mapping,
                          "shader": "sample lut_curvature at (N.L * 0.5 + 0.5, curvature_lut_map) with clamp",
                          "fraction_below_range": float((inside < lo).mean()),
                          "fraction_above_range": float((inside > hi).mean()),
                          "padding_px": padding})


PASS = BakePass(
    memory_bytes_per_texel=35,  # its 4096^2 peak with a margin (skinbake.pipeline.memory)
    output_keys=frozenset({"resolution", "padding_px"}),
    name="curvature_map",
    version=1,
    description="per-texel curvature (1/mm) and the map on the curvature LUT's axis",
    run=_run,
    outputs=OUTPUTS,
    effects=frozenset({fx.PREINTEGRATED_SKIN}),
    reads=("mesh",),
    needs=("curvature",),
    params=_params,
    settings=CurvatureSettings,
    section="curvature",
)
