"""The seven blend methods: formulas, flat detail, strength, mask, and hard cases (no NaN/Inf ever)."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.normals.blend import BLEND_METHODS, blend_normals, detail_at_strength
from skinbake.normals.compare import angular_error_rad, rotation_truth

ALL = list(BLEND_METHODS)
KEEP_FLAT = ["partial_derivative", "whiteout", "udn", "unity_basis", "rnm"]
FLOAT32_RAD = 1e-6  # direction error of float32 unit vectors after a few operations


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_normals(n, rng, min_z=0.05):
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + min_z
    return _unit(v)


def _flat(shape):
    f = np.zeros(shape + (3,), np.float32)
    f[..., 2] = 1.0
    return f


def test_registry_has_seven_methods_and_rejects_unknown_names():
    assert set(ALL) == {"linear", "overlay", "partial_derivative", "whiteout", "udn", "unity_basis", "rnm"}
    n = _flat((2,))
    with pytest.raises(ParameterError, match="unknown normal blend method 'rnn'; valid: linear, overlay"):
        blend_normals(n, n, "rnn")


@pytest.mark.parametrize("method", ALL)
def test_kernel_matches_the_published_formula(method):
    """The fused numba kernel against the plain numpy formula (REFERENCE.md section 4)."""
    rng = np.random.default_rng(10)
    n1 = _random_normals(4000, rng)
    n2 = _random_normals(4000, rng)
    out = blend_normals(n1.astype(np.float32), n2.astype(np.float32), method)
    ref = BLEND_METHODS[method].reference(n1, n2)
    assert angular_error_rad(out, ref).max() < FLOAT32_RAD


@pytest.mark.parametrize("method", ALL)
def test_flat_detail(method):
    """A flat detail map leaves the base unchanged for PD, whiteout, UDN, Unity basis, RNM;
    linear and overlay move it (measured: see the comparison table's flat-detail column)."""
    rng = np.random.default_rng(11)
    base = _random_normals(5000, rng).astype(np.float32)
    shift = np.degrees(angular_error_rad(blend_normals(base, _flat((5000,)), method), base))
    if method in KEEP_FLAT:
        assert BLEND_METHODS[method].keeps_flat_detail
        assert shift.max() < np.degrees(FLOAT32_RAD)
    else:
        assert not BLEND_METHODS[method].keeps_flat_detail
        assert shift.max() > 5.0  # linear halves the tilt; overlay pushes z up


def test_linear_flat_detail_halves_the_tilt():
    """normalize(n1 + z) bisects n1 and +Z: a base tilted by 60 deg comes out at 30 deg."""
    t = np.radians(60.0)
    base = np.array([[np.sin(t), 0.0, np.cos(t)]], np.float32)
    out = blend_normals(base, _flat((1,)), "linear")
    assert np.degrees(np.arccos(out[0, 2])) == pytest.approx(30.0, abs=1e-4)


@pytest.mark.parametrize("method", KEEP_FLAT)
def test_zero_strength_and_zero_mask_keep_the_base(method):
    rng = np.random.default_rng(12)
    base = _random_normals(1000, rng).astype(np.float32)
    detail = _random_normals(1000, rng).astype(np.float32)
    assert angular_error_rad(blend_normals(base, detail, method, strength=0.0), base).max() < FLOAT32_RAD


@pytest.mark.parametrize("method", ALL)
def test_mask(method):
    rng = np.random.default_rng(13)
    base = _random_normals(300, rng).astype(np.float32)
    detail = _random_normals(300, rng).astype(np.float32)
    full = blend_normals(base, detail, method)
    mask = np.zeros(300, np.float32)
    mask[:100] = 1.0
    mask[100:200] = 0.5
    out = blend_normals(base, detail, method, mask=mask)
    unit_base = base[200:] / np.linalg.norm(base[200:].astype(np.float64), axis=-1, keepdims=True)
    assert np.abs(out[200:] - unit_base).max() < 1e-7  # the (normalised) base, to float32 rounding
    assert angular_error_rad(out[:100], full[:100]).max() < FLOAT32_RAD
    # half weight lies between base and full blend, on the great circle through both
    a = angular_error_rad(out[100:200], base[100:200])
    b = angular_error_rad(out[100:200], full[100:200])
    c = angular_error_rad(base[100:200], full[100:200])
    assert np.allclose(a + b, c, atol=1e-5)
    with pytest.raises(ParameterError, match="mask must have shape"):
        blend_normals(base, detail, method, mask=mask[:10])


def test_strength_scales_the_slope_and_stays_on_the_sphere():
    """Strength s: a detail normal of gradient g = -xy/z becomes the normal of gradient s g."""
    rng = np.random.default_rng(14)
    d = _random_normals(1000, rng, min_z=0.3)
    g = -d[:, :2] / d[:, 2:3]
    for s in (0.0, 0.25, 1.0, 2.5):
        got = detail_at_strength(d, s)
        expect = _unit(np.concatenate([-s * g, np.ones((1000, 1))], axis=-1))
        assert angular_error_rad(got, expect).max() < FLOAT32_RAD
        assert np.abs(np.linalg.norm(got, axis=-1) - 1).max() < 1e-6
        # and the kernels see the same detail: RNM on a flat base is the identity
        flat = _flat((1000,))
        assert angular_error_rad(blend_normals(flat, d.astype(np.float32), "rnm", strength=s), got).max() < FLOAT32_RAD
    with pytest.raises(ParameterError, match="strength"):
        blend_normals(flat, flat, "rnm", strength=-1.0)
    with pytest.raises(ParameterError, match="strength"):
        blend_normals(flat, flat, "rnm", strength=float("nan"))


def _hard_bases():
    e = 1e-3
    return np.array([
        [1.0, 0.0, 0.0],  # z = 0
        [0.0, -1.0, 0.0],
        [0.6, 0.8, 0.0],
        [1.0, 0.0, -e],  # z slightly negative
        [0.0, 1.0, -1e-7],
        [0.0, 0.0, -1.0],  # RNM's singularity
        [1e-9, 0.0, -1.0],  # next to it
        [0.0, 1e-4, -1.0],
        [0.3, 0.2, -0.9],
        [0.0, 0.0, 0.0],  # all-zero texel
        [0.0, 0.0, 5.0],  # unnormalised
        [2.0, -3.0, 4.0],
        [1e-30, 1e-30, 1e-30],
        [0.0, 0.0, 1.0],
    ], np.float32)


def _hard_details():
    return np.array([
        [0.0, 0.0, 1.0], [0.5, 0.0, 0.866], [0.0, -0.7, 0.714], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0],
        [0.0, 0.0, 0.0], [3.0, 4.0, 12.0], [-0.2, 0.1, -0.5],
    ], np.float32)


