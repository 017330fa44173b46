"""Per-vertex surface curvature in 1/mm: a registry of estimators.

| name | sign | method |
| --- | --- | --- |
| ``faceworks`` | unsigned (>= 0) | NVIDIA FaceWorks edge-based estimate + neighbour passes (:mod:`.faceworks`) |
| ``rusinkiewicz2004`` | signed mean H | per-face second fundamental form (:mod:`.rusinkiewicz2004`) |

pymeshlab's filters (:mod:`.pymeshlab_filters`: cotangent mean curvature and
quadric fitting) are kept as comparison baselines (tests, ``skinbake bench
curvature``) but are not selectable: measured here they are wrong on boundary
vertices, noisy on irregular triangles, 8-28x slower on a million vertices
(``skinbake bench curvature``), and VCGlib aborts the
process on a zero-length edge or isolated vertex (quadric fitting). The own
Rusinkiewicz implementation is exact on spheres and cylinders and finite on
every broken mesh tested, so it is the signed estimator.

Entry points: :func:`vertex_curvature` on arrays (a position-welded mesh) and
:func:`mesh_curvature` on a :class:`~skinbake.geometry.skinmesh.SkinMesh`,
which welds the mesh first (so UV seams are not boundaries), estimates on the
welded topology and maps the values back to every source vertex (split
vertices on both sides of a seam get bit-identical values).

Signed estimators give ``H > 0`` where the surface is convex seen from outside
(counter-clockwise faces). ``smoothing_mm`` optionally blurs the result by a
Gaussian of that standard deviation in mm measured along the surface (heat
diffusion, :func:`.smoothing.smooth_heat_mm`), independent of tessellation.
FaceWorks' own neighbour passes cover a number of rings, i.e. a distance that
shrinks as the mesh gets denser: on the real head, one Loop subdivision moved
the median radius by 14 % with 2 passes and by 1 % with ``smoothing_passes =
0, smoothing_mm = 2`` (measured; Loop also smooths the surface itself).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from skinbake.errors import ParameterError, check_choice
from skinbake.geometry.curvature._mesh import check_mesh, vertex_areas, vertex_normals
from skinbake.geometry.curvature.faceworks import curvature_faceworks
from skinbake.geometry.curvature.pymeshlab_filters import (
    curvature_pymeshlab_meyer2003,
    curvature_pymeshlab_quadric,
)
from skinbake.geometry.curvature.rusinkiewicz2004 import (
    PrincipalCurvatures,
    curvature_rusinkiewicz2004,
    curvature_tensors_rusinkiewicz2004,
)
from skinbake.geometry.curvature.smoothing import cotangent_laplacian, smooth_heat_mm

if TYPE_CHECKING:  # pragma: no cover
    from skinbake.geometry.skinmesh import SkinMesh

__all__ = [
    "ESTIMATORS",
    "Estimator",
    "PrincipalCurvatures",
    "curvature_faceworks",
    "curvature_pymeshlab_meyer2003",
    "curvature_pymeshlab_quadric",
    "curvature_rusinkiewicz2004",
    "curvature_tensors_rusinkiewicz2004",
    "mesh_curvature",
    "cotangent_laplacian",
    "smooth_heat_mm",
    "vertex_areas",
    "vertex_curvature",
    "vertex_normals",
]


@dataclass(frozen=True)
class Estimator:
    """A registered curvature estimator.

    function(positions_mm, faces, normals, smoothing_passes) -> (P,) float64, 1/mm
    signed : whether the result carries the convex (+) / concave (-) sign
    """

    function: Callable[[np.ndarray, np.ndarray, np.ndarray, int], np.ndarray]
    signed: bool
    description: str


ESTIMATORS: dict[str, Estimator] = {
    "faceworks": Estimator(
        lambda p, f, n, passes: curvature_faceworks(p, f, normals=n, smoothing_passes=passes),
        signed=False,
        description="NVIDIA FaceWorks edge-based |dn|/|dp|, 0.5 (min + max), neighbour passes",
    ),
    "rusinkiewicz2004": Estimator(
        lambda p, f, n, passes: curvature_rusinkiewicz2004(p, f, normals=n),
        signed=True,
        description="Rusinkiewicz 2004 per-face second fundamental form, signed mean curvature",
    ),
}


def vertex_curvature(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    *,
    estimator: str = "faceworks",
    smoothing_mm: float = 0.0,
    smoothing_passes: int = 2,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """Per-vertex curvature (1/mm) of a position-welded mesh.

    positions_mm : (P, 3) float in mm; faces : (F, 3) int
    estimator : a name in :data:`ESTIMATORS`
    smoothing_mm : surface Gaussian sigma in mm applied afterwards (0 = none)
    smoothing_passes : FaceWorks neighbour passes (``faceworks`` only)
    normals : (P, 3) unit normals for ``faceworks``/``rusinkiewicz2004``;
        None uses Max-weighted geometric normals

    Returns (P,) float64, finite (degenerate faces, isolated vertices,
    boundaries and non-manifold edges included).
    """
    check_choice("curvature estimator", estimator, ESTIMATORS)
    if not np.isfinite(smoothing_mm) or smoothing_mm < 0:
        raise ParameterError(f"smoothing_mm must be a finite number >= 0; got {smoothing_mm}")
    pos, fac = check_mesh(positions_mm, faces)
    nrm = vertex_normals(pos, fac) if normals is None else normals
    values = ESTIMATORS[estimator].function(pos, fac, nrm, int(smoothing_passes))
    if smoothing_mm > 0:
        values = smooth_heat_mm(values, pos, fac, vertex_areas(pos, fac), smoothing_mm)
    return np.where(np.isfinite(values), values, 0.0)


def mesh_curvature(
    mesh: "SkinMesh",
    *,
    estimator: str = "faceworks",
    smoothing_mm: float = 0.0,
    smoothing_passes: int = 2,
    weld_tol_mm: float = 1e-6,
    welded=None,
) -> np.ndarray:
    """(V,) float64 curvature in 1/mm for every source vertex of ``mesh``.

    ``welded``: ``mesh.weld(weld_tol_mm)`` when the caller already has it (the pass checks it first).

    Welds by position (``SkinMesh.weld(weld_tol_mm)``) so seams and stray
    duplicates are interior, estimates there with :func:`vertex_curvature`,
    and gathers back through ``vertex_to_position``. Faces with a repeated corner after the weld
    (a triangle strip's degenerate joins, slivers the weld collapses) are left out: they have no
    area, but their fake edges changed the estimate of the vertices they touch (by 5-9 % on a
    strip-encoded glTF ellipsoid, in a tester's comparison with the same surface as triangles).
    """
    if welded is None:
        welded = mesh.weld(weld_tol_mm)
    f = welded.faces
    proper = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
    per_position = vertex_curvature(
        welded.positions_mm,
        f if proper.all() else f[proper],
        estimator=estimator,
        smoothing_mm=smoothing_mm,
        smoothing_passes=smoothing_passes,
    )
    return per_position[welded.vertex_to_position]
