"""Normalised diffusion (Christensen and Burley 2015): closed forms and hard cases."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from skinbake.errors import ParameterError
from skinbake.profiles import make_profile
from skinbake.profiles.burley2015 import NormalizedDiffusion, S_FITS

from ._integrals import projection, total_2d


def test_s_fits_at_published_formulas():
    # values of the three fits computed by hand from the memo's formulas
    a = np.array([0.0, 0.33, 0.8, 1.0])
    np.testing.assert_allclose(S_FITS["perpendicular_mfp"](a), [1.85 + 7 * 0.8**3, 1.52 + 7 * 0.47**3, 1.05,
                                                                0.85 + 7 * 0.2**3])
    np.testing.assert_allclose(S_FITS["diffuse_transmission_mfp"](a), [1.9 + 3.5 * 0.64, 1.57 + 3.5 * 0.47**2, 1.1,
                                                                       0.9 + 3.5 * 0.04])
    np.testing.assert_allclose(S_FITS["searchlight_dmfp"](a), [3.5 + 100 * 0.33**4, 3.5, 3.5 + 100 * 0.47**4,
                                                               3.5 + 100 * 0.67**4])


@pytest.mark.parametrize("fit", list(S_FITS))
def test_total_reflectance_is_albedo(fit):
    p = NormalizedDiffusion([0.8, 0.5, 0.2], [1.0, 0.5, 0.25], fit)
    for c in range(3):
        assert total_2d(p, c, 400.0) == pytest.approx(p.albedo[c], rel=1e-7)
    np.testing.assert_allclose(p.total_reflectance_rgb, p.albedo)


def test_radial_cdf_matches_integral():
    p = NormalizedDiffusion([0.6, 0.6, 0.6], [1.0, 2.0, 3.0])
    for r in (0.1, 1.0, 5.0):
        num = [integrate.quad(lambda x: 2 * np.pi * x * p.reflectance(x)[c], 0, r, limit=400)[0] / p.albedo[c]
               for c in range(3)]
        np.testing.assert_allclose(p.radial_cdf(r), num, rtol=1e-7)


def test_line_spread_is_projection_of_reflectance():
    p = NormalizedDiffusion([0.7, 0.4, 0.2], [1.5, 0.8, 0.3])
    for t in (0.05, 0.5, 2.0):
        for c in range(3):
            assert p.line_spread(t)[c] == pytest.approx(projection(p, c, t, 400.0), rel=1e-6)
    # and integrates to A over the line
    for c in range(3):
        val = 2 * integrate.quad(lambda t: p.line_spread(t)[c], 0, 400, points=[1e-6, 1e-3, 1, 10], limit=400)[0]
        assert val == pytest.approx(p.albedo[c], rel=1e-6)


@pytest.mark.parametrize("albedo", [0.0, 1.0])
def test_albedo_zero_and_one_are_finite_and_normalisable(albedo):
    p = NormalizedDiffusion([albedo] * 3, [1.0] * 3)
    r = np.array([0.0, 1e-9, 0.5, 50.0])
    assert np.isfinite(p.reflectance(r)).all() and np.isfinite(p.line_spread(r)).all()
    np.testing.assert_allclose(p.total_reflectance_rgb, albedo)
    n = p.normalized()
    np.testing.assert_allclose(n.total_reflectance_rgb, 1.0)
    assert total_2d(n, 0, 800.0) == pytest.approx(1.0, rel=1e-6)


def test_zero_length_is_a_delta():
    p = NormalizedDiffusion([0.5, 0.5, 0.5], [0.0, 1.0, 0.0])
    np.testing.assert_allclose(p.delta_rgb, [0.5, 0.0, 0.5])
    assert np.all(p.reflectance([0.0, 1.0])[:, [0, 2]] == 0)
    assert np.isfinite(p.line_spread([0.0, 1.0])).all()


def test_skin_presets_derive_from_the_dipole():
    p = make_profile({"model": "normalized_diffusion", "preset": "skin1"})
    d = make_profile({"model": "dipole", "preset": "skin1"})
    np.testing.assert_allclose(p.albedo, d.total_reflectance_rgb)
    np.testing.assert_allclose(p.length_mm, 1 / d.sigma_tr)
    assert (np.diff(p.length_mm) < 0).all()  # red scatters furthest


@pytest.mark.parametrize("cfg, key", [
    ({"albedo_rgb": [1.2, 0.5, 0.5], "length_mm_rgb": [1, 1, 1]}, "albedo_rgb"),
    ({"albedo_rgb": [0.5, 0.5, 0.5], "length_mm_rgb": [-1, 1, 1]}, "length_mm_rgb"),
    ({"albedo_rgb": [0.5, 0.5], "length_mm_rgb": [1, 1, 1]}, "albedo_rgb"),
    ({"preset": "skin1", "s_fit": "magic"}, "s_fit"),
    ({"preset": "skin9"}, "preset"),
])
def test_bad_parameters_name_the_key(cfg, key):
    with pytest.raises(ParameterError, match=key):
        make_profile({"model": "normalized_diffusion", **cfg})


def test_a_vanishing_length_is_a_delta_and_fits():
    """length 1e-300 mm: the scales underflowed and the fit's octave count overflowed (exit 3)."""
    from skinbake.profiles import fit_for_config

    p = NormalizedDiffusion([0.5] * 3, [1e-300, 1.0, 1.0])
    assert p.delta_rgb[0] == pytest.approx(0.5) and p.delta_rgb[1] == 0.0
    lo, hi = p.scales_mm()
    assert 0.0 < lo < hi and np.isfinite(hi / lo)
    fit = fit_for_config(p)
    assert np.isfinite(fit.weights_rgb).all()
    # the delta channel is all in the narrowest Gaussian (variance 0.0064 mm^2, the closest to 0)
    assert fit.weights_rgb[0, 0] == pytest.approx(fit.weights_rgb[:, 0].sum(), rel=1e-6)
