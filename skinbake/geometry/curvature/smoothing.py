"""Smoothing of per-vertex curvature over a distance in millimetres, along the surface.

Ring-based smoothing (FaceWorks' neighbour passes) covers a distance that
depends on the tessellation; heat diffusion over the surface does not. In the
plane, the heat equation ``du/dt = Laplacian u`` turns a field into its
convolution with a Gaussian of variance ``2 t`` per axis, so diffusing for
``t = sigma^2 / 2`` is a Gaussian blur of standard deviation ``sigma_mm``
measured along the surface (geodesically: heat does not jump across the gap
between the lips or the two sides of an ear, as a Euclidean ball would).

Discretisation (Desbrun, Meyer, Schroeder, Barr 1999, "Implicit fairing of
irregular meshes", Sec. 2.2-2.3 (backward Euler) with the cotangent Laplacian,
Pinkall and Polthier 1993, Eq. 8 / Meyer et al. 2003 Eq. 8, and the lumped
mixed-area mass matrix ``M`` of Meyer et al. 2003 Sec. 3.3): ``steps`` backward
Euler steps of ``tau = t / steps``::

    (M + tau L) u_{k+1} = M u_k,     L_jk = -1/2 (cot a_jk + cot b_jk),  L_jj = -sum_k L_jk

Each step's kernel has per-axis variance ``2 tau`` exactly, so the total is
``sigma^2`` for any ``steps``; more steps make its shape closer to a Gaussian.
Because ``L 1 = 0`` and ``1^T L = 0``, a constant field is unchanged and the
area integral ``sum_j A_j u_j`` is conserved (both tested). Each step is solved
by conjugate gradients with a Jacobi preconditioner (``M + tau L`` is
symmetric positive definite).
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError

#: Backward Euler steps of the heat flow (shape of the kernel; variance is exact anyway).
DEFAULT_STEPS = 4
#: Relative residual at which each conjugate-gradient solve stops.
CG_RTOL = 1e-8


def cotangent_laplacian(positions_mm: np.ndarray, faces: np.ndarray):
    """(P, P) scipy.sparse CSR cotangent Laplacian (positive semi-definite), 1/1.

    A face whose corner has ``|a x b| <= 1e-12 |a| |b|`` (degenerate) contributes nothing.
    """
    from scipy import sparse

    pos = np.asarray(positions_mm, dtype=np.float64)
    fac = np.asarray(faces, dtype=np.int64)
    n = len(pos)
    rows, cols, vals = [], [], []
    for c in range(3):
        i = fac[:, c]
        j = fac[:, (c + 1) % 3]
        k = fac[:, (c + 2) % 3]
        a = pos[j] - pos[i]
        b = pos[k] - pos[i]
        cr = np.linalg.norm(np.cross(a, b), axis=1)
        ab = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
        ok = cr > 1e-12 * ab
        cot = np.where(ok, np.einsum("ij,ij->i", a, b) / np.where(ok, cr, 1.0), 0.0)
        w = 0.5 * cot  # Pinkall-Polthier: the edge (j, k) opposite corner i gets cot(angle at i) / 2
        rows += [j, k, j, k]
        cols += [k, j, j, k]
        vals += [-w, -w, w, w]
    return sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def smooth_heat_mm(
    values: np.ndarray,
    positions_mm: np.ndarray,
    faces: np.ndarray,
    areas_mm2: np.ndarray,
    sigma_mm: float,
    *,
    steps: int = DEFAULT_STEPS,
) -> np.ndarray:
    """Blur per-vertex ``values`` by a surface Gaussian of standard deviation ``sigma_mm``.

    values : (P,) float; positions_mm : (P, 3); faces : (F, 3); areas_mm2 :
    (P,) lumped vertex areas (mixed Voronoi), >= 0. sigma_mm : >= 0 (0 returns
    a copy). Vertices with no area (isolated) keep their value.
    Returns (P,) float64, finite where ``values`` are.
    """
    from scipy import sparse
    from scipy.sparse.linalg import LinearOperator, cg

    if not np.isfinite(sigma_mm) or sigma_mm < 0:
        raise ParameterError(f"smoothing_mm must be a finite number >= 0; got {sigma_mm}")
    if steps < 1:
        raise ParameterError(f"smoothing steps must be >= 1; got {steps}")
    u = np.array(values, dtype=np.float64)
    if sigma_mm == 0 or len(u) == 0 or len(faces) == 0:
        return u
    area = np.asarray(areas_mm2, dtype=np.float64)
    floor = 1e-12 * max(float(area[area > 0].mean()) if (area > 0).any() else 1.0, 1e-300)
    mass = np.where(area > 0, area, floor)
    tau = 0.5 * sigma_mm**2 / steps  # t = sigma^2 / 2, split into equal backward Euler steps
    system = (sparse.diags(mass) + tau * cotangent_laplacian(positions_mm, faces)).tocsr()
    diag = system.diagonal()
    inv_diag = np.where(diag > 0, 1.0 / np.where(diag > 0, diag, 1.0), 1.0)
    jacobi = LinearOperator(system.shape, matvec=lambda x: inv_diag * x, dtype=np.float64)
    for _ in range(steps):
        u_next, info = cg(system, mass * u, x0=u, rtol=CG_RTOL, maxiter=2000, M=jacobi)
        if info < 0 or not np.isfinite(u_next).all():  # pragma: no cover - SPD system
            raise ParameterError(f"curvature smoothing did not converge (sigma {sigma_mm} mm)")
        u = u_next
    return u
