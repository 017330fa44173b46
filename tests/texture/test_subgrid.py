"""Chart-safe interpolation from a subgrid of texels (mirrors skinbake/texture/subgrid.py)."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.texture.subgrid import MAX_STEP, auto_step, fill_from_grid, grid_mask


def _plane(h: int, w: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    return 2.0 * x - 3.0 * y + 7.0


def test_an_affine_function_is_reproduced_exactly_where_a_chart_holds_all_four_corners():
    """Bilinear interpolation is exact for affine functions: inside one chart covering the grid's
    cells, every texel equals the function (the reference is the function itself)."""
    h, w, step = 33, 41, 4
    labels = np.zeros((h, w), np.int64)
    truth = _plane(h, w)
    out, need, _ = fill_from_grid(np.where(grid_mask(labels, step), truth, -1e9), labels, step)
    inside = np.zeros((h, w), bool)
    inside[: (h - 1) // step * step + 1, : (w - 1) // step * step + 1] = True  # cells with all four corners
    np.testing.assert_allclose(out[inside], truth[inside], rtol=0, atol=1e-9)
    assert not need.any() and np.isfinite(out).all()  # (the last rows / columns take the corners they have)


def test_grid_texels_keep_their_sample_and_nothing_crosses_into_another_chart():
    """Two charts side by side (values 1 and 1000) and a third one touching them: every texel's value
    comes from its own chart's samples only; grid texels are their own sample bit for bit."""
    h, w, step = 24, 24, 8
    labels = np.zeros((h, w), np.int64)
    labels[:, 12:] = 1
    labels[20:, :] = 2
    vals = np.select([labels == 0, labels == 1], [1.0, 1000.0], 5.0) + 1e-3 * np.random.default_rng(0).random((h, w))
    g = grid_mask(labels, step)
    out, need, _ = fill_from_grid(np.where(g, vals, np.nan), labels, step)
    assert np.array_equal(out[g], vals[g])
    ok = ~need
    for lab, lo, hi in ((0, 1.0, 1.001), (1, 1000.0, 1000.001)):
        sel = ok & (labels == lab)
        assert sel.any() and out[sel].min() >= lo and out[sel].max() <= hi, lab
    # chart 2 (rows 20..23) holds no grid row (0, 8, 16): every one of its texels is left to the caller
    assert need[labels == 2].all() and not need[labels != 2].any()
    assert np.isnan(out[need]).all()


def test_texels_short_of_a_corner_are_flagged_partial():
    """Two charts side by side (columns 0..9 and 10..26) in a 30 x 27 texture, step 4: lattice rows
    0..28 and columns 0..24. A texel is partial exactly where one of its weighted corners lies outside
    the image (row 29, columns 25, 26) or in the other chart (column 9: its corner column 12; columns
    10, 11: their corner column 8); its value is then the renormalised mean of the corners it has (the
    constant extrapolation the caller completes). Everywhere else the plane is exact."""
    h, w, step = 30, 27, 4
    labels = np.zeros((h, w), np.int64)
    labels[:, 10:] = 1
    truth = _plane(h, w)
    out, need, partial = fill_from_grid(np.where(grid_mask(labels, step), truth, np.nan), labels, step)
    y, x = np.mgrid[0:h, 0:w]
    expect = (y > 28) | (x == 9) | (x == 10) | (x == 11) | (x > 24)
    assert np.array_equal(partial, expect) and not need.any()
    np.testing.assert_allclose(out[~partial], truth[~partial], rtol=0, atol=1e-9)
    # column 9, row 2: only its left corners (rows 0, 4 at column 8) count: the plane at column 8
    assert out[2, 9] == pytest.approx(truth[2, 8])
    assert np.abs(out[partial] - truth[partial]).max() > 1.0  # (what extrapolation costs here)


def test_texels_without_a_label_are_nan_and_not_needed():
    labels = np.full((9, 9), -1, np.int64)
    labels[:5, :5] = 3
    out, need, _ = fill_from_grid(np.ones((9, 9)), labels, 4)
    assert np.isnan(out[labels < 0]).all() and not need[labels < 0].any()
    assert np.allclose(out[labels >= 0], 1.0)


