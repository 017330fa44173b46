"""Curvature LUT (Penner and Borshukov 2011): limits, hard cases, independent references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from skinbake.errors import ParameterError
from skinbake.lut import curvature_lut, curvature_lut_axes, preintegrate_ring
from skinbake.lut.reference import ring_midpoint_numpy, ring_reference
from skinbake.profiles import make_profile
from skinbake.profiles.burley2015 import NormalizedDiffusion
from skinbake.profiles.deon2007 import SumOfGaussians
from skinbake.profiles.jensen2001 import Dipole

NL = np.sort(np.concatenate([[-1.0], np.linspace(-0.99, 0.99, 23), [0.0, 1.0]]))
PROFILES = {
    "sum_of_gaussians": make_profile({}),
    "burley": make_profile({"model": "normalized_diffusion"}),
    "dipole": make_profile({"model": "dipole", "preset": "skin2"}),
    "burley_albedo0": NormalizedDiffusion([0.0] * 3, [1.0, 0.5, 0.2]),
    "burley_albedo1": NormalizedDiffusion([1.0] * 3, [1.0, 0.5, 0.2]),
    "dipole_sigma_a0": Dipole([0.0, 0.0, 0.0], [1.0, 1.5, 2.0]),
    "very_wide": SumOfGaussians([1e4], [[1.0, 1.0, 1.0]]),
}
LAMBERT_TOL = 1e-4


def test_axes_are_texel_centres_row_zero_top():
    nl, k = curvature_lut_axes((4, 2), (0.0, 1.0))
    np.testing.assert_allclose(nl, [-0.75, -0.25, 0.25, 0.75])
    np.testing.assert_allclose(k, [0.75, 0.25])  # v = 1 - (y + 0.5) / H


def test_curvature_zero_is_lambert_exactly():
    d = preintegrate_ring(PROFILES["sum_of_gaussians"], NL, [0.0])
    np.testing.assert_array_equal(d[0], np.repeat(np.maximum(NL, 0)[:, None], 3, axis=1))


@pytest.mark.parametrize("name", [n for n in PROFILES if n != "very_wide"])
def test_tiny_curvature_approaches_lambert(name):
    d = preintegrate_ring(PROFILES[name], NL, [1e-6])
    np.testing.assert_allclose(d[0], np.repeat(np.maximum(NL, 0)[:, None], 3, axis=1), atol=LAMBERT_TOL)


@pytest.mark.parametrize("profile", [SumOfGaussians([0.0], [[1.0, 1.0, 1.0]]),
                                     NormalizedDiffusion([0.5] * 3, [0.0] * 3)], ids=["sog", "burley"])
def test_zero_width_profile_is_lambert(profile):
    d = preintegrate_ring(profile, NL, [0.0, 0.01, 1.0, 100.0])
    np.testing.assert_allclose(d, np.broadcast_to(np.maximum(NL, 0)[None, :, None], d.shape), atol=1e-15)


@pytest.mark.parametrize("name", list(PROFILES))
def test_bounded_finite_and_monotone_in_nl(name):
    d = preintegrate_ring(PROFILES[name], NL, [0.0, 0.01, 0.3, 1.0, 10.0, 1000.0])
    assert np.isfinite(d).all()
    assert (d >= 0).all() and (d <= 1).all()
    assert (np.diff(d, axis=1) >= -1e-9).all()


def test_very_high_curvature_averages_the_ring():
    # r far below the profile width: the weight is flat around the ring, D -> mean of sat(cos) = 1/pi
    for name in ("sum_of_gaussians", "very_wide"):
        d = preintegrate_ring(PROFILES[name], NL, [1e4])
        np.testing.assert_allclose(d[0], 1.0 / np.pi, atol=1e-3)
    d = preintegrate_ring(PROFILES["very_wide"], NL, [5.0])  # r = 0.2 mm, sigma = 100 mm
    np.testing.assert_allclose(d[0], 1.0 / np.pi, atol=1e-3)


def test_scale_of_the_profile_does_not_matter():
    p = PROFILES["sum_of_gaussians"]
    scaled = SumOfGaussians(p.variances_mm2, 0.37 * p.weights_rgb)
    k = [0.05, 0.5]
    np.testing.assert_allclose(preintegrate_ring(scaled, NL, k), preintegrate_ring(p, NL, k), atol=1e-14)


def _penner_single_gaussian(variance_mm2: float, nl: float, kappa: float) -> float:
    """Penner's ring integral written out for one Gaussian with its 1D (line-spread) normalisation:
    w(x) = exp(-(2 r sin(x/2))^2 / 2v), independent of skinbake's profile code."""
    r = 1.0 / kappa
    theta = np.arccos(nl)
    w = lambda x: np.exp(-(2 * r * np.sin(x / 2)) ** 2 / (2 * variance_mm2))  # noqa: E731
    kinks = sorted({np.pi / 2 - theta, -np.pi / 2 - theta, 3 * np.pi / 2 - theta} & set(
        v for v in (np.pi / 2 - theta, -np.pi / 2 - theta, 3 * np.pi / 2 - theta) if -np.pi < v < np.pi))
    pts = kinks + [0.0]
    num = integrate.quad(lambda x: max(np.cos(theta + x), 0.0) * w(x), -np.pi, np.pi, points=pts, limit=400,
                         epsabs=1e-14, epsrel=1e-12)[0]
    den = integrate.quad(w, -np.pi, np.pi, points=[0.0], limit=400, epsabs=1e-14, epsrel=1e-12)[0]
    return num / den


