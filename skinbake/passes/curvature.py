"""Pass ``curvature``: per-vertex surface curvature (needed by ``curvature_map`` and ``mesh_fix``).

mesh (mm) -> weld by position (seams are not boundaries) -> estimator
(``[curvature] estimator``, see :mod:`skinbake.geometry.curvature`) ->
optional surface Gaussian of ``smoothing_mm`` -> values mapped back to every
source vertex.

Output ``curvature_vertex`` (.npy, (V,) float32, 1/mm): one value per source
vertex of the mesh as loaded (glTF / GLB and PLY: the file's vertex order; OBJ:
one per distinct v/vt/vn corner the faces use, grouped by v in file order;
tests/io/test_meshes.py checks both); split vertices on both sides of a seam carry the
same value (``mesh_fix`` stores it as a vertex attribute). The per-texel maps
are the ``curvature_map`` pass's (:mod:`skinbake.passes.curvature_map`): a new
output resolution or LUT range rebakes them, not this pass and ``mesh_fix``.

Both passes read the ``[curvature]`` section (:class:`CurvatureSettings`).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from skinbake.pipeline.pass_api import BakePass, Output

#: LUT curvature range used when the config has no ``[lut]`` section (radii 100 mm to 1 mm).
DEFAULT_LUT_RANGE_PER_MM: tuple[float, float] = (0.01, 1.0)

#: Median radii of curvature outside this range (mm) suggest a wrong ``mesh.mm_per_unit``.
PLAUSIBLE_MEDIAN_RADIUS_MM: tuple[float, float] = (2.0, 200.0)


class CurvatureSettings(BaseModel):
    """``[curvature]`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    estimator: str = Field("faceworks", description="faceworks (unsigned, as NVIDIA FaceWorks) or "
                                                     "rusinkiewicz2004 (signed mean curvature)")
    smoothing_passes: int = Field(2, ge=0, le=64, description="FaceWorks neighbour-averaging passes (faceworks only)")
    smoothing_mm: float = Field(0.0, ge=0.0, le=100.0,
                                description="surface Gaussian blur of the curvature, sigma in mm (0 = none)")
    lut_mapping: Literal["magnitude", "convex"] = Field(
        "magnitude", description="LUT axis value from |k| (magnitude) or max(k, 0) (convex: concave reads flat)")
    weld_tolerance_mm: float = Field(1e-3, gt=0.0, le=1.0, description="positions closer than this are welded")

    @field_validator("estimator")
    @classmethod
    def _known_estimator(cls, v: str) -> str:
        from skinbake.geometry.curvature import ESTIMATORS

        if v not in ESTIMATORS:
            raise ValueError(f"unknown curvature estimator {v!r}; valid: {', '.join(sorted(ESTIMATORS))}")
        return v


def settings_of(config) -> CurvatureSettings:
    s = config.section("curvature") if config is not None else None
    return s if isinstance(s, CurvatureSettings) else CurvatureSettings()


def lut_range_of(config) -> tuple[tuple[float, float], str]:
    """The LUT's curvature range (1/mm) and where it came from."""
    lut = config.section("lut") if config is not None else None
    rng = getattr(lut, "curvature_range_per_mm", None)
    if rng is None:
        return DEFAULT_LUT_RANGE_PER_MM, "default (no [lut] section)"
    given = "curvature_range_per_mm" in ((getattr(config, "raw", None) or {}).get("lut") or {})
    return (float(rng[0]), float(rng[1])), ("[lut] curvature_range_per_mm" if given
                                            else "[lut] curvature_range_per_mm's default")


def map_to_lut_axis(curvature_per_mm: np.ndarray, range_per_mm: tuple[float, float],
                    mapping: str = "magnitude") -> np.ndarray:
    """Curvature (1/mm) -> LUT v coordinate in [0, 1]: ``clamp((k' - lo) / (hi - lo), 0, 1)``.

    ``k' = |k|`` (magnitude) or ``max(k, 0)`` (convex). Matches the LUT row
    convention ``curvature_per_mm = lo + v (hi - lo)`` (contracts, LUT section).
    """
    from skinbake.shading.lut_mapping import curvature_for_lut

    lo, hi = range_per_mm
    k = curvature_for_lut(curvature_per_mm, mapping)
    return np.clip((k - lo) / (hi - lo), 0.0, 1.0)


def _params(config) -> dict[str, Any]:
    return {**settings_of(config).model_dump(mode="json"), "mm_per_unit": config.mesh.mm_per_unit}


OUTPUTS = (
    Output("curvature_vertex", "curvature/curvature_vertex.npy", kind="array", encoding="none", units="1/mm",
           description="(V,) float32 curvature per source vertex of the mesh as loaded"),
)


def describe(s: CurvatureSettings) -> dict[str, Any]:
    """The manifest data every curvature output records about its estimate."""
    from skinbake.geometry.curvature import ESTIMATORS

    est = ESTIMATORS[s.estimator]
    return {
        "estimator": s.estimator,
        "estimator_description": est.description,
        "signed": est.signed,
        "sign_convention": "positive = convex seen from outside" if est.signed else "unsigned (>= 0)",
        "smoothing_passes": s.smoothing_passes if s.estimator == "faceworks" else 0,
        "smoothing_mm": s.smoothing_mm,
        "smoothing_mm_method": "surface heat diffusion, Gaussian sigma in mm" if s.smoothing_mm else "none",
        "normals": "recomputed on the position-welded mesh (Max 1999 weights), one per position",
        "units": "1/mm",
    }


def load_vertex_curvature(ctx, mesh) -> np.ndarray:
    """The ``curvature_vertex`` output as (V,) float64 for a pass that ``needs`` this one, checked
    against ``mesh`` (one value per source vertex); InputError when they disagree."""
    from skinbake.errors import InputError

    k = np.asarray(ctx.load("curvature_vertex"), dtype=np.float64).reshape(-1)
    if len(k) != len(mesh.positions_mm):
        raise InputError(f"curvature_vertex has {len(k)} values, the mesh has {len(mesh.positions_mm)} "
                         "vertices (one value per source vertex expected): bake the curvature pass again "
                         "(--force)")
    return k


def _run(ctx) -> None:
    from skinbake.geometry.curvature import mesh_curvature
    from skinbake.geometry.seams import check_weld_damage

    s = settings_of(ctx.config)
    mesh = ctx.mesh()
    w = mesh.weld(s.weld_tolerance_mm)
    check_weld_damage(mesh.positions_mm, mesh.faces, w.vertex_to_position, w.positions_mm, s.weld_tolerance_mm,
                      f"{ctx.config.file}: key 'curvature.weld_tolerance_mm'")
    k_vertex = mesh_curvature(mesh, estimator=s.estimator, smoothing_mm=s.smoothing_mm,
                              smoothing_passes=s.smoothing_passes, weld_tol_mm=s.weld_tolerance_mm, welded=w)
    magnitude = np.abs(k_vertex)
    median_k = float(np.median(magnitude[magnitude > 0])) if (magnitude > 0).any() else 0.0
    median_radius_mm = (1.0 / median_k) if median_k > 0 else None
    if median_radius_mm is None or not (PLAUSIBLE_MEDIAN_RADIUS_MM[0] <= median_radius_mm
                                        <= PLAUSIBLE_MEDIAN_RADIUS_MM[1]):
        shown = "undefined (flat)" if median_radius_mm is None else f"{median_radius_mm:.3g} mm"
        ctx.warn(f"median radius of curvature is {shown} (scanned heads: 10-20 mm); "
                 f"check mesh.mm_per_unit = {ctx.config.mesh.mm_per_unit}")
    ctx.write_array("curvature_vertex", k_vertex.astype(np.float32),
                    data={**describe(s), "median_radius_mm": median_radius_mm, "vertices": int(len(k_vertex)),
                          "per": "source vertex of the mesh as loaded (seam copies carry equal values)"})


PASS = BakePass(
    output_keys=frozenset(),
    name="curvature",
    version=5,  # 2: seam copies welded by a radius test (geometry.seams.group_coincident), as mesh_fix;
    # 3: the maps moved to the curvature_map pass; 4: faces with a repeated corner after the weld
    # are left out of the estimate (new values where a mesh has them); 5: a weld tolerance that makes
    # real faces degenerate is an error (geometry.seams.check_weld_damage)
    description="per-vertex curvature (1/mm) of the welded mesh",
    run=_run,
    outputs=OUTPUTS,
    reads=("mesh",),
    params=_params,
    settings=CurvatureSettings,
)
