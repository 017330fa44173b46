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


def _rms_inside_vs_brute_force(sigma_mm: float, quality: str, rng, npts: int) -> float:
    """RMS error of blur_mm on 176^2 white noise at 0.1 mm/texel, at ``npts`` texels 4 sigma inside."""
    n = 176
    img = np.random.default_rng(5).random((n, n, 3)).astype(np.float32)
    st = np.full((n, n, 2), 0.1, np.float32)
    mask = np.ones((n, n), bool)
    out = blur_mm(img, sigma_mm, st, mask, quality=quality)
    margin = int(4 * sigma_mm / 0.1) + 1
    pts = rng.integers(margin, n - margin, size=(npts, 2))
    ref = brute_force_at(img, sigma_mm, st, mask, pts)
    return float(np.sqrt(np.mean((out[pts[:, 0], pts[:, 1]] - ref) ** 2)))


def test_wide_blurs_match_brute_force():
    # The default level's reduced-resolution maps keep the full-resolution recursive
    # filter's accuracy class: RMS < 1e-4 on white noise in [0, 1] (bench: 1e-5 .. 3e-5).
    rng = np.random.default_rng(6)
    for sigma_mm in (0.75, 1.41):  # 7.5 and 14 texels: D = 2 and 4
        assert pyr.level_for(sigma_mm / 0.1) > 1
        assert _rms_inside_vs_brute_force(sigma_mm, "default", rng, 40) < 1e-4


def test_draft_level_near_its_coarse_minimum_matches_brute_force():
    # The draft level keeps coarse sigmas down to 1.6; there the coarse blur is the sampled Gaussian
    # (discrete_gaussian.COARSE_SWITCH_TEXELS), not Lindeberg's discrete one, whose fourth cumulant
    # (t, against a Gaussian's 0) showed after upsampling: RMS 1.1e-3 / 5.9e-4 / 2.1e-4 at
    # D = 2 / 4 / 8 with the discrete kernel, 1.8e-4 / 1.5e-4 / 7e-5 with the sampled one.
    rng = np.random.default_rng(6)
    for s_t, d, bound in ((3.61, 2, 2.5e-4), (7.26, 4, 2.5e-4), (14.5, 8, 1.2e-4)):
        assert pyr.level_for(s_t, coarse_min=1.6) == d
        coarse_sigma = np.sqrt((s_t**2 - pyr.extra_variance(d)) / d**2)
        assert 1.6 <= coarse_sigma < 2.0  # below the default switch: the case at stake
        assert _rms_inside_vs_brute_force(s_t * 0.1, "draft", rng, 60) < bound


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


# --- the kernels against a direct numpy transcription of the module docstring ---------------

_TAPS = np.array([pyr._W0, pyr._W1, pyr._W1, pyr._W0])


def _ref_decimate(v: np.ndarray) -> np.ndarray:
    """[1 3 3 1] / 8 centred between texels, decimated by 2, zero beyond the edges: (h, w, K) -> (h2, w2, K),
    coarse texel i from texels 2i-2 .. 2i+1, so that texel 0 is in coarse texels 0 and 1 as every texel is
    in two."""
    h, w, _ = v.shape
    h2, w2 = (h + 3) // 2, (w + 3) // 2
    p = np.zeros((h + 6, w + 6, v.shape[2]))
    p[2:h + 2, 2:w + 2] = v  # texel x at x + 2: taps 2i-2 .. 2i+1 at 2i .. 2i+3
    p = sum(t * p[:, s:s + 2 * w2:2] for s, t in enumerate(_TAPS))
    return sum(t * p[s:s + 2 * h2:2] for s, t in enumerate(_TAPS))


def _ref_down_first(img, labels, lab, box, su=None, sv=None):
    m = labels[box] == lab
    chans = [np.where(m[..., None], img[box], 0.0), m[..., None].astype(float)]
    if su is not None:  # the inverse squared spacings
        with np.errstate(divide="ignore", invalid="ignore"):
            chans += [np.where(m, 1.0 / su[box].astype(float) ** 2, 0.0)[..., None],
                      np.where(m, 1.0 / sv[box].astype(float) ** 2, 0.0)[..., None]]
    return _ref_decimate(np.concatenate(chans, axis=-1))


