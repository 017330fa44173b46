"""``blur_mm`` / ``blur_stack``: accuracy against brute force, energy, chart safety, stretch, hard cases."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion.blur import METHODS, QUALITY_LEVELS, blur_mm, blur_stack
from skinbake.diffusion.brute_force import brute_force_at
from skinbake.errors import ParameterError

# d'Eon and Luebke 2007 (GPU Gems 3 ch. 14), REFERENCE 1.1: variances (mm^2) and weights.
VARIANCES = np.array([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
WEIGHTS = np.array([[0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.0],
                    [0.113, 0.007, 0.007], [0.358, 0.004, 0.0], [0.078, 0.0, 0.0]])

# Error tolerance on white noise in [0, 1], RMS over interior texels (issue: < 1e-3 of the range).
RMS_TOL = 1e-3
LEVELS = sorted(QUALITY_LEVELS)


def _noise(h, w, c=3, seed=0):
    return np.random.default_rng(seed).random((h, w, c)).astype(np.float32)


def _uniform(h, w, mm_per_texel):
    return np.full((h, w, 2), mm_per_texel, np.float32)


def _interior_points(h, w, margin, count=40, seed=3):
    rng = np.random.default_rng(seed)
    return np.stack([rng.integers(margin, h - margin, count), rng.integers(margin, w - margin, count)], axis=1)


@pytest.mark.parametrize("quality", LEVELS + ["fft"])
def test_flat_chart_matches_brute_force(quality):
    # Six published Gaussians at 4 texels/mm: sigma 0.32 .. 10.9 texels.
    h, w = 112, 120
    img = _noise(h, w)
    st = _uniform(h, w, 0.25)
    mask = np.ones((h, w), bool)
    maps = blur_stack(img, VARIANCES, st, mask, quality=quality)
    for v, m in zip(VARIANCES, maps):
        sigma = np.sqrt(v)
        margin = int(np.ceil(4 * sigma / 0.25)) + 1
        pts = _interior_points(h, w, margin)
        ref = brute_force_at(img, sigma, st, mask, pts)
        err = m[pts[:, 0], pts[:, 1]] - ref
        assert np.sqrt(np.mean(err**2)) < RMS_TOL, (quality, v)


@pytest.mark.parametrize("name", sorted(METHODS))
def test_every_method_blurs_a_channel_subset_as_the_copied_channels(name):
    from skinbake.diffusion.blur import Spacing

    h, w = 40, 48
    img = _noise(h, w, 5, seed=9)
    mask = np.ones((h, w), bool)
    mask[18:21, :] = False
    sp = Spacing(np.full((1, 1), 0.1, np.float32), np.full((1, 1), 0.1, np.float32))
    chans = np.array([3, 1])
    sig = np.array([0.3, 0.15])
    got = METHODS[name].run(img, sig, sp, mask, chans)
    ref = METHODS[name].run(np.ascontiguousarray(img[..., chans]), sig, sp, mask)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6)


def test_every_method_is_registered_with_a_level():
    assert set(QUALITY_LEVELS.values()) <= set(METHODS)
    with pytest.raises(ParameterError, match="valid"):
        blur_mm(_noise(8, 8), 0.1, _uniform(8, 8, 0.1), np.ones((8, 8), bool), quality="ultra")


def test_recombined_stack_on_impulse_reproduces_profile():
    # An impulse of value 1 in one texel of area A: map i is G(v_i, r) A, so
    # sum_i w_i map_i / A = R(r) = sum_i w_i G(v_i, r) (GPU Gems 3 eq. 14-3).
    from skinbake.diffusion.brute_force import kernel_1d

    n, spacing = 201, 0.2  # 5 texels/mm: sigma 0.4 .. 13.6 texels, the image spans +-7 sigma_6
    area = spacing**2
    img = np.zeros((n, n, 3), np.float32)
    img[n // 2, n // 2] = 1.0
    maps = blur_stack(img, VARIANCES, _uniform(n, n, spacing), np.ones((n, n), bool))
    combined = sum(WEIGHTS[i] * maps[i].astype(np.float64) for i in range(6)) / area
    # energy: the profile integrates to sum_i w_i per channel
    assert np.allclose(combined.sum(axis=(0, 1)) * area, WEIGHTS.sum(axis=0), atol=1e-4)
    # spread: the 2D second moment of R is sum_i w_i 2 v_i (mm^2), exact for each Gaussian
    yy, xx = (np.mgrid[0:n, 0:n] - n // 2) * spacing
    moment = (combined * (xx**2 + yy**2)[..., None]).sum(axis=(0, 1)) * area
    assert np.allclose(moment, (WEIGHTS * 2 * VARIANCES[:, None]).sum(axis=0), rtol=5e-3)
    # radial curve: R(r) with each Gaussian as the texture resolves it (sampled Gaussian,
    # or the discrete Gaussian below 2 texels), from r = 2 texels where R > 1e-3 R(0)
    r_texels = np.arange(2, 50)
    row = combined[n // 2, n // 2 + r_texels]
    ref = np.zeros((len(r_texels), 3))
    for i, v in enumerate(VARIANCES):
        k = kernel_1d(np.sqrt(v) / spacing)
        c = len(k) // 2
        k2 = np.zeros(60)
        k2[: min(60, c + 1)] = k[c : c + 60]
        ref += WEIGHTS[i][None, :] * (k2[r_texels] * k[c])[:, None] / area
    assert (np.abs(row - ref) / ref.max(axis=0)).max() < 1e-3
    big = ref > 1e-2 * ref.max(axis=0)
    assert (np.abs(row - ref)[big] / ref[big]).max() < 0.03
    # and where every Gaussian is resolved (sigma >= 2 texels contributes all of it), the
    # continuous profile itself: red from 8 to 26 texels (1.9 sigma_6)
    r = r_texels * spacing
    cont = sum(WEIGHTS[i][0] * np.exp(-(r**2) / (2 * v)) / (2 * np.pi * v) for i, v in enumerate(VARIANCES))
    far = (r_texels >= 8) & (r_texels <= 26)  # within the 4-sigma FIR support of map 5
    assert (np.abs(row[far, 0] - cont[far]) / cont[far].max()).max() < 5e-3
    # the FIR level follows the curve into its tail (the recursive filter's relative
    # error grows beyond 2 sigma, where the profile is < 1 % of its peak)
    fir = blur_stack(img, VARIANCES, _uniform(n, n, spacing), np.ones((n, n), bool), quality="high")
    row_fir = sum(WEIGHTS[i][0] * fir[i][n // 2, n // 2 + r_texels, 0].astype(np.float64) for i in range(6)) / area
    assert (np.abs(row_fir[far] - cont[far]) / cont[far]).max() < 0.01


def test_mean_preserved_and_constant_stays_constant():
    h, w = 96, 96
    img = _noise(h, w)
    st = _uniform(h, w, 0.25)
    mask = np.zeros((h, w), bool)
    mask[8:90, 5:80] = True
    mask[40:60, 30:50] = False  # a hole: non-convex chart
    for quality in LEVELS:
        out = blur_mm(img, 1.0, st, np.ones((h, w), bool), quality=quality)
        inner = slice(20, -20)
        assert abs(out[inner, inner].mean() - img[inner, inner].mean()) < 2e-3
        const = np.full((h, w, 3), 0.37, np.float32)
        out_c = blur_mm(const, 1.0, st, mask, quality=quality)
        assert np.abs(out_c[mask] - 0.37).max() < 1e-5  # normalised convolution, up to the borders


def test_no_energy_from_outside_a_chart():
    # A chart surrounded by a bright background, and a second bright chart across a one-texel gap.
    h, w = 80, 100
    img = np.full((h, w, 3), 1000.0, np.float32)
    chart = np.zeros((h, w), bool)
    chart[10:70, 10:50] = True
    img[chart] = _noise(h, w)[chart]
    other = np.zeros((h, w), bool)
    other[10:70, 51:90] = True  # column 50 is the gap
    mask = chart | other
    for quality in LEVELS + ["fft"]:
        out = blur_mm(img, 2.0, _uniform(h, w, 0.25), mask, quality=quality)
        assert out[chart].max() <= img[chart].max() + 1e-5
        assert out[chart].min() >= img[chart].min() - 1e-5
        assert np.allclose(out[other], 1000.0, rtol=1e-5)
        assert np.array_equal(out[~mask], img[~mask])  # outside texels returned unchanged


def test_stretch_halves_the_blur_in_texels_and_matches_in_world_space():
    # Layout A: 0.25 mm per texel along U; layout B: the same surface at 0.5 mm per
    # texel along U (the UVs take half the texels). A sinusoid of wavelength L mm
    # blurred by sigma keeps amplitude exp(-2 pi^2 sigma^2 / L^2) in both layouts.
    sigma, wavelength = 1.411, 16.0
    expected = np.exp(-2 * np.pi**2 * sigma**2 / wavelength**2)
    for su, w in ((0.25, 256), (0.5, 128)):
        h = 40
        x_mm = (np.arange(w) + 0.5) * su
        img = np.repeat(np.sin(2 * np.pi * x_mm / wavelength)[None, :, None], h, axis=0)
        img = np.repeat(img, 3, axis=2).astype(np.float32)
        st = np.stack([np.full((h, w), su), np.full((h, w), 0.25)], axis=-1).astype(np.float32)
        for quality in ("default", "high"):
            out = blur_mm(img, sigma, st, np.ones((h, w), bool), quality=quality)
            inner = slice(int(5 * sigma / su), w - int(5 * sigma / su))
            assert np.abs(out[h // 2, inner, 0] - expected * img[h // 2, inner, 0]).max() < 2e-3
    # impulse: variance along U in texels is (sigma / su)^2, a quarter in layout B
    img = np.zeros((41, 121, 1), np.float32)
    img[20, 60] = 1.0
    for su in (0.25, 0.5):
        st = np.stack([np.full((41, 121), su), np.full((41, 121), 0.25)], axis=-1).astype(np.float32)
        out = blur_mm(img, 0.75, st, np.ones((41, 121), bool))[20, :, 0].astype(np.float64)
        r = np.arange(121) - 60
        var_u = (out * r**2).sum() / out.sum()
        assert var_u == pytest.approx((0.75 / su) ** 2, rel=1e-2)


def test_varying_stretch_matches_brute_force_at_local_sigma():
    h, w = 96, 96
    img = _noise(h, w)
    yy, xx = np.mgrid[0:h, 0:w] / 95.0
    st = np.stack([0.25 * (1 + 0.3 * np.sin(np.pi * xx)), 0.25 * (1 + 0.2 * yy)], axis=-1).astype(np.float32)
    mask = np.ones((h, w), bool)
    pts = _interior_points(h, w, 30)
    ref = brute_force_at(img, 1.0, st, mask, pts)
    for quality in ("default", "high"):
        out = blur_mm(img, 1.0, st, mask, quality=quality)
        err = out[pts[:, 0], pts[:, 1]] - ref
        # the separable passes use the local sigma of each pass's texel: a smooth
        # stretch field differs from the point-wise reference by its gradient
        assert np.sqrt(np.mean(err**2)) < 5e-3


def test_per_channel_sigma():
    h, w = 80, 80
    img = _noise(h, w)
    st = _uniform(h, w, 0.25)
    sig = np.array([1.2, 0.6, 0.3])
    out = blur_mm(img, sig, st, np.ones((h, w), bool))
    pts = _interior_points(h, w, 22)
    ref = brute_force_at(img, sig, st, np.ones((h, w), bool), pts)
    assert np.sqrt(np.mean((out[pts[:, 0], pts[:, 1]] - ref) ** 2)) < RMS_TOL


def test_incremental_composition_matches_direct_in_the_interior():
    h, w = 128, 128
    img = _noise(h, w)
    st = _uniform(h, w, 0.25)
    mask = np.ones((h, w), bool)
    direct = blur_stack(img, VARIANCES[:5], st, mask, quality="high")
    inc = blur_stack(img, VARIANCES[:5], st, mask, quality="high", incremental=True)
    inner = slice(30, -30)
    for a, b in zip(direct, inc):
        assert np.sqrt(np.mean((a[inner, inner] - b[inner, inner]) ** 2)) < RMS_TOL


@pytest.mark.parametrize("quality", LEVELS + ["fft"])
def test_hard_cases_stay_finite(quality):
    h, w = 48, 72  # non-square
    img = (_noise(h, w) * 5e4).astype(np.float32)  # HDR
    st = _uniform(h, w, 0.2)
    st[5:10, 5:10] = 0.0  # zero stretch (collapsed triangles)
    st[20:25, 20:30, 0] = np.inf  # infinite stretch
    st[30:32, 40:50] = np.nan  # undefined
    mask = np.zeros((h, w), bool)
    mask[2:46, 2:60] = True
    mask[40, 66] = True  # one-texel chart
    for sigma in (1e6, 0.0, 0.01, (0.05, 3.0, 1e3)):
        out = blur_mm(img, sigma, st, mask, quality=quality)
        assert out.shape == img.shape and out.dtype == np.float32
        assert np.isfinite(out).all()
        assert out[40, 66].tolist() == pytest.approx(img[40, 66].tolist(), rel=1e-6)
        assert out[mask].max() <= img[mask].max() * (1 + 1e-5)
    # sigma larger than the chart: close to the chart's mean
    const_chart = np.where(mask[..., None], img, 0.0)
    out = blur_mm(const_chart, 1e6, _uniform(h, w, 0.2), mask, quality=quality)
    block = out[2:46, 2:60]
    assert np.abs(block - img[2:46, 2:60].mean(axis=(0, 1))).max() < 0.05 * img.max()


def test_input_types_and_errors():
    h, w = 16, 24
    st = _uniform(h, w, 0.2)
    mask = np.ones((h, w), bool)
    img16 = _noise(h, w).astype(np.float16)
    assert blur_mm(img16, 0.3, st, mask).dtype == np.float32
    gray = _noise(h, w)[..., 0]
    assert blur_mm(gray, 0.3, st, mask).shape == (h, w)
    with pytest.raises(ParameterError, match="integer"):
        blur_mm((_noise(h, w) * 255).astype(np.uint8), 0.3, st, mask)
    with pytest.raises(ParameterError, match="stretch"):
        blur_mm(_noise(h, w), 0.3, st[:, :-1], mask)
    with pytest.raises(ParameterError, match="mask"):
        blur_mm(_noise(h, w), 0.3, st, mask[:-1])
    with pytest.raises(ParameterError, match="sigma"):
        blur_mm(_noise(h, w), -1.0, st, mask)
    with pytest.raises(ParameterError, match="sigma"):
        blur_mm(_noise(h, w), (0.1, 0.2), st, mask)
    # wrong types are parameter errors too, not numpy's ValueError or TypeError
    with pytest.raises(ParameterError, match="sigma_mm must be numbers"):
        blur_mm(_noise(h, w), ["a", "b", "c"], st, mask)
    with pytest.raises(ParameterError, match="variances_mm2 must be numbers"):
        blur_stack(_noise(h, w), [{"v": 1}], st, mask)
    with pytest.raises(ParameterError, match="unknown blur quality"):
        blur_mm(_noise(h, w), 0.3, st, mask, quality=["default"])
    bad = _noise(h, w)
    bad[3, 4, 1] = np.nan
    with pytest.raises(ParameterError, match="x=4, y=3"):
        blur_mm(bad, 0.3, st, mask)
    with pytest.raises(ParameterError, match="no finite positive"):
        blur_mm(_noise(h, w), 0.3, np.full((h, w, 2), np.nan, np.float32), mask)
    empty = blur_mm(_noise(h, w), 0.3, st, np.zeros((h, w), bool))
    assert np.array_equal(empty, _noise(h, w))


def test_mask_must_be_bool_or_zero_one_and_stats_a_list():
    h, w = 16, 24
    st = _uniform(h, w, 0.2)
    img = _noise(h, w)
    mask = np.zeros((h, w), bool)
    mask[2:14, 3:20] = True
    ref = blur_mm(img, 0.3, st, mask)
    # 0 / 1 numbers are the same mask as the bool one
    for dtype in (np.uint8, np.int32, np.float32):
        assert np.array_equal(blur_mm(img, 0.3, st, mask.astype(dtype)), ref)
    # a soft mask (coverage 0.5 at a texel) would silently become True: an error naming the texel
    soft = mask.astype(np.float32)
    soft[5, 7] = 0.5
    with pytest.raises(ParameterError, match=r"0\.5.*x=7, y=5"):
        blur_mm(img, 0.3, st, soft)
    with pytest.raises(ParameterError, match="x=1, y=0"):
        blur_stack(img, [0.01], st, np.where(np.arange(w)[None, :] == 1, np.nan, 1.0) * np.ones((h, 1)))
    with pytest.raises(ParameterError, match="x=0, y=0"):
        blur_mm(img, 0.3, st, np.full((h, w), 255, np.uint8))  # an 8-bit mask image, not decoded
    with pytest.raises(ParameterError, match="mask must be bool"):
        blur_mm(img, 0.3, st, np.full((h, w), "a"))
    with pytest.raises(ParameterError, match="stats must be a list"):
        blur_stack(img, [0.01], st, mask, stats={})
    stats: list = []
    blur_stack(img, [0.01, 0.04], st, mask, stats=stats)
    assert len(stats) == 2


@pytest.mark.parametrize("quality", LEVELS + ["fft", "iir_vyv5", "iir_vyv5_pyramid"])
def test_extreme_finite_sigmas_and_values(quality):
    """A sigma of 1e200 mm blurs as one wider than the image (the local cap, here 2 * 40 + 1 texels
    of 0.1 mm) where its square overflowed a float (an OverflowError in the pyramid's level choice
    until Dec 25 2026); an image near float32's maximum blurs as the same image scaled down (a
    Gaussian is linear), where the filters' pair sums overflowed to inf."""
    h, w = 40, 32
    st = _uniform(h, w, 0.1)
    st[3:6, 3:6] = np.inf  # (no blur there; the cap takes the widest finite spacing)
    mask = np.zeros((h, w), bool)
    mask[2:38, 2:24] = True
    img = _noise(h, w)
    huge = blur_mm(img, 1e200, st, mask, quality=quality)
    assert np.array_equal(huge, blur_mm(img, 0.1 * (2 * 40 + 1), st, mask, quality=quality))
    assert np.isfinite(huge).all()
    top = np.float32(np.finfo(np.float32).max)
    big = blur_mm(img * top, 0.3, st, mask, quality=quality)
    ref = blur_mm(img, 0.3, st, mask, quality=quality).astype(np.float64) * float(top)
    assert np.isfinite(big).all()
    assert np.abs(big.astype(np.float64) - ref)[mask].max() <= 1e-6 * float(top)
    stack = blur_stack(img * top, [0.01, 0.09], st, mask, quality=quality, incremental=True)
    plain = blur_stack(img, [0.01, 0.09], st, mask, quality=quality, incremental=True)
    for a, b in zip(stack, plain):
        assert np.abs(a.astype(np.float64) - b.astype(np.float64) * float(top))[mask].max() <= 1e-6 * float(top)


