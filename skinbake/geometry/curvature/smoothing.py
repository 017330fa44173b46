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
symmetric positive definite), matrix-free and compiled with numba: ``L x`` is
a loop over the faces' cotangent weights (assembling ``L`` with scipy took
longer than the whole solve on a million vertices). :func:`cotangent_laplacian`
assembles the same operator as a sparse matrix, for tests and callers.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError

#: Backward Euler steps of the heat flow (shape of the kernel; variance is exact anyway).
DEFAULT_STEPS = 4
#: Relative residual at which each conjugate-gradient solve stops (ample for a blur).
CG_RTOL = 1e-6
#: Widths beyond this many bounding-box diagonals of the mesh are taken as this many: the heat flow
#: has then reached each connected part's area-weighted mean (the deviation decays as
#: ``exp(-lambda_1 t)``, ``lambda_1`` the part's first non-zero Laplacian eigenvalue, about
#: ``(pi / d)^2`` for a part of extent ``d``: ``exp(-pi^2 C^2 / 2)`` at ``t = (C d)^2 / 2``, below
#: 1e-200 for C = 10), and a wider one only makes ``M + tau L`` worse conditioned: a torus next to a
#: sphere smoothed by 1e10 mm came out 0.029 /mm off its mean (its curvature 0.03 to 0.1 /mm).
SIGMA_CAP_DIAGONALS = 10.0
#: Conjugate-gradient iterations per step before giving up.
MAX_CG_ITERATIONS = 5000


_KERNELS: dict[str, object] = {}


def _cot_kernel():
    if "cot" in _KERNELS:
        return _KERNELS["cot"]
    import numba

    @numba.njit(cache=True, nogil=True)
    def half_cotangents(pos, faces):
        # w[f, c] = cot(angle at corner c) / 2, the weight of the edge opposite corner c
        # (Pinkall and Polthier 1993, Eq. 8); 0 for a degenerate corner.
        nf = faces.shape[0]
        w = np.zeros((nf, 3))
        for f in range(nf):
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
                cx = ay * bz - az * by
                cy = az * bx - ax * bz
                cz = ax * by - ay * bx
                cr = np.sqrt(cx * cx + cy * cy + cz * cz)
                ab = np.sqrt((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz))
                if cr > 1e-12 * ab:
                    w[f, c] = 0.5 * (ax * bx + ay * by + az * bz) / cr
        return w

    @numba.njit(cache=True, nogil=True)
    def heat_step_pcg(w, faces, mass, tau, inv_diag, b, x, rtol, maxiter):
        # Solve (M + tau L) x = b by conjugate gradients with a Jacobi
        # preconditioner (Saad 2003, "Iterative Methods for Sparse Linear
        # Systems", Algorithm 9.1), x holding the start value. One fused loop
        # per vector operation; returns the iterations used (-1: no convergence).
        # (L x is inlined twice below: calling another jitted closure defeats numba's cache)
        n = b.shape[0]
        lx = np.zeros(n)
        for f in range(faces.shape[0]):
            for c in range(3):
                j = faces[f, (c + 1) % 3]
                k = faces[f, (c + 2) % 3]
                d = w[f, c] * (x[j] - x[k])
                lx[j] += d
                lx[k] -= d
        r = np.empty(n)
        z = np.empty(n)
        bn = 0.0
        for i in range(n):
            r[i] = b[i] - (mass[i] * x[i] + tau * lx[i])
            z[i] = inv_diag[i] * r[i]
            bn += b[i] * b[i]
        bn = np.sqrt(bn)
        if bn == 0.0:
            bn = 1.0
        p = z.copy()
        rz = 0.0
        for i in range(n):
            rz += r[i] * z[i]
        ap = np.zeros(n)
        for it in range(maxiter):
            rn = 0.0
            for i in range(n):
                rn += r[i] * r[i]
            if np.sqrt(rn) <= rtol * bn:
                return it
            ap[:] = 0.0
            for f in range(faces.shape[0]):
                for c in range(3):
                    j = faces[f, (c + 1) % 3]
                    k = faces[f, (c + 2) % 3]
                    d = w[f, c] * (p[j] - p[k])
                    ap[j] += d
                    ap[k] -= d
            pap = 0.0
            for i in range(n):
                ap[i] = mass[i] * p[i] + tau * ap[i]
                pap += p[i] * ap[i]
            if not (pap > 0.0):
                return -1
            alpha = rz / pap
            rz_new = 0.0
            for i in range(n):
                x[i] += alpha * p[i]
                r[i] -= alpha * ap[i]
                z[i] = inv_diag[i] * r[i]
                rz_new += r[i] * z[i]
            beta = rz_new / rz
            rz = rz_new
            for i in range(n):
                p[i] = z[i] + beta * p[i]
        return -1

    _KERNELS["cot"] = half_cotangents
    _KERNELS["pcg"] = heat_step_pcg
    return half_cotangents