def _ref_upsample(coarse, d, labels, lab, box, chans, src, out):
    hc, wc, kk = coarse.shape
    out = out.astype(np.float64)
    off = -0.5 * (d - 1)  # coarse texel i at fine i d - (d - 1) / 2 of the box
    for y in range(box[0].start, box[0].stop):
        for x in range(box[1].start, box[1].stop):
            if labels[y, x] != lab:
                continue
            acc = np.zeros(kk)
            uy, ux = (y - box[0].start - off) / d, (x - box[1].start - off) / d
            iy, ix = int(np.floor(uy)), int(np.floor(ux))
            for cy, wy in ((iy, 1 - (uy - iy)), (iy + 1, uy - iy)):
                for cx, wx in ((ix, 1 - (ux - ix)), (ix + 1, ux - ix)):
                    if 0 <= cy < hc and 0 <= cx < wc:
                        acc += wy * wx * coarse[cy, cx]
            if acc[-1] > 1e-30:
                out[y, x, chans] = acc[:-1] / acc[-1]
            else:
                out[y, x, chans] = src[y, x, chans]
    return out


def _charts(h, w, seed):
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    mask = np.zeros((h, w), bool)
    for _ in range(6):
        cy, cx, r = rng.uniform(0, h), rng.uniform(0, w), rng.uniform(8, 40)
        mask |= (yy - cy) ** 2 + (xx - cx) ** 2 < r * r
    labels, n = ndimage.label(mask)
    return labels.astype(np.int32), ndimage.find_objects(labels), mask


@pytest.mark.parametrize("channels", [3, 2, 1])
@pytest.mark.parametrize("vary", [0, 1])
def test_pyramid_levels_match_the_reference(channels, vary):
    # Odd and even sizes, several row bands, a chart's box and the whole image; the texels of
    # other charts hold non-finite values, which must not reach the chart.
    h, w = 157, 134
    labels, boxes, mask = _charts(h, w, seed=channels + 3 * vary)
    rng = np.random.default_rng(1)
    img = rng.random((h, w, channels)).astype(np.float32)
    img[~mask] = np.nan
    lsu = (rng.random((h, w)) + 0.5).astype(np.float32)  # spacings (mm per texel)
    lsv = (rng.random((h, w)) + 0.5).astype(np.float32)
    lsu[~mask] = 0.0  # 1 / 0^2 = inf outside the chart, and NaN: neither reaches it
    lsv[~mask] = np.nan
    z = np.zeros((1, 1), np.float32)
    biggest = int(np.argmax([(b[0].stop - b[0].start) * (b[1].stop - b[1].start) for b in boxes])) + 1
    for lab, box in ((biggest, boxes[biggest - 1]), (1, (slice(0, h), slice(0, w)))):
        args = (lsu, lsv) if vary else (z, z)
        lev = pyr.down_first(img, labels, lab, box[0].start, box[0].stop, box[1].start, box[1].stop, *args, vary)
        ref = _ref_down_first(img, labels, lab, box, *((lsu, lsv) if vary else ()))
        assert lev.dtype == np.float32 and lev.shape == ref.shape
        np.testing.assert_allclose(lev, ref, rtol=2e-6, atol=2e-6)
        lev2 = pyr.down_next(lev)
        np.testing.assert_allclose(lev2, _ref_decimate(lev.astype(np.float64)), rtol=2e-6, atol=2e-6)


@pytest.mark.parametrize("factor", [2, 3, 4, 16])
def test_upsample_matches_the_reference(factor):
    # All channels at once (whole-texel stores), one channel, a permutation; coarse texels
    # with D = 0 fall back to ``src``; the texels of other charts are left alone.
    h, w = 141, 150
    labels, boxes, _ = _charts(h, w, seed=10 + factor)
    rng = np.random.default_rng(factor)
    src = rng.random((h, w, 3)).astype(np.float32)
    for lab in (1, len(boxes)):
        box = boxes[lab - 1]
        bh, bw = box[0].stop - box[0].start, box[1].stop - box[1].start
        hc, wc = (bh + factor) // factor + 1, (bw + factor) // factor + 1
        for chans in (np.arange(3), np.array([1]), np.array([2, 0])):
            coarse = (rng.random((hc, wc, len(chans) + 1)) + 0.1).astype(np.float32)
            coarse[rng.random((hc, wc)) < 0.15, -1] = 0.0
            coarse[:2, :2, -1] = 0.0  # a corner of D = 0: interpolated D = 0 there
            out = rng.random((h, w, 3)).astype(np.float32)
            ref = _ref_upsample(coarse.astype(np.float64), factor, labels, lab, box, chans, src, out)
            pyr.upsample(coarse, factor, labels, lab, box[0].start, box[0].stop, box[1].start, box[1].stop,
                         chans, src, out)
            # every texel, including the box's first D // 2 columns (left of coarse column 0)
            np.testing.assert_allclose(out, ref, rtol=2e-6, atol=1e-6)