def test_stretch_maps_of_any_real_dtype_and_others_refused():
    """float16 and integer stretch maps blur as their float32 values (float16 reached a numba
    kernel that has no float16 and raised NotImplementedError); object arrays are refused."""
    h, w = 16, 24
    img, mask = _noise(h, w), np.ones((h, w), bool)
    st = _uniform(h, w, 0.25)
    want = blur_mm(img, 0.6, st, mask)
    for dtype in (np.float16, np.float64, np.int32):
        got = blur_mm(img, 0.6, (st * 4).astype(dtype) / 4 if dtype is np.int32 else st.astype(dtype), mask)
        assert np.array_equal(got, want), dtype
    with pytest.raises(ParameterError, match="stretch_mm_per_texel must be real numbers"):
        blur_mm(img, 0.6, st.astype(object), mask)


@pytest.mark.parametrize("quality", ["default", "high"])
@pytest.mark.parametrize("chart", ["ring", "corner"])
def test_pyramid_levels_match_brute_force_beside_concave_borders(quality, chart):
    """A square ring 6 texels wide and an L of two 6-texel arms (uniform 0.1 mm per texel), at sigmas
    the pyramid takes to D = 2 and 4: every chart texel within 1e-3 of the 2D normalised
    convolution over the chart (white noise in [0, 1]). The coarse blurs convolve the whole chart
    box; convolved over runs of the chart they were off by up to 4.5e-2 beside the inner corners,
    the column pass missing the row pass's values off the chart (Dec 25 2026)."""
    h = w = 128
    img = _noise(h, w, 1, seed=1)
    st = _uniform(h, w, 0.1)
    mask = np.zeros((h, w), bool)
    if chart == "ring":
        mask[30:90, 30:90] = True
        mask[36:84, 36:84] = False
    else:
        mask[30:90, 30:36] = True
        mask[30:36, 30:90] = True
    pts = np.argwhere(mask)
    for sigma in (0.6, 1.0, 2.0):
        ref = brute_force_at(img, sigma, st, mask, pts, truncate=8)
        got = blur_mm(img, sigma, st, mask, quality=quality)[pts[:, 0], pts[:, 1]]
        assert np.abs(got - ref).max() < 1e-3, sigma


