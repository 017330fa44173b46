"""pymeshlab's (VCGlib's) curvature filters, wrapped as estimators for comparison.

- ``pymeshlab_meyer2003``: ``compute_scalar_by_discrete_curvature_per_vertex
  (curvaturetype='Mean Curvature')``, the cotangent mean-curvature normal of
  Meyer, Desbrun, Schroeder and Barr 2003 (Sec. 3.5, Eq. 8), signed.
- ``pymeshlab_quadric``: ``compute_curvature_principal_directions_per_vertex
  (method='Quadric Fitting', curvcolormethod='Mean Curvature')``, a local
  quadric fit around each vertex (VCGlib ``update/curvature_fitting.h``), signed.

Both run on the mesh in millimetres, so they return 1/mm. VCGlib's outputs are
not NaN-free on degenerate input (non-finite values are replaced by 0) and are
wrong on boundary vertices (about 0.57 /mm on a flat grid, measured). Its
'Principal Component Analysis' and 'Normal Cycles' methods are not in 1/length
(REFERENCE.md Sec. 3) and are deliberately not offered.
"""

from __future__ import annotations

import numpy as np

from skinbake.geometry.curvature._mesh import check_mesh


def _run(pos: np.ndarray, fac: np.ndarray, apply) -> np.ndarray:
    """Run ``apply(meshset)`` on a cleaned copy and scatter the vertex quality back.

    VCGlib crashes (segmentation fault, measured with pymeshlab 2023.12 and
    later) on isolated vertices in the quadric filter, so the copy keeps only
    faces with three distinct corners and only the vertices they reference;
    the others get 0.
    """
    from skinbake.geometry.meshlab import pymeshlab_module

    pymeshlab = pymeshlab_module()

    out = np.zeros(len(pos))
    good = fac[(fac[:, 0] != fac[:, 1]) & (fac[:, 1] != fac[:, 2]) & (fac[:, 2] != fac[:, 0])]
    if len(good) == 0:
        return out
    used, local = np.unique(good, return_inverse=True)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=pos[used], face_matrix=local.reshape(-1, 3).astype(np.int32)))
    apply(ms)
    q = np.asarray(ms.current_mesh().vertex_scalar_array(), dtype=np.float64)
    if len(q) != len(used):  # pragma: no cover - pymeshlab keeps vertices without autoclean
        raise RuntimeError(f"pymeshlab returned {len(q)} values for {len(used)} vertices")
    out[used] = np.where(np.isfinite(q), q, 0.0)
    return out


def curvature_pymeshlab_meyer2003(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P,) signed mean curvature in 1/mm from pymeshlab's discrete (cotangent) filter."""
    pos, fac = check_mesh(positions_mm, faces)
    return _run(pos, fac, lambda ms: ms.compute_scalar_by_discrete_curvature_per_vertex(
        curvaturetype="Mean Curvature"))


def curvature_pymeshlab_quadric(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P,) signed mean curvature in 1/mm from pymeshlab's quadric-fitting filter."""
    pos, fac = check_mesh(positions_mm, faces)
    return _run(pos, fac, lambda ms: ms.compute_curvature_principal_directions_per_vertex(
        method="Quadric Fitting", curvcolormethod="Mean Curvature", autoclean=False))
