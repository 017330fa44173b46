"""Per-vertex quantities the curvature estimators share: normals and areas.

All kernels take ``positions_mm (P, 3) float64`` and ``faces (F, 3) int64`` of a
position-welded mesh and are compiled with numba (serial, ``cache=True``): a
scatter over faces is a data race in parallel and ``np.add.at`` is an order of
magnitude slower on a million vertices.

Degenerate input is part of the contract: a zero-area face contributes nothing,
a vertex no face touches gets a zero normal and zero area, and nothing divides
by a length below :data:`LENGTH_EPS_MM`.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError

#: Edges and normals shorter than this (mm) are treated as zero length.
LENGTH_EPS_MM = 1e-12

_KERNELS: dict[str, object] = {}


def _compile() -> dict[str, object]:
    if _KERNELS:
        return _KERNELS
    import numba

    @numba.njit(cache=True, nogil=True)
    def max_weighted_normals(pos, faces, eps):
        # Max 1999, "Weights for computing vertex normals from facet normals",
        # J. Graphics Tools 4(2): n_v = sum_f (e1 x e2) / (|e1|^2 |e2|^2) over the
        # two edges e1, e2 of face f leaving v. Exact for a mesh inscribed in a sphere.
        nv = pos.shape[0]
        out = np.zeros((nv, 3))
        for f in range(faces.shape[0]):
            for c in range(3):
                i = faces[f, c]
                j = faces[f, (c + 1) % 3]
                k = faces[f, (c + 2) % 3]
                ax = pos[j, 0] - pos[i, 0]
                ay = pos[j, 1] - pos[i, 1]
                az = pos[j, 2] - pos[i, 2]
                bx = pos[k, 0] - pos[i, 0]
                by = pos[k, 1] - pos[i, 1]
                bz = pos[k, 2] - pos[i, 2]
                la = ax * ax + ay * ay + az * az
                lb = bx * bx + by * by + bz * bz
                if la <= eps * eps or lb <= eps * eps:
                    continue
                w = 1.0 / (la * lb)
                out[i, 0] += (ay * bz - az * by) * w
                out[i, 1] += (az * bx - ax * bz) * w
                out[i, 2] += (ax * by - ay * bx) * w
        for i in range(nv):
            n = np.sqrt(out[i, 0] ** 2 + out[i, 1] ** 2 + out[i, 2] ** 2)
            if n > 0.0 and np.isfinite(n):
                out[i, 0] /= n
                out[i, 1] /= n
                out[i, 2] /= n
            else:
                out[i, 0] = 0.0
                out[i, 1] = 0.0
                out[i, 2] = 0.0
        return out

    @numba.njit(cache=True, nogil=True)
    def mixed_areas(pos, faces):
        # Meyer, Desbrun, Schroeder, Barr 2003, "Discrete differential-geometry
        # operators for triangulated 2-manifolds", Sec. 3.3 (Fig. 4, A_mixed):
        # Voronoi area per corner for non-obtuse triangles (Eq. 7), else half /
        # quarter of the triangle area; in the form of Rusinkiewicz's trimesh2
        # (compute_pointareas). Returns the (F, 3) corner areas. Scalars only.
        nf = faces.shape[0]
        corner = np.zeros((nf, 3))
        for f in range(nf):
            i0 = faces[f, 0]
            i1 = faces[f, 1]
            i2 = faces[f, 2]
            # e0 = p2 - p1, e1 = p0 - p2, e2 = p1 - p0
            e0x, e0y, e0z = pos[i2, 0] - pos[i1, 0], pos[i2, 1] - pos[i1, 1], pos[i2, 2] - pos[i1, 2]
            e1x, e1y, e1z = pos[i0, 0] - pos[i2, 0], pos[i0, 1] - pos[i2, 1], pos[i0, 2] - pos[i2, 2]
            e2x, e2y, e2z = pos[i1, 0] - pos[i0, 0], pos[i1, 1] - pos[i0, 1], pos[i1, 2] - pos[i0, 2]
            l0 = e0x * e0x + e0y * e0y + e0z * e0z
            l1 = e1x * e1x + e1y * e1y + e1z * e1z
            l2 = e2x * e2x + e2y * e2y + e2z * e2z
            cx = e0y * e1z - e0z * e1y
            cy = e0z * e1x - e0x * e1z
            cz = e0x * e1y - e0y * e1x
            area = 0.5 * np.sqrt(cx * cx + cy * cy + cz * cz)
            if not (area > 0.0):
                continue
            d01 = e0x * e1x + e0y * e1y + e0z * e1z
            d12 = e1x * e2x + e1y * e2y + e1z * e2z
            d20 = e2x * e0x + e2y * e0y + e2z * e0z
            # barycentric weights of the circumcentre; <= 0 means that corner is obtuse
            b0 = l0 * (l1 + l2 - l0)
            b1 = l1 * (l2 + l0 - l1)
            b2 = l2 * (l0 + l1 - l2)
            if b0 <= 0.0:
                corner[f, 1] = -0.25 * l2 * area / d20
                corner[f, 2] = -0.25 * l1 * area / d01
                corner[f, 0] = area - corner[f, 1] - corner[f, 2]
            elif b1 <= 0.0:
                corner[f, 2] = -0.25 * l0 * area / d01
                corner[f, 0] = -0.25 * l2 * area / d12
                corner[f, 1] = area - corner[f, 2] - corner[f, 0]
            elif b2 <= 0.0:
                corner[f, 0] = -0.25 * l1 * area / d12
                corner[f, 1] = -0.25 * l0 * area / d20
                corner[f, 2] = area - corner[f, 0] - corner[f, 1]
            else:
                s = 0.5 * area / (b0 + b1 + b2)
                corner[f, 0] = s * (b1 + b2)
                corner[f, 1] = s * (b2 + b0)
                corner[f, 2] = s * (b0 + b1)
            for c in range(3):
                if not np.isfinite(corner[f, c]) or corner[f, c] < 0.0:
                    corner[f, 0] = area / 3.0
                    corner[f, 1] = area / 3.0
                    corner[f, 2] = area / 3.0
                    break
        return corner

    _KERNELS["normals"] = max_weighted_normals
    _KERNELS["mixed_areas"] = mixed_areas
    return _KERNELS


def check_mesh(positions_mm: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate and convert ``positions_mm (P, 3)`` and ``faces (F, 3)``.

    Returns C-contiguous float64 positions and int64 faces. Raises
    :class:`ParameterError` naming the bad array for a wrong shape, non-finite
    positions or out-of-range indices.
    """
    pos = np.ascontiguousarray(positions_mm, dtype=np.float64)
    fac = np.ascontiguousarray(faces, dtype=np.int64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ParameterError(f"positions_mm must have shape (P, 3); got {pos.shape}")
    if fac.ndim != 2 or fac.shape[1] != 3:
        raise ParameterError(f"faces must have shape (F, 3); got {fac.shape}")
    if not np.isfinite(pos).all():
        bad = int(np.argwhere(~np.isfinite(pos).all(axis=1))[0, 0])
        raise ParameterError(f"positions_mm: vertex {bad} is not finite ({pos[bad].tolist()})")
    check_face_indices(fac, len(pos), "faces")
    return pos, fac


def check_face_indices(faces: np.ndarray, n_vertices: int, what: str) -> None:
    """ParameterError naming (after ``what``) the first face of ``faces (F, 3)`` that refers to a
    vertex outside ``0 .. n_vertices - 1``."""
    if faces.size and (faces.min() < 0 or faces.max() >= n_vertices):
        i = int(np.flatnonzero((faces < 0).any(axis=1) | (faces >= n_vertices).any(axis=1))[0])
        raise ParameterError(f"{what}: face {i} {faces[i].tolist()} refers to a vertex outside 0..{n_vertices - 1}")


def vertex_normals(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P, 3) unit vertex normals with Max's (1999) weights; zero where undefined.

    The orientation follows the faces' winding (counter-clockwise = outward).
    """
    pos, fac = check_mesh(positions_mm, faces)
    return _compile()["normals"](pos, fac, LENGTH_EPS_MM)


def corner_areas(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) mixed Voronoi area (mm^2) of each face corner (Meyer et al. 2003)."""
    pos, fac = check_mesh(positions_mm, faces)
    return _compile()["mixed_areas"](pos, fac)


def vertex_areas(positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(P,) mixed Voronoi area (mm^2) around each vertex; they sum to the surface area."""
    pos, fac = check_mesh(positions_mm, faces)
    corner = _compile()["mixed_areas"](pos, fac)
    return np.bincount(fac.reshape(-1), weights=corner.reshape(-1), minlength=len(pos))


def checked_normals(normals: np.ndarray | None, positions_mm: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Caller's normals validated and normalised, or Max-weighted normals when None."""
    if normals is None:
        return vertex_normals(positions_mm, faces)
    n = np.array(normals, dtype=np.float64)
    if n.shape != np.shape(positions_mm):
        raise ParameterError(f"normals must have shape {np.shape(positions_mm)}; got {n.shape}")
    n = np.where(np.isfinite(n), n, 0.0)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > LENGTH_EPS_MM)