@pytest.mark.parametrize("quality", ["reference", "fir"])
def test_full_resolution_fir_is_exact_beside_concave_borders_at_sigmas_past_the_fused_radius(quality):
    """The ring chart and a rectangle (two charts), sigmas of 20 and 30 texels (one per channel), past
    the fused FIR's 64 taps that the exact-border pass used: every chart texel within 1e-6 of the 2D
    normalised convolution. Those texels kept the per-run normalisation: 4.3e-2 off on the ring."""
    h = w = 128
    img = _noise(h, w, 2, seed=1)
    st = _uniform(h, w, 0.1)
    mask = np.zeros((h, w), bool)
    mask[30:90, 30:90] = True
    mask[36:84, 36:84] = False
    mask[100:110, 100:120] = True
    pts = np.argwhere(mask)
    ref = brute_force_at(img, (2.0, 3.0), st, mask, pts, truncate=8)
    got = blur_mm(img, (2.0, 3.0), st, mask, quality=quality)[pts[:, 0], pts[:, 1]]
    assert np.abs(got - ref).max() < 1e-6


def test_stack_stats_report_per_texel_levels_and_anisotropic_texels():
    # A chart with a strip of extreme anisotropy (U spacing 0.004 mm: sigma_u 75 texels for map 3;
    # V spacing 0.1 mm): the strip's narrow axis cannot keep a coarse level's minimum while its wide
    # axis fits the FIR, so its texels are promoted; the stats say so, per map, and the maps stay
    # finite and close to the brute force away from the strip (there at D = 2, coarse sigma 2.1).
    h, w = 96, 128
    img = _noise(h, w, seed=4)
    mask = np.ones((h, w), bool)
    st = _uniform(h, w, 0.1)
    st[:, :12, 0] = 0.004
    stats = []
    maps = blur_stack(img, VARIANCES[:3], st, mask, stats=stats)
    assert len(stats) == 3 and all(np.isfinite(m).all() for m in maps)
    (s3, per_level, promoted, capped), = stats[2]
    assert s3 == pytest.approx(np.sqrt(VARIANCES[2])) and per_level.sum() == h * w
    assert promoted == 12 * h and capped == 0 and per_level.tolist() == [0, (w - 12) * h, 0, 12 * h, 0]
    pts = np.array([[48, 60], [20, 100], [70, 40]])
    ref = brute_force_at(img, np.sqrt(VARIANCES[2]), st, mask, pts)
    assert np.abs(maps[2][pts[:, 0], pts[:, 1]] - ref).max() < 5e-4  # level 1, coarse sigma 2.1 (module doc)


