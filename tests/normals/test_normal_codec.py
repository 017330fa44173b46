"""Packing, green conventions, BC5 z reconstruction, 8/16-bit, and telling a photo from a normal map."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import InputError, ParameterError
from skinbake.normals.codec import (
    diagnose_normal_map,
    pack_normals,
    quantize_packed,
    rebuilds_z,
    require_normal_map,
    unpack_normals,
)

UNIT_TOL = 1e-6  # float32 unit-length tolerance


def _random_normals(shape, rng, min_z=0.05):
    v = rng.normal(size=shape + (3,))
    v[..., 2] = np.abs(v[..., 2]) + min_z
    return (v / np.linalg.norm(v, axis=-1, keepdims=True)).astype(np.float32)


def _length(n):
    return np.linalg.norm(np.asarray(n, np.float64), axis=-1)


def test_round_trip_and_unit_length():
    rng = np.random.default_rng(0)
    n = _random_normals((8, 9), rng)
    back = unpack_normals(pack_normals(n))
    assert np.abs(back - n).max() < 1e-6
    assert np.abs(_length(back) - 1).max() < UNIT_TOL


def test_packing_of_known_vectors():
    n = np.array([[[0, 0, 1], [1, 0, 0], [0, -1, 0]]], np.float32)
    p = pack_normals(n)
    assert np.allclose(p, [[[0.5, 0.5, 1.0], [1.0, 0.5, 0.5], [0.5, 0.0, 0.5]]])


def test_directx_flips_green_only():
    n = np.array([[[0.6, 0.0, 0.8], [0.0, 0.6, 0.8]]], np.float32)
    p_gl = pack_normals(n, green="opengl")
    p_dx = pack_normals(n, green="directx")
    assert np.allclose(p_dx[..., 1], 1.0 - p_gl[..., 1])
    assert np.allclose(p_dx[..., [0, 2]], p_gl[..., [0, 2]])
    assert np.allclose(unpack_normals(p_dx, green="directx"), n, atol=1e-6)
    with pytest.raises(ParameterError, match="directx"):
        unpack_normals(p_gl, green="up")


def test_two_channel_reconstructs_z_with_clamping():
    # (x, y) = (0.6, 0.0) -> z = 0.8 exactly
    p = np.array([[[0.8, 0.5]]], np.float32)
    assert np.allclose(unpack_normals(p), [[[0.6, 0.0, 0.8]]], atol=1e-6)
    # (x, y) outside the unit disc (compression overshoot): clamped onto it, z = 0, unit length
    over = np.array([[[1.0, 1.0], [0.0, 0.5]]], np.float32)
    n = unpack_normals(over)
    assert np.allclose(n[0, 0], [np.sqrt(0.5), np.sqrt(0.5), 0.0], atol=1e-6)
    assert np.allclose(n[0, 1], [-1.0, 0.0, 0.0], atol=1e-6)
    assert np.isfinite(n).all() and np.abs(_length(n) - 1).max() < UNIT_TOL


def test_empty_blue_channel_is_treated_as_two_channel():
    rng = np.random.default_rng(1)
    n = _random_normals((6, 6), rng)
    rgb = pack_normals(n)
    rgb[..., 2] = 0.0  # a BC5 map saved as RGB: blue would mean z = -1 (RNM's singularity)
    assert np.allclose(unpack_normals(rgb), n, atol=1e-5)
    assert diagnose_normal_map(rgb).two_channel
    # asked explicitly to use the stored blue, it is -1
    assert np.allclose(unpack_normals(rgb, reconstruct_z=False)[..., 2] < 0, True)


def test_rebuilds_z_is_the_auto_rule_of_unpack_and_diagnose():
    """Two channels, or a blue channel of at most one 8-bit step everywhere (uint8, uint16 or
    float); one texel of blue above it keeps the stored z. The validator uses the same rule."""
    rgb = np.full((4, 4, 3), 128, np.uint8)
    assert rebuilds_z(rgb[..., :2])
    for blue, rebuilt in [(0, True), (1, True), (2, False)]:
        rgb[..., 2] = blue
        assert rebuilds_z(rgb) is rebuilt
        assert rebuilds_z(rgb.astype(np.float32) / 255) is rebuilt
        assert diagnose_normal_map(rgb).two_channel is rebuilt
        assert bool((unpack_normals(rgb)[..., 2] > 0).all()) is rebuilt  # rebuilt z >= 0; stored ~-1
    rgb[..., 2] = 0
    rgb[3, 3, 2] = 255
    assert not rebuilds_z(rgb)
    assert rebuilds_z(np.full((2, 2, 3), 257, np.uint16))  # 257 / 65535 = 1 / 255


def test_all_zero_texels_become_flat():
    p = np.zeros((3, 4, 3), np.float32)
    p[0, 0] = (0.5, 0.5, 1.0)
    n = unpack_normals(p)
    assert np.allclose(n[1:], (0, 0, 1))
    # packed (0.5, 0.5, 0.5) is the zero vector: also flat, finite
    g = np.full((2, 2, 3), 0.5, np.float32)
    assert np.allclose(unpack_normals(g), (0, 0, 1))


def test_integer_inputs_8_and_16_bit():
    n = np.array([[[0.6, 0.0, 0.8]]], np.float32)
    p = pack_normals(n)
    u8 = np.round(p * 255).astype(np.uint8)
    u16 = np.round(p * 65535).astype(np.uint16)
    assert np.allclose(unpack_normals(u8), n, atol=5e-3)
    assert np.allclose(unpack_normals(u16), n, atol=5e-5)
    with pytest.raises(ParameterError, match="dtype"):
        unpack_normals(u8.astype(np.int32))


def test_8_bit_quantisation_length_error_is_renormalised():
    """REFERENCE.md section 4: 8-bit quantisation gives input lengths off by up to 0.0065."""
    rng = np.random.default_rng(2)
    n = _random_normals((256, 256), rng, min_z=0.0)
    q = quantize_packed(pack_normals(n), 8)
    raw = q * 2.0 - 1.0
    err = np.abs(_length(raw) - 1.0)
    assert err.max() <= 0.0066 and err.max() > 0.002  # the published bound, and it is reached
    back = unpack_normals(q)
    assert np.abs(_length(back) - 1).max() < UNIT_TOL
    # direction error of 8-bit storage: at most about half a code step per channel
    ang = np.degrees(np.arccos(np.clip(np.sum(back * n, axis=-1), -1, 1)))
    assert ang.max() < 0.5
    q16 = quantize_packed(pack_normals(n), 16)
    assert np.abs(_length(q16 * 2.0 - 1.0) - 1).max() < 1e-4
    with pytest.raises(ParameterError):
        quantize_packed(q, 10)


def test_normal_map_is_accepted():
    rng = np.random.default_rng(3)
    v = rng.normal(scale=0.3, size=(64, 64, 3))
    v[..., 2] = 1.0
    p = quantize_packed(pack_normals(v.astype(np.float32)), 8)
    d = require_normal_map(p, what="normal")
    assert d.verdict == "ok" and d.mean_z > 0.9 and d.off_unit_fraction == 0.0


def _skin_photo(rng, shape=(64, 64)):
    """Linear skin-like colours (around (0.55, 0.32, 0.22)) with texture: a colour photo."""
    base = np.array([0.55, 0.32, 0.22])
    return np.clip(base * (1 + 0.3 * rng.normal(size=shape + (3,))), 0, 1).astype(np.float32)


def test_colour_photo_is_an_error_naming_the_input():
    rng = np.random.default_rng(4)
    photo = _skin_photo(rng)
    d = diagnose_normal_map(photo)
    assert d.verdict == "not_a_normal_map"
    assert d.off_unit_fraction > 0.5
    with pytest.raises(InputError, match=r"textures\.normal.*not look like a tangent-space normal map"):
        require_normal_map(photo, what="textures.normal (face.png)")


def test_normal_map_decoded_as_srgb_is_an_error():
    rng = np.random.default_rng(5)
    v = rng.normal(scale=0.2, size=(32, 32, 3))
    v[..., 2] = 1.0
    p = pack_normals(v.astype(np.float32)).astype(np.float64)
    srgb_decoded = np.where(p <= 0.04045, p / 12.92, ((p + 0.055) / 1.055) ** 2.4).astype(np.float32)
    d = diagnose_normal_map(srgb_decoded)
    assert d.verdict == "not_a_normal_map"
    assert any("srgb" in s for s in d.problems)


def test_grey_height_map_is_an_error():
    rng = np.random.default_rng(6)
    h = rng.uniform(0.3, 0.7, size=(32, 32, 1)).astype(np.float32)
    assert diagnose_normal_map(np.repeat(h, 3, axis=-1)).verdict == "not_a_normal_map"


def test_doubtful_map_is_suspect_not_error():
    rng = np.random.default_rng(7)
    v = rng.normal(scale=0.2, size=(64, 64, 3))
    v[..., 2] = 1.0
    n = v / np.linalg.norm(v, axis=-1, keepdims=True)
    n[:, :20] *= 0.7  # 30 % of texels far from unit length
    packed = np.clip(n * 0.5 + 0.5, 0, 1).astype(np.float32)  # stored without normalising
    assert diagnose_normal_map(packed).verdict == "suspect"
    assert require_normal_map(packed, what="x").verdict == "suspect"  # a warning, not an error


def test_real_scan_maps(lee_perry_smith):
    from skinbake.io.images import read_image

    nm = read_image(lee_perry_smith / "Infinite-Level_02_Tangent_SmoothUV.jpg", encoding="linear")
    assert diagnose_normal_map(nm).verdict == "ok"
    photo = read_image(lee_perry_smith / "Map-COL.jpg", encoding="srgb")
    with pytest.raises(InputError, match="not look like"):
        require_normal_map(photo, what="textures.normal (Map-COL.jpg)")


def test_the_diagnosis_decides_two_channel_on_every_texel_as_unpack_does():
    """Above max_texels the diagnosis reads a subsample; it decided "two-channel" there, while
    unpack_normals (every texel) kept the stored z of a map whose only blue texels the subsample
    skipped."""
    rgb = np.full((600, 600, 3), 128, np.uint8)
    rgb[..., 2] = 0
    rgb[1, 1, 2] = 255  # not on the every-other-texel subsample of a 600^2 map
    assert not rebuilds_z(rgb)
    assert diagnose_normal_map(rgb, max_texels=90_000).two_channel is False