@pytest.mark.parametrize("method", ALL)
def test_hard_cases_give_finite_unit_normals(method):
    b = _hard_bases()
    d = _hard_details()
    base = np.repeat(b, len(d), axis=0)
    detail = np.tile(d, (len(b), 1))
    for strength in (0.0, 1.0, 3.0):
        out = blend_normals(base, detail, method, strength=strength)
        assert np.isfinite(out).all()
        assert np.abs(np.linalg.norm(out, axis=-1) - 1).max() < 1e-5


def test_rnm_at_the_singularity_is_a_half_turn():
    """At n1 = -Z exactly RNM is 0/0; the kernel takes the half-turn about +X, which takes +Z
    to -Z and is the limit along the x = 0 plane."""
    base = np.array([[0.0, 0.0, -1.0]] * 3, np.float32)
    detail = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, 0.6, 0.8]], np.float32)
    out = blend_normals(base, detail, "rnm")
    assert np.allclose(out, [[0, 0, -1], [0.6, 0.0, -0.8], [0.0, -0.6, -0.8]], atol=1e-6)
    near = np.array([[0.0, np.sin(np.pi - 1e-4), np.cos(np.pi - 1e-4)]] * 3, np.float32)
    assert angular_error_rad(blend_normals(near, detail, "rnm"), out).max() < 1e-3


