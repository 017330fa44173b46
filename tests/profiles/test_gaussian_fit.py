"""Sum-of-Gaussians NNLS fit: published weights back, exact recoveries, reported error."""

from __future__ import annotations

import numpy as np

from skinbake.profiles import fit_sum_of_gaussians, make_profile
from skinbake.profiles.deon2007 import DEON2007_VARIANCES_MM2, DEON2007_WEIGHTS_RGB, SumOfGaussians


def test_fit_of_published_profile_returns_published_weights_to_three_decimals():
    fit = fit_sum_of_gaussians(make_profile({}))
    np.testing.assert_array_equal(np.round(fit.weights_rgb, 3), np.array(DEON2007_WEIGHTS_RGB))
    np.testing.assert_allclose(fit.weights_rgb, DEON2007_WEIGHTS_RGB, atol=1e-6)
    assert (fit.relative_error_rgb < 1e-6).all()
    np.testing.assert_allclose(fit.variances_mm2[:, 0], DEON2007_VARIANCES_MM2)
    assert (np.diff(fit.variances_mm2, axis=0) > 0).all()


def test_fit_weights_of_a_normalised_profile_sum_to_about_one():
    p = make_profile({"model": "dipole", "preset": "skin1"}).normalized()
    fit = fit_sum_of_gaussians(p)
    assert (fit.weights_rgb >= 0).all()
    np.testing.assert_allclose(fit.weights_rgb.sum(axis=0), 1.0, atol=0.1)
    assert (fit.relative_error_rgb < 0.1).all()


def test_burley_fit_error_is_reported():
    fit = fit_sum_of_gaussians(make_profile({"model": "normalized_diffusion"}).normalized())
    assert np.isfinite(fit.relative_error_rgb).all()
    assert ((fit.relative_error_rgb > 1e-3) & (fit.relative_error_rgb < 1.0)).all()


def test_free_variances_recover_a_two_gaussian_profile():
    truth = SumOfGaussians([0.03, 0.9], [[0.3, 0.6, 0.8], [0.7, 0.4, 0.2]])
    fit = fit_sum_of_gaussians(truth, [0.01, 2.0], free_variances=True)
    np.testing.assert_allclose(fit.variances_mm2[:, 0], [0.03, 0.9], rtol=1e-4)
    np.testing.assert_allclose(fit.weights_rgb, truth.weights_rgb, atol=1e-4)
    fixed = fit_sum_of_gaussians(truth, [0.01, 2.0])
    assert (fixed.relative_error_rgb > fit.relative_error_rgb).all()


def test_free_variances_improve_burley():
    p = make_profile({"model": "normalized_diffusion"}).normalized()
    fixed = fit_sum_of_gaussians(p)
    free = fit_sum_of_gaussians(p, free_variances=True)
    assert free.relative_error_rgb.sum() < fixed.relative_error_rgb.sum()


def test_delta_goes_to_the_narrowest_gaussian():
    p = SumOfGaussians([0.0, 0.567], [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    fit = fit_sum_of_gaussians(p)
    np.testing.assert_allclose(fit.weights_rgb[0], 0.5, atol=1e-6)
    np.testing.assert_allclose(fit.weights_rgb[3], 0.5, atol=1e-6)


def test_n_gaussians_must_be_a_positive_integer():
    import pytest

    from skinbake.errors import ParameterError

    p = make_profile({"model": "normalized_diffusion"}).normalized()
    for bad in (3.5, 0, -2, True, "4", None):
        with pytest.raises(ParameterError, match=r"n_gaussians: expected an integer >= 1, got"):
            fit_sum_of_gaussians(p, free_variances=True, n_gaussians=bad)
    # a NumPy integer is an integer: the fit has that many Gaussians
    fit = fit_sum_of_gaussians(p, free_variances=True, n_gaussians=np.int64(4))
    assert fit.variances_mm2.shape[0] == 4 and fit.weights_rgb.shape == (4, 3)
