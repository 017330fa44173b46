"""Recombination of the blurred maps (GPU Gems 3 eq. 14-3)."""

import numpy as np
import pytest
from scipy import ndimage

from skinbake.errors import ParameterError
from skinbake.shading.texture_space import normalized_weights, recombine_blurs

DEON_V = np.array([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
DEON_W = np.array([[0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.000],
                   [0.113, 0.007, 0.007], [0.358, 0.004, 0.000], [0.078, 0.000, 0.000]])


def test_weights_of_the_published_table_already_sum_to_one():
    np.testing.assert_allclose(normalized_weights(DEON_W), DEON_W, atol=2e-3)
    np.testing.assert_allclose(normalized_weights(DEON_W).sum(0), 1.0, atol=1e-12)


def test_zero_channel_puts_weight_on_the_narrowest_map():
    w = normalized_weights(np.array([[0, 1, np.nan], [0, 1, 0]]))
    np.testing.assert_allclose(w, [[1, 0.5, 1], [0, 0.5, 0]])


def test_uniform_map_is_preserved():
    blurs = [np.full((8, 8, 3), 0.4)] * 6
    np.testing.assert_allclose(recombine_blurs(blurs, normalized_weights(DEON_W * 3.0)), 0.4, atol=1e-12)


def test_recombined_impulse_reproduces_the_profile():
    # An impulse blurred by each Gaussian and recombined must equal R(r) = sum w_i G(v_i, r) sampled on the grid
    # (REFERENCE.md 1.1). 0.05 mm texels, 21 mm wide, so the widest Gaussian (sigma 2.72 mm) fits.
    texel = 0.05
    n = 421
    img = np.zeros((n, n))
    img[n // 2, n // 2] = 1.0 / texel**2  # unit energy
    blurs = [np.repeat(ndimage.gaussian_filter(img, np.sqrt(v) / texel, mode="constant", truncate=6)[..., None],
                       3, axis=2) for v in DEON_V[1:]]
    blurs.insert(0, np.repeat(ndimage.gaussian_filter(img, np.sqrt(DEON_V[0]) / texel, truncate=6)[..., None], 3, 2))
    out = recombine_blurs(blurs, DEON_W)
    r = np.abs(np.arange(n) - n // 2) * texel
    profile = sum(w * np.exp(-r[:, None] ** 2 / (2 * v)) / (2 * np.pi * v) for w, v in zip(DEON_W, DEON_V))
    row = out[n // 2]
    sel = r > 0.3  # beyond 3 texels, where grid sampling of the narrow terms is accurate
    np.testing.assert_allclose(row[sel], profile[sel], rtol=0.02, atol=1e-4)


def test_shape_mismatches_are_errors():
    with pytest.raises(ParameterError):
        recombine_blurs([np.zeros((4, 4, 3))] * 2, DEON_W)
    with pytest.raises(ParameterError):
        recombine_blurs([np.zeros((4, 4, 3)), np.zeros((5, 4, 3))], DEON_W[:2])
