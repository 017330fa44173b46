"""Transmittance from thickness (Jimenez et al. 2010) against the plane integral of the profile."""

import numpy as np
import pytest
from scipy import integrate

from skinbake.errors import ParameterError
from skinbake.shading.jimenez2010 import transmittance, translucency

V = np.array([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
W = np.array([[0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.000],
              [0.113, 0.007, 0.007], [0.358, 0.004, 0.000], [0.078, 0.000, 0.000]])


def _profile(r, c):
    return sum(w * np.exp(-r**2 / (2 * v)) / (2 * np.pi * v) for w, v in zip(W[:, c], V))


@pytest.mark.parametrize("d", [0.0, 0.3, 1.0, 3.0])
def test_matches_numerical_plane_integral(d):
    # T(d) = int_plane R(sqrt(r^2 + d^2)) dA, by adaptive quadrature (independent of the closed form).
    t = transmittance(np.array([d]), V, W)[0]
    for c in range(3):
        ref, _ = integrate.quad(lambda r: _profile(np.sqrt(r * r + d * d), c) * 2 * np.pi * r, 0, np.inf, limit=400,
                                points=None)
        assert t[c] == pytest.approx(ref, rel=1e-6, abs=1e-12)


def test_limits_and_hard_cases():
    t = transmittance(np.array([0.0, -1.0, np.nan, np.inf, 1e6]), V, W)
    np.testing.assert_allclose(t[0], W.sum(0))
    np.testing.assert_allclose(t[1], W.sum(0))  # negative thickness clamps to 0
    np.testing.assert_array_equal(t[2:], 0.0)
    d = np.linspace(0, 10, 50)
    assert (np.diff(transmittance(d, V, W), axis=0) <= 1e-15).all()  # thicker transmits less
    tt = transmittance(np.array([2.0]), V, W)[0]
    assert tt[0] > tt[1] > tt[2]  # red travels farthest in skin


def test_back_wrap_term():
    n = np.array([[0.0, 0.0, 1.0]] * 3)
    lights = np.array([[0, 0, 1.0], [0, 0, -1.0], [1, 0, 0.0]])
    t = translucency(n, lights, np.zeros(3), V, W)
    np.testing.assert_allclose(t[0], 0.0)  # light in front: sat(0.3 - 1) = 0
    np.testing.assert_allclose(t[1], W.sum(0))  # from behind: sat(0.3 + 1) = 1
    np.testing.assert_allclose(t[2], 0.3 * W.sum(0))


def test_bad_profile_is_an_error():
    with pytest.raises(ParameterError):
        transmittance(np.zeros(1), np.zeros(6), W)
