"""Texels near a non-rectangular chart's border: the 2D normalised convolution (:mod:`skinbake.diffusion.chart_borders`)."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion import chart_borders as cb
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


@pytest.mark.parametrize("varying", ["u", "v"])
def test_the_targets_with_one_axis_of_uniform_stretch_are_the_stated_ones(varying):
    """Each axis's spacing is (1, 1) or (H, W) on its own; the kernel took both as uniform only when
    both were, and otherwise read the (1, 1) one at (y, x): memory past the array, so a varying run
    of calls got different targets (749-845 of 2785 texels wrong)."""
    from skinbake.diffusion.chart_borders import chessboard_distance, targets

    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    mask = (yy - 48) ** 2 + (xx - 48) ** 2 < 40**2
    vary = np.where(yy < 48, 0.1, 0.05).astype(np.float32)
    one = np.full((1, 1), 0.1, np.float32)
    su, sv = (vary, one) if varying == "u" else (one, vary)
    dist = chessboard_distance(mask)
    got = targets(dist, mask, su, sv, 0.3, 6.0, 63.0 / 6.0)
    narrow = np.minimum(np.broadcast_to(su, mask.shape), np.broadcast_to(sv, mask.shape))
    want = mask & (dist <= np.ceil(6.0 * 0.3 / narrow))
    assert np.array_equal(got, want)
    for _ in range(5):
        assert np.array_equal(targets(dist, mask, su, sv, 0.3, 6.0, 63.0 / 6.0), want)



def test_the_targets_match_their_definition_on_random_spacings():
    """The kernel's division-free form against the definition in numpy: a mask texel (within
    ``active``) whose sigma over its narrower spacing is at most smax and whose chessboard distance
    is at most ceil(truncate sigma / narrow); +inf spacing (no blur) and 0 (left to the recursive
    filter) are never targets."""
    from skinbake.diffusion.chart_borders import chessboard_distance, targets

    rng = np.random.default_rng(31)
    n = 120
    yy, xx = np.mgrid[0:n, 0:n]
    mask = ((yy - 60) ** 2 + (xx - 55) ** 2 < 50**2) & (rng.random((n, n)) > 0.02)
    su = rng.uniform(0.005, 0.3, (n, n)).astype(np.float32)
    sv = rng.uniform(0.005, 0.3, (n, n)).astype(np.float32)
    su[rng.random((n, n)) < 0.02] = np.inf
    sv[rng.random((n, n)) < 0.02] = 0.0
    active = rng.random((n, n)) > 0.3
    dist = chessboard_distance(mask)
    narrow = np.minimum(su, sv).astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = 0.3 / narrow
        want = mask & active & (narrow > 0) & (s <= 10.5) & (dist <= np.ceil(4.0 * s))
    got = targets(dist, mask, su, sv, 0.3, 4.0, 10.5, active)
    assert np.array_equal(got, want) and 100 < want.sum() < mask.sum()
    assert np.array_equal(targets(dist, mask, su, sv, 0.3, 4.0, 10.5), want | (mask & ~active & (narrow > 0)
                          & (s <= 10.5) & (dist <= np.ceil(4.0 * s))))

def test_a_varying_stretch_keeps_the_border_close_to_the_brute_force():
    """U spacing that depends on x only, V on y only: the FIR's per-pass kernels are then the brute
    force's own, so it is an exact reference. Outside the chart the row pass takes the nearest chart
    texel's U spacing of its row; the chart's median there left an RMS of 4e-3 at the border (1.8e-2
    normalised per run)."""
    n = 112
    yy, xx = np.mgrid[0:n, 0:n]
    mask = (yy - 56) ** 2 + (xx - 56) ** 2 < 46**2
    st = np.stack([0.05 + 0.1 * xx / n, 0.06 + 0.08 * yy / n], axis=-1).astype(np.float32)
    img = np.random.default_rng(4).random((n, n, 1)).astype(np.float32)
    from scipy import ndimage

    border = mask & ~ndimage.binary_erosion(mask, iterations=3)
    pts = np.argwhere(border)[::3]
    out = blur_mm(img, 0.3, st, mask, quality="high")
    ref = brute_force_at(img, 0.3, st, mask, pts, truncate=5.0)
    err = out[pts[:, 0], pts[:, 1]] - ref
    assert np.sqrt(np.mean(err**2)) < 1e-3 and np.isfinite(out).all()


def test_a_zero_stretch_texel_in_one_chart_leaves_the_others_exact():
    """Zero stretch (the widest blur) sends a call to the recursive filter, which normalises per run:
    one such texel in chart A used to take every chart there (chart B's border RMS 1.3e-2 at
    default). The charts with zero stretch now take a call of their own."""
    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    a = (yy - 30) ** 2 + (xx - 25) ** 2 < 18**2
    b = (yy - 60) ** 2 + (xx - 70) ** 2 < 20**2
    mask = a | b
    st = np.full((n, n, 2), 0.1, np.float32)
    st[30, 25] = 0.0
    img = np.random.default_rng(6).random((n, n, 1)).astype(np.float32)
    from scipy import ndimage

    border_b = b & ~ndimage.binary_erosion(b, iterations=3)
    pts = np.argwhere(border_b)[::2]
    out = blur_mm(img, 0.3, st, mask, quality="default")
    ref = brute_force_at(img, 0.3, st, mask, pts, truncate=4.0)
    assert np.abs(out[pts[:, 0], pts[:, 1]] - ref).max() < 1e-5
    assert np.isfinite(out).all() and np.array_equal(out[~mask], img[~mask])


def _row_nearest_brute(sp, labels, lab, box):
    """Texel by texel: the nearest chart texel of the row (the left one at a tie), else the chart's median."""
    part = sp[box]
    inside = labels[box] == lab
    out = part.astype(np.float32).copy()
    med = np.float32(np.median(part[inside]))
    for y in range(part.shape[0]):
        cols = np.flatnonzero(inside[y])
        for x in range(part.shape[1]):
            if inside[y, x]:
                continue
            if not len(cols):
                out[y, x] = med
                continue
            d = np.abs(cols - x)
            best = cols[d == d.min()].min()  # (a tie: the left one)
            out[y, x] = part[y, best]
    return out


