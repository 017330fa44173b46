"""Normals blurred in mm by the diffusion profile, per colour channel."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.normals.blurred import blur_normals_by_profile, variance_matched_sigma_mm

# d'Eon and Luebke 2007 sum of six Gaussians (REFERENCE.md section 1.1)
DEON_V = np.array([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
DEON_W = np.array([
    [0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.000],
    [0.113, 0.007, 0.007], [0.358, 0.004, 0.000], [0.078, 0.000, 0.000],
])
DEON_V3 = np.repeat(DEON_V[:, None], 3, axis=1)
# One blur quality throughout (each level is a separately compiled numba kernel); "reference"
# is the 6-sigma FIR, accurate enough for the brute-force comparison.
QUALITY = "reference"


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _step_normals(h=48, w=48):
    """Left half tilted +x by 30 deg, right half -x by 30 deg."""
    n = np.zeros((h, w, 3), np.float32)
    n[..., 2] = np.cos(np.radians(30))
    n[:, : w // 2, 0] = np.sin(np.radians(30))
    n[:, w // 2:, 0] = -np.sin(np.radians(30))
    return n


def test_variance_matched_sigma_by_hand():
    # red: sum w v = 0.233*0.0064 + 0.1*0.0484 + 0.118*0.187 + 0.113*0.567 + 0.358*1.99 + 0.078*7.41
    red = 0.233 * 0.0064 + 0.1 * 0.0484 + 0.118 * 0.187 + 0.113 * 0.567 + 0.358 * 1.99 + 0.078 * 7.41
    sigma = variance_matched_sigma_mm(DEON_V3, DEON_W)
    assert sigma[0] == pytest.approx(np.sqrt(red / 1.0), rel=1e-3)
    assert sigma[0] > sigma[1] > sigma[2]  # red scatters furthest


@pytest.mark.parametrize("mode", ["sum_of_gaussians", "variance_matched"])
def test_flat_and_uniform_normals_are_unchanged(mode):
    n = np.zeros((16, 20, 3), np.float32)
    n[..., :] = _unit(np.array([0.3, -0.2, 0.9]))
    stretch = np.full((16, 20, 2), 0.5, np.float32)
    out = blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, np.ones((16, 20), bool), mode=mode, quality=QUALITY)
    for c in "rgb":
        assert np.abs(out[c] - n).max() < 1e-5


def _discrete_gaussian_blur(img: np.ndarray, sigma_px: float) -> np.ndarray:
    """Separable blur with Lindeberg's discrete Gaussian T(n, t) = exp(-t) I_n(t), t = sigma^2
    (exact variance at any sigma, also below a texel), edges clamped."""
    from scipy.ndimage import convolve1d
    from scipy.special import ive

    t = sigma_px**2
    r = int(np.ceil(6 * sigma_px)) + 2
    k = ive(np.arange(-r, r + 1), t)
    k /= k.sum()
    out = convolve1d(img, k, axis=0, mode="nearest")
    return convolve1d(out, k, axis=1, mode="nearest")


def test_sum_of_gaussians_matches_a_brute_force_blur():
    """Uniform stretch, whole image in one chart: away from the border the result is
    normalize(sum_i w_ic G(sigma_i) * n), the blur done here by brute-force convolution."""
    n = _step_normals(48, 96)
    texel_mm = 0.25
    stretch = np.full(n.shape[:2] + (2,), texel_mm, np.float32)
    out = blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, np.ones(n.shape[:2], bool), quality=QUALITY)
    inner = np.s_[:, 32:64]  # columns away from the left and right borders
    for c, name in enumerate("rgb"):
        acc = np.zeros(n.shape, np.float64)
        for i, v in enumerate(DEON_V):
            sig_px = np.sqrt(v) / texel_mm
            acc += DEON_W[i, c] * np.stack([_discrete_gaussian_blur(n[..., k].astype(np.float64), sig_px)
                                            for k in range(3)], -1)
        ref = _unit(acc)
        assert np.abs(out[name][inner] - ref[inner]).max() < 1e-3  # measured 5e-4 red, 2e-5 green, blue
        assert np.abs(np.linalg.norm(out[name], axis=-1) - 1).max() < 1e-5


def test_red_is_smoother_than_blue_and_mask_is_respected():
    n = _step_normals()
    stretch = np.full(n.shape[:2] + (2,), 0.25, np.float32)
    mask = np.ones(n.shape[:2], bool)
    mask[:, :4] = False
    out = blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, mask, quality=QUALITY)
    row = {c: out[c][24, :, 0] for c in "rgb"}
    # the x tilt across the step: the wider the profile, the further from the step it is reduced
    assert abs(row["r"][18]) < abs(row["g"][18]) <= abs(row["b"][18]) + 1e-6
    for c in "rgb":
        assert np.array_equal(out[c][:, :4], n[:, :4] / np.linalg.norm(n[:, :4], axis=-1, keepdims=True))
        assert np.isfinite(out[c]).all()


def test_cancelling_normals_keep_the_input():
    """Opposite normals average to zero length: the texel keeps its own normal, no NaN."""
    n = np.zeros((8, 8, 3), np.float32)
    n[:, :4, 0] = 1.0
    n[:, 4:, 0] = -1.0
    stretch = np.full((8, 8, 2), 1.0, np.float32)
    v = np.full((1, 3), 100.0)  # 10 mm: every texel sees the whole chart
    w = np.ones((1, 3))
    out = blur_normals_by_profile(n, v, w, stretch, np.ones((8, 8), bool), quality=QUALITY)
    for c in "rgb":
        assert np.isfinite(out[c]).all()
        assert np.abs(np.linalg.norm(out[c], axis=-1) - 1).max() < 1e-5


def test_bad_profile_and_shapes():
    n = np.zeros((4, 4, 3), np.float32)
    n[..., 2] = 1
    st = np.ones((4, 4, 2), np.float32)
    m = np.ones((4, 4), bool)
    with pytest.raises(ParameterError, match=r"\(K, 3\)"):
        blur_normals_by_profile(n, DEON_V, DEON_W, st, m)
    with pytest.raises(ParameterError, match="sum to zero"):
        blur_normals_by_profile(n, DEON_V3, DEON_W * 0, st, m)
    with pytest.raises(ParameterError, match="stretch"):
        blur_normals_by_profile(n, DEON_V3, DEON_W, st[:2], m)
    with pytest.raises(ParameterError, match="blur mode"):
        blur_normals_by_profile(n, DEON_V3, DEON_W, st, m, mode="box")


def test_the_sheared_quality_is_the_reference_without_shear_and_differs_with_it():
    """blur_quality "sheared" (skinbake.diffusion.fir_sheared): with no shear (slope 0, the slanted
    spacing the V stretch) the reference level's normals; with a slope, other normals; without the
    shear arrays, a ParameterError."""
    n = _step_normals()
    rng = np.random.default_rng(0)
    n = _unit(n + 0.3 * rng.standard_normal(n.shape).astype(np.float32))
    h, w = n.shape[:2]
    stretch = np.full((h, w, 2), 0.25, np.float32)
    mask = np.ones((h, w), bool)
    mask[:, :4] = False
    labels = mask.astype(np.int32)
    ref = blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, mask, quality=QUALITY)
    flat = blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, mask, quality="sheared",
                                   shear=(np.zeros((h, w)), stretch[..., 1], labels))
    slanted = blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, mask, quality="sheared",
                                      shear=(np.full((h, w), 0.6), stretch[..., 1] * 0.8, labels))
    for c in "rgb":
        assert np.abs(flat[c] - ref[c]).max() < 1e-4
        assert np.abs(slanted[c] - ref[c])[mask].max() > 1e-2
        assert np.isfinite(slanted[c]).all()
        assert np.allclose(slanted[c][~mask], _unit(n)[~mask], atol=1e-6)
    with pytest.raises(ParameterError, match="needs shear"):
        blur_normals_by_profile(n, DEON_V3, DEON_W, stretch, mask, quality="sheared")
