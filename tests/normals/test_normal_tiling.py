"""Tiling the detail map onto the output grid, resampling the base."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.normals.tiling import resample_normals, tile_detail
from skinbake.texture.sampling import sample_bilinear, texel_uv


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _normals(h, w, seed):
    rng = np.random.default_rng(seed)
    v = rng.normal(scale=0.4, size=(h, w, 3))
    v[..., 2] = 1.0
    return _unit(v).astype(np.float32)


def test_tiling_matches_wrapped_bilinear_sampling():
    d = _normals(16, 12, 0)
    out = tile_detail(d, 2.5, (40, 50))
    uv = texel_uv(40, 50).reshape(-1, 2) * 2.5
    ref = _unit(sample_bilinear(d, uv, wrap=True)).reshape(50, 40, 3)
    assert np.abs(out - ref).max() < 1e-6


def test_integer_tiling_on_a_matching_grid_repeats_the_map_exactly():
    d = _normals(8, 8, 1)
    out = tile_detail(d, 4.0, (32, 32))  # one output texel per detail texel
    assert np.abs(out - np.tile(d, (4, 4, 1))).max() < 1e-6


def test_minified_detail_is_prefiltered_not_aliased():
    """A checkerboard of two tilts, tiled so 4 detail texels fall in each output texel:
    the box prefilter averages them to straight up; point sampling would keep one tilt."""
    d = np.zeros((8, 8, 3), np.float32)
    yy, xx = np.mgrid[:8, :8]
    s = np.where((xx + yy) % 2 == 0, 0.5, -0.5)
    d[..., 0] = s
    d[..., 2] = 1.0
    d = _unit(d)
    out = tile_detail(d, 4.0, (8, 8))
    assert np.abs(out[..., 0]).max() < 1e-5
    assert np.abs(np.linalg.norm(out, axis=-1) - 1).max() < 1e-6


def test_resample_base():
    b = _normals(20, 30, 2)
    same = resample_normals(b, (30, 20))
    assert np.abs(same - b).max() < 1e-6
    up = resample_normals(b, (45, 35))
    ref = _unit(sample_bilinear(b, texel_uv(45, 35).reshape(-1, 2))).reshape(35, 45, 3)
    assert np.abs(up - ref).max() < 1e-6
    down = resample_normals(b, (10, 7))
    assert down.shape == (7, 10, 3) and np.isfinite(down).all()


def test_bad_arguments():
    d = _normals(4, 4, 3)
    with pytest.raises(ParameterError, match="tiling"):
        tile_detail(d, 0.0, (4, 4))
    with pytest.raises(ParameterError, match="shape"):
        tile_detail(d[..., :2], 1.0, (4, 4))
    with pytest.raises(ParameterError, match="size"):
        resample_normals(d, (0, 4))


def test_a_base_map_is_prefiltered_along_each_axis_by_its_own_ratio():
    """A 1024 x 256 map of slopes varying along v only, baked at 256^2: the rows need no filtering, so the
    result matches the same map made at 256 x 256 (one ratio for both axes box-filtered the rows 4x: the
    slope amplitude fell from 0.51 to 0.21, 34 deg off, a tester's probe)."""
    from skinbake.normals.tiling import resample_normals

    def slopes(w, h):
        v = 1 - (np.arange(h) + 0.5) / h
        sy = np.broadcast_to(0.6 * np.cos(2 * np.pi * 40 * v)[:, None], (h, w))
        n = np.stack([np.zeros_like(sy), sy, np.ones_like(sy)], axis=2)
        return (n / np.linalg.norm(n, axis=2, keepdims=True)).astype(np.float32)

    got = resample_normals(slopes(1024, 256), (256, 256))
    want = resample_normals(slopes(256, 256), (256, 256))
    angle = np.degrees(np.arccos(np.clip((got * want).sum(axis=2), -1, 1)))
    assert angle.max() < 0.5, angle.max()
    assert np.abs(got[..., 1]).max() > 0.45


def test_tiling_note_names_the_key_below_two_output_texels_per_repeat():
    """tiling_note: min(W, H) / tiling output texels per repeat; from 2 up no note."""
    from skinbake.normals.tiling import MIN_TEXELS_PER_REPEAT, tiling_note

    assert MIN_TEXELS_PER_REPEAT == 2.0
    assert tiling_note(512.0, (1024, 2048)) is None  # exactly 2 texels per repeat along the narrow side
    note = tiling_note(513.0, (1024, 2048))
    assert note is not None and "textures.detail_normal.tiling = 513" in note and "1.996 output texel" in note
    assert tiling_note(8.0, (32, 32)) is None
