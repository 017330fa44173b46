"""Signed curvature from a per-face second fundamental form (Rusinkiewicz 2004).

Source: S. Rusinkiewicz, "Estimating Curvatures and Their Derivatives on
Triangle Meshes", 3DPVT 2004, Sec. 3 (per-face fit) and Sec. 4 (per-vertex
accumulation), following his reference implementation (trimesh2,
``TriMesh_curvature.cc``).

Per face, in an orthonormal face frame ``(t, b)``, the second fundamental form
``II = [[e, f], [f, g]]`` is the least-squares solution of (Sec. 3, Eq. 4)::

    II [e_j . t, e_j . b]^T = [dn_j . t, dn_j . b]^T     for the 3 edges e_j,

where ``dn_j`` is the difference of the vertex normals along edge ``e_j``.
Each face tensor is re-expressed in every corner vertex's tangent frame by
rotating the face plane onto the vertex tangent plane (Sec. 4.1, Eq. 6) and
averaged with weights ``A_corner / A_vertex`` (mixed Voronoi areas, Meyer et
al. 2003). The vertex tensor's trace / 2 is the mean curvature ``H`` and its
eigenvalues are the principal curvatures ``k1 >= k2``.

Sign: with outward (counter-clockwise) normals, ``II`` is the derivative of
the normal, so a convex region (sphere seen from outside) has ``H > 0`` and a
concave one ``H < 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.geometry.curvature._mesh import check_mesh, checked_normals, corner_areas

_KERNELS: dict[str, object] = {}


@dataclass(frozen=True)
class PrincipalCurvatures:
    """Per-vertex curvature tensor results, 1/mm.

    mean_per_mm : (P,) signed mean curvature H = (k1 + k2) / 2
    k1_per_mm, k2_per_mm : (P,) principal curvatures, k1 >= k2
    gaussian_per_mm2 : (P,) Gaussian curvature k1 k2 (1/mm^2)
    """

    mean_per_mm: np.ndarray
    k1_per_mm: np.ndarray
    k2_per_mm: np.ndarray

    @property
    def gaussian_per_mm2(self) -> np.ndarray:
        return self.k1_per_mm * self.k2_per_mm


def _compile() -> dict[str, object]:
    if _KERNELS:
        return _KERNELS
    import numba

    # Written with scalars and tuples only: numba then allocates nothing per
    # face (small temporary arrays made this kernel 10x slower). No helper
    # functions: a closure over another jitted function defeats numba's cache.
    @numba.njit(cache=True, nogil=True)
    def tensors(pos, nrm, faces, corner_area):
        nv = pos.shape[0]
        nf = faces.shape[0]
        varea = np.zeros(nv)
        for f in range(nf):
            for c in range(3):
                varea[faces[f, c]] += corner_area[f, c]
        # initial tangent frame per vertex: (edge x n) and n x that (trimesh2)
        pd1 = np.zeros((nv, 3))
        for f in range(nf):
            for c in range(3):
                i = faces[f, c]
                j = faces[f, (c + 1) % 3]
                for a in range(3):
                    pd1[i, a] = pos[j, a] - pos[i, a]
        pd2 = np.zeros((nv, 3))
        valid = np.zeros(nv, dtype=np.bool_)
        for i in range(nv):
            nx, ny, nz = nrm[i, 0], nrm[i, 1], nrm[i, 2]
            if (nx * nx + ny * ny + nz * nz) < 0.25:
                continue
            ex, ey, ez = pd1[i, 0], pd1[i, 1], pd1[i, 2]
            ux, uy, uz = ey * nz - ez * ny, ez * nx - ex * nz, ex * ny - ey * nx
            lu = np.sqrt((ux * ux + uy * uy + uz * uz))
            if not (lu > 1e-300):
                # edge parallel to the normal or of zero length: any tangent will do
                if abs(nx) < 0.9:
                    ux, uy, uz = 0.0, -nz, ny  # (1,0,0) x n
                else:
                    ux, uy, uz = nz, 0.0, -nx  # (0,1,0) x n
                lu = np.sqrt((ux * ux + uy * uy + uz * uz))
            ux, uy, uz = ux / lu, uy / lu, uz / lu
            pd1[i, 0], pd1[i, 1], pd1[i, 2] = ux, uy, uz
            pd2[i, 0], pd2[i, 1], pd2[i, 2] = ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux
            valid[i] = True
        tens = np.zeros((nv, 3))  # (c1, c12, c2) in the vertex frame (pd1, pd2)
        for f in range(nf):
            i0 = faces[f, 0]
            i1 = faces[f, 1]
            i2 = faces[f, 2]
            if not (valid[i0] and valid[i1] and valid[i2]):
                continue
            # edges opposite each corner: e0 = p2 - p1, e1 = p0 - p2, e2 = p1 - p0
            e0x, e0y, e0z = pos[i2, 0] - pos[i1, 0], pos[i2, 1] - pos[i1, 1], pos[i2, 2] - pos[i1, 2]
            e1x, e1y, e1z = pos[i0, 0] - pos[i2, 0], pos[i0, 1] - pos[i2, 1], pos[i0, 2] - pos[i2, 2]
            e2x, e2y, e2z = pos[i1, 0] - pos[i0, 0], pos[i1, 1] - pos[i0, 1], pos[i1, 2] - pos[i0, 2]
            l0 = np.sqrt((e0x * e0x + e0y * e0y + e0z * e0z))
            fx, fy, fz = e0y * e1z - e0z * e1y, e0z * e1x - e0x * e1z, e0x * e1y - e0y * e1x
            lf = np.sqrt((fx * fx + fy * fy + fz * fz))
            if not (l0 > 0.0) or not (lf > 1e-300):
                continue
            tx, ty, tz = e0x / l0, e0y / l0, e0z / l0
            fx, fy, fz = fx / lf, fy / lf, fz / lf
            bx, by, bz = fy * tz - fz * ty, fz * tx - fx * tz, fx * ty - fy * tx
            # Rusinkiewicz 2004 Eq. 4: normal equations of the 6x3 least-squares system
            w00 = 0.0
            w01 = 0.0
            w22 = 0.0
            m0 = 0.0
            m1 = 0.0
            m2 = 0.0
            for j in range(3):
                if j == 0:
                    ex, ey, ez = e0x, e0y, e0z
                    ia, ib = i2, i1
                elif j == 1:
                    ex, ey, ez = e1x, e1y, e1z
                    ia, ib = i0, i2
                else:
                    ex, ey, ez = e2x, e2y, e2z
                    ia, ib = i1, i0
                dnx = nrm[ia, 0] - nrm[ib, 0]
                dny = nrm[ia, 1] - nrm[ib, 1]
                dnz = nrm[ia, 2] - nrm[ib, 2]
                u = (ex * tx + ey * ty + ez * tz)
                v = (ex * bx + ey * by + ez * bz)
                w00 += u * u
                w01 += u * v
                w22 += v * v
                dnu = (dnx * tx + dny * ty + dnz * tz)
                dnv = (dnx * bx + dny * by + dnz * bz)
                m0 += dnu * u
                m1 += dnu * v + dnv * u
                m2 += dnv * v
            w11 = w00 + w22
            # solve [[w00 w01 0] [w01 w11 w01] [0 w01 w22]] (e f g)^T = m by Cramer's rule
            det = w00 * (w11 * w22 - w01 * w01) - w01 * (w01 * w22)
            scale = w11 * w11 * w11
            if not (scale > 0.0) or not (abs(det) > 1e-12 * scale):
                continue
            ce = (m0 * (w11 * w22 - w01 * w01) - w01 * (m1 * w22 - w01 * m2)) / det
            cf = (w00 * (m1 * w22 - w01 * m2) - m0 * (w01 * w22)) / det
            cg = (w00 * (w11 * m2 - m1 * w01) - w01 * (w01 * m2) + m0 * (w01 * w01)) / det
            for c in range(3):
                vi = faces[f, c]
                if not (varea[vi] > 0.0):
                    continue
                # Sec. 4.1, Eq. 6: rotate the vertex frame into the face plane ...
                nx, ny, nz = nrm[vi, 0], nrm[vi, 1], nrm[vi, 2]
                ax, ay, az = pd1[vi, 0], pd1[vi, 1], pd1[vi, 2]
                cx, cy, cz = pd2[vi, 0], pd2[vi, 1], pd2[vi, 2]
                ndot = (nx * fx + ny * fy + nz * fz)
                if ndot <= -1.0 + 1e-12:
                    rux, ruy, ruz = -ax, -ay, -az
                    rvx, rvy, rvz = -cx, -cy, -cz
                else:
                    px, py, pz = fx - ndot * nx, fy - ndot * ny, fz - ndot * nz
                    s = 1.0 / (1.0 + ndot)
                    qx, qy, qz = (nx + fx) * s, (ny + fy) * s, (nz + fz) * s
                    pa = (px * ax + py * ay + pz * az)
                    pc = (px * cx + py * cy + pz * cz)
                    rux, ruy, ruz = ax - qx * pa, ay - qy * pa, az - qz * pa
                    rvx, rvy, rvz = cx - qx * pc, cy - qy * pc, cz - qz * pc
                # ... and express II there: II' = R^T II R with R = [[u1 u2] [v1 v2]]
                u1 = (rux * tx + ruy * ty + ruz * tz)
                v1 = (rux * bx + ruy * by + ruz * bz)
                u2 = (rvx * tx + rvy * ty + rvz * tz)
                v2 = (rvx * bx + rvy * by + rvz * bz)
                c1 = ce * u1 * u1 + cf * (2.0 * u1 * v1) + cg * v1 * v1
                c12 = ce * u1 * u2 + cf * (u1 * v2 + u2 * v1) + cg * v1 * v2
                c2 = ce * u2 * u2 + cf * (2.0 * u2 * v2) + cg * v2 * v2
                wt = corner_area[f, c] / varea[vi]  # Sec. 4.2: Voronoi-area weights
                tens[vi, 0] += wt * c1
                tens[vi, 1] += wt * c12
                tens[vi, 2] += wt * c2
        return tens

    _KERNELS["tensors"] = tensors
    return _KERNELS


def curvature_tensors_rusinkiewicz2004(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    *,
    normals: np.ndarray | None = None,
) -> PrincipalCurvatures:
    """Per-vertex principal and mean curvature (1/mm), Rusinkiewicz (2004).

    positions_mm : (P, 3) float, position-welded vertices in mm
    faces : (F, 3) int, counter-clockwise seen from outside
    normals : (P, 3) unit normals; None computes Max-weighted normals

    All outputs are finite; a vertex without a usable face gets 0.
    """
    pos, fac = check_mesh(positions_mm, faces)
    nrm = checked_normals(normals, pos, fac)
    corner = corner_areas(pos, fac)
    tens = _compile()["tensors"](pos, nrm, fac, corner)
    tens = np.where(np.isfinite(tens), tens, 0.0)
    c1, c12, c2 = tens[:, 0], tens[:, 1], tens[:, 2]
    mean = 0.5 * (c1 + c2)  # H = trace(II) / 2
    half_gap = np.sqrt(0.25 * (c1 - c2) ** 2 + c12**2)  # eigenvalues of the symmetric 2x2 tensor
    return PrincipalCurvatures(mean_per_mm=mean, k1_per_mm=mean + half_gap, k2_per_mm=mean - half_gap)


def curvature_rusinkiewicz2004(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    *,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """Signed mean curvature H (1/mm), (P,) float64; > 0 convex, < 0 concave."""
    return curvature_tensors_rusinkiewicz2004(positions_mm, faces, normals=normals).mean_per_mm
