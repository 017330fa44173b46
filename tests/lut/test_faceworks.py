"""FaceWorks delta encoding round trip."""

from __future__ import annotations

import numpy as np

from skinbake.lut import curvature_lut, curvature_lut_axes, decode_delta, encode_delta
from skinbake.profiles import make_profile


def test_round_trip_and_formula():
    size = (32, 16)
    lut = curvature_lut(make_profile({}), size)
    nl, _ = curvature_lut_axes(size)
    enc, clipped = encode_delta(lut, nl)
    raw = 2 * (lut - np.maximum(nl, 0)[None, :, None]) + 0.5
    ok = (raw >= 0) & (raw <= 1)
    # only a few texels at the highest curvature (r near 1 mm, ring-normalised) leave the +-0.25 band
    assert clipped == np.mean(~ok) and clipped < 0.01
    np.testing.assert_allclose(enc[ok], raw[ok], atol=1e-6)
    np.testing.assert_allclose(decode_delta(enc, nl)[ok], lut[ok], atol=1e-6)
    # at 8 bits the decoded LUT is within half a code / 2 of the original
    q = np.round(enc * 255) / 255
    assert np.abs(decode_delta(q, nl) - lut)[ok].max() <= 0.5 / 255 / 2 + 1e-6


def test_clipping_is_reported():
    lut = np.ones((2, 2, 3), np.float32)
    enc, clipped = encode_delta(lut, np.array([-1.0, 1.0]))
    assert clipped == 0.5 and enc.max() == 1.0
