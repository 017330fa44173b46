"""Texels near a non-rectangular chart's border: the 2D normalised convolution (:mod:`skinbake.diffusion.chart_borders`)."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion.blur import blur_mm
from skinbake.diffusion.brute_force import brute_force_at, kernel_1d


@pytest.mark.parametrize("quality", ["default", "high", "reference"])
@pytest.mark.parametrize("sigma_texels", [0.8, 3.0])
def test_an_l_shaped_chart_of_three_texels_gives_the_analytic_value(quality, sigma_texels):
    """Chart A = (0, 0), B = (0, 1), C = (1, 0), an impulse at B, read at C. The 2D normalised
    convolution is k1^2 / (k0^2 + k0 k1 + k1^2) (k the normalised 1D kernel: B is one texel from C
    along each axis, A and C one along one); normalising each pass over its run gave
    k1^2 / (k0 + k1)^2 (0.236 against 0.315 at sigma 3)."""
    img = np.zeros((3, 3, 1), np.float32)
    img[0, 1] = 1.0
    mask = np.zeros((3, 3), bool)
    mask[0, 0] = mask[0, 1] = mask[1, 0] = True
    st = np.full((3, 3, 2), 0.1, np.float32)
    k = kernel_1d(sigma_texels)
    k0, k1 = k[len(k) // 2], k[len(k) // 2 + 1]
    out = blur_mm(img, sigma_texels * 0.1, st, mask, quality=quality)
    assert out[1, 0, 0] == pytest.approx(k1**2 / (k0**2 + k0 * k1 + k1**2), rel=1e-4)


@pytest.mark.parametrize("quality, tol", [("default", 1e-5), ("high", 1e-5), ("reference", 1e-5), ("draft", 0.3)])
def test_the_border_of_a_disc_and_a_triangle_matches_the_brute_force(quality, tol):
    """White noise on a disc and a triangle (every border texel's window crosses a diagonal edge):
    at full resolution every level but draft matches the brute-force 2D normalised convolution at
    the border; draft normalises per run (cheaper; its error there is measured, 1e-2 RMS)."""
    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    disc = (yy - 30) ** 2 + (xx - 30) ** 2 < 22**2
    tri = (xx > 55) & (yy > 10) & (yy < xx - 45)
    mask = disc | tri
    rng = np.random.default_rng(2)
    img = rng.random((n, n, 3)).astype(np.float32)
    st = np.full((n, n, 2), 0.1, np.float32)
    from scipy import ndimage

    border = mask & ~ndimage.binary_erosion(mask, iterations=2)
    pts = np.argwhere(border)[::5]
    for s in (0.17, 0.3):  # 1.7 and 3 texels: full resolution at every level
        out = blur_mm(img, s, st, mask, quality=quality)
        truncate = {"draft": 3.0, "default": 4.0, "high": 5.0, "reference": 6.0}[quality]  # each level's FIR
        ref = brute_force_at(img, s, st, mask, pts, truncate=truncate)
        err = np.abs(out[pts[:, 0], pts[:, 1]] - ref)
        assert err.max() < tol, (quality, s, err.max())
        assert np.array_equal(out[~mask], img[~mask])
    if quality == "draft":
        assert err.max() > 1e-3  # (the per-run normalisation it keeps)