@pytest.mark.parametrize("variance", [0.0484, 1.99])
@pytest.mark.parametrize("kappa", [0.02, 0.4, 3.0])
def test_single_gaussian_matches_the_written_out_ring_integral(variance, kappa):
    p = SumOfGaussians([variance], [[1.0, 1.0, 1.0]])
    nl = np.array([-0.9, -0.3, 0.0, 0.2, 0.7, 1.0])
    expect = [_penner_single_gaussian(variance, v, kappa) for v in nl]
    np.testing.assert_allclose(preintegrate_ring(p, nl, [kappa])[0, :, 0], expect, atol=1e-5)
    np.testing.assert_allclose(preintegrate_ring(p, nl, [kappa], quality="reference")[0, :, 0], expect, atol=1e-9)


def test_normalisation_is_line_spread_not_2d_slice():
    # Two Gaussians: the LUT must weight each by w_i / sqrt(2 pi v_i) on the ring (its line spread),
    # not by w_i / (2 pi v_i) (the 2D profile sampled on the ring). Compare with both written out.
    v = np.array([0.0484, 1.99])
    wts = np.array([0.5, 0.5])
    p = SumOfGaussians(v, np.repeat(wts[:, None], 3, axis=1))
    nl, kappa = 0.0, 0.5
    d = preintegrate_ring(p, [nl], [kappa], quality="reference")[0, 0, 0]
    r = 1 / kappa

    def ring(coef):
        w = lambda x: sum(c * np.exp(-(2 * r * np.sin(x / 2)) ** 2 / (2 * vi)) for c, vi in zip(coef, v))  # noqa
        num = integrate.quad(lambda x: max(np.cos(np.pi / 2 + x), 0.0) * w(x), -np.pi, np.pi,
                             points=[-np.pi / 2, 0.0], limit=400)[0]
        return num / integrate.quad(w, -np.pi, np.pi, points=[0.0], limit=400)[0]

    line_spread = ring(wts / np.sqrt(2 * np.pi * v))
    slice_2d = ring(wts / (2 * np.pi * v))
    assert d == pytest.approx(line_spread, abs=1e-7)
    assert abs(line_spread - slice_2d) > 1e-2


@pytest.mark.parametrize("name", ["sum_of_gaussians", "burley", "dipole"])
def test_default_quality_against_adaptive_reference(name):
    nl, k = curvature_lut_axes((48, 48))
    rows = [0, 9, 23, 40, 47]
    ref = ring_reference(PROFILES[name], nl, k[rows])
    d = preintegrate_ring(PROFILES[name], nl, k[rows])
    assert np.abs(d - ref).max() < 1e-5


def test_low_curvature_agrees_with_faceworks_generator_form():
    # FaceWorks: 1D Gaussians, arc length clipped to +-10 mm, no ring denominator. At r = 100 mm its
    # weight integrates to ~1, so it must agree with the ring-normalised LUT.
    p = PROFILES["sum_of_gaussians"]
    nl = np.linspace(-1, 1, 33)
    ours = preintegrate_ring(p, nl, [0.01])[0]
    fw = ring_midpoint_numpy(p, nl, [0.01], samples=40000, clip_mm=10.0)[0]
    np.testing.assert_allclose(ours, fw, atol=2e-4)


def test_curvature_lut_image():
    lut = curvature_lut(PROFILES["sum_of_gaussians"], (16, 8), (0.0, 1.0))
    assert lut.shape == (8, 16, 3) and lut.dtype == np.float32
    # bottom row is the lowest curvature: closest to Lambert
    lam = np.maximum(curvature_lut_axes((16, 8))[0], 0)
    assert np.abs(lut[-1] - lam[:, None]).max() < np.abs(lut[0] - lam[:, None]).max()
    # red scatters furthest: more light past the terminator
    assert (lut[0, 7, 0] > lut[0, 7, 1]) and (lut[0, 7, 1] > lut[0, 7, 2])


@pytest.mark.parametrize("kwargs, key", [
    ({"size": (0, 16)}, "size"),
    ({"size": (16, -1)}, "size"),
    ({"curvature_range_per_mm": (0.5, 0.5)}, "empty range"),
    ({"curvature_range_per_mm": (0.5, 0.1)}, "empty range"),
    ({"curvature_range_per_mm": (-0.1, 1.0)}, "curvature_range_per_mm"),
    ({"curvature_range_per_mm": (0.0, float("inf"))}, "finite"),
    ({"quality": "ultra"}, "valid: default, draft, high, reference"),
])
def test_bad_parameters(kwargs, key):
    with pytest.raises(ParameterError, match=key):
        curvature_lut(PROFILES["sum_of_gaussians"], **kwargs)


def test_bad_axes_values():
    p = PROFILES["sum_of_gaussians"]
    with pytest.raises(ParameterError, match="nl"):
        preintegrate_ring(p, [1.5], [0.1])
    with pytest.raises(ParameterError, match="curvature_per_mm"):
        preintegrate_ring(p, [0.5], [-0.1])
    with pytest.raises(ParameterError, match="curvature_per_mm"):
        preintegrate_ring(p, [0.5], [np.nan])


@pytest.mark.parametrize("name", ["sum_of_gaussians", "burley", "dipole_sigma_a0", "burley_albedo1"])
def test_radius_one_micron_against_reference(name):
    # r = 1e-3 mm, far below every profile's width (Burley's log singularity included)
    nl = np.linspace(-1, 1, 9)
    d = preintegrate_ring(PROFILES[name], nl, [1e3])
    assert np.abs(d - ring_reference(PROFILES[name], nl, [1e3])).max() < 1e-5
