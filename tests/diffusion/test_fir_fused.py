"""The fused two-pass FIR (skinbake.diffusion.fir_fused) against independent references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ive

from skinbake.diffusion import fir_fused as ff
from skinbake.diffusion.blur import blur_mm
from skinbake.diffusion.brute_force import brute_force_at


def _uni(sp: float) -> np.ndarray:
    return np.full((1, 1), sp, np.float32)


def _run(img, sigma_mm, su, sv, mask):
    return ff.fir_fused(np.ascontiguousarray(img, np.float32), np.broadcast_to(np.asarray(sigma_mm, float),
                        (img.shape[2],)).copy(), su, sv, mask)


@pytest.mark.parametrize("t", [1e-6, 0.01, 0.09, 0.64, 1.5, 2.5, 3.99])
def test_discrete_kernel_matches_bessel_function(t):
    # Lindeberg 1990 eq. 19: T(n; t) = exp(-t) I_n(t), here from scipy's ive, not from the code.
    w, r = ff.uniform_kernel(1.0, t, 4.0, ff._table_radii())
    ref = ive(np.arange(r + 1), t)
    ref = ref / (ref[0] + 2 * ref[1:].sum())
    # below TINY_T the kernel is the identity, off by the first neighbour's weight t / 2
    assert np.abs(w[: r + 1] - ref).max() < (1e-7 if t >= ff.TINY_T else t)
    assert ive(r + 1, t) <= ff.TABLE_TAIL * ive(0, t)  # the radius covers the kernel to float32 precision


@pytest.mark.parametrize("sigma", [2.0, 2.7, 6.5, 15.5])
def test_sampled_kernel_is_the_truncated_gaussian(sigma):
    w, r = ff.uniform_kernel(1.0, sigma**2, 4.0, ff._table_radii())
    assert r == int(np.ceil(4.0 * sigma))
    k = np.exp(-np.arange(r + 1) ** 2 / (2 * sigma**2))
    assert np.abs(w[: r + 1] - k / (k[0] + 2 * k[1:].sum())).max() < 1e-6


@pytest.mark.parametrize("sigma", [1.25, 1.6, 1.99])
def test_a_lower_switch_takes_the_sampled_gaussian_below_two_texels(sigma):
    # the pyramid's coarse blurs (switch = COARSE_SWITCH_TEXELS): from the switch up, the sampled
    # Gaussian exp(-k^2 / (2 sigma^2)) (numpy here), not the discrete one of the default switch
    tab_r = ff._table_radii()
    w, r = ff.uniform_kernel(1.0, sigma**2, 4.0, tab_r, min(sigma, 1.5) ** 2)
    assert r == int(np.ceil(4.0 * sigma))
    k = np.exp(-np.arange(r + 1) ** 2 / (2 * sigma**2))
    assert np.abs(w[: r + 1] - k / (k[0] + 2 * k[1:].sum())).max() < 1e-6
    wd, rd = ff.uniform_kernel(1.0, sigma**2, 4.0, tab_r)  # default switch: Lindeberg's kernel
    ref = ive(np.arange(rd + 1), sigma**2)
    assert np.abs(wd[: rd + 1] - ref / (ref[0] + 2 * ref[1:].sum())).max() < 1e-7
    assert np.abs(wd[:4] - w[:4]).max() > 1e-4  # (the two kernels do differ at these sigmas)


def test_switch_sets_the_kernel_of_a_varying_stretch_call_and_is_range_checked():
    # per-texel weights: sigma 1.6-1.9 texels across the image, switch 1.5 -> the sampled Gaussian
    # at every texel, compared with a direct 1D convolution per column of rows (numpy)
    h, w = 40, 64
    rng = np.random.default_rng(3)
    img = rng.random((h, w, 1), dtype=np.float32)
    sig_t = np.linspace(1.6, 1.9, w, dtype=np.float32)
    su = np.broadcast_to(0.1 / sig_t, (h, w)).astype(np.float32)
    sv = np.full((1, 1), np.inf, np.float32)  # no blur along V
    mask = np.ones((h, w), bool)
    out = ff.fir_fused(img, np.array([0.1]), su, sv, mask, switch=1.5)
    x = np.arange(w)
    for j in (5, 20, 40, 58):
        k = np.exp(-((x - j) ** 2) / (2 * float(sig_t[j]) ** 2)) * (np.abs(x - j) <= np.ceil(4 * sig_t[j]))
        assert np.abs(out[:, j, 0] - img[:, :, 0] @ k / k.sum()).max() < 1e-5
    dflt = ff.fir_fused(img, np.array([0.1]), su, sv, mask)
    assert np.abs(dflt - out).max() > 1e-4  # the default switch keeps the discrete Gaussian there
    for bad in (1.0, 2.5):
        with pytest.raises(ValueError, match="switch must be"):
            ff.fir_fused(img, np.array([0.1]), su, sv, mask, switch=bad)


@pytest.mark.parametrize("shape", [(96, 130), (300, 257)])
@pytest.mark.parametrize("sigma_texels", [0.3, 0.8, 2.2, 4.3, 9.0])
def test_uniform_matches_brute_force_2d(shape, sigma_texels):
    h, w = shape
    rng = np.random.default_rng(1)
    img = rng.random((h, w, 3), dtype=np.float32)
    mask = np.ones((h, w), bool)
    out = _run(img, 0.1 * sigma_texels, _uni(0.1), _uni(0.1), mask)
    pts = np.concatenate([rng.integers(0, [h, w], size=(40, 2)), [[0, 0], [h - 1, w - 1], [0, w - 1]]])
    ref = brute_force_at(img, 0.1 * sigma_texels, np.full((h, w, 2), 0.1), mask, pts, truncate=4.0)
    assert np.abs(out[pts[:, 0], pts[:, 1]] - ref).max() < 2e-5  # borders included (normalised)


def test_varying_stretch_and_mask_match_brute_force():
    # U spacing varies along x only and V spacing along y only, so the separable passes see the
    # output texel's own sigmas and agree with the direct 2D kernel wherever it lies in the chart.
    from scipy import ndimage

    h, w = 120, 150
    rng = np.random.default_rng(2)
    img = rng.random((h, w, 3), dtype=np.float32) * 4.0  # HDR
    yy, xx = np.mgrid[0:h, 0:w]
    st = np.stack([0.1 * (1 + 0.4 * np.sin(xx / 17.0)), 0.1 * (1 + 0.3 * np.cos(yy / 11.0))], -1).astype(np.float32)
    mask = ((xx - 60) ** 2 + (yy - 55) ** 2 < 45**2) | ((xx > 112) & (yy > 20) & (yy < 100))
    for s in (0.05, 0.15, 0.3):
        out = _run(img, s, np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1]), mask)
        radius = int(np.ceil(4 * s / 0.06)) + 1  # widest local kernel (spacing >= 0.06 mm)
        inside = ndimage.binary_erosion(np.pad(mask, 1), np.ones((2 * radius + 1,) * 2))[1:-1, 1:-1]
        cand = np.argwhere(inside)
        assert len(cand) > 100
        pts = cand[rng.integers(0, len(cand), 60)]
        ref = brute_force_at(img, s, st, mask, pts, truncate=4.0)
        got = out[pts[:, 0], pts[:, 1]]
        assert np.abs(got - ref).max() < 2e-5 * 4.0
        assert np.array_equal(out[~mask], img[~mask])  # outside the charts: unchanged


def test_matches_the_reference_fir_method_per_run():
    # Same definition as fir_truncated (normalised per chart run, per-texel sigma): agree closely.
    h, w = 90, 110
    rng = np.random.default_rng(3)
    img = rng.random((h, w, 3), dtype=np.float32)
    st = (0.1 * (1 + 0.5 * rng.random((h, w, 2)))).astype(np.float32)
    mask = rng.random((h, w)) > 0.15
    from skinbake.diffusion.blur import Method, _blur_checked, _separable, _spacings
    from skinbake.diffusion.separable import MODE_FIR

    per_run = Method("fir per run", "", _separable(MODE_FIR, truncate=4.0, exact_borders=False))
    for s in (0.08, 0.22, 0.45):
        got = _run(img, s, np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1]), mask)
        ref = _blur_checked(img, np.full(3, s), _spacings(st, mask), mask, per_run)
        # fir interpolates Lindeberg's kernel linearly in t between table rows (a mixture of two
        # kernels, ~5e-5 off T(t) itself at small t); the fused kernel computes T(t) per texel
        assert np.abs(got - ref).max() < 1e-4


def test_no_leak_across_a_one_texel_gap_and_constants_kept():
    h, w = 64, 70
    img = np.full((h, w, 3), 100.0, np.float32)  # bright background and a second chart
    mask = np.zeros((h, w), bool)
    mask[10:50, 5:30] = True
    mask[10:50, 31:60] = True  # one-texel gap at column 30
    img[10:50, 5:30] = 0.25
    img[10:50, 31:60] = 3.0
    out = _run(img, 0.6, _uni(0.1), _uni(0.1), mask)
    assert np.abs(out[10:50, 5:30] - 0.25).max() < 1e-6 * 0.25
    assert np.abs(out[10:50, 31:60] - 3.0).max() < 1e-6 * 3.0
    assert np.array_equal(out[~mask], img[~mask])


@pytest.mark.parametrize("channels", [1, 2, 4, 5])
def test_channel_counts_and_per_channel_sigma(channels):
    h, w = 40, 57
    rng = np.random.default_rng(4)
    img = rng.random((h, w, channels), dtype=np.float32)
    sig = np.linspace(0.05, 0.4, channels)
    mask = np.ones((h, w), bool)
    out = _run(img, sig, _uni(0.1), _uni(0.1), mask)
    for c in range(channels):
        one = _run(img[..., c : c + 1].copy(), sig[c], _uni(0.1), _uni(0.1), mask)
        assert np.abs(out[..., c] - one[..., 0]).max() < 1e-6


def test_channels_of_one_sigma_filtered_together_agree_with_one_channel_at_a_time():
    # Varying stretch with every local sigma above the switch: the weights are generated inside
    # the tap loops, three channels of one sigma in one loop (_gen_sym3), others one at a time
    # (_gen_sym1), and chunks at a run's end from stored weight rows (_asym). Each path must give
    # what the single-channel blur gives.
    h, w = 70, 300  # two chunks per row
    rng = np.random.default_rng(11)
    img = rng.random((h, w, 5), dtype=np.float32)
    yy, xx = np.mgrid[0:h, 0:w]  # U spacing along x only, V along y only: the 2D kernel is separable
    st = np.stack([0.1 * (1 + 0.3 * np.sin(xx / 13.0)), 0.1 * (1 + 0.3 * np.cos(yy / 7.0))], -1).astype(np.float32)
    mask = np.ones((h, w), bool)
    mask[:, 140] = False  # a run end inside the first chunk
    sig = np.array([0.3, 0.3, 0.3, 0.45, 0.3])
    su, sv = np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1])
    assert ff._fuse(np.array([0, 0, 0, 1, 0])).tolist() == [3, 1, 1, 1, 1]
    out = ff.fir_fused(img, sig, su, sv, mask)
    for c in range(5):
        one = ff.fir_fused(np.ascontiguousarray(img[..., c : c + 1]), sig[c : c + 1], su, sv, mask)
        assert np.abs(out[..., c] - one[..., 0]).max() < 1e-6
    pts = np.array([[35, 70], [35, 220], [5, 141], [60, 299]])
    ref = brute_force_at(img[..., :3], 0.3, st, mask, pts, truncate=4.0)
    assert np.abs(out[pts[:, 0], pts[:, 1], :3] - ref).max() < 2e-5


def test_parallel_and_serial_bands_agree(monkeypatch):
    h, w = 300, 280
    rng = np.random.default_rng(5)
    img = rng.random((h, w, 3), dtype=np.float32)
    mask = rng.random((h, w)) > 0.05
    st = (0.1 * (1 + 0.3 * rng.random((h, w, 2)))).astype(np.float32)
    su, sv = np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1])
    a = _run(img, 0.3, su, sv, mask)
    monkeypatch.setattr(ff, "PARALLEL_MIN_TEXELS", 10**12)
    b = _run(img, 0.3, su, sv, mask)
    assert np.array_equal(a, b)


def test_degenerate_sizes_and_infinite_spacing():
    rng = np.random.default_rng(6)
    for h, w in ((1, 1), (1, 9), (9, 1), (3, 200)):
        img = rng.random((h, w, 3), dtype=np.float32)
        out = _run(img, 0.5, _uni(0.1), _uni(0.1), np.ones((h, w), bool))
        assert np.all(np.isfinite(out))
        # a constant stays constant whatever the image size against the kernel
        const = _run(np.full((h, w, 3), 2.0, np.float32), 0.5, _uni(0.1), _uni(0.1), np.ones((h, w), bool))
        assert np.abs(const - 2.0).max() < 1e-6
    img = rng.random((20, 30, 3), dtype=np.float32)
    inf = np.full((20, 30), np.inf, np.float32)
    # no blur at +inf spacing or sigma 0 (to float32 rounding of the normalisation)
    assert np.allclose(_run(img, 0.5, inf, inf, np.ones((20, 30), bool)), img, rtol=1e-6, atol=0)
    assert np.allclose(_run(img, 0.0, _uni(0.1), _uni(0.1), np.ones((20, 30), bool)), img, rtol=1e-6, atol=0)


def test_fits_guards_the_tap_radius():
    assert ff.fits(ff.max_sigma_texels(4.0), 4.0)
    assert not ff.fits(ff.max_sigma_texels(4.0) * 1.01, 4.0)
    assert not ff.fits(np.inf, 4.0)
    img = np.zeros((8, 8, 3), np.float32)
    with pytest.raises(ValueError, match="fits"):
        _run(img, 10.0, _uni(0.1), _uni(0.1), np.ones((8, 8), bool))


def test_spacing_outside_the_mask_is_ignored():
    # A baked stretch map is 0 outside the charts (the sample head's): it must not reach the kernels.
    h, w = 70, 90
    rng = np.random.default_rng(7)
    img = rng.random((h, w, 3), dtype=np.float32)
    mask = rng.random((h, w)) > 0.3
    st = (0.1 * (1 + 0.5 * rng.random((h, w, 2)))).astype(np.float32)
    ref = _run(img, 0.15, np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1]), mask)
    for junk in (0.0, np.nan, -1.0):
        bad = st.copy()
        bad[~mask] = junk
        out = _run(img, 0.15, np.ascontiguousarray(bad[..., 0]), np.ascontiguousarray(bad[..., 1]), mask)
        assert np.all(np.isfinite(out))
        assert np.array_equal(out, ref)


def test_a_dense_strip_takes_a_coarse_level_and_the_rest_stays_at_full_resolution():
    # A strip of 12x denser texels (sigma 0.2 mm = 24 texels there, beyond the 15.75-texel reach of
    # the 4-sigma FIR) inside a chart of 2-texel sigma. Per chart, the pyramid would have had to
    # send the whole chart to the recursive filter; per texel, the strip takes level 3 (D = 8)
    # and the rest the full-resolution FIR: closer to the brute force than the recursive filter
    # everywhere, and exact to float32 away from the strip.
    from skinbake.diffusion.blur import METHODS, _blur_checked, _spacings

    h, w = 96, 96
    rng = np.random.default_rng(8)
    img = rng.random((h, w, 3), dtype=np.float32)
    mask = np.ones((h, w), bool)
    st = np.full((h, w, 2), 0.1, np.float32)
    st[:, :10] = 0.0083
    s = 0.2
    assert not ff.fits(s / 0.0083, 4.0)
    sp = _spacings(st, mask)
    out = _blur_checked(img, np.full(3, s), sp, mask, METHODS["fir_pyramid"])
    assert np.array_equal(out, blur_mm(img, s, st, mask))
    (sig, per_level, promoted, capped), = sp.level_stats
    assert sig == s and per_level.tolist() == [86 * 96, 0, 0, 10 * 96, 0] and promoted == capped == 0
    iir = blur_mm(img, s, st, mask, quality="iir_vyv5")
    far = np.array([[48, 48], [20, 70], [70, 30], [50, 20]])
    # (strip texels next to the 12x jump read coarse texels that straddle it: 5e-3 there, 6e-4 at
    # the image edge; the recursive filter is off by 1e-2 everywhere in the strip)
    strip = np.array([[48, 4], [30, 8]])
    for pts, tol in ((far, 1e-6), (strip, 5e-3)):
        ref = brute_force_at(img, s, st, mask, pts)
        err = np.abs(out[pts[:, 0], pts[:, 1]] - ref).max(axis=1)
        assert err.max() < tol
        assert np.all(err < np.abs(iir[pts[:, 0], pts[:, 1]] - ref).max(axis=1))


def test_channel_subset_of_a_wider_image():
    # ``chans`` blurs some channels of a wider image (a pyramid level's numerators and weight),
    # exactly as blurring the copied channels; outside the mask the picked input comes back.
    from scipy import ndimage

    h, w = 70, 90
    rng = np.random.default_rng(8)
    img = rng.random((h, w, 6), dtype=np.float32)
    mask = np.zeros((h, w), bool)
    mask[5:60, 8:80] = True
    mask[30:34, :] = False
    st = (0.1 * (1 + 0.3 * rng.random((h, w, 2)))).astype(np.float32)
    su, sv = np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1])
    chans = np.array([4, 0, 3])
    sig = np.array([0.2, 0.2, 0.12])
    got = ff.fir_fused(img, sig, su, sv, mask, chans=chans)
    ref = ff.fir_fused(np.ascontiguousarray(img[..., chans]), sig, su, sv, mask)
    assert got.shape == (h, w, 3)
    np.testing.assert_array_equal(got, ref)
    np.testing.assert_array_equal(got[~mask], img[..., chans][~mask])
    assert ndimage.label(mask)[1] == 2


@pytest.mark.parametrize("achunk", [ff.ACT_CHUNK, 48, ff.CHUNK])
def test_active_texels_only_match_the_whole_blur(achunk):
    # ``active``: only those texels are computed and written (into ``out[..., chans]``), with
    # the values the whole blur gives them; every other texel of ``out`` is left as it was.
    # ``achunk``: the active call's chunk width (48 does not divide the rows) changes only which
    # texels a chunk's radius comes from.
    h, w = 150, 610  # several chunks per row, several bands
    rng = np.random.default_rng(11)
    img = rng.random((h, w, 4), dtype=np.float32)
    yy, xx = np.mgrid[0:h, 0:w]
    mask = ((xx - 200) ** 2 / 180**2 + (yy - 70) ** 2 / 60**2 < 1) | (xx > 420)
    st = np.stack([0.1 * (1 + 0.4 * np.sin(xx / 37.0)), 0.1 * (1 + 0.3 * np.cos(yy / 23.0))], -1).astype(np.float32)
    su, sv = np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1])
    active = mask & (((xx // 50 + yy // 40) % 3 == 0) | (xx > 590))
    chans = np.array([0, 2, 3])
    for s in (0.07, 0.3, 0.9):  # sigma 0.5 - 1.2, 2 - 5, 6.4 - 15 texels
        ref = ff.fir_fused(img, np.full(3, s), su, sv, mask, chans=chans)
        out = np.full((h, w, 4), -7.0, np.float32)
        ff.fir_fused(img, np.full(3, s), su, sv, mask, chans=chans, active=active, out=out, achunk=achunk)
        # the same kernels (the chunks' radii come from the texels needed, so only the summation's
        # grouping of the taps may differ: float32 rounding)
        np.testing.assert_allclose(out[active][:, chans], ref[active], rtol=0, atol=1e-6)
        assert np.all(out[~active] == -7.0) and np.all(out[..., 1] == -7.0)


@pytest.mark.parametrize("achunk", [ff.ACT_CHUNK, 48])
def test_active_whole_runs_into_an_image_of_the_filtered_channels(achunk):
    # ``out`` holds exactly the filtered channels (the pyramid's full-resolution texels of a stack):
    # a chunk's run whose texels are all active is written whole (interleaved), the others texel
    # by texel; both give the whole blur's values and leave every inactive texel as it was.
    h, w = 90, 700
    rng = np.random.default_rng(21)
    img = rng.random((h, w, 3), dtype=np.float32)
    yy, xx = np.mgrid[0:h, 0:w]
    mask = (xx - 350) ** 2 / 340**2 + (yy - 45) ** 2 / 44**2 < 1
    st = np.stack([0.1 * (1 + 0.4 * np.sin(xx / 41.0)), 0.1 * (1 + 0.3 * np.cos(yy / 19.0))], -1).astype(np.float32)
    su, sv = np.ascontiguousarray(st[..., 0]), np.ascontiguousarray(st[..., 1])
    active = mask & ((xx < 400) | ((xx + 3 * yy) % 7 == 0))  # whole runs on the left, scattered texels right
    for s in (0.07, 0.3):
        ref = ff.fir_fused(img, np.full(3, s), su, sv, mask)
        out = np.full((h, w, 3), -7.0, np.float32)
        ff.fir_fused(img, np.full(3, s), su, sv, mask, active=active, out=out, achunk=achunk)
        np.testing.assert_allclose(out[active], ref[active], rtol=0, atol=1e-6)
        assert np.all(out[~active] == -7.0)


def test_clamp_caps_only_the_texels_that_do_not_fit():
    # A strip of near-zero spacing (local sigma far beyond the tap radius) next to normal texels:
    # without clamp the kernel refuses; with it, texels whose row and column kernels never reach
    # the strip are exactly the unclamped result of an image without the strip.
    h, w = 80, 300
    rng = np.random.default_rng(12)
    img = rng.random((h, w, 3), dtype=np.float32)
    mask = np.ones((h, w), bool)
    su = np.full((h, w), 0.1, np.float32)
    su[:, :6] = 1e-4  # sigma 2000 texels along U there
    sv = np.full((h, w), 0.1, np.float32)
    with pytest.raises(ValueError, match="FIR radius"):
        ff.fir_fused(img, np.full(3, 0.2), su, sv, mask)
    got = ff.fir_fused(img, np.full(3, 0.2), su, sv, mask, clamp=True)
    assert np.isfinite(got).all()
    ref = ff.fir_fused(img, np.full(3, 0.2), np.full((1, 1), 0.1, np.float32), sv, mask)
    far = np.s_[:, 6 + 64:]  # beyond the widest radius from the strip
    np.testing.assert_array_equal(got[far], ref[far])


def test_a_chunk_mixing_sub_texel_and_wide_sigmas():
    # Regression: in a chunk whose widest sigma (8 texels: radius 33) is far above its sub-texel
    # ones (0.8 texel: Miller's rows 0..~10), the discrete-Gaussian taps above the texels' start
    # orders must be 0 (they were read from stale scratch rows: NaN or wrong weights).
    h, w = 96, 128
    img = np.random.default_rng(4).random((h, w, 3)).astype(np.float32)
    mask = np.ones((h, w), bool)
    u = np.full((h, w), 0.1, np.float32)
    u[:, :12] = 0.01
    v = np.full((1, 1), 0.1, np.float32)
    out = ff.fir_fused(img, np.full(3, 0.08), u, v, mask)
    assert np.isfinite(out).all()
    st = np.stack([u, np.full((h, w), 0.1, np.float32)], -1)
    pts = np.array([[48, 20], [30, 40], [60, 13]])  # sub-texel sigma, within 33 texels of the strip
    ref = brute_force_at(img, 0.08, st, mask, pts, truncate=4.0)
    assert np.abs(out[pts[:, 0], pts[:, 1]] - ref).max() < 2e-5


@pytest.mark.parametrize("reach", [0, 3, 64])
@pytest.mark.parametrize("cw", [128, 100, 1])
def test_reach_and_chunks_marks_the_texels_and_chunks_within_reach_of_an_active_one(reach, cw):
    # Independently: a texel is needed where its column holds an active texel at most ``reach``
    # rows away (columns in several blocks); a row's chunk has bit 0 where it holds an active texel
    # and bit 1 where it holds a needed one.
    rng = np.random.default_rng(12)
    act = rng.random((150, 600)) > 0.995
    act[:, 599] |= np.arange(150) % 37 == 0  # (the last, partial chunk)
    need = np.zeros(act.shape, bool)
    rc = ff.reach_and_chunks(act, reach, cw, need)
    ref = np.zeros(act.shape, bool)
    for y, x in zip(*np.nonzero(act)):
        ref[max(0, y - reach): y + reach + 1, x] = True
    assert np.array_equal(need, ref)
    nc = -(-600 // cw)
    assert rc.shape == (150, nc)
    for c in range(nc):
        part = np.s_[:, c * cw:(c + 1) * cw]
        assert np.array_equal(rc[:, c] & 1, act[part].any(axis=1))
        assert np.array_equal(rc[:, c] >> 1, ref[part].any(axis=1))


def test_ratio_writes_the_ratio_of_the_plain_convolutions_at_the_active_texels_only():
    # Independently: the plain convolutions of f m and m (K + 1 planes) at every texel, divided in
    # numpy; ratio mode writes N / D into a larger image at out_at, at the active texels, and
    # leaves every other texel (and channel) of it as it was.
    rng = np.random.default_rng(21)
    h, w = 40, 70
    m = (rng.random((h, w)) > 0.3).astype(np.float32)
    f = rng.random((h, w, 2)).astype(np.float32)
    planes = np.concatenate([f * m[..., None], m[..., None]], axis=2)
    su = (0.05 + 0.05 * rng.random((h, w))).astype(np.float32)
    sv = np.full((1, 1), 0.08, np.float32)
    inside = np.ones((h, w), bool)
    full = ff.fir_fused(planes, np.full(3, 0.2), su, sv, inside, 4.0, plain=True)
    act = rng.random((h, w)) > 0.8
    dest = np.full((h + 9, w + 5, 4), -7.0, np.float32)
    ff.fir_fused(None, np.full(3, 0.2), su, sv, np.ones((1, 1), bool), 4.0, full=True, src=ff.planar(planes),
                 active=act, out=dest, out_chans=np.array([3, 1]), out_at=(6, 2), ratio=True, plain=True)
    want = dest.copy()
    want[:] = -7.0
    sub = want[6:6 + h, 2:2 + w]
    sub[..., 3][act] = (full[..., 0] / full[..., 2])[act]
    sub[..., 1][act] = (full[..., 1] / full[..., 2])[act]
    np.testing.assert_allclose(dest, want, rtol=2e-6, atol=1e-7)
    with pytest.raises(ValueError, match="ratio"):
        ff.fir_fused(planes, np.full(3, 0.2), su, sv, inside, 4.0, ratio=True)
    with pytest.raises(ValueError, match="out_at"):
        ff.fir_fused(planes, np.full(3, 0.2), su, sv, inside, 4.0, active=act, out=dest, out_at=(12, 0))


def test_vertical_extents_count_the_run_above_and_below_each_texel():
    # Independently, texel by texel: how many texels of the same column run lie above / below,
    # capped at cap, -1 outside the mask; int8 holds the FIR's cap (MAX_RADIUS + 1).
    rng = np.random.default_rng(17)
    mask = rng.random((300, 260)) > 0.05
    mask[:, 7] = True  # a column of one 300-texel run: counts reach the cap
    cap = ff.MAX_RADIUS + 1
    up, down = ff.vertical_extents(mask, cap)
    assert up.dtype == np.int8 and cap <= np.iinfo(np.int8).max
    for x in (0, 7, 100, 259):
        for y in range(300):
            if not mask[y, x]:
                assert up[y, x] == -1 and down[y, x] == -1
                continue
            a = 0
            while y - a - 1 >= 0 and mask[y - a - 1, x]:
                a += 1
            b = 0
            while y + b + 1 < 300 and mask[y + b + 1, x]:
                b += 1
            assert (up[y, x], down[y, x]) == (min(a, cap), min(b, cap))
    assert up[:, 7].max() == cap
    with pytest.raises(ValueError, match="127"):
        ff.vertical_extents(mask, 128)


def test_a_one_texel_image_honours_out_at_and_ratio():
    # Regression (a reviewer's repro): the one-texel shortcut wrote at out[0, 0] whatever out_at
    # said, and with ratio the band wrote the raw N and D planes there, undivided.
    one = np.ones((1, 1), bool)
    sp = np.full((1, 1), 0.1, np.float32)
    img = np.array([[[5.0, 6.0]]], np.float32)
    out = np.zeros((4, 5, 2), np.float32)
    ff.fir_fused(img, np.array([0.3, 0.3]), sp, sp, one, 4.0, active=one, out=out, out_at=(2, 3))
    want = np.zeros_like(out)
    want[2, 3] = [5.0, 6.0]  # (one texel: the normalised blur is the texel itself)
    np.testing.assert_allclose(out, want, rtol=1e-6)
    src = ff.planar(np.array([[[2.0, 1.0]]], np.float32), np.arange(2))
    out = np.zeros((4, 5, 2), np.float32)
    ff.fir_fused(None, np.array([0.3, 0.3]), sp, sp, one, 4.0, full=True, src=src, active=one, out=out,
                 out_chans=np.array([1]), out_at=(2, 3), ratio=True, plain=True)
    want = np.zeros_like(out)
    want[2, 3, 1] = 2.0  # N / D of one texel: 2 w0 / w0
    np.testing.assert_allclose(out, want, rtol=1e-6)
