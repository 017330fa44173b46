"""Smoothing of per-vertex curvature over a radius in millimetres.

Ring-based smoothing (FaceWorks' neighbour passes) covers a distance that
depends on the tessellation; a Gaussian in millimetres does not. Each vertex
value becomes the area-weighted Gaussian average of the values within
``3 sigma_mm`` (Euclidean distance), the discrete form of the surface
convolution ``(G_sigma * k)(x) = int G(|x - y|) k(y) dA(y) / int G dA``::

    k'_i = sum_j w_ij A_j k_j / sum_j w_ij A_j,
    w_ij = exp(-|p_i - p_j|^2 / (2 sigma^2)) * max(n_i . n_j, 0)

``A_j`` is the mixed Voronoi area (Meyer et al. 2003), so the result does not
depend on how densely a region is tessellated. The normal factor keeps the
Euclidean ball from averaging across a thin gap (upper and lower lip, the two
sides of an ear): surfaces facing away from each other do not mix. A Euclidean
radius equals the geodesic one to O(sigma^3 k^2) on a smooth surface, i.e.
within 1 % for sigma below a tenth of the radius of curvature.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError

#: The Gaussian is truncated at this many sigmas (weight 1.1e-2 of the centre).
TRUNCATE_SIGMAS = 3.0


def smooth_gaussian_mm(
    values: np.ndarray,
    positions_mm: np.ndarray,
    normals: np.ndarray,
    areas_mm2: np.ndarray,
    sigma_mm: float,
) -> np.ndarray:
    """Area-weighted, normal-gated Gaussian average of ``values`` over ``sigma_mm``.

    values : (P,) float; positions_mm : (P, 3); normals : (P, 3) unit (zero rows
    allowed: such a vertex only averages with itself); areas_mm2 : (P,) >= 0.
    sigma_mm : Gaussian standard deviation in mm; 0 returns a copy.
    Returns (P,) float64, finite where ``values`` are.
    """
    from scipy import sparse
    from scipy.spatial import cKDTree

    if not np.isfinite(sigma_mm) or sigma_mm < 0:
        raise ParameterError(f"smoothing_mm must be a finite number >= 0; got {sigma_mm}")
    vals = np.asarray(values, dtype=np.float64)
    if sigma_mm == 0 or len(vals) == 0:
        return vals.copy()
    pos = np.asarray(positions_mm, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    area = np.maximum(np.asarray(areas_mm2, dtype=np.float64), 0.0)
    tree = cKDTree(pos)
    pairs = tree.query_pairs(TRUNCATE_SIGMAS * sigma_mm, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d2 = np.einsum("ij,ij->i", pos[i] - pos[j], pos[i] - pos[j])
    w = np.exp(-0.5 * d2 / sigma_mm**2) * np.maximum(np.einsum("ij,ij->i", nrm[i], nrm[j]), 0.0)
    n = len(vals)
    # symmetric kernel matrix plus the diagonal (w_ii = 1)
    rows = np.concatenate([i, j, np.arange(n)])
    cols = np.concatenate([j, i, np.arange(n)])
    data = np.concatenate([w, w, np.ones(n)])
    kernel = sparse.csr_matrix((data, (rows, cols)), shape=(n, n))
    # a vertex of zero area (isolated, degenerate) still counts for itself
    a = np.where(area > 0, area, 0.0)
    num = kernel @ (a * vals)
    den = kernel @ a
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), vals)