def test_row_nearest_matches_a_texel_by_texel_search():
    rng = np.random.default_rng(5)
    labels = rng.integers(0, 3, (23, 31)).astype(np.int32)
    labels[7] = 0  # a row without chart 1
    labels[9, ::2] = 1  # ties between two chart texels
    sp = rng.random((40, 50)).astype(np.float32)
    full = np.zeros((40, 50), np.int32)
    full[5:28, 11:42] = labels
    box = (slice(5, 28), slice(11, 42))
    got = cb.row_nearest(sp, full, 1, box)
    np.testing.assert_array_equal(got, _row_nearest_brute(sp, full, 1, box))


def test_chart_input_is_the_masked_planar_image_and_its_indicator():
    from skinbake.diffusion.fir_fused import PAD, planar

    rng = np.random.default_rng(6)
    img = rng.random((20, 30, 3)).astype(np.float32)
    labels = rng.integers(0, 3, (20, 30)).astype(np.int32)
    box = (slice(3, 17), slice(4, 25))
    sub, su, sv = cb.chart_input(img, labels, 2, box, np.ones((1, 1), np.float32), img[..., 0])
    inside = (labels[box] == 2)
    want = np.concatenate([img[box] * inside[..., None], inside[..., None]], axis=2).astype(np.float32)
    np.testing.assert_array_equal(sub, planar(want))
    assert sub.shape == (4, 14, 21 + 2 * PAD)
    assert su.shape == (1, 1)
    np.testing.assert_array_equal(sv, img[box][..., 0])


def test_chessboard_distance_matches_a_brute_force_search():
    rng = np.random.default_rng(7)
    mask = rng.random((19, 27)) > 0.15
    mask[3:15, 4:22] = True  # a block whose centre is several texels from the nearest outside texel
    got = cb.chessboard_distance(mask)
    oy, ox = np.nonzero(~mask)
    want = np.zeros(mask.shape, np.int32)
    for y, x in zip(*np.nonzero(mask)):
        want[y, x] = np.min(np.maximum(np.abs(oy - y), np.abs(ox - x)))
    np.testing.assert_array_equal(got, want)
    assert got.max() >= 5
    assert (cb.chessboard_distance(np.ones((4, 5), bool)) == np.iinfo(np.int32).max).all()


