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
