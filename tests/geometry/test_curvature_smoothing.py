"""Curvature smoothing in millimetres (surface heat diffusion): invariants and width."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.geometry.curvature import smooth_heat_mm, vertex_areas, vertex_curvature
from skinbake.geometry.curvature.surfaces import height_field, latlong_sphere, torus


def test_constant_field_is_unchanged():
    pos, faces, _ = torus(60.0, 20.0, 60, 20)
    out = smooth_heat_mm(np.full(len(pos), 0.25), pos, faces, vertex_areas(pos, faces), 5.0)
    np.testing.assert_allclose(out, 0.25, rtol=1e-7)


def test_area_integral_is_conserved():
    pos, faces, _ = torus(60.0, 20.0, 60, 20)
    area = vertex_areas(pos, faces)
    rng = np.random.default_rng(1)
    u = rng.uniform(0, 1, len(pos))
    out = smooth_heat_mm(u, pos, faces, area, 12.0)
    # exact for the exact solve; the conjugate-gradient residual (1e-6) bounds the drift
    assert np.sum(area * out) == pytest.approx(np.sum(area * u), rel=1e-5)
    assert out.std() < 0.5 * u.std()  # and it does smooth


@pytest.mark.parametrize("sigma_mm", [1e4, 1e10, 1e300])
def test_a_width_far_beyond_the_mesh_gives_each_parts_mean(sigma_mm):
    """The analytic limit: heat flow for t -> inf leaves each connected part at its area-weighted
    mean (the integral is conserved, the field becomes constant). A torus (80 mm across) beside a
    small sphere, the curvature field of each: at 1e10 mm the torus came out 0.029 /mm off its mean
    (its field spans 0.054 to 0.073 /mm; the conjugate gradients' tolerance is relative to a system
    scaled by tau = 1e20); at 1e300 mm squaring sigma raised OverflowError."""
    pos_a, fac_a, _ = torus(30.0, 10.0, 48, 24)
    pos_b, fac_b = latlong_sphere(5.0, 12, 24)[:2]
    pos = np.vstack([pos_a, pos_b + [100.0, 0.0, 0.0]])
    faces = np.vstack([fac_a, fac_b + len(pos_a)])
    k = vertex_curvature(pos, faces)
    area = vertex_areas(pos, faces)
    out = smooth_heat_mm(k, pos, faces, area, sigma_mm)
    for part in (slice(0, len(pos_a)), slice(len(pos_a), len(pos))):
        mean = np.sum(area[part] * k[part]) / np.sum(area[part])
        np.testing.assert_allclose(out[part], mean, rtol=1e-6)
    assert np.ptp(k[:len(pos_a)]) > 0.01  # (the torus' field is not constant: 0.054 to 0.073 /mm)


@pytest.mark.parametrize("sigma_mm", [2.0, 4.0])
def test_point_source_spreads_with_variance_sigma_squared_per_axis(sigma_mm):
    # a unit impulse at the centre of an irregular plane: the heat kernel at
    # t = sigma^2 / 2 has E[x^2] = E[y^2] = sigma^2 (exact for backward Euler, any steps)
    pos, faces = height_field(lambda x, y: 0.0 * x, 40.0, 81, jitter=0.5)
    area = vertex_areas(pos, faces)
    c = int(np.argmin(np.linalg.norm(pos[:, :2], axis=1)))
    u = np.zeros(len(pos))
    u[c] = 1.0 / area[c]
    out = smooth_heat_mm(u, pos, faces, area, sigma_mm)
    mass = area * out
    d = pos[:, :2] - pos[c, :2]
    var = (mass[:, None] * d**2).sum(axis=0) / mass.sum()
    np.testing.assert_allclose(var, sigma_mm**2, rtol=0.05)


def test_smoothing_is_independent_of_tessellation_density():
    # the same noisy field sampled on a coarse and a fine sphere: after a 5 mm
    # blur both agree to 3 % of the field's range at the shared directions
    fields = []
    for n_lat, n_lon in [(30, 60), (60, 120)]:
        pos, faces = latlong_sphere(40.0, n_lat, n_lon)
        field = np.sin(pos[:, 0] / 6.0) * np.cos(pos[:, 1] / 7.0)
        out = smooth_heat_mm(field, pos, faces, vertex_areas(pos, faces), 5.0)
        fields.append((pos, out))
    (pc, oc), (pf, of) = fields
    from scipy.spatial import cKDTree

    _, idx = cKDTree(pf).query(pc)
    assert np.abs(oc - of[idx]).max() < 0.03 * (oc.max() - oc.min())


def test_sphere_curvature_survives_smoothing():
    pos, faces = latlong_sphere(20.0, 30, 60, jitter=0.3)
    for name in ["faceworks", "rusinkiewicz2004"]:
        k = vertex_curvature(pos, faces, estimator=name, smoothing_mm=3.0)
        np.testing.assert_allclose(k * 20.0, 1.0, rtol=1e-5)


def test_negative_sigma_is_rejected():
    pos, faces = latlong_sphere(1.0, 4, 8)
    with pytest.raises(ParameterError, match="smoothing_mm"):
        smooth_heat_mm(np.zeros(len(pos)), pos, faces, vertex_areas(pos, faces), -1.0)


def test_matrix_free_solve_matches_a_direct_sparse_solve():
    # brute force: (M + tau L)^steps applied with scipy's direct solver on the assembled L
    from scipy import sparse
    from scipy.sparse.linalg import spsolve

    from skinbake.geometry.curvature import cotangent_laplacian

    pos, faces = latlong_sphere(15.0, 12, 24, jitter=0.4)
    area = vertex_areas(pos, faces)
    rng = np.random.default_rng(2)
    u0 = rng.normal(size=len(pos))
    sigma, steps = 3.0, 4
    lap = cotangent_laplacian(pos, faces)
    np.testing.assert_allclose(lap @ np.ones(len(pos)), 0.0, atol=1e-9)
    assert abs(lap - lap.T).max() < 1e-12
    system = (sparse.diags(area) + 0.5 * sigma**2 / steps * lap).tocsc()
    u = u0.copy()
    for _ in range(steps):
        u = spsolve(system, area * u)
    np.testing.assert_allclose(smooth_heat_mm(u0, pos, faces, area, sigma, steps=steps), u, atol=1e-5)
