"""skinbake.diffusion.checks: the parallel finiteness scan against numpy.isfinite."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion.checks import all_finite


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", [0, 77_777, -1])
def test_detects_every_non_finite_value_anywhere(bad, where):
    a = np.random.default_rng(0).random(300_001).astype(np.float32)  # large: the parallel path
    assert all_finite(a)
    a[where] = bad
    assert not all_finite(a)
    assert not all_finite(a.reshape(-1, 1)[::1])


def test_extremes_that_are_finite():
    a = np.zeros(200_000, np.float32)
    a[[1, 2, 3, 4]] = [np.finfo(np.float32).max, -np.finfo(np.float32).max, 1e-45, -0.0]
    assert all_finite(a) == bool(np.isfinite(a).all())


def test_small_and_float64_arrays_use_numpy():
    assert all_finite(np.array([1.0, 2.0]))
    assert not all_finite(np.array([1.0, np.nan]))
    assert not all_finite(np.full(100_000, np.inf, np.float64))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_split_pair_matches_numpy(dtype):
    from skinbake.diffusion.checks import split_pair

    rng = np.random.default_rng(5)
    st = (rng.random((37, 53, 2)) * 3 - 1).astype(dtype)
    st[4, 7, 0] = np.inf
    u, v, ext_u, ext_v = split_pair(st)
    assert u.flags.c_contiguous and v.flags.c_contiguous and u.dtype == v.dtype == np.float32
    np.testing.assert_array_equal(u, st[..., 0].astype(np.float32))
    np.testing.assert_array_equal(v, st[..., 1].astype(np.float32))
    assert ext_u == (float(u.min()), np.inf)
    assert ext_v == (float(v.min()), float(v.max()))
    st[30, 50, 1] = np.nan  # a NaN makes both bounds NaN, as numpy's min and max
    _, _, ext_u, ext_v = split_pair(st)
    assert ext_u[0] == float(st[..., 0].astype(np.float32).min()) and np.isnan(ext_v[0]) and np.isnan(ext_v[1])


def test_label_ranges_match_scipy():
    from scipy import ndimage

    from skinbake.diffusion.checks import label_ranges

    rng = np.random.default_rng(6)
    labels = rng.integers(0, 5, (41, 67)).astype(np.int32)
    labels[labels == 3] = 0  # a label with no texel
    u = rng.random((41, 67)).astype(np.float32)
    v = rng.random((41, 67)).astype(np.float32)
    index = np.arange(1, 5)
    lo, hi = label_ranges(u, v, labels, 4)
    for k in (0, 1, 3):
        lab = index[k]
        assert lo[k] == min(ndimage.minimum(u, labels, lab), ndimage.minimum(v, labels, lab))
        assert hi[k] == max(ndimage.maximum(u, labels, lab), ndimage.maximum(v, labels, lab))
    assert lo[2] == np.inf and hi[2] == -np.inf
    lo1, hi1 = label_ranges(np.full((1, 1), 0.5, np.float32), v, labels, 4)
    assert lo1[0] == min(0.5, ndimage.minimum(v, labels, 1)) and hi1[0] == max(0.5, ndimage.maximum(v, labels, 1))


def test_outside_copied_holds_the_texels_outside_the_mask():
    from skinbake.diffusion.checks import outside_copied

    rng = np.random.default_rng(9)
    img = rng.random((37, 53, 3), dtype=np.float32)
    mask = rng.random((37, 53)) > 0.4
    out = outside_copied(img, mask)
    assert out.shape == img.shape and out.dtype == np.float32 and out is not img
    assert np.array_equal(out[~mask], img[~mask])


def test_masked_range_matches_numpy_over_the_mask():
    # Against numpy on the masked values: min and max of the usable ones (>= 0, +inf included),
    # the count of NaN and negative ones; whatever lies outside the mask does not count.
    from skinbake.diffusion.checks import masked_range

    rng = np.random.default_rng(4)
    sp = rng.random((70, 130)).astype(np.float32)
    mask = rng.random((70, 130)) > 0.3
    sp[~mask & (rng.random((70, 130)) > 0.5)] = np.nan  # outside: ignored
    sp[~mask & (rng.random((70, 130)) > 0.5)] = -5.0
    sp[5, 7], mask[5, 7] = np.inf, True
    lo, hi, bad = masked_range(sp, mask)
    assert (lo, hi, bad) == (float(sp[mask].min()), np.inf, 0)
    sp[mask & (rng.random((70, 130)) > 0.95)] = np.nan
    sp[9, 3], mask[9, 3] = -np.inf, True
    lo, hi, bad = masked_range(sp, mask)
    vals = sp[mask]
    assert bad == int((np.isnan(vals) | (vals < 0)).sum()) and bad > 2
    assert (lo, hi) == (float(vals[vals >= 0].min()), float(vals[vals >= 0].max()))


@pytest.mark.parametrize("n", [10, 300_001])  # the numpy path and the parallel one
def test_top_exponent_is_the_largest_exponent_of_frexp(n):
    """IEEE 754 single: a finite x != 0 has biased exponent e = frexp(x)[1] + 126 (0 for zeros and
    subnormals), inf and NaN 255."""
    from skinbake.diffusion.checks import top_exponent

    rng = np.random.default_rng(1)
    a = (rng.standard_normal(n) * 10.0 ** rng.integers(-30, 30, n)).astype(np.float32)
    want = int(np.frexp(np.abs(a[np.abs(a) >= np.finfo(np.float32).tiny]).astype(np.float64))[1].max()) + 126
    assert top_exponent(a) == want
    a[n // 2] = -np.finfo(np.float32).max
    assert top_exponent(a) == 254
    a[n // 3] = np.nan
    assert top_exponent(a) == 255
    assert top_exponent(np.zeros(n, np.float32)) == 0