def test_coarse_spacing_gives_the_remaining_variance():
    # A level carrying m / spacing^2: the coarse spacing makes the coarse sigma
    # sqrt(sigma_mm^2 mean(1 / spacing^2) - K(D)) / D (module docstring), computed here directly.
    rng = np.random.default_rng(3)
    h, w, cc, d, s = 9, 11, 3, 4, 1.3
    m = rng.random((h, w)) + 0.2
    inv_u = 1.0 / (0.05 + 0.1 * rng.random((h, w))) ** 2
    inv_v = 1.0 / (0.05 + 0.1 * rng.random((h, w))) ** 2
    level = np.zeros((h, w, cc + 3), np.float32)
    level[..., cc] = m
    level[..., cc + 1] = m * inv_u
    level[..., cc + 2] = m * inv_v
    # no weight (their spacings: the nearest texel with weight in the row): texel (0, 0), whose
    # nearest is (0, 1); texels 4..6 of row 2: 4 takes 3, 5 is as near 3 as 7 and takes the left
    # one, 6 takes 7; row 5, with no texel with weight: the largest spacing of the level
    level[0, 0, cc] = 0.0
    level[2, 4:7, cc] = 0.0
    level[5, :, cc] = 0.0
    su, sv, ranges = pyr.coarse_spacing(level, cc, s, d)
    k = pyr.extra_variance(d)
    weighted = level[..., cc] > 0
    for got, inv, rng_a in ((su, inv_u, ranges[0]), (sv, inv_v, ranges[1])):
        sig_c = np.sqrt(s * s * inv - k) / d  # coarse texels
        np.testing.assert_allclose((s / got)[weighted], sig_c[weighted], rtol=1e-5)
        assert got[0, 0] == got[0, 1]
        assert got[2, 4] == got[2, 3] and got[2, 5] == got[2, 3] and got[2, 6] == got[2, 7]
        # the ranges are the weighted texels' and hold every texel (row 5: their largest)
        assert rng_a == (float(got[weighted].min()), float(got[weighted].max()))
        assert (got[5] == rng_a[1]).all() and got.min() >= rng_a[0] and got.max() <= rng_a[1]
    bufs = (np.full(h * w + 5, -3.0, np.float32), np.full(h * w + 5, -3.0, np.float32))
    su2, sv2, ranges2 = pyr.coarse_spacing(level, cc, s, d, bufs)  # into reused buffers: the same
    assert np.array_equal(su2, su) and np.array_equal(sv2, sv) and ranges2 == ranges
    level[..., cc] = 0.0  # no texel with weight: empty ranges
    assert pyr.coarse_spacing(level, cc, s, d)[2] == ((np.inf, np.inf), (np.inf, np.inf))


