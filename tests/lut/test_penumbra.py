"""Shadow-penumbra LUT: limits, hard cases, adaptive reference."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.lut import penumbra_lut, penumbra_lut_axes, preintegrate_penumbra
from skinbake.lut.penumbra import sharpened_shadow, smoothstep_inverse
from skinbake.lut.reference import penumbra_reference
from skinbake.profiles import make_profile
from skinbake.profiles.burley2015 import NormalizedDiffusion
from skinbake.profiles.deon2007 import SumOfGaussians
from skinbake.profiles.jensen2001 import Dipole

P = np.concatenate([[0.0], np.linspace(0.01, 0.99, 21), [1.0]])
PROFILES = {
    "sum_of_gaussians": make_profile({}),
    "burley": make_profile({"model": "normalized_diffusion"}),
    "dipole_sigma_a0": Dipole([0.0, 0.0, 0.0], [1.0, 1.5, 2.0]),
    "burley_albedo0": NormalizedDiffusion([0.0] * 3, [1.0, 0.5, 0.2]),
    "dipole": make_profile({"model": "dipole", "preset": "skin1"}),
}


def test_smoothstep_inverse_round_trip():
    q = smoothstep_inverse(P)
    np.testing.assert_allclose(3 * q**2 - 2 * q**3, P, atol=1e-14)
    assert q[0] == pytest.approx(0.0) and q[-1] == pytest.approx(1.0)


@pytest.mark.parametrize("sharpening", [1.0, 10.0])
def test_zero_width_profile_gives_the_sharpened_shadow(sharpening):
    p = SumOfGaussians([0.0], [[1.0, 1.0, 1.0]])
    d = preintegrate_penumbra(p, P, [0.5, 8.0, 100.0], sharpening=sharpening)
    expect = sharpened_shadow(sharpening * (smoothstep_inverse(P) - 0.5) + 0.5)
    np.testing.assert_allclose(d, np.broadcast_to(expect[None, :, None], d.shape), atol=1e-14)
    if sharpening == 1.0:
        np.testing.assert_allclose(d[0, :, 0], P, atol=1e-14)


def test_wide_penumbra_hardly_scatters():
    d = preintegrate_penumbra(PROFILES["sum_of_gaussians"], P, [1e4], sharpening=1.0)
    np.testing.assert_allclose(d[0], np.repeat(P[:, None], 3, axis=1), atol=1e-4)


@pytest.mark.parametrize("name", list(PROFILES))
def test_bounded_finite_and_monotone(name):
    d = preintegrate_penumbra(PROFILES[name], P, [0.1, 8.0, 100.0])
    assert np.isfinite(d).all() and (d >= 0).all() and (d <= 1).all()
    assert (np.diff(d, axis=1) >= -1e-12).all()


def test_scattering_softens_a_sharp_shadow_most_in_red():
    d = preintegrate_penumbra(PROFILES["sum_of_gaussians"], [0.02], [8.0], sharpening=10.0)[0, 0]
    assert d[0] > d[1] > d[2] > 0


@pytest.mark.parametrize("name", ["sum_of_gaussians", "burley"])
def test_default_quality_against_adaptive_reference(name):
    p, w = penumbra_lut_axes((32, 32))
    rows = [0, 15, 31]
    ref = penumbra_reference(PROFILES[name], p, w[rows], sharpening=10.0)
    d = preintegrate_penumbra(PROFILES[name], p, w[rows], sharpening=10.0)
    assert np.abs(d - ref).max() < 1e-4


def test_axes():
    p, w = penumbra_lut_axes((4, 2), (10.0, 20.0), "width")
    np.testing.assert_allclose(p, [0.125, 0.375, 0.625, 0.875])
    np.testing.assert_allclose(w, [17.5, 12.5])
    _, w = penumbra_lut_axes((4, 2), (10.0, 20.0))
    np.testing.assert_allclose(1 / w, [1 / 20 + 0.75 * (1 / 10 - 1 / 20), 1 / 20 + 0.25 * (1 / 10 - 1 / 20)])
    lut = penumbra_lut(PROFILES["sum_of_gaussians"], (8, 4))
    assert lut.shape == (4, 8, 3) and lut.dtype == np.float32


@pytest.mark.parametrize("kwargs, key", [
    ({"size": (0, 4)}, "size"),
    ({"width_range_mm": (0.0, 10.0)}, "width_range_mm"),
    ({"width_range_mm": (10.0, 10.0)}, "empty range"),
    ({"sharpening": 0.5}, "sharpening"),
    ({"sharpening": 1001.0}, r"sharpening: expected a number in \[1, 1000\]"),  # cancellation: wrong LUTs
    ({"v_axis": "log"}, "v_axis"),
])
def test_bad_parameters(kwargs, key):
    with pytest.raises(ParameterError, match=key):
        penumbra_lut(PROFILES["sum_of_gaussians"], **kwargs)


@pytest.mark.parametrize("name", ["sum_of_gaussians", "burley"])
def test_the_largest_sharpening_is_as_accurate_as_the_default(name):
    """At MAX_SHARPENING the moment form's cancellation (~ eps (k / 2)^3) stays far below the
    quadrature error; at 1e6 it gave 1.0 for shadowed texels."""
    from skinbake.lut.penumbra import MAX_SHARPENING

    p, w = penumbra_lut_axes((32, 32))
    rows = [0, 15, 31]
    ref = penumbra_reference(PROFILES[name], p, w[rows], sharpening=MAX_SHARPENING)
    d = preintegrate_penumbra(PROFILES[name], p, w[rows], sharpening=MAX_SHARPENING)
    assert np.abs(d - ref).max() < 1e-4


@pytest.mark.parametrize("name", ["sum_of_gaussians", "burley", "dipole"])
def test_the_lut_gives_exactly_0_and_1_at_the_shadow_values_0_and_1(name):
    """A texel outside any penumbra reads the shadow value 0 or 1: the LUT must give exactly 0 and 1 there
    (the integral leaked the profile's tail: 0.057 / 0.943 in red at 8 mm for Burley, a tester's brute force).
    The map is affine per row and channel, so the LUT stays non-decreasing and between the two ends."""
    from skinbake.lut.penumbra import exact_ends_map

    p, w = penumbra_lut_axes((16, 8))
    raw = preintegrate_penumbra(PROFILES[name], [0.0, 1.0], w)
    leak = np.abs(raw[:, 0] - 0.0).max() + np.abs(raw[:, 1] - 1.0).max()
    assert leak > (1e-3 if name == "sum_of_gaussians" else 5e-2)  # the case the map is for (red, 8 mm)
    ends = exact_ends_map(raw, raw[:, :1], raw[:, 1:])
    np.testing.assert_allclose(ends[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(ends[:, 1], 1.0, atol=1e-12)
    lut = penumbra_lut(PROFILES[name], (16, 8))
    assert (np.diff(lut, axis=1) >= 0).all() and lut.min() >= 0 and lut.max() <= 1
    # a shadow value of 0 or 1 reads the end columns (clamp addressing): exactly 0 and 1 there
    assert (lut[:, 0] == 0).all() and (lut[:, -1] == 1).all()
    lut = lut[:, 1:-1]  # (the texel centres in between: the mapped integral)
    p_all, p = p, p[1:-1]
    # independent: the map of the brute-force integral at the texel centres
    ref = penumbra_reference(PROFILES[name], p, w, sharpening=10.0)
    ref_ends = penumbra_reference(PROFILES[name], [0.0, 1.0], w, sharpening=10.0)
    want = (ref - ref_ends[:, :1]) / (ref_ends[:, 1:] - ref_ends[:, :1])
    np.testing.assert_allclose(lut, want, atol=2e-4)  # (the default level: 3e-5 to 8e-5 measured)
    raw_lut = penumbra_lut(PROFILES[name], (16, 8), exact_ends=False)
    np.testing.assert_allclose(raw_lut, preintegrate_penumbra(PROFILES[name], p_all, w).astype(np.float32))


def test_exact_ends_is_the_identity_for_a_zero_width_profile():
    from skinbake.lut.penumbra import sharpened_shadow, smoothstep_inverse
    from skinbake.profiles import make_profile

    delta = make_profile({"model": "sum_of_gaussians", "variances_mm2": [0.0], "weights_rgb": [[1.0, 1.0, 1.0]]})
    p, w = penumbra_lut_axes((16, 4))
    want = sharpened_shadow(10.0 * (smoothstep_inverse(p) - 0.5) + 0.5)
    np.testing.assert_allclose(penumbra_lut(delta, (16, 4))[..., 0], np.broadcast_to(want, (4, 16)), atol=1e-6)