def test_rnm_near_the_singularity_matches_the_rotation_truth():
    """1 + z loses its digits as z -> -1; the kernel computes it as (x^2 + y^2) / (1 - z)."""
    rng = np.random.default_rng(15)
    theta = np.pi - np.geomspace(1e-3, 0.5, 200)  # base 150 .. 179.94 deg from +Z
    phi = rng.uniform(0, 2 * np.pi, 200)
    base = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)
    detail = _random_normals(200, rng, min_z=0.2)
    truth, valid = rotation_truth(base, detail)
    assert valid.all()
    out = blend_normals(base.astype(np.float32), detail.astype(np.float32), "rnm")
    assert angular_error_rad(out, truth).max() < 1e-4  # float32 inputs, tilt up to 179.94 deg


def test_non_finite_inputs_are_refused():
    n = _flat((4,))
    bad = n.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ParameterError, match="base normals contain a non-finite value at flat index"):
        blend_normals(bad, n, "rnm")
    bad[2, 1] = np.inf
    with pytest.raises(ParameterError, match="detail"):
        blend_normals(n, bad, "udn")
    with pytest.raises(ParameterError, match=r"mask contains a non-finite value at flat index \(1,\)"):
        blend_normals(n, n, "rnm", mask=np.array([1.0, np.nan, 0.0, 1.0], np.float32))
    with pytest.raises(ParameterError, match="shape"):
        blend_normals(n, n[:2], "rnm")


def test_any_leading_shape():
    rng = np.random.default_rng(16)
    base = _random_normals(24, rng).astype(np.float32)
    detail = _random_normals(24, rng).astype(np.float32)
    flat = blend_normals(base, detail, "rnm")
    assert np.array_equal(blend_normals(base.reshape(2, 3, 4, 3), detail.reshape(2, 3, 4, 3), "rnm"),
                          flat.reshape(2, 3, 4, 3))
    assert blend_normals(base[:0], detail[:0], "rnm").shape == (0, 3)


@pytest.mark.parametrize("strength", [1e20, 1e40, 1e155, 1e300])
def test_a_huge_strength_gives_horizontal_detail_not_flat_zero_or_nan(strength):
    """Strength scales the detail's slope: as it grows, normalize(s x, s y, z) tends to the
    horizontal (x, y, 0) / |(x, y)|, the analytic limit. (s x)^2 overflowed: the blend kernels
    (float64) gave flat detail from s ~ 1e151 on, detail_at_strength (float32) the zero vector from
    1e20 and NaN from 1e39."""
    from skinbake.normals.blend import BLEND_METHODS, detail_at_strength

    rng = np.random.default_rng(4)
    detail = rng.normal(size=(64, 3)).astype(np.float32)
    detail[:, 2] = np.abs(detail[:, 2]) + 0.1
    detail /= np.linalg.norm(detail, axis=1, keepdims=True)
    limit = detail.copy()
    limit[:, 2] = 0.0
    limit /= np.linalg.norm(limit, axis=1, keepdims=True)
    got = detail_at_strength(detail, strength)
    np.testing.assert_allclose(got, limit, atol=1e-6)
    base = rng.normal(size=(64, 3)).astype(np.float32)
    base[:, 2] = np.abs(base[:, 2]) + 0.5
    base /= np.linalg.norm(base, axis=1, keepdims=True)
    for method in BLEND_METHODS:
        out = blend_normals(base, detail, method, strength=strength)
        assert np.isfinite(out).all(), method
        np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-5, err_msg=method)
        # the kernel's own strength agrees with blending the limit detail at strength 1
        np.testing.assert_allclose(out, blend_normals(base, limit, method), atol=1e-4, err_msg=method)