def test_constants_mirrored_to_keep_blur_free_of_numba_match_their_modules():
    # blur.py repeats two constants so that importing it loads no numba module
    from skinbake.diffusion import blur, fir_fused, pyramid

    assert blur._FIR_MAX_RADIUS == fir_fused.MAX_RADIUS
    assert blur.COARSE_MIN_SIGMA_ == pyramid.COARSE_MIN_SIGMA
    assert blur.METHODS["fir_pyramid"].run is not None
    assert blur._fused(4.0).max_sigma_texels == fir_fused.max_sigma_texels(4.0)


def test_the_stack_keeps_the_chart_distance_capped_at_255_in_bytes():
    """Spacing.distance: the chessboard distance capped at 255 (uint8), which changes no border
    target: a target's distance is at most the FIR's tap radius (MAX_RADIUS, below 255)."""
    from skinbake.diffusion import fir_fused
    from skinbake.diffusion.blur import Spacing
    from skinbake.diffusion.chart_borders import chessboard_distance

    n = 600
    mask = np.ones((n, n), bool)
    mask[:, :3] = False  # distances up to 597 along x
    sp = Spacing(np.full((1, 1), 0.1, np.float32), np.full((1, 1), 0.1, np.float32))
    got = sp.distance(mask)
    assert got.dtype == np.uint8 and sp.distance(mask) is got
    assert np.array_equal(got, np.minimum(chessboard_distance(mask), 255))
    assert got.max() == 255 and fir_fused.MAX_RADIUS < 255


