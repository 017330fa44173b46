"""Pass ``mesh_fix``: the crack-free subdivided, displaced mesh (effect ``displacement``).

weld seams and stray duplicates, drop zero-area faces -> subdivide (pymeshlab, uniform) ->
displace along one normal per position by the displacement map, reconciled
per position -> verify (seam gap exactly 0, no new boundary edges, natural
openings kept, face count) -> write OBJ and GLB in the source mesh's units,
with UVs, normals, tangents (when the input had them) and the per-vertex
curvature of the ``curvature`` pass as an attribute.

Settings ``[mesh_fix]``: ``scheme``, ``quality`` (``draft`` = 1 iteration,
``default`` = 2, ``high`` = 3) or an explicit ``iterations``, and
``weld_tolerance_mm``. Without a displacement texture the mesh is subdivided
only (with a warning).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output

#: Subdivision iterations of each quality level (faces x 4 per iteration).
QUALITY_ITERATIONS: dict[str, int] = {"draft": 1, "default": 2, "high": 3}


class MeshFixSettings(BaseModel):
    """``[mesh_fix]`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    scheme: Literal["loop", "ls3_loop", "butterfly", "midpoint"] = Field(
        "loop", description="subdivision scheme (pymeshlab)")
    quality: Literal["draft", "default", "high"] = Field(
        "default", description="draft = 1, default = 2, high = 3 subdivision iterations")
    iterations: int | None = Field(None, ge=0, le=4, description="explicit iteration count (overrides quality)")
    weld_tolerance_mm: float = Field(1e-3, gt=0, le=1.0, description="positions closer than this are one position")

    @property
    def resolved_iterations(self) -> int:
        return QUALITY_ITERATIONS[self.quality] if self.iterations is None else int(self.iterations)


def _settings(config) -> MeshFixSettings:
    return config.section("mesh_fix") or MeshFixSettings()


def _params(config) -> dict:
    s = _settings(config)
    return {"scheme": s.scheme, "iterations": s.resolved_iterations, "weld_tolerance_mm": s.weld_tolerance_mm,
            "mm_per_unit": config.mesh.mm_per_unit}


def _curvature_per_position(curv_vertex: np.ndarray, vertex_to_position: np.ndarray, n_positions: int) -> np.ndarray:
    """(P,) mean of the per-source-vertex curvature over the copies of each position."""
    c = np.asarray(curv_vertex, dtype=np.float64).reshape(-1)
    total = np.bincount(vertex_to_position, weights=c, minlength=n_positions)
    count = np.bincount(vertex_to_position, minlength=n_positions)
    return np.divide(total, count, out=np.zeros(n_positions), where=count > 0)


def _run(ctx) -> None:
    from skinbake.errors import InputError
    from skinbake.geometry.crack_check import require_crack_free, verify_crack_free
    from skinbake.geometry.displacement import displace, one_sided_note
    from skinbake.geometry.mesh_export import build_export_mesh, write_glb, write_obj
    from skinbake.geometry.seams import check_weld_damage, drop_zero_area_faces, weld_skinmesh
    from skinbake.geometry.subdivision import SCHEMES, subdivide
    from skinbake.passes.curvature import load_vertex_curvature

    s: MeshFixSettings = ctx.settings or MeshFixSettings()
    iterations = s.resolved_iterations
    mesh = ctx.mesh()
    if mesh.uv is None:
        raise InputError(f"{mesh.source}: mesh_fix needs UVs to sample the displacement map")
    # Zero-area faces go before subdivision: their new edge vertices would land exactly on
    # existing vertices and the exact-weld crack check would count false cracks.
    raw_weld = weld_skinmesh(mesh, s.weld_tolerance_mm)
    check_weld_damage(mesh.positions_mm, mesh.faces, raw_weld.vertex_to_position, raw_weld.positions_mm,
                      s.weld_tolerance_mm, f"{ctx.config.file}: key 'mesh_fix.weld_tolerance_mm'", flat_too=True)
    welded = drop_zero_area_faces(raw_weld)
    if welded.opened_edges:
        raise InputError(f"{mesh.source}: dropping {welded.zero_area_faces} zero-area face(s) (flat within "
                         f"{s.weld_tolerance_mm:g} mm) would open {welded.opened_edges} edge(s): their long edges "
                         "are shared by more than two faces or by other flat faces; remove the slivers in the "
                         "mesh, or lower mesh_fix.weld_tolerance_mm")
    if welded.collapsed_faces:
        ctx.warn(f"welding at {s.weld_tolerance_mm:g} mm collapsed {welded.collapsed_faces} zero-area face(s); "
                 "they are dropped")
    if welded.zero_area_faces:
        ctx.warn(f"{welded.zero_area_faces} face(s) have zero area (corners on one line within "
                 f"{s.weld_tolerance_mm:g} mm); they are dropped before subdivision")
    if len(welded.faces) == 0:
        raise InputError(f"{mesh.source}: every face has zero area at the weld tolerance "
                         f"{s.weld_tolerance_mm:g} mm; nothing to subdivide")
    curv_v = load_vertex_curvature(ctx, mesh)
    curv_p = _curvature_per_position(curv_v, welded.vertex_to_position, len(welded.positions_mm))
    try:
        sub = subdivide(welded.positions_mm, welded.faces, scheme=s.scheme, iterations=iterations,
                        corner_uv=welded.corner_uv, vertex_values=curv_p)
    except InputError as exc:
        raise InputError(f"{mesh.source}: {exc} (welded at {s.weld_tolerance_mm:g} mm)") from None
    disp_data: dict = {"displaced": False}
    positions = sub.positions_mm
    if ctx.has_texture("displacement"):
        dc = ctx.config.textures.displacement
        if getattr(dc, "encoding", "linear") == "srgb":
            ctx.warn(f"{ctx.config.texture_path('displacement')}: textures.displacement is declared encoding = "
                     "'srgb'; a displacement map stores heights and should be 'linear' (decoded as declared; "
                     "validate: SB-TEX-014)")
        if mesh.uv_generated:
            ctx.warn("the mesh's UVs were generated by xatlas: the displacement map was authored for other UVs "
                     "and will land in the wrong places")
        d = displace(sub.positions_mm, sub.faces, sub.corner_uv, ctx.texture("displacement"),
                     scale_mm=dc.scale_mm, midlevel=dc.midlevel)
        note = one_sided_note(*d.height_range, dc.midlevel, dc.scale_mm)
        if note:
            ctx.warn(note)
        positions = d.positions_mm
        disp_data = {"displaced": True, "scale_mm": dc.scale_mm, "midlevel": dc.midlevel,
                     "offset_min_mm": float(d.offset_mm.min()), "offset_max_mm": float(d.offset_mm.max()),
                     "seam_disagreement_mm": d.seam_spread_mm}
    else:
        ctx.warn("no textures.displacement: the mesh is subdivided but not displaced")
    export = build_export_mesh(positions, sub.faces, sub.corner_uv, curvature_per_mm=sub.vertex_values[:, 0],
                               with_tangents=mesh.tangents is not None or bool(mesh.extras.get("had_tangents")))
    unit_per_mm = 1.0 / ctx.config.mesh.mm_per_unit
    # Verify what the GLB will hold: float32 vertices in the file's units, one per wedge.
    glb_vertices = (export.positions_mm * unit_per_mm)[export.wedge_position].astype(np.float32)
    glb_vertices_mm = glb_vertices.astype(np.float64) * ctx.config.mesh.mm_per_unit  # same bits in, same out
    report = verify_crack_free(input_faces=welded.faces, output_vertex_positions=glb_vertices_mm,
                               output_vertex_groups=export.wedge_position, output_faces=export.corner_wedge,
                               iterations=iterations, face_factor=SCHEMES[s.scheme].face_factor)
    require_crack_free(report, f"{mesh.source} after {s.scheme} x{iterations}")
    data = {
        "scheme": s.scheme, "iterations": iterations, "weld": welded.counts(),
        "verification": report.as_dict(), "displacement": disp_data,
        "positions": int(len(export.positions_mm)), "vertices": int(len(export.wedge_position)),
        "faces": int(len(export.faces)), "units": f"source mesh units ({ctx.config.mesh.mm_per_unit:g} mm per unit)",
        "attributes": ["uv", "normal"] + (["tangent"] if export.wedge_tangents is not None else []) + ["_CURVATURE"],
        "curvature_units": "1/mm",
    }
    comment = f"{s.scheme} x{iterations}; seam gap {report.seam_gap_mm:g} mm"
    ctx.write_file("mesh_obj", lambda p: write_obj(p, export, unit_per_mm=unit_per_mm, comment=comment),
                   data=dict(data, format="obj", curvature_storage="'#_CURVATURE <value>' comment lines, v order"))
    ctx.write_file("mesh_glb", lambda p: write_glb(p, export, unit_per_mm=unit_per_mm,
                                                   extras={"scheme": s.scheme, "iterations": iterations}),
                   data=dict(data, format="glb", curvature_storage="vertex attribute _CURVATURE (float32)"))


PASS = BakePass(
    output_keys=frozenset(),
    name="mesh_fix",
    version=4,  # 3: positions no face uses left out of the export; 4: a dropped zero-area face's
    # neighbour is split at its corner (no slit), a weld tolerance that flattens real faces is an error
    description="crack-free subdivided, displaced mesh (OBJ + GLB) with a curvature attribute",
    run=_run,
    outputs=(
        Output("mesh_obj", "mesh/mesh_fixed.obj", "file", encoding="none", units="source mesh units",
               description="welded, subdivided, displaced mesh; curvature in '#_CURVATURE' lines"),
        Output("mesh_glb", "mesh/mesh_fixed.glb", "file", encoding="none", units="source mesh units",
               description="welded, subdivided, displaced mesh; curvature in attribute _CURVATURE"),
    ),
    effects=frozenset({fx.DISPLACEMENT}),
    reads=("mesh",),
    optional_reads=("displacement",),
    effect_reads={fx.DISPLACEMENT: ("displacement",)},
    needs=("curvature",),
    params=_params,
    settings=MeshFixSettings,
)