def test_auto_step_is_the_largest_power_of_two_within_the_spacing():
    assert auto_step(0.244, 2.0) == 8  # 1.95 mm
    assert auto_step(0.25, 2.0) == 8  # exactly 2 mm
    assert auto_step(0.26, 2.0) == 4
    assert auto_step(3.0, 2.0) == 1
    assert auto_step(1e-4, 2.0) == MAX_STEP == 16
    assert auto_step(float("nan"), 2.0) == 1 and auto_step(0.0, 2.0) == 1


def test_bad_arguments_are_named():
    with pytest.raises(ParameterError, match="step must be an integer >= 1"):
        grid_mask(np.zeros((4, 4), np.int64), 0)
    with pytest.raises(ParameterError, match="must have one shape"):
        fill_from_grid(np.zeros((4, 5)), np.zeros((4, 4), np.int64), 2)
    with pytest.raises(ParameterError, match=r"labels must be \(H, W\)"):
        grid_mask(np.zeros(4, np.int64), 2)


def test_face_spacing_max_is_the_jacobians_largest_singular_value():
    """A triangle whose surface is its UV triangle stretched 3x along U and 0.5x along V, then
    rotated in 3D: widest spacing 3 * (mm per UV unit) / texels per UV unit, whatever the rotation."""
    from skinbake.texture.subgrid import face_spacing_max

    uv = np.array([[[0.1, 0.1], [0.3, 0.1], [0.1, 0.4]]])
    mm_per_uv = 50.0
    flat = np.concatenate([uv[0] * mm_per_uv * np.array([3.0, 0.5]), np.zeros((3, 1))], axis=1)
    c, s_ = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, 0, s_], [0, 1, 0], [-s_, 0, c]]) @ np.array([[1, 0, 0], [0, c, -s_], [0, s_, c]])
    pos = (flat @ rot.T)[None]
    got = face_spacing_max(pos, uv, 64, 128)
    assert got[0] == pytest.approx(3.0 * mm_per_uv / 64, rel=1e-12)
    assert np.isinf(face_spacing_max(pos, np.zeros((1, 3, 2)), 64, 64)[0])  # no UV area


def test_the_surface_test_keeps_the_two_arms_of_a_u_shaped_chart_apart():
    """One chart shaped like a U: arm A (rows 0..3) and arm B (rows 5..8) joined at the left, a
    one-texel gap between them in UV, 100 mm apart on the surface. Without the surface test, arm B's
    texels take arm A's grid samples across the gap; with it, only their own (or none: need)."""
    h, w, step = 9, 16, 4
    labels = np.full((h, w), -1, np.int64)
    labels[0:4] = 0
    labels[5:9] = 0
    labels[:, 0:2] = 0  # the bottom of the U, joining the arms
    y, x = np.mgrid[0:h, 0:w]
    z = np.where(y >= 5, 100.0, 0.0)  # arm B lies 100 mm away (the join is a steep wall)
    points = np.stack([x * 1.0, y * 1.0, z], axis=-1)
    face = np.arange(h * w, dtype=np.int32).reshape(h, w)  # one (degenerate) face per texel, at its point
    corners = np.repeat(points.reshape(-1, 1, 3), 3, axis=1)
    bary = np.zeros((h, w, 3), np.float32)
    bary[..., 0] = 1.0
    smax = np.ones(h * w)  # 1 mm per texel
    vals = np.where(y >= 5, 7.0, 3.0)
    g = grid_mask(labels, step)
    plain, _, _ = fill_from_grid(np.where(g, vals, np.nan), labels, step)
    arm_b = (labels == 0) & (y >= 5) & (x >= 2)
    assert (plain[arm_b] < 7.0 - 1e-9).any()  # leaked from arm A (row 4 is a grid row in neither arm)
    safe, need, partial = fill_from_grid(np.where(g, vals, np.nan), labels, step, surface=(face, bary, corners, smax))
    done = arm_b & ~need
    assert done.any() and np.allclose(safe[done], 7.0)
    # a corner the surface test rejects is missing too: arm B's rows 5..7 are all short of their row-4
    # corners (empty, or arm A's join 100 mm away); on grid row 8 only the columns past the last
    # lattice column 12 are
    assert (partial | need)[5:8, 2:].all()
    assert partial[8, 13:].all() and not partial[8, :13].any()
    arm_a = (labels == 0) & (y <= 3)
    assert np.allclose(safe[arm_a & ~need], 3.0) and not need[arm_a & (x % step == 0) & (y % step == 0)].any()


