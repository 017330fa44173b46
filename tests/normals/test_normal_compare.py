"""Ground truths, exactness of PD and RNM for their truths, error statistics and the sheet."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skinbake.errors import ParameterError

from skinbake.normals.blend import blend_normals
from skinbake.normals.codec import pack_normals, quantize_packed, unpack_normals
from skinbake.normals.compare import (
    angular_error_rad,
    compare_methods,
    compare_synthetic,
    error_stats_deg,
    height_truth,
    normals_from_gradient,
    render_comparison_sheet,
    rotation_truth,
    synthetic_pair,
)

EXACT_RAD = 1e-5  # the bound for "exact"


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.fixture(scope="module")
def pair():
    return synthetic_pair(128)


def test_synthetic_gradients_match_finite_differences_of_the_heights():
    """The analytic gradients against central differences of the heights. On a 1024 grid
    the difference error (k h)^2 / 6 is about 1 % for the finest detail term."""
    fine = synthetic_pair(1024)
    step = 1.0 / 1024
    for hgt, grad in ((fine.base_height, fine.base_grad), (fine.detail_height, fine.detail_grad)):
        du = (hgt[1:-1, 2:] - hgt[1:-1, :-2]) / (2 * step)
        dv = (hgt[:-2, 1:-1] - hgt[2:, 1:-1]) / (2 * step)  # row 0 is the top: v falls with the row
        scale = np.abs(grad).max()
        assert np.abs(du - grad[1:-1, 1:-1, 0]).max() < 2e-2 * scale
        assert np.abs(dv - grad[1:-1, 1:-1, 1]).max() < 2e-2 * scale
    assert np.abs(fine.detail_grad).max() < 1.0 < np.abs(fine.base_grad).max()  # steep base, gentler detail


def test_partial_derivative_is_exact_for_the_height_truth(pair):
    truth, valid = pair.height_truth()
    out = blend_normals(pair.base.astype(np.float32), pair.detail.astype(np.float32), "partial_derivative")
    assert valid.all()
    assert angular_error_rad(out, truth).max() < EXACT_RAD


def test_rnm_is_exact_for_the_rotation_truth(pair):
    truth, valid = rotation_truth(pair.base, pair.detail)
    out = blend_normals(pair.base.astype(np.float32), pair.detail.astype(np.float32), "rnm")
    assert valid.all()
    assert angular_error_rad(out, truth).max() < EXACT_RAD


def test_rnm_is_exact_for_the_rotation_truth_on_any_base():
    rng = np.random.default_rng(20)
    base = _unit(rng.normal(size=(20000, 3)))  # the whole sphere, including below the horizon
    base = base[base[:, 2] > -0.99]  # near -Z float32 inputs limit accuracy (tested in test_normal_blend)
    d = rng.normal(size=(base.shape[0], 3))
    d[:, 2] = np.abs(d[:, 2]) + 0.05
    detail = _unit(d)
    truth, valid = rotation_truth(base, detail)
    out = blend_normals(base.astype(np.float32), detail.astype(np.float32), "rnm")
    assert angular_error_rad(out[valid], truth[valid]).max() < EXACT_RAD


def test_rotation_truth_is_the_shortest_rotation_from_z_to_the_base():
    rng = np.random.default_rng(21)
    base = _unit(rng.normal(size=(500, 3)))
    z = np.tile([0.0, 0.0, 1.0], (500, 1))
    rz, _ = rotation_truth(base, z)
    assert np.abs(rz - base).max() < 1e-12  # takes +Z to the base
    a = _unit(rng.normal(size=(500, 3)))
    b = _unit(rng.normal(size=(500, 3)))
    ra, _ = rotation_truth(base, a)
    rb, _ = rotation_truth(base, b)
    assert np.allclose(np.sum(ra * rb, -1), np.sum(a * b, -1), atol=1e-12)  # a rotation keeps angles
    axis = _unit(np.cross(z, base))
    ax_rot, _ = rotation_truth(base, axis)
    assert np.abs(ax_rot - axis).max() < 1e-12  # the axis Z x n1 is fixed: the shortest rotation
    _, valid = rotation_truth(np.array([[0.0, 0.0, -1.0]]), np.array([[0.0, 0.0, 1.0]]))
    assert not valid[0]


def test_height_truth_from_maps_equals_the_analytic_one(pair):
    analytic, _ = pair.height_truth()
    from_maps, valid = height_truth(pair.base, pair.detail)
    assert valid.all()
    assert angular_error_rad(from_maps, analytic).max() < 1e-10
    # texels without a finite slope are left out
    _, v = height_truth(np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, 1.0]] * 2))
    assert v.tolist() == [False, True]


def test_flat_height_fields_compose_to_the_other():
    g = np.zeros((4, 4, 2))
    g[..., 0] = 0.5
    assert np.allclose(normals_from_gradient(g), _unit([-0.5, 0.0, 1.0]))


def test_angular_error_is_accurate_for_tiny_angles():
    a = np.array([[0.0, 0.0, 1.0]])
    for ang in (1e-9, 1e-6, 1e-3, 1.0, 3.0):
        b = np.array([[np.sin(ang), 0.0, np.cos(ang)]])
        assert angular_error_rad(a, b)[0] == pytest.approx(ang, rel=1e-6)


def test_error_stats():
    e = np.radians(np.arange(1, 101, dtype=np.float64))
    s = error_stats_deg(e)
    assert s["mean_deg"] == pytest.approx(50.5) and s["max_deg"] == pytest.approx(100.0)
    assert s["p99_deg"] == pytest.approx(99.01)
    assert error_stats_deg(e, np.zeros(100, bool)) == {"mean_deg": None, "p99_deg": None, "max_deg": None,
                                                         "texels": 0}


def test_a_truth_with_no_valid_texel_reads_not_measured_not_a_perfect_score(tmp_path):
    """Where every texel is left out of a truth (base normals at or below the horizon), the table
    said 0 / 0 / 0 and the JSON mean 0.0: a perfect score for what was not measured at all."""
    from skinbake.normals.compare import compare_methods, render_comparison_sheet

    base = np.zeros((16, 16, 3), np.float32)
    base[..., 2] = -1.0  # straight into the surface: no valid texel for either truth
    detail = np.zeros((16, 16, 3), np.float32)
    detail[..., 1], detail[..., 2] = 0.3, 0.95
    cmp = compare_methods(base, detail, source="test")
    for m in cmp.methods:
        assert all(e["texels"] == 0 and e["mean_deg"] is None for e in m.errors.values())
    table = cmp.table()
    assert "n/a (no valid texel)" in table and "0 / 0 / 0" not in table
    assert render_comparison_sheet(cmp, crop_px=8).ndim == 3


def test_8_bit_inputs_stay_close_to_the_truth(pair):
    """8-bit storage of both maps (REFERENCE.md: lengths off by up to 0.0065): PD still within
    a fraction of a degree of the height truth, RNM of the rotation truth, no NaN."""
    b8 = unpack_normals(quantize_packed(pack_normals(pair.base.astype(np.float32)), 8))
    d8 = unpack_normals(quantize_packed(pack_normals(pair.detail.astype(np.float32)), 8))
    truth_h, _ = pair.height_truth()
    truth_r, _ = rotation_truth(pair.base, pair.detail)
    pd = blend_normals(b8, d8, "partial_derivative")
    rnm = blend_normals(b8, d8, "rnm")
    assert np.isfinite(pd).all() and np.isfinite(rnm).all()
    assert np.degrees(angular_error_rad(pd, truth_h)).max() < 1.0
    assert np.degrees(angular_error_rad(rnm, truth_r)).max() < 1.0


def test_comparison_table_json_and_sheet(tmp_path):
    cmp = compare_synthetic(64)
    names = [m.name for m in cmp.methods]
    assert names == ["linear", "overlay", "partial_derivative", "whiteout", "udn", "unity_basis", "rnm"]
    by = {m.name: m for m in cmp.methods}
    assert by["partial_derivative"].errors["height"]["max_deg"] < np.degrees(EXACT_RAD)
    assert by["rnm"].errors["rotation"]["max_deg"] < np.degrees(EXACT_RAD)
    assert by["rnm"].errors["height"]["mean_deg"] > 1.0  # the truths differ: each method is exact for one
    for name in ("linear", "overlay"):  # the report shows how far a flat detail moves the base
        assert by[name].flat_detail_shift["max_deg"] > 1.0
    for name in ("partial_derivative", "whiteout", "udn", "unity_basis", "rnm"):
        assert by[name].flat_detail_shift["max_deg"] < 1e-4
    report = cmp.to_json()
    text = json.dumps(report, allow_nan=False)
    assert "exact for partial_derivative" in text and "exact for rnm" in text
    assert all(m["ms_per_megapixel"] > 0 for m in report["methods"])
    table = cmp.table()
    assert "partial_derivative" in table and "truth 'height'" in table
    sheet = render_comparison_sheet(cmp, crop_px=32, dpi=40)
    assert sheet.ndim == 3 and sheet.shape[2] == 3 and np.isfinite(sheet).all()
    assert 0.0 <= sheet.min() and sheet.max() <= 1.0
    from skinbake.io.images import read_image, write_image

    write_image(tmp_path / "sheet.png", sheet, fmt="png8", encoding="srgb")
    back = read_image(tmp_path / "sheet.png", encoding="srgb")
    assert back.shape == sheet.shape and np.abs(back - sheet).max() < 0.01


def test_compare_methods_on_hard_maps_is_finite():
    base = np.array([[[0, 0, -1], [1, 0, 0], [0, 0, 0], [0.3, 0, -0.2]]], np.float32)
    detail = np.array([[[0.5, 0, 0.8], [0, 0, 1], [0, 0.3, 0.9], [0, 0, 1]]], np.float32)
    cmp = compare_methods(base, detail, source="hard cases")
    json.dumps(cmp.to_json(), allow_nan=False)
    assert any("left out" in n for n in cmp.notes)
    for m in cmp.methods:
        assert np.isfinite(m.result).all()


def test_angular_error_matches_arccos_of_the_normalised_dot_for_vectors_of_any_length():
    """The one-pass kernel against an independent formula, arccos(a.b / |a||b|), where that is
    well-conditioned (angles 0.1 .. 3.0 rad); a zero vector gives 0; float32 input; shapes kept."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(40, 30, 3)) * rng.uniform(0.01, 100.0, size=(40, 30, 1))
    b = rng.normal(size=(40, 30, 3))
    ref = np.arccos(np.sum(a * b, -1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)))
    got = angular_error_rad(a, b)
    ok = (ref > 0.1) & (ref < 3.0)
    assert got.shape == (40, 30) and ok.sum() > 1000
    np.testing.assert_allclose(got[ok], ref[ok], rtol=1e-12, atol=0)
    np.testing.assert_allclose(angular_error_rad(a.astype(np.float32), b.astype(np.float32))[ok], ref[ok],
                               rtol=1e-5)
    assert angular_error_rad(np.zeros((2, 3)), b[0, :2])[0] == 0.0
    with pytest.raises(ParameterError, match=r"two \(\.\.\., 3\) arrays of one shape"):
        angular_error_rad(a, b[:1])
