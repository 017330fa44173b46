"""Sum of Gaussians (d'Eon and Luebke 2007): published table, integrals, zero-width terms."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.profiles import make_profile
from skinbake.profiles.deon2007 import DEON2007_VARIANCES_MM2, DEON2007_WEIGHTS_RGB, SumOfGaussians

from ._integrals import projection, total_2d


def test_published_table_weights_sum_to_one_per_channel():
    # GPU Gems 3 table 14-1: each channel's weights sum to 1 (to the printed 3 decimals)
    w = np.array(DEON2007_WEIGHTS_RGB)
    np.testing.assert_allclose(w.sum(axis=0), 1.0, atol=1.5e-3)
    np.testing.assert_allclose(np.sqrt(DEON2007_VARIANCES_MM2), [0.080, 0.220, 0.432, 0.753, 1.411, 2.722],
                               atol=1e-3)


def test_default_profile_is_the_published_fit():
    p = make_profile({})
    assert p.model == "sum_of_gaussians"
    np.testing.assert_array_equal(p.weights_rgb, DEON2007_WEIGHTS_RGB)


def test_total_reflectance_matches_2d_integral():
    p = make_profile({})
    for c in range(3):
        assert total_2d(p, c, 60.0) == pytest.approx(p.total_reflectance_rgb[c], abs=1e-9)


def test_line_spread_is_projection_of_reflectance():
    p = make_profile({})
    for t in (0.0, 0.1, 0.7, 3.0):
        for c in range(3):
            assert p.line_spread(t)[c] == pytest.approx(projection(p, c, t, 60.0), rel=1e-7, abs=1e-12)


def test_zero_variance_term_is_a_delta():
    p = SumOfGaussians([0.0, 1.0], [[0.25, 0.5, 1.0], [0.75, 0.5, 0.0]])
    np.testing.assert_allclose(p.delta_rgb, [0.25, 0.5, 1.0])
    assert np.isfinite(p.reflectance([0.0, 1.0])).all()
    np.testing.assert_allclose(p.line_spread(0.0), np.array([0.75, 0.5, 0.0]) / np.sqrt(2 * np.pi))
    np.testing.assert_allclose(p.normalized().total_reflectance_rgb, 1.0)


def test_normalized_divides_by_total():
    p = SumOfGaussians([0.1, 1.0], [[0.2, 0.1, 0.3], [0.2, 0.3, 0.1]])
    n = p.normalized()
    np.testing.assert_allclose(n.total_reflectance_rgb, 1.0)
    np.testing.assert_allclose(n.reflectance(0.5), p.reflectance(0.5) / p.total_reflectance_rgb)


@pytest.mark.parametrize("cfg, key", [
    ({"variances_mm2": [-1.0], "weights_rgb": [[1, 1, 1]]}, "variances_mm2"),
    ({"variances_mm2": [1.0], "weights_rgb": [[1, -1, 1]]}, "weights_rgb"),
    ({"variances_mm2": [1.0, 2.0], "weights_rgb": [[1, 1, 1]]}, "weights_rgb"),
    ({"preset": "nope"}, "preset"),
])
def test_bad_parameters_name_the_key(cfg, key):
    with pytest.raises(ParameterError, match=key):
        make_profile({"model": "sum_of_gaussians", **cfg})


def test_zero_total_channel_cannot_be_normalised():
    p = SumOfGaussians([1.0], [[1.0, 0.0, 1.0]])
    with pytest.raises(ParameterError, match="channel g"):
        p.normalized()
