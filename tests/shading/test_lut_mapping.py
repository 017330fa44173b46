"""The curvature/N.L -> LUT coordinate mapping against the LUT contract (contracts.md)."""

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.shading.expressions import evaluate
from skinbake.shading.lut_mapping import LutMapping, lut_coordinates

MAPPING = LutMapping((0.01, 1.0))


def test_texel_centres_map_to_their_own_coordinates():
    # Contract: column x holds N.L = 2 (x + 0.5) / W - 1; row y holds k = lo + v (hi - lo), v = 1 - (y + 0.5) / H.
    w, h = 256, 128
    lo, hi = 0.01, 1.0
    x = np.arange(w)
    y = np.arange(h)
    u_centre = (x + 0.5) / w
    v_centre = 1.0 - (y + 0.5) / h
    u, _ = lut_coordinates(2 * u_centre - 1, 0.5, MAPPING)
    _, v = lut_coordinates(0.0, lo + v_centre * (hi - lo), MAPPING)
    np.testing.assert_allclose(u, u_centre, rtol=0, atol=1e-15)
    np.testing.assert_allclose(v, v_centre, rtol=0, atol=1e-14)


def test_values_outside_the_tabulated_range_clamp_to_the_edges():
    u, v = lut_coordinates(np.array([-3.0, -1.0, 1.0, 7.0]), np.array([0.0, 0.01, 1.0, 50.0]), MAPPING)
    np.testing.assert_array_equal(u, [0.0, 0.0, 1.0, 1.0])
    np.testing.assert_array_equal(v, [0.0, 0.0, 1.0, 1.0])


def test_non_finite_inputs_give_finite_coordinates():
    u, v = lut_coordinates(np.array([np.nan, np.inf, -np.inf]), np.array([np.nan, np.inf, -np.inf]), MAPPING)
    assert np.isfinite(u).all() and np.isfinite(v).all()
    assert ((u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)).all()


def test_broadcasting_and_shapes():
    u, v = lut_coordinates(np.zeros((4, 5)), np.full((1, 5), 0.2), MAPPING)
    assert u.shape == v.shape == (4, 5)


@pytest.mark.parametrize("bad", [(1.0, 0.5), (0.5, 0.5), (-0.1, 1.0), (0.0, np.inf)])
def test_bad_ranges_are_parameter_errors(bad):
    with pytest.raises(ParameterError, match="curvature_range_per_mm"):
        LutMapping(bad)


@pytest.mark.parametrize("expr", ["__import__('os')", "a.b", "a ** 2", "[1, 2]", "max(1, 2)", "a if a else 1"])
def test_expression_evaluator_accepts_only_the_shared_subset(expr):
    with pytest.raises(ParameterError):
        evaluate(expr, {"a": 1.0})


def test_expression_evaluator_arithmetic():
    assert evaluate("clamp(-(a - 3.0) * 2.0 / 4.0, 0.0, 1.0)", {"a": 2.0}) == 0.5