def test_refinement_steps_keep_each_texels_samples_within_the_limit():
    from skinbake.texture.subgrid import refinement_steps

    spacing = np.array([[0.2, 0.3, 0.6, 1.3, 2.1, np.inf]])
    covered = np.array([[True, True, True, True, True, True]])
    steps = refinement_steps(spacing, covered, 8, 2.0)
    # 8 * 0.2 = 1.6 fits; 0.3: 8 * 0.3 = 2.4 > 2, 4 * 0.3 = 1.2 fits; 0.6 -> 2; 1.3 -> 1; 2.1 -> 1 (the finest);
    # a non-finite spacing (a face with no UV area) keeps the step
    assert steps.tolist() == [[8, 4, 2, 1, 1, 8]]
    covered[0, 2] = False
    assert refinement_steps(spacing, covered, 8, 2.0)[0, 2] == 0
    assert (refinement_steps(spacing, covered, 1, 0.01)[covered] == 1).all()
    with pytest.raises(ParameterError, match="power of two"):
        refinement_steps(spacing, covered, 6, 2.0)


def test_the_lattice_nests_and_grid_mask_is_its_labelled_texels():
    from skinbake.texture.subgrid import lattice

    coarse, fine = lattice((9, 13), 4), lattice((9, 13), 2)
    assert coarse.sum() == 3 * 4 and fine.sum() == 5 * 7 and not (coarse & ~fine).any()
    labels = np.full((9, 13), -1)
    labels[:, 5:] = 0
    assert (grid_mask(labels, 4) == (coarse & (labels >= 0))).all()


def test_lattice_corners_are_the_samples_fill_from_grid_reads_for_the_region():
    """Independent check through fill_from_grid itself: a lattice texel is returned exactly when
    changing its sample changes the interpolated value of some texel of the region (three charts
    of irregular shape, a random region, steps 2 and 4)."""
    from skinbake.texture.subgrid import lattice_corners

    rng = np.random.default_rng(3)
    h, w = 23, 19
    y, x = np.mgrid[0:h, 0:w]
    labels = np.where((x - 6) ** 2 + (y - 8) ** 2 < 40, 0, np.where(x > 11, 1, -1)).astype(np.int64)
    labels[18:, :9] = 2
    region = rng.random((h, w)) < 0.15
    for step in (2, 4):
        got = lattice_corners(region, labels, step)
        base = rng.random((h, w))
        ref, _, _ = fill_from_grid(base, labels, step)
        read = np.zeros((h, w), bool)
        for gy, gx in zip(*np.nonzero(grid_mask(labels, step))):
            moved = base.copy()
            moved[gy, gx] += 1.0
            out, _, _ = fill_from_grid(moved, labels, step)
            read[gy, gx] = bool((np.abs(out - ref)[region & (labels >= 0)] > 1e-12).any())
        assert read.any() and np.array_equal(got, read), step


def test_a_region_computes_only_its_texels_with_the_same_values():
    """fill_from_grid restricted to a region: inside it, out / need / partial as over the whole image;
    outside it, NaN and neither needed nor partial (the two-chart layout of the partial test)."""
    h, w, step = 30, 27, 4
    labels = np.zeros((h, w), np.int64)
    labels[:, 10:] = 1
    labels[25:, 20:] = -1
    vals = np.where(grid_mask(labels, step), _plane(h, w), np.nan)
    region = np.random.default_rng(5).random((h, w)) < 0.3
    full = fill_from_grid(vals, labels, step)
    part = fill_from_grid(vals, labels, step, region=region)
    for a, b in zip(full, part):
        np.testing.assert_array_equal(b[region], a[region])
    assert np.isnan(part[0][~region]).all() and not part[1][~region].any() and not part[2][~region].any()
    assert full[2][region].any() and full[2][~region].any()  # (partial texels on both sides)
    with pytest.raises(ParameterError, match="region"):
        fill_from_grid(vals, labels, step, region=region[:5])
