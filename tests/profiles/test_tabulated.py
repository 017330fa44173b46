"""Tabulated profile: exact integrals of the piecewise-linear interpolant."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.profiles import make_profile
from skinbake.profiles.tabulated import Tabulated

from ._integrals import projection, total_2d


def _sampled_gaussians():
    sog = make_profile({})
    r = np.linspace(0.0, 20.0, 2001)
    return sog, Tabulated(r, sog.reflectance(r))


def test_total_matches_the_sampled_profile():
    sog, tab = _sampled_gaussians()
    np.testing.assert_allclose(tab.total_reflectance_rgb, sog.total_reflectance_rgb, atol=2e-3)  # interpolation error of the 0.08 mm term
    for c in range(3):
        assert total_2d(tab, c, 20.0) == pytest.approx(tab.total_reflectance_rgb[c], rel=1e-6)


def test_line_spread_closed_form_and_interpolation():
    sog, tab = _sampled_gaussians()
    t = np.array([0.0, 0.05, 0.4, 2.5, 15.0])
    exact = tab.line_spread_exact(t)
    for i, ti in enumerate(t):
        for c in range(3):
            assert exact[i, c] == pytest.approx(projection(tab, c, ti, 20.0), rel=1e-6, abs=1e-10)
    np.testing.assert_allclose(tab.line_spread(t), exact, rtol=1e-3, atol=1e-4 * exact.max())
    np.testing.assert_allclose(exact, sog.line_spread(t), rtol=2e-3, atol=1e-5)
    assert (tab.line_spread([20.0, 25.0]) == 0).all()


def test_config_and_errors():
    p = make_profile({"model": "tabulated", "radius_mm": [0, 1, 2], "reflectance_rgb": [[1, 1, 1], [0.5, 0.4, 0.3],
                                                                                          [0, 0, 0]]})
    assert p.model == "tabulated"
    with pytest.raises(ParameterError, match="radius_mm"):
        make_profile({"model": "tabulated", "radius_mm": [0, 2, 1], "reflectance_rgb": [[1, 1, 1]] * 3})
    with pytest.raises(ParameterError, match="radius_mm"):
        make_profile({"model": "tabulated", "radius_mm": [-1, 2], "reflectance_rgb": [[1, 1, 1]] * 2})
    with pytest.raises(ParameterError, match="reflectance_rgb"):
        make_profile({"model": "tabulated", "radius_mm": [0, 1], "reflectance_rgb": [[1, 1, 1]] * 3})
    with pytest.raises(ParameterError, match="reflectance_rgb"):
        make_profile({"model": "tabulated", "radius_mm": [0, 1]})
    with pytest.raises(ParameterError, match="channel r"):
        Tabulated([0, 1], [[0, 1, 1], [0, 1, 1]]).normalized()