def test_the_plan_samples_are_contiguous_copies_of_every_fourth_texel_made_once_per_mask():
    """Spacing.sampled: the per-texel pyramid's plan reads (u, v, mask, labels)[::4, ::4]; the copies
    hold exactly those values, are C-contiguous, are made once per mask, and a (1, 1) uniform
    spacing stays (1, 1)."""
    from skinbake.diffusion.blur import Spacing

    rng = np.random.default_rng(3)
    u = rng.random((37, 50), dtype=np.float32) + 0.05
    v = np.full((1, 1), 0.2, np.float32)
    mask = rng.random((37, 50)) < 0.8
    labels = rng.integers(0, 5, (37, 50)).astype(np.int32)
    sp = Spacing(u, v)
    su, sv, sm, sl = sp.sampled(mask, labels)
    for got, full in ((su, u), (sm, mask), (sl, labels)):
        assert got.flags.c_contiguous and np.array_equal(got, full[::4, ::4])
    assert sv is v
    assert sp.sampled(mask, labels)[0] is su  # cached
    other = mask.copy()
    assert sp.sampled(other, labels)[0] is not su  # a new mask: new copies


def test_a_charts_input_carries_the_ranges_of_its_box_spacings():
    """Spacing.chart_input: the exact-border FIR of each map reads the box's spacing ranges from the
    cache instead of scanning the box (four passes); they are the min / max of the spacings it
    returns (U filled beside the chart, V as it is), per chart, and the cache holds them per image."""
    from scipy import ndimage

    from skinbake.diffusion.blur import Spacing

    rng = np.random.default_rng(8)
    n = 64
    mask = np.zeros((n, n), bool)
    mask[4:30, 6:50] = True
    mask[40:60, 10:20] = True
    mask[10:20, 20:30] = False  # (a hole: U is filled there from the row's chart texels)
    u = rng.uniform(0.05, 0.4, (n, n)).astype(np.float32)
    v = rng.uniform(0.05, 0.4, (n, n)).astype(np.float32)
    img = rng.random((n, n, 3), dtype=np.float32)
    sp = Spacing(u, v)
    labels, nlab = ndimage.label(mask)
    assert nlab == 2
    for lab in (1, 2):
        box, _, su, sv, ext = sp.chart_input(img, mask, lab)
        assert ext == ((float(su.min()), float(su.max())), (float(sv.min()), float(sv.max())))
        inside = labels[box] == lab
        assert ext[0][1] >= float(u[box][inside].max()) and ext[1] == (float(v[box].min()), float(v[box].max()))
        assert sp.chart_input(img, mask, lab)[4] is ext  # once per image


def test_per_channel_sigmas_take_each_groups_own_pyramid_level_under_uniform_stretch():
    """One call with per-channel sigmas (1.18, 0.26, 0.16 mm at 0.2 mm per texel: levels D = 2, 1, 1)
    equals one call per sigma, channel by channel: each group of equal sigma takes its own level.
    Before Dec 25 2026 every group took the narrowest group's level, and the wide channel differed
    from its own call by 4e-4 (run at full resolution where its own call takes the pyramid)."""
    rng = np.random.default_rng(11)
    img = rng.normal(size=(96, 120, 3)).astype(np.float32)
    stretch = np.full((96, 120, 2), 0.2, np.float32)
    mask = np.zeros((96, 120), bool)
    mask[4:90, 6:70] = True
    mask[10:60, 80:116] = True
    sig = np.array([1.17595417, 0.26101609, 0.15739187])
    together = blur_mm(img, sig, stretch, mask)
    for c, s in enumerate(sig):
        alone = blur_mm(img[..., c], s, stretch, mask)
        np.testing.assert_allclose(together[..., c], alone, rtol=0, atol=1e-6)
