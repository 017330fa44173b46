"""The one-pass mix of blurred normal fields against the numpy formulation it replaced."""

import numpy as np
import pytest

from skinbake.normals.profile_mix import MIN_LENGTH, mix_normalised


def _numpy_mix(fields, p, n, m):
    """The stack-einsum-renormalise of blurred.py before the kernel (Dec 25 2026)."""
    mixed = np.einsum("hwkd,ck->chwd", np.stack(fields, axis=2), p.astype(np.float32), optimize=True)
    out = []
    for c in range(p.shape[0]):
        res = np.where(np.isfinite(mixed[c]), mixed[c], np.float32(0.0))
        length = np.sqrt(np.einsum("...i,...i->...", res, res))
        keep = ~m | ~(length > MIN_LENGTH)
        res = res / np.where(keep, np.float32(1.0), length)[..., None]
        res[keep] = n[keep]
        out.append(res)
    return np.stack(out)


def _unit(a):
    return (a / np.linalg.norm(a, axis=-1, keepdims=True)).astype(np.float32)


@pytest.mark.parametrize("k", [1, 3, 6])
def test_the_mix_equals_the_numpy_formulation(k):
    rng = np.random.default_rng(k)
    h, w = 23, 41
    n = _unit(rng.normal(size=(h, w, 3)) + [0, 0, 2])
    fields = [_unit(rng.normal(size=(h, w, 3)) + [0, 0, 1]) * rng.uniform(0.5, 1.0, (h, w, 1)).astype(np.float32)
              for _ in range(k)]
    fields = [f.astype(np.float32) for f in fields]
    # cancelling sums: two opposite fields with equal weight at one texel
    if k >= 2:
        fields[1][5, 7] = -fields[0][5, 7]
    fields[0][2, 3, 1] = np.nan  # a non-finite component reads as 0
    p = rng.random((3, k))
    if k >= 2:
        p[:, :2] = 0.5
        p[:, 2:] = 0.0
    m = rng.random((h, w)) > 0.2
    got = mix_normalised(fields, p, n, m)
    ref = _numpy_mix(fields, p, n, m)
    assert got.shape == (3, h, w, 3) and got.dtype == np.float32
    np.testing.assert_allclose(got, ref, atol=2e-6, rtol=0)
    assert np.array_equal(got[:, ~m], np.broadcast_to(n[~m], (3,) + n[~m].shape))  # outside: the input
    if k >= 2:
        assert np.array_equal(got[:, 5, 7], np.broadcast_to(n[5, 7], (3, 3)))  # no direction: the input
    lengths = np.linalg.norm(got, axis=-1)
    np.testing.assert_allclose(lengths, 1.0, atol=2e-6)


def test_shapes_are_checked():
    n = np.zeros((4, 5, 3), np.float32)
    with pytest.raises(ValueError, match="fields must be"):
        mix_normalised([np.zeros((4, 6, 3), np.float32)], np.ones((3, 1)), n, np.ones((4, 5), bool))
    with pytest.raises(ValueError, match=r"p must be \(C, 1\)"):
        mix_normalised([n], np.ones((3, 2)), n, np.ones((4, 5), bool))