def _random_charts(seed: int, n: int = 200):
    """Two discs (one with a hole) and scattered holes, random spacings with +inf and 0 among them."""
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:n, 0:n]
    mask = (((yy - 90) ** 2 + (xx - 90) ** 2 < 85**2) & ((yy - 90) ** 2 + (xx - 100) ** 2 > 15**2)) \
        | ((yy - 170) ** 2 + (xx - 175) ** 2 < 22**2)
    mask &= rng.random((n, n)) > 0.01
    su = rng.uniform(0.005, 0.3, (n, n)).astype(np.float32)
    sv = rng.uniform(0.005, 0.3, (n, n)).astype(np.float32)
    su[rng.random((n, n)) < 0.02] = np.inf
    sv[rng.random((n, n)) < 0.02] = 0.0
    labels, nlab = ndimage.label(mask)
    dist = np.minimum(cb.chessboard_distance(mask), 255).astype(np.uint8)
    return rng, mask, su, sv, labels.astype(np.int32), nlab, dist


def test_band_lists_are_the_texels_within_the_depth_per_chart():
    """Each chart's list against numpy's definition: its mask texels within ``depth`` of a texel
    outside, in raster order."""
    _, mask, _, _, labels, nlab, dist = _random_charts(5)
    band, starts = cb.band_lists(dist, mask, labels, nlab, 20)
    assert len(starts) == nlab + 2 and starts[-1] == len(band)
    for lab in range(1, nlab + 1):
        want = np.flatnonzero(mask & (labels == lab) & (dist <= 20))
        assert np.array_equal(band[starts[lab]:starts[lab + 1]], want)
    assert starts[1] == 0  # (nothing outside the mask)


@pytest.mark.parametrize("sigma", [0.05, 0.3, 1.2])
@pytest.mark.parametrize("with_active", [False, True])
def test_band_targets_are_the_whole_image_targets(sigma, with_active):
    """redo_borders looks for targets in the border band only: the band (depth from band_depth) and
    the per-texel rule give exactly targets()' set, also where sigma reaches the tap cap (sigma 1.2 mm
    over 0.005-0.3 mm spacings: up to 240 texels, capped at smax = 15.75), with +inf and 0 spacings,
    and within ``active``; the deepest target lies within band_depth."""
    from skinbake.diffusion.fir_fused import max_sigma_texels

    rng, mask, su, sv, labels, nlab, dist = _random_charts(11)
    active = (rng.random(mask.shape) > 0.3) if with_active else None
    smax = max_sigma_texels(4.0)
    depth = cb.band_depth(4.0, smax)
    band, _ = cb.band_lists(dist, mask, labels, nlab, depth)
    keep = cb.band_targets(band, dist, mask.shape, su, sv, sigma, 4.0, smax, active)
    want = cb.targets(dist, mask, su, sv, sigma, 4.0, smax, active)
    assert np.array_equal(np.sort(band[keep]), np.flatnonzero(want))
    assert want.sum() > 100 and dist[want].max() <= depth
    one = np.full((1, 1), 0.02, np.float32)  # a uniform axis
    keep = cb.band_targets(band, dist, mask.shape, one, sv, sigma, 4.0, smax, active)
    assert np.array_equal(np.sort(band[keep]), np.flatnonzero(cb.targets(dist, mask, one, sv, sigma, 4.0, smax,
                                                                         active)))


def test_band_depth_is_reached():
    """A texel at the sigma cap whose window just reaches outside: its distance is band_depth - 1
    (= truncate smax when that is whole, the rule's strict inequality), within the band; one texel
    deeper is not a target."""
    n = 160
    mask = np.zeros((n, n), bool)
    mask[5:155, 5:155] = True
    dist = np.minimum(cb.chessboard_distance(mask), 255).astype(np.uint8)
    sp = np.full((1, 1), 0.125, np.float32)  # (sigma = smax spacing exactly in binary)
    smax = 15.75
    got = cb.targets(dist, mask, sp, sp, smax * 0.125, 4.0, smax)
    assert dist[got].max() == 63 and cb.band_depth(4.0, smax) == 64