def test_texel_levels_follow_the_coarse_sigma_rule():
    # Per texel, independently: the coarsest level keeping the narrow axis' coarse sigma
    # sqrt(s^2 - K(D)) / D >= cmin (level_for's rule), raised until the wide axis' is <= smax;
    # capped where no level fits the wide axis.
    rng = np.random.default_rng(0)
    h, w = 60, 90
    u = (0.002 + 0.4 * rng.random((h, w)) ** 2).astype(np.float32)
    v = (0.002 + 0.4 * rng.random((h, w)) ** 2).astype(np.float32)
    mask = rng.random((h, w)) > 0.1
    labels = np.where(mask, 1 + (np.arange(w)[None, :] >= 45), 0).astype(np.int32)
    s, cmin, smax = 0.75, 2.0, 15.75
    ref = np.full((h, w), -1)
    prom = cap = 0
    for y, x in zip(*np.nonzero(mask)):
        sn, sw = s / float(max(u[y, x], v[y, x])), s / float(min(u[y, x], v[y, x]))
        ln = max(lv for lv in range(5) if lv == 0 or sn**2 - pyr.extra_variance(2**lv) >= (cmin * 2**lv) ** 2)
        fit = [lv for lv in range(5) if (sw**2 - (pyr.extra_variance(2**lv) if lv else 0)) / 4**lv <= smax**2]
        lw = min(fit) if fit else 4
        ref[y, x] = max(ln, lw)
        prom += lw > ln
        cap += not fit
    counts, promoted, capped = pyr.texel_levels(u, v, mask, labels, 2, s, cmin, smax)
    code, zero, counts2, promoted2, capped2 = pyr.texel_codes(u, v, mask, labels, 2, s, cmin, smax)
    assert np.array_equal(code[mask] % 8, ref[mask]) and np.array_equal(code[mask] // 8, labels[mask])
    assert np.all(code[~mask] == -1) and np.array_equal(zero, mask & (ref == 0))
    for lab in (1, 2):
        assert counts[lab].tolist() == np.bincount(ref[labels == lab], minlength=5).tolist()
    assert counts[0].sum() == 0 and (promoted, capped) == (prom, cap) and prom > 0 and cap > 0
    assert np.array_equal(counts2, counts) and (promoted2, capped2) == (promoted, capped)
    bufs = (np.full((h, w), 99, np.int32), np.ones((h, w), bool))  # reused buffers: the same results
    code3, zero3 = pyr.texel_codes(u, v, mask, labels, 2, s, cmin, smax, out=bufs)[:2]
    assert code3 is bufs[0] and np.array_equal(code3, code) and np.array_equal(zero3, zero)
    # a level imposed on chart 2: its texels all take it, chart 1 keeps its own
    code, zero, counts2, _, _ = pyr.texel_codes(u, v, mask, labels, 2, s, cmin, smax, np.array([-1, -1, 3]))
    assert np.all(code[labels == 2] == 2 * 8 + 3) and np.array_equal(code[labels == 1] % 8, ref[labels == 1])
    assert counts2[2].tolist() == [0, 0, 0, int((labels == 2).sum()), 0] and not zero[labels == 2].any()


def test_texel_codes_with_uniform_or_infinite_spacing_labels_outside_the_mask_and_a_forced_chart():
    # The same rule, independently per texel, where U is one uniform spacing, V holds +inf (no
    # blur: the finest level), the labels go on outside the mask (a sub-mask of the charts), and
    # chart 1 has a level imposed: its texels neither count as promoted nor as capped.
    rng = np.random.default_rng(3)
    h, w = 41, 300  # rows with long runs and several chart changes
    u = np.full((1, 1), 0.05, np.float32)
    v = (0.002 + 0.3 * rng.random((h, w)) ** 2).astype(np.float32)
    v[rng.random((h, w)) < 0.05] = np.inf
    labels = (1 + (np.arange(w)[None, :] // 70) % 2 + np.zeros((h, 1), int)).astype(np.int32)
    mask = rng.random((h, w)) > 0.2
    s, cmin, smax = 0.6, 2.0, 15.75
    thr_n, thr_w = pyr.level_thresholds(s, cmin, smax)
    ref = np.full((h, w), -1)
    prom = cap = 0
    for y, x in zip(*np.nonzero(mask)):
        hi, lo = max(0.05, float(v[y, x])), min(0.05, float(v[y, x]))
        ln = int(sum(hi <= thr_n[lv] for lv in range(1, 5)))
        lw = int(sum(lo < thr_w[lv] for lv in range(5)))
        if labels[y, x] == 1:
            ref[y, x] = 8 + 2
        else:
            ref[y, x] = 16 + max(ln, min(lw, 4))
            prom += min(lw, 4) > ln
            cap += lw == 5
    force = np.array([-1, 2, -1])
    code, zero, counts, promoted, capped = pyr.texel_codes(u, v, mask, labels, 2, s, cmin, smax, force)
    assert np.array_equal(code, ref) and np.array_equal(zero, ref == 16)
    assert (promoted, capped) == (prom, cap) and prom > 0 and (ref[mask] % 8 == 0).any()
    for lab in (1, 2):
        assert counts[lab].tolist() == np.bincount(ref[labels * mask == lab] % 8, minlength=5).tolist()


@pytest.mark.parametrize("runs", [1, 10])
@pytest.mark.parametrize("box", [(0, 150, 0, 97), (7, 133, 11, 90)])
def test_coarse_needs_are_the_texels_upsampling_reads(box, runs):
    # Independently, per fine texel of level l >= 1 in the box: the coarse rows and columns
    # floor(u), floor(u) + 1 at u = (x - x0 + (D - 1) / 2) / D that exist in the level.
    # ``runs``: codes per texel, or ten runs of one code per row (as a chart's texels come).
    rng = np.random.default_rng(5)
    code = np.where(rng.random((150, 97)) > 0.2, 3 * 8 + rng.integers(0, 5, (150, 97)), 2 * 8 + 1).astype(np.int32)
    if runs > 1:
        starts = np.sort(rng.choice(97, 9, replace=False))
        cols = np.searchsorted(starts, np.arange(97), side="right")  # 10 runs per row
        code = np.take_along_axis(code, np.minimum(cols, 96)[None, :].repeat(150, 0), axis=1)
    y0, y1, x0, x1 = box
    hc, wc = (y1 - y0 + 3) // 2, (x1 - x0 + 3) // 2
    need = pyr.coarse_needs(code, 3, y0, y1, x0, x1, hc, wc)
    ref = np.zeros((5, hc, wc), bool)
    for y in range(y0, y1):
        for x in range(x0, x1):
            lev = code[y, x] - 24
            if 1 <= lev < 5:
                d = 2**lev
                iy = int(np.floor((y - y0 + (d - 1) / 2) / d))
                ix = int(np.floor((x - x0 + (d - 1) / 2) / d))
                for ry in (iy, iy + 1):
                    for rx in (ix, ix + 1):
                        if 0 <= ry < hc and 0 <= rx < wc:
                            ref[lev, ry, rx] = True
    assert ref[1:].any(axis=(1, 2)).all() and not ref[0].any()
    assert np.array_equal(need, ref)
    # into a reused buffer (larger, holding an earlier call's values): the same
    dirty = np.ones(ref.size + 13, bool)
    assert np.array_equal(pyr.coarse_needs(code, 3, y0, y1, x0, x1, hc, wc, dirty), ref)


@pytest.mark.parametrize("sigma_mm", [0.43, 1.41])  # 4.3 and 14 texels: D = 2 and 4
def test_wide_blurs_at_a_chart_border_are_as_accurate_as_inside(sigma_mm):
    """At a chart's first row and column (an image edge, or a chart border inside the image) the
    pyramid matches the brute-force normalised convolution as well as inside the chart. It used to
    be 20 to 40 times worse there (RMS 2e-3 to 4e-3 on white noise in [0, 1]): the decimation's taps
    started one texel late, so a box's first texels lost a quarter of their weight, and the coarse
    blur normalised its own windows at the border (pyramid module docstring)."""
    n = 224
    rng = np.random.default_rng(11)
    img = rng.random((n, n, 1)).astype(np.float32)
    st = np.full((n, n, 2), 0.1, np.float32)
    mask = np.zeros((n, n), bool)
    mask[:, 90:] = True  # a chart from the image's top edge, whose left border is inside the image
    assert pyr.level_for(sigma_mm / 0.1, coarse_min=2.0) > 1
    out = blur_mm(img, sigma_mm, st, mask)
    rows = rng.integers(60, n - 60, size=40)
    cols = rng.integers(150, n - 60, size=40)
    margin = int(4 * sigma_mm / 0.1) + 1
    inside = np.stack([rng.integers(margin, n - margin, 40), rng.integers(90 + margin, n - margin, 40)], 1)
    errs = {}
    for name, pts in (("left border", np.stack([rows, np.full(40, 90)], 1)),
                      ("top edge", np.stack([np.zeros(40, int), cols], 1)), ("inside", inside)):
        ref = brute_force_at(img, sigma_mm, st, mask, pts)
        errs[name] = float(np.sqrt(np.mean((out[pts[:, 0], pts[:, 1]] - ref) ** 2)))
    assert errs["inside"] < 1e-4
    assert errs["left border"] < max(3 * errs["inside"], 3e-5), errs
    assert errs["top edge"] < max(3 * errs["inside"], 3e-5), errs
