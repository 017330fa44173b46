"""Edge-based unsigned curvature as computed by NVIDIA FaceWorks.

Source: NVIDIA GameWorks FaceWorks 1.0 (2014), ``src/precomp.cpp``,
``GFSDK_FaceWorks_CalculateMeshCurvature``:

1. for every edge ``(a, b)`` of every triangle, ``k_ab = |n_a - n_b| / |p_a - p_b|``
   (the change of the unit normal per unit length along the edge; for two
   points of a sphere of radius r it is exactly ``1/r``);
2. per vertex, ``k_v = 0.5 (min_e k_e + max_e k_e)`` over the edges touching it
   (on a cylinder: 0 along the axis, 1/r around it, so ``k_v = 1/(2r)``, the
   mean curvature);
3. ``smoothing_passes`` times, replace each vertex value by the average of its
   neighbours' values, each triangle contributing its two other corners (so an
   interior edge is counted twice, as in FaceWorks; the vertex itself is not
   included).

Differences from the C++ original, all for degenerate input only: an edge
shorter than :data:`~skinbake.geometry.curvature._mesh.LENGTH_EPS_MM` or with
a zero normal at either end is skipped (FaceWorks divides by zero there), and
a vertex with no usable edge gets 0 instead of ``0.5 * FLT_MAX`` (1.7e38).
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError
from skinbake.geometry.curvature._mesh import LENGTH_EPS_MM, check_mesh, checked_normals

_KERNELS: dict[str, object] = {}


def _compile() -> dict[str, object]:
    if _KERNELS:
        return _KERNELS
    import numba

    @numba.njit(cache=True, nogil=True)
    def edge_min_max(pos, nrm, faces, eps):
        nv = pos.shape[0]
        kmin = np.full(nv, np.inf)
        kmax = np.zeros(nv)
        for f in range(faces.shape[0]):
            for c in range(3):
                a = faces[f, c]
                b = faces[f, (c + 1) % 3]
                dp = ((pos[b, 0] - pos[a, 0]) ** 2 + (pos[b, 1] - pos[a, 1]) ** 2
                      + (pos[b, 2] - pos[a, 2]) ** 2)
                if dp <= eps * eps:
                    continue
                na = nrm[a, 0] ** 2 + nrm[a, 1] ** 2 + nrm[a, 2] ** 2
                nb = nrm[b, 0] ** 2 + nrm[b, 1] ** 2 + nrm[b, 2] ** 2
                if na < 0.25 or nb < 0.25:  # zero (undefined) normal at an end
                    continue
                dn = ((nrm[b, 0] - nrm[a, 0]) ** 2 + (nrm[b, 1] - nrm[a, 1]) ** 2
                      + (nrm[b, 2] - nrm[a, 2]) ** 2)
                # FaceWorks precomp.cpp: curvature = sqrt(|dN|^2 / |dP|^2)
                k = np.sqrt(dn / dp)
                if k < kmin[a]:
                    kmin[a] = k
                if k > kmax[a]:
                    kmax[a] = k
                if k < kmin[b]:
                    kmin[b] = k
                if k > kmax[b]:
                    kmax[b] = k
        out = np.zeros(nv)
        for i in range(nv):
            if np.isfinite(kmin[i]):
                # FaceWorks: curvature = 0.5 (min + max)
                out[i] = 0.5 * (kmin[i] + kmax[i])
        return out

    @numba.njit(cache=True, nogil=True)
    def neighbour_average(values, faces, passes):
        nv = values.shape[0]
        cur = values.copy()
        total = np.zeros(nv)
        count = np.zeros(nv, dtype=np.int64)
        for _ in range(passes):
            total[:] = 0.0
            count[:] = 0
            for f in range(faces.shape[0]):
                i0 = faces[f, 0]
                i1 = faces[f, 1]
                i2 = faces[f, 2]
                total[i0] += cur[i1] + cur[i2]
                total[i1] += cur[i2] + cur[i0]
                total[i2] += cur[i0] + cur[i1]
                count[i0] += 2
                count[i1] += 2
                count[i2] += 2
            for i in range(nv):
                # FaceWorks: curvature = sum / max(1, count); an isolated vertex keeps its value
                if count[i] > 0:
                    cur[i] = total[i] / count[i]
        return cur

    _KERNELS["edge_min_max"] = edge_min_max
    _KERNELS["neighbour_average"] = neighbour_average
    return _KERNELS


def neighbour_average(values: np.ndarray, faces: np.ndarray, passes: int) -> np.ndarray:
    """FaceWorks' ring smoothing: ``passes`` rounds of neighbour averaging over triangles.

    values : (P,) float; faces : (F, 3) int. Returns a new (P,) float64 array.
    """
    if passes < 0:
        raise ParameterError(f"smoothing_passes must be >= 0; got {passes}")
    vals = np.ascontiguousarray(values, dtype=np.float64)
    if passes == 0:
        return vals.copy()
    return _compile()["neighbour_average"](vals, np.ascontiguousarray(faces, dtype=np.int64), int(passes))


def curvature_faceworks(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    *,
    normals: np.ndarray | None = None,
    smoothing_passes: int = 2,
) -> np.ndarray:
    """Unsigned per-vertex curvature in 1/mm, FaceWorks' edge-based estimator.

    positions_mm : (P, 3) float, position-welded vertices in mm
    faces : (F, 3) int
    normals : (P, 3) unit vertex normals; None computes Max-weighted normals
        from the faces (what a seam-free, welded mesh should use)
    smoothing_passes : neighbour-averaging rounds (FaceWorks' sample uses 2)

    Returns (P,) float64 >= 0, finite; 0 at vertices with no usable edge.
    """
    pos, fac = check_mesh(positions_mm, faces)
    if smoothing_passes < 0:
        raise ParameterError(f"smoothing_passes must be >= 0; got {smoothing_passes}")
    nrm = checked_normals(normals, pos, fac)
    raw = _compile()["edge_min_max"](pos, nrm, fac, LENGTH_EPS_MM)
    return neighbour_average(raw, fac, smoothing_passes)
