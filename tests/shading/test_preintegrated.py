"""LUT sampling: bilinear at the contract's coordinates, storage decoding, and the ring-integral limits."""

import numpy as np

from skinbake.preview.synthetic import ring_integral_lut
from skinbake.shading.lut_mapping import LutMapping
from skinbake.shading.preintegrated import decode_lut_value, preintegrated_diffuse

MAPPING = LutMapping((0.02, 0.5))


def _affine_lut(w, h, lo, hi):
    """A LUT whose channels hold N.L, curvature and a mix, at texel centres (affine, so bilinear is exact)."""
    ndl = 2 * (np.arange(w) + 0.5) / w - 1
    k = lo + (1 - (np.arange(h) + 0.5) / h) * (hi - lo)
    nn, kk = np.meshgrid(ndl, k)
    return np.stack([nn, kk, 0.3 * nn + 2 * kk], axis=-1)


def test_sampling_returns_the_tabulated_function_between_texel_centres():
    w, h = 32, 16
    lut = _affine_lut(w, h, 0.02, 0.5)
    rng = np.random.default_rng(1)
    # stay inside the texel-centre hull, where clamp-to-edge does not apply
    ndl = rng.uniform(-1 + 1 / w, 1 - 1 / w, 500)
    k = rng.uniform(0.02 + 0.48 / (2 * h), 0.5 - 0.48 / (2 * h), 500)
    d = preintegrated_diffuse(lut, ndl, k, MAPPING)
    # the result is clipped at 0 (a LUT value is a non-negative irradiance factor)
    np.testing.assert_allclose(d, np.clip(np.stack([ndl, k, 0.3 * ndl + 2 * k], 1), 0, None), atol=1e-12)
    assert d.shape == (500, 3)


def test_per_channel_n_dot_l_reads_each_channel_at_its_own_column():
    lut = _affine_lut(64, 8, 0.02, 0.5)
    ndl = np.array([[0.1, 0.5, 0.9]])
    d = preintegrated_diffuse(lut, ndl, np.array([0.2]), MAPPING)
    np.testing.assert_allclose(d[0, 0], 0.1, atol=1e-12)  # channel 0 holds N.L
    np.testing.assert_allclose(d[0, 2], 0.3 * 0.9 + 2 * 0.2, atol=1e-12)


def test_faceworks_delta_encoding_round_trip():
    ndl = np.linspace(-1, 1, 41)
    dvals = np.clip(ndl, 0, 1) + 0.1 * np.exp(-ndl**2 * 10)
    stored = np.clip(2 * (dvals - np.clip(ndl, 0, 1)) + 0.5, 0, 1)  # GFSDK_FaceWorks_GenerateCurvatureLUT
    np.testing.assert_allclose(decode_lut_value(stored, ndl, "faceworks_delta"), dvals, atol=1e-12)


def test_ring_integral_flat_limit_is_lambert():
    # Penner and Borshukov: radius -> infinity gives sat(N.L) (REFERENCE.md 2). Curvature 1e-4 /mm = 10 m radius.
    lut = ring_integral_lut(64, 4, (1e-4, 2e-4), steps=4000)
    ndl = 2 * (np.arange(64) + 0.5) / 64 - 1
    np.testing.assert_allclose(lut[0, :, 0], np.clip(ndl, 0, 1), atol=2e-3)
    assert (lut >= 0).all() and (lut <= 1 + 1e-6).all()


def test_ring_integral_wraps_light_past_the_terminator_and_red_most():
    lut = ring_integral_lut(64, 8, (0.1, 0.5))
    col = 28  # N.L = 2 * 28.5 / 64 - 1 < 0
    assert 2 * (col + 0.5) / 64 - 1 < 0
    assert (lut[:, col, 0] > 1e-3).all()
    assert (lut[:, col, 0] > lut[:, col, 1]).all() and (lut[:, col, 1] >= lut[:, col, 2] - 1e-7).all()
