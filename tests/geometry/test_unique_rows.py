"""unique_rows is np.unique(axis=0), faster: checked against numpy itself on every path."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.geometry.unique_rows import unique_rows


@pytest.mark.parametrize("case", ["small_ints", "negative_ints", "wide_ints", "one_wide_column", "huge_ints", "floats", "one_column",
                                  "single_row", "empty"])
def test_same_as_numpy(case):
    rng = np.random.default_rng(7)
    a = {
        "small_ints": rng.integers(0, 20, (500, 2)),
        "negative_ints": rng.integers(-50, 50, (400, 3)).astype(np.int32),
        "wide_ints": rng.integers(0, 2**40, (300, 3)),      # spans too wide: dense ranks
        "one_wide_column": np.stack([rng.integers(0, 2**40, 300), rng.integers(0, 3, 300)], axis=1),  # no arange
        "huge_ints": np.concatenate([rng.integers(-2**62, 2**62, (300, 3)), rng.integers(-2**62, 2**62, (1, 3))[[0] * 5]]),
        "floats": np.round(rng.random((600, 3)), 1),
        "one_column": rng.integers(0, 9, (50, 1)),
        "single_row": np.array([[3, 1, 2]]),
        "empty": np.zeros((0, 2), dtype=np.int64),
    }[case]
    want = np.unique(a, axis=0, return_inverse=True, return_counts=True)
    got = unique_rows(a, return_inverse=True, return_counts=True)
    assert got[0].dtype == want[0].dtype
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1].reshape(-1))
    np.testing.assert_array_equal(got[2], want[2])
    np.testing.assert_array_equal(unique_rows(a), want[0])
    assert (got[0][got[1]] == a).all()  # the inverse rebuilds the rows


def test_rejects_non_2d():
    with pytest.raises(ValueError, match="2D"):
        unique_rows(np.arange(4))
