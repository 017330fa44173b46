"""Pass ``stretch``: UV stretch map (mm per texel along U and V) and chart mask.

Serves no effect itself; ``diffuse_blur`` and ``blurred_normals`` need it.
Outputs, at ``output.resolution``:

| output | channels | units | meaning |
| --- | --- | --- | --- |
| stretch | 2 (U, V) | mm/texel | surface distance of one texel step along U (x) and V (y); 0 outside charts |
| chart_mask | 1 | 1 | 1 inside charts (texel centre covered by a triangle), 0 elsewhere |

Check: per chart, the area each texel stands for summed over the chart equals
the chart's surface area in mm^2 (:func:`skinbake.diffusion.stretch.chart_areas`);
a chart off by more than its rasterisation tolerance (border texels) gets a
warning, which usually means overlapping UVs. The manifest ``data`` records
the per-chart areas, and the integral of ``stretch_u * stretch_v``, which
equals the area where the UV map has no shear and exceeds it where it does,
and the angle at which U and V meet on the surface (:func:`shear_report`:
percentiles, and the share of texels below 60 degrees; the scanned head's
layout 41 / 57 / 70 degrees at p5 / p25 / median, 31 % below 60), which the
blur's per-axis stretch does not model.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skinbake.pipeline.pass_api import BakePass, Output

#: Relative area error allowed beyond the border-texel bound before a warning.
AREA_TOLERANCE = 0.02


def area_report(smap, mesh) -> dict[str, Any]:
    """Per-chart area check as JSON-able data, with each chart's tolerance and pass/fail."""
    from skinbake.diffusion.stretch import chart_areas

    ca = chart_areas(smap, mesh)
    border = ca.border_texels
    # Border texels are covered or not by where their centre falls: up to half of
    # each may be missing or extra.
    tol = AREA_TOLERANCE + 0.5 * border / np.maximum(ca.texels, 1)
    rel = ca.relative_error
    ok = rel <= tol
    return {
        "charts": int(len(ca.texels)),
        "chart_texels": ca.texels.tolist(),
        "chart_area_mesh_mm2": ca.mesh_mm2.tolist(),
        "chart_area_raster_mm2": ca.raster_mm2.tolist(),
        "chart_area_stretch_product_mm2": ca.stretch_mm2.tolist(),
        "chart_area_relative_error": rel.tolist(),
        "chart_area_tolerance": tol.tolist(),
        "chart_area_ok": ok.tolist(),
        "total_area_mesh_mm2": float(ca.mesh_mm2.sum()),
        "total_area_raster_mm2": float(ca.raster_mm2.sum()),
    }


def shear_report(smap) -> dict[str, Any]:
    """The angle between the U and V directions on the surface over the chart texels
    (:meth:`~skinbake.diffusion.stretch.StretchMap.uv_angles_deg`). The blur corrects each axis'
    stretch but not shear (a texture-space kernel at an angle other than 90 degrees is a tilted
    ellipse on the surface: :mod:`skinbake.diffusion.brute_force`), so these say how far a layout is
    from what the blur models."""
    angle = smap.uv_angles_deg()
    if not angle.size:
        return {"uv_angle_deg_p5_p25_p50": [90.0, 90.0, 90.0], "uv_angle_texels_below_60_deg": 0.0}
    return {"uv_angle_deg_p5_p25_p50": [round(float(v), 2) for v in np.percentile(angle, [5, 25, 50])],
            "uv_angle_texels_below_60_deg": round(float((angle < 60.0).mean()), 4)}


def _off_tile(uv: np.ndarray | None) -> str | None:
    """How many vertices have UVs outside the 0..1 tile (:func:`skinbake.texture.raster.off_tile`, the
    rule of validate's SB-MSH-004), and the first; None when none do."""
    from skinbake.texture.raster import off_tile

    if uv is None or not len(uv):
        return None
    outside = off_tile(uv)
    if not outside.any():
        return None
    first = int(np.argmax(outside))
    return (f"{int(outside.sum())} of {len(uv)} vertices have UVs outside the 0..1 tile (first: vertex {first} at "
            f"({uv[first, 0]:.4g}, {uv[first, 1]:.4g}))")


def _run(ctx) -> None:
    from skinbake.diffusion.stretch import stretch_map

    mesh = ctx.mesh()
    width, height = ctx.resolution()
    smap = stretch_map(mesh, width, height)
    off_tile = _off_tile(mesh.uv)
    if off_tile:
        ctx.warn(f"{mesh.source or 'the mesh'}: {off_tile}; skinbake bakes the 0..1 tile only: the texels of "
                 "those triangles beyond it are not covered (validate: SB-MSH-004)")
    if not smap.mask.any():
        ctx.warn(f"no triangle of {mesh.source or 'the mesh'} covers a texel centre at {width}x{height}: "
                 "the chart mask is empty (UVs outside [0, 1] or degenerate)")
    report = area_report(smap, mesh)
    bad = [k for k, good in enumerate(report["chart_area_ok"]) if not good]
    if bad:  # one warning (a layout with many small charts at a low resolution gave one per chart)
        k = bad[0]
        ctx.warn(f"{len(bad)} of {len(report['chart_area_ok'])} texel charts (4-connected covered texels, which "
                 "may be more than the mesh's UV charts that validate counts): rasterised area differs from the mesh area "
                 f"beyond the tolerance (first: chart {k + 1}, {report['chart_area_raster_mm2'][k]:.1f} mm^2 against "
                 f"{report['chart_area_mesh_mm2'][k]:.1f} mm^2, {100 * report['chart_area_relative_error'][k]:.1f} % "
                 f"(tolerance {100 * report['chart_area_tolerance'][k]:.1f} %); charts "
                 f"{', '.join(str(b + 1) for b in bad[:10])}{', ...' if len(bad) > 10 else ''}): "
                 + ("UVs outside the 0..1 tile, overlapping or flipped?" if off_tile else
                    "overlapping or flipped UVs, or charts too small for the resolution?"))
    stretch = np.where(np.isfinite(smap.stretch_mm_per_texel), smap.stretch_mm_per_texel, 0.0).astype(np.float32)
    inside = stretch[smap.mask]
    data = dict(report)
    data["median_mm_per_texel_uv"] = (np.median(inside, axis=0).tolist() if inside.size else [0.0, 0.0])
    data["texels_per_mm_uv"] = [1.0 / v if v > 0 else 0.0 for v in data["median_mm_per_texel_uv"]]
    data.update(shear_report(smap))
    ctx.write_image("stretch", stretch, data=data)
    ctx.write_image("chart_mask", smap.mask.astype(np.float32)[..., None],
                    data={"coverage": float(smap.mask.mean()), "charts": report["charts"]})


PASS = BakePass(
    memory_bytes_per_texel=35,  # its 4096^2 peak with a margin (skinbake.pipeline.memory)
    output_keys=frozenset({"resolution"}),
    name="stretch",
    version=2,  # 2: the manifest records the UV angle (shear_report)
    description="UV stretch map (mm per texel along U and V) and chart mask, checked against chart areas",
    run=_run,
    outputs=(
        Output("stretch", "diffusion/stretch", "image", encoding="linear", units="mm/texel",
               description="mm of surface per texel step along U (channel 0) and V (channel 1)",
               format="exr-float"),
        Output("chart_mask", "diffusion/chart_mask", "image", encoding="linear", units="1",
               description="1 inside UV charts, 0 outside"),
    ),
    reads=("mesh",),
    params=lambda config: {"size": list(config.output.size)},
)
