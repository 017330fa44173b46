"""Axis-by-axis resize (:mod:`skinbake.texture.resize`)."""

from __future__ import annotations

import numpy as np

from skinbake.texture.resize import resize


def _stripes(w: int, h: int, period: float) -> np.ndarray:
    x = (np.arange(w) + 0.5)
    return np.broadcast_to(0.4 + 0.1 * np.cos(2 * np.pi * x / period)[None, :, None], (h, w, 3)).astype(np.float32)


def test_a_shrinking_axis_is_area_averaged_even_when_the_other_grows():
    """A 1024 x 200 image of stripes 3.4 texels wide at 256 x 256: along x each output texel is the mean of
    4 input texels whichever way y goes (one bilinear call point-sampled x: 0.20 .. 0.60, a tester's probe)."""
    src = _stripes(1024, 200, 3.4)
    got = resize(src, 256, 256)
    want = src[0, :, 0].reshape(256, 4).mean(axis=1)  # the exact box average along x
    assert got.shape == (256, 256, 3)
    np.testing.assert_allclose(got[:, :, 0], np.broadcast_to(want, (256, 256)), atol=1e-6)
    assert np.ptp(got) < 0.05  # (point sampling: 0.20 .. 0.60)


def test_a_growing_axis_is_bilinear_and_a_single_channel_keeps_its_axis():
    y = np.arange(4, dtype=np.float32)
    src = np.broadcast_to(y[:, None, None], (4, 8, 1)).copy()
    got = resize(src, 4, 8)  # x shrinks 2x (area), y grows 2x (bilinear, texel centres)
    assert got.shape == (8, 4, 1)
    centres = (np.arange(8) + 0.5) / 2 - 0.5  # output row centres in input rows
    np.testing.assert_allclose(got[:, 0, 0], np.clip(centres, 0, 3), atol=1e-6)
    assert resize(np.ones((3, 5), np.float32), 5, 3).shape == (3, 5)
