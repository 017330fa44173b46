"""pymeshlab's (VCGlib's) curvature filters, wrapped as estimators for comparison.

- ``pymeshlab_meyer2003``: ``compute_scalar_by_discrete_curvature_per_vertex
  (curvaturetype='Mean Curvature')``, the cotangent mean-curvature normal of
  Meyer, Desbrun, Schroeder and Barr 2003 (Sec. 3.5, Eq. 8), signed.
- ``pymeshlab_quadric``: ``compute_curvature_principal_directions_per_vertex
  (method='Quadric Fitting', curvcolormethod='Mean Curvature')``, a local
  quadric fit (VCGlib ``PrincipalDirectionsPCA``/quadric; Goldfeather and
  Interrante 2004 style), signed.

Both run on the mesh in millimetres, so they return 1/mm. VCGlib's outputs are
not NaN-free on degenerate input; non-finite values are replaced by 0. Its
'Principal Component Analysis' and 'Normal Cycles' methods are not in 1/length
(REFERENCE.md Sec. 3) and are deliberately not offered.
"""

from __future__ import annotations

import numpy as np

from skinbake.geometry.curvature._mesh import check_mesh


def _meshset(pos: np.ndarray, fac: np.ndarray):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=pos, face_matrix=fac.astype(np.int32)))
    return ms


def _scalar(ms, n: int) -> np.ndarray:
    q = np.asarray(ms.current_mesh().vertex_scalar_array(), dtype=np.float64)
    if len(q) != n:  # pragma: no cover - pymeshlab keeps vertices without autoclean
        raise RuntimeError(f"pymeshlab returned {len(q)} values for {n} vertices")
    return np.where(np.isfinite(q), q, 0.0)


def curvature_pymeshlab_meyer2003(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P,) signed mean curvature in 1/mm from pymeshlab's discrete (cotangent) filter."""
    pos, fac = check_mesh(positions_mm, faces)
    ms = _meshset(pos, fac)
    ms.compute_scalar_by_discrete_curvature_per_vertex(curvaturetype="Mean Curvature")
    return _scalar(ms, len(pos))


def curvature_pymeshlab_quadric(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P,) signed mean curvature in 1/mm from pymeshlab's quadric-fitting filter."""
    pos, fac = check_mesh(positions_mm, faces)
    ms = _meshset(pos, fac)
    ms.compute_curvature_principal_directions_per_vertex(
        method="Quadric Fitting", curvcolormethod="Mean Curvature", autoclean=False)
    return _scalar(ms, len(pos))
