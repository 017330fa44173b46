"""Wide blurs at reduced resolution (:mod:`skinbake.diffusion.pyramid`): variance, accuracy, chart safety."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion import pyramid as pyr
from skinbake.diffusion.blur import blur_mm
from skinbake.diffusion.brute_force import brute_force_at


def test_factor_keeps_the_coarse_sigma_wide_enough():
    assert pyr.level_for(4.0) == 1
    for s in (6.0, 8.0, 14.0, 27.0, 60.0, 1e6):
        d = pyr.level_for(s)
        assert d >= 2 and d <= pyr.MAX_FACTOR
        assert s**2 - pyr.extra_variance(d) >= (pyr.COARSE_MIN_SIGMA * d) ** 2
        if d < pyr.MAX_FACTOR:
            assert s**2 - pyr.extra_variance(2 * d) < (pyr.COARSE_MIN_SIGMA * 2 * d) ** 2


@pytest.mark.parametrize("sigma_texels", [7.0, 12.0])
def test_impulse_variance_is_sigma_squared_at_every_phase(sigma_texels):
    # Variance bookkeeping: pyramid (D^2 - 1)/4 + coarse D^2 s_c^2 + bilinear D^2 phi (1 - phi)
    # = sigma^2 on average over the phases, within D^2 / 16 at each (module docstring).
    d = pyr.level_for(sigma_texels)
    assert d in (2, 4)
    n = 160
    for phase in range(d):
        img = np.zeros((n, n, 1), np.float32)
        c = n // 2 + phase
        img[c, c] = 1.0
        out = blur_mm(img, sigma_texels, np.ones((n, n, 2), np.float32), np.ones((n, n), bool))[..., 0]
        out = out.astype(np.float64)
        r = np.arange(n) - c
        assert out.sum() == pytest.approx(1.0, abs=2e-3)
        var_x = (out.sum(axis=0) * r**2).sum() / out.sum()
        var_y = (out.sum(axis=1) * r**2).sum() / out.sum()
        tol = d * d / 16 + 0.01 * sigma_texels**2
        assert abs(var_x - sigma_texels**2) < tol and abs(var_y - sigma_texels**2) < tol


def test_wide_blurs_match_brute_force():
    # The default level's reduced-resolution maps keep the full-resolution recursive
    # filter's accuracy class: RMS < 1e-4 on white noise in [0, 1] (bench: 1e-5 .. 3e-5).
    n = 176
    img = np.random.default_rng(5).random((n, n, 3)).astype(np.float32)
    st = np.full((n, n, 2), 0.1, np.float32)
    mask = np.ones((n, n), bool)
    rng = np.random.default_rng(6)
    for sigma_mm in (0.75, 1.41):  # 7.5 and 14 texels: D = 2 and 4
        assert pyr.level_for(sigma_mm / 0.1) > 1
        out = blur_mm(img, sigma_mm, st, mask)
        margin = int(4 * sigma_mm / 0.1) + 1
        pts = rng.integers(margin, n - margin, size=(40, 2))
        ref = brute_force_at(img, sigma_mm, st, mask, pts)
        assert np.sqrt(np.mean((out[pts[:, 0], pts[:, 1]] - ref) ** 2)) < 1e-4


def test_charts_across_a_gap_and_diagonal_stay_apart():
    # Charts are blurred one at a time (4-connected components): a one-texel gap or a
    # diagonal contact lets nothing through, a constant stays constant.
    n = 96
    img = np.zeros((n, n, 3), np.float32)
    mask = np.zeros((n, n), bool)
    mask[4:92, 4:47] = True
    mask[4:92, 48:92] = True  # gap: column 47
    img[4:92, 48:92] = 1000.0
    diag = np.zeros((n, n), bool)
    diag[:48, :48] = True
    diag[48:, 48:] = True  # touch at one corner only
    st = np.full((n, n, 2), 0.1, np.float32)
    for m, bright in ((mask, (slice(4, 92), slice(48, 92))), (diag, (slice(48, n), slice(48, n)))):
        x = np.where(m[..., None], 0.25, 0.0).astype(np.float32)
        x[bright] = 1000.0
        out = blur_mm(x, 1.5, st, m)  # 15 texels: D = 4
        dark = m.copy()
        dark[bright] = False
        assert np.abs(out[dark] - 0.25).max() < 1e-4
        assert np.abs(out[bright][m[bright]] - 1000.0).max() < 1e-2
        assert np.array_equal(out[~m], x[~m])


def test_varying_stretch_on_the_pyramid_matches_brute_force():
    h = w = 128
    img = np.random.default_rng(2).random((h, w, 3)).astype(np.float32)
    yy, xx = np.mgrid[0:h, 0:w] / (h - 1)
    st = np.stack([0.1 * (1 + 0.3 * np.sin(np.pi * xx)), 0.1 * (1 + 0.2 * yy)], axis=-1).astype(np.float32)
    mask = np.ones((h, w), bool)
    pts = np.random.default_rng(3).integers(45, 83, size=(30, 2))
    ref = brute_force_at(img, 0.9, st, mask, pts)
    out = blur_mm(img, 0.9, st, mask)
    assert np.sqrt(np.mean((out[pts[:, 0], pts[:, 1]] - ref) ** 2)) < 5e-3  # as the full-resolution test