def cotangent_laplacian(positions_mm: np.ndarray, faces: np.ndarray):
    """(P, P) scipy.sparse CSR cotangent Laplacian ``L`` (positive semi-definite, ``L 1 = 0``).

    ``L_jk = -1/2 (cot a_jk + cot b_jk)`` for each edge, ``L_jj = -sum_k L_jk``;
    a face whose corner has ``|a x b| <= 1e-12 |a| |b|`` (degenerate) contributes nothing there.
    """
    from scipy import sparse

    pos = np.ascontiguousarray(positions_mm, dtype=np.float64)
    fac = np.ascontiguousarray(faces, dtype=np.int64)
    n = len(pos)
    w = _cot_kernel()(pos, fac)
    j = fac[:, [1, 2, 0]].reshape(-1)  # the edge opposite corner c joins corners c+1 and c+2
    k = fac[:, [2, 0, 1]].reshape(-1)
    wv = w.reshape(-1)
    off = sparse.csr_matrix((np.concatenate([-wv, -wv]), (np.concatenate([j, k]), np.concatenate([k, j]))),
                            shape=(n, n))
    diag = np.bincount(j, weights=wv, minlength=n) + np.bincount(k, weights=wv, minlength=n)
    return (off + sparse.diags(diag)).tocsr()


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
    pos = np.ascontiguousarray(positions_mm, dtype=np.float64)
    # (every vertex's box, not only the faces': a wider box only raises the cap; np.unique of a
    # million-vertex mesh's corners would cost more than the box)
    diagonal = float(np.linalg.norm(np.ptp(pos, axis=0))) if len(pos) else 0.0
    if 0 < diagonal < np.inf:  # (every part at its mean already: SIGMA_CAP_DIAGONALS)
        sigma_mm = min(float(sigma_mm), SIGMA_CAP_DIAGONALS * diagonal)
    tau = 0.5 * sigma_mm**2 / steps  # t = sigma^2 / 2, split into equal backward Euler steps
    fac = np.ascontiguousarray(faces, dtype=np.int64)
    w = _cot_kernel()(pos, fac)
    n = len(u)
    diag = mass + tau * (np.bincount(fac[:, [1, 2, 0]].reshape(-1), weights=w.reshape(-1), minlength=n)
                         + np.bincount(fac[:, [2, 0, 1]].reshape(-1), weights=w.reshape(-1), minlength=n))
    inv_diag = np.where(diag > 0, 1.0 / np.where(diag > 0, diag, 1.0), 1.0)
    for _ in range(steps):
        # matrix-free: assembling L in scipy costs more than the whole solve
        iterations = _KERNELS["pcg"](w, fac, mass, tau, inv_diag, mass * u, u, CG_RTOL, MAX_CG_ITERATIONS)
        if iterations < 0 or not np.isfinite(u).all():  # pragma: no cover - SPD system
            raise ParameterError(f"curvature smoothing did not converge (sigma {sigma_mm} mm, {steps} steps)")
    return u
