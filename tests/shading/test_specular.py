"""Kelemen/Szirmay-Kalos skin specular (GPU Gems 3 listings 14-1, 14-2)."""

import numpy as np
import pytest
from scipy import integrate

from skinbake.shading.kelemen_szirmay_kalos import beckmann_ph, fresnel_schlick, ks_specular


@pytest.mark.parametrize("m", [0.2, 0.3, 0.5])
def test_beckmann_ph_is_normalised_to_pi_over_the_hemisphere(m):
    # Listing 14-1's P_H omits the 1/pi of the normalised Beckmann distribution: int P_H cos(a) dw = pi.
    val, _ = integrate.quad(lambda a: beckmann_ph(np.cos(a), m) * np.cos(a) * np.sin(a) * 2 * np.pi, 0, np.pi / 2,
                            limit=200)
    assert val == pytest.approx(np.pi, rel=1e-6)


def test_fresnel_limits():
    assert fresnel_schlick(1.0, 0.028) == pytest.approx(0.028)
    assert fresnel_schlick(0.0, 0.028) == pytest.approx(1.0)


def test_specular_zero_below_the_horizon_and_finite_everywhere():
    n = np.array([[0.0, 0.0, 1.0]] * 4)
    lights = np.array([[0, 0, -1.0], [1, 0, 0.0], [0.0, 0.6, 0.8], [0, 0, 1.0]])
    eye = np.array([[0, 0, 1.0], [-1, 0, 0.0], [0, -0.6, 0.8], [0, 0, -1.0]])  # last: L = -V, half vector 0
    s = ks_specular(n, lights, eye)
    assert np.isfinite(s).all()
    assert s[0] == 0 and s[1] == 0 and s[3] == 0
    assert s[2] > 0


def test_specular_peaks_at_the_mirror_direction_and_scales_with_rho_s():
    n = np.array([0.0, 0.0, 1.0])
    eye = np.array([0.0, 0.6, 0.8])
    angles = np.linspace(-0.5, 0.5, 101)
    lights = np.stack([np.zeros_like(angles), -np.sin(np.arcsin(0.6) + angles), np.cos(np.arcsin(0.6) + angles)], 1)
    s = ks_specular(np.tile(n, (101, 1)), lights, eye)
    assert abs(angles[np.argmax(s)]) < 0.06
    s2 = ks_specular(np.tile(n, (101, 1)), lights, eye, rho_s=0.36)
    np.testing.assert_allclose(s2, 2 * s, rtol=1e-12)
