"""Dipole (Jensen et al. 2001): total diffuse reflectance, line spread, sigma_a = 0."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.profiles import make_profile
from skinbake.profiles.jensen2001 import Dipole, diffuse_fresnel

from ._integrals import projection, total_2d


def test_presets_are_the_measured_skin_table():
    p = make_profile({"model": "dipole", "preset": "skin1"})
    np.testing.assert_array_equal(p.sigma_s_prime, [0.74, 0.88, 1.01])
    np.testing.assert_array_equal(p.sigma_a, [0.032, 0.17, 0.48])
    q = make_profile({"model": "dipole", "preset": "skin2"})
    np.testing.assert_array_equal(q.sigma_s_prime, [1.09, 1.59, 1.79])
    np.testing.assert_array_equal(q.sigma_a, [0.013, 0.070, 0.145])


@pytest.mark.parametrize("preset", ["skin1", "skin2"])
def test_total_reflectance_closed_form_equals_integral(preset):
    p = make_profile({"model": "dipole", "preset": preset})
    np.testing.assert_allclose(p.total_reflectance_rgb, p.total_reflectance_closed_form(), rtol=1e-12)
    for c in range(3):
        assert total_2d(p, c, 2000.0) == pytest.approx(p.total_reflectance_closed_form()[c], rel=1e-6)


def test_line_spread_is_projection_of_reflectance():
    p = make_profile({"model": "dipole", "preset": "skin1"})
    for t in (0.0, 0.3, 2.0, 10.0):
        for c in range(3):
            assert p.line_spread(t)[c] == pytest.approx(projection(p, c, t, 3000.0), rel=1e-6)


def test_no_absorption_reflects_everything():
    # sigma_a = 0: alpha' = 1, R_d = 1/2 (1 + e^0) e^0 = 1 exactly; sigma_tr = 0 must not divide by zero
    p = Dipole([0.0, 0.0, 0.0], [1.0, 2.0, 0.5])
    np.testing.assert_allclose(p.total_reflectance_closed_form(), 1.0)
    np.testing.assert_allclose(p.total_reflectance_rgb, 1.0)
    r = np.array([0.0, 0.1, 10.0, 1e4])
    assert np.isfinite(p.reflectance(r)).all() and np.isfinite(p.line_spread(r)).all()
    # the K1 limit: line spread equals the projection of R
    assert p.line_spread(1.0)[0] == pytest.approx(projection(p, 0, 1.0, 1e6), rel=1e-5)


def test_diffuse_fresnel_formula():
    eta = 1.3
    assert diffuse_fresnel(eta) == pytest.approx(-1.440 / 1.69 + 0.710 / 1.3 + 0.668 + 0.0636 * 1.3)
    assert 0.4 < diffuse_fresnel(1.3) < 0.5


def test_normalized_when_no_scattering():
    p = Dipole([0.5, 0.5, 0.5], [0.0, 1.0, 1.0])  # sigma_s' = 0 in red: reflects nothing
    assert p.total_reflectance_rgb[0] == 0.0
    n = p.normalized()
    np.testing.assert_allclose(n.total_reflectance_rgb, 1.0)
    assert total_2d(n, 0, 500.0) == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("cfg, key", [
    ({"sigma_a_per_mm": [-0.1, 0.1, 0.1], "sigma_s_prime_per_mm": [1, 1, 1]}, "sigma_a_per_mm"),
    ({"sigma_a_per_mm": [0.0, 0.1, 0.1], "sigma_s_prime_per_mm": [0, 1, 1]}, "sigma_s_prime_per_mm"),
    ({"preset": "skin1", "eta": 0.5}, "eta"),
    # beyond any tissue (1e300 overflowed inside scipy: a raw ValueError)
    ({"sigma_a_per_mm": [1e300] * 3, "sigma_s_prime_per_mm": [1, 1, 1]}, r"sigma_a_per_mm: values must be <= 10000"),
    ({"sigma_a_per_mm": [0.1] * 3, "sigma_s_prime_per_mm": [1e5] * 3}, r"sigma_s_prime_per_mm: values must be <= 10000"),
    ({"preset": "skin3"}, "preset"),
])
def test_bad_parameters_name_the_key(cfg, key):
    with pytest.raises(ParameterError, match=key):
        make_profile({"model": "dipole", **cfg})
