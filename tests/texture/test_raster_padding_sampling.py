"""UV rasterisation, chart padding and bilinear sampling against brute-force references."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.texture.padding import pad_charts
from skinbake.texture.raster import rasterize_uv
from skinbake.texture.sampling import sample_bilinear, texel_uv


def brute_inside(tri_uv, w, h):
    """Reference coverage: texel centres inside the triangle by signed areas (independent code)."""
    uv = texel_uv(w, h).reshape(-1, 2)
    a, b, c = tri_uv

    def cross(p, q, r):
        return (q[0] - p[0]) * (r[:, 1] - p[1]) - (q[1] - p[1]) * (r[:, 0] - p[0])

    d1, d2, d3 = cross(a, b, uv), cross(b, c, uv), cross(c, a, uv)
    neg = (d1 < 0) | (d2 < 0) | (d3 < 0)
    pos = (d1 > 0) | (d2 > 0) | (d3 > 0)
    return (~(neg & pos)).reshape(h, w)


def test_coverage_matches_brute_force_and_area():
    rng = np.random.default_rng(3)
    for _ in range(20):
        tri = rng.random((3, 2))
        r = rasterize_uv(tri[None], 64, 48)
        ref = brute_inside(tri, 64, 48)
        assert (r.mask != ref).sum() <= 2  # texels exactly on an edge may differ
        e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
        area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
        assert abs(r.mask.sum() - area * 64 * 48) <= 0.05 * area * 64 * 48 + 40


def test_barycentrics_reconstruct_texel_uv():
    tri = np.array([[0.1, 0.1], [0.9, 0.2], [0.3, 0.95]])
    r = rasterize_uv(tri[None], 32, 32)
    uv = r.interpolate(np.repeat(tri[None], 1, 0))
    ref = texel_uv(32, 32)
    m = r.mask
    assert np.abs(uv[m] - ref[m]).max() < 1e-5
    assert (uv[~m] == 0.0).all()  # uncovered texels take the fill
    one = r.interpolate(np.array([[2.0, 3.0, 5.0]]), fill=-7.0)  # (F, 3): one channel, squeezed
    assert one.shape == (32, 32) and one.dtype == np.float32 and (one[~m] == -7.0).all()
    b = r.bary[m].astype(np.float64)
    np.testing.assert_allclose(one[m], b @ [2.0, 3.0, 5.0], rtol=1e-6)


def test_degenerate_and_nan_triangles_cover_nothing():
    tris = np.array([[[0, 0], [1, 1], [0.5, 0.5]], [[0, 0], [np.nan, 0], [0, 1]]], float)
    assert not rasterize_uv(tris, 16, 16).mask.any()


def test_bad_size():
    with pytest.raises(ValueError, match="positive"):
        rasterize_uv(np.zeros((1, 3, 2)), 0, 4)


def test_padding_takes_nearest_chart_value_within_margin():
    img = np.zeros((9, 9), np.float32)
    mask = np.zeros((9, 9), bool)
    mask[4, 2:4] = True
    img[4, 2], img[4, 3] = 1.0, 2.0
    out = pad_charts(img, mask, 2, fill=-1)
    assert out[4, 4] == 2.0 and out[4, 5] == 2.0 and out[4, 1] == 1.0 and out[4, 0] == 1.0
    assert out[4, 6] == -1 and out[0, 0] == -1
    assert (out[mask] == img[mask]).all()


def test_bilinear_sampling_exact_for_linear_ramp():
    w, h = 16, 8
    uv = texel_uv(w, h)
    img = (2 * uv[..., 0] + 3 * uv[..., 1]).astype(np.float32)
    q = np.random.default_rng(0).uniform(0.1, 0.9, (100, 2))
    assert np.allclose(sample_bilinear(img, q), 2 * q[:, 0] + 3 * q[:, 1], atol=1e-5)


def test_one_chart_padding_pads_every_image_of_its_mask_as_pad_charts_does():
    """ChartPadding.of(mask, margin) once, applied to several images (one and three channels): each
    result equals pad_charts of that image, and a texel outside takes its nearest chart texel's
    value (brute force over the chart's texels) within the margin, the fill beyond it."""
    from skinbake.errors import ParameterError
    from skinbake.texture.padding import ChartPadding

    rng = np.random.default_rng(4)
    mask = np.zeros((30, 40), bool)
    mask[5:12, 6:15] = True
    mask[20:27, 25:38] = True
    pad = ChartPadding.of(mask, 3)
    inside = np.argwhere(mask)
    for img in (rng.random((30, 40)).astype(np.float32), rng.random((30, 40, 3)).astype(np.float32)):
        got = pad.apply(img, fill=-1.0)
        assert np.array_equal(got, pad_charts(img, mask, 3, fill=-1.0))
        for y, x in np.argwhere(~mask):
            d2 = ((inside - (y, x)) ** 2).sum(axis=1)
            if d2.min() <= 9:
                # ties between equidistant chart texels may pick either: the value is one of them
                assert any(np.array_equal(got[y, x], img[ty, tx]) for ty, tx in inside[d2 == d2.min()])
            else:
                assert np.all(got[y, x] == -1.0)
        assert np.array_equal(got[mask], img[mask])
    with pytest.raises(ParameterError, match="does not match image shape"):
        pad.apply(np.zeros((30, 41)))


@pytest.mark.parametrize("margin", [1, 5, 32])
def test_the_windowed_search_pads_the_texels_the_distance_transform_does(monkeypatch, margin):
    # margins up to WINDOW_MAX_MARGIN search offsets nearest first; wider ones take the distance
    # transform: the same targets, and each source at the same (nearest) distance
    from skinbake.texture import padding

    rng = np.random.default_rng(margin)
    mask = np.zeros((90, 70), bool)
    for _ in range(6):
        y, x = rng.integers(0, 80, 2)
        mask[y:y + rng.integers(1, 12), x:x + rng.integers(1, 9)] = True
    mask[0, :5] = True  # a chart on the image's edge
    win = padding.ChartPadding.of(mask, margin)
    monkeypatch.setattr(padding, "WINDOW_MAX_MARGIN", -1)
    edt = padding.ChartPadding.of(mask, margin)
    assert np.array_equal(np.sort(win.target), np.sort(edt.target)) and len(win.target)
    w = mask.shape[1]
    d2 = lambda p: (p.target // w - p.source // w) ** 2 + (p.target % w - p.source % w) ** 2  # noqa: E731
    assert np.array_equal(d2(win)[np.argsort(win.target)], d2(edt)[np.argsort(edt.target)])
    assert mask.ravel()[win.source].all() and d2(win).max() <= margin * margin
    assert np.array_equal(win.far, edt.far)


@pytest.mark.parametrize("shape, r, density", [((64, 97), 1, 0.01), ((130, 70), 5, 0.002), ((40, 40), 32, 0.001),
                                               ((33, 65), 3, 0.0), ((20, 30), 2, 1.0)])
def test_the_search_region_is_the_square_dilation_of_the_mask(shape, r, density):
    from scipy import ndimage

    from skinbake.texture.padding import square_dilation

    mask = np.random.default_rng(r).random(shape) < density
    out = square_dilation(mask, r)
    ref = ndimage.maximum_filter1d(ndimage.maximum_filter1d(mask.view(np.uint8), 2 * r + 1, axis=0),
                                   2 * r + 1, axis=1).view(bool)
    assert np.array_equal(out, ref)
