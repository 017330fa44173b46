"""UV stretch map and chart areas, against meshes of known size."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skinbake.diffusion.stretch import chart_areas, face_jacobians, stretch_map
from skinbake.errors import InputError
from skinbake.geometry.skinmesh import SkinMesh

HEAD = Path(__file__).resolve().parents[3] / "shared" / "assets" / "lee_perry_smith" / "LeePerrySmith.glb"


def _quad(size_mm=(40.0, 20.0), uv_scale=(1.0, 1.0), shear=0.0) -> SkinMesh:
    """A flat w x h mm rectangle, UVs [0, su] x [0, sv] (optionally sheared in 3D)."""
    w, h = size_mm
    pos = np.array([[0, 0, 0], [w, 0, 0], [w + shear, h, 0], [shear, h, 0]], dtype=np.float64)
    su, sv = uv_scale
    uv = np.array([[0, 0], [su, 0], [su, sv], [0, sv]], dtype=np.float64)
    return SkinMesh(positions_mm=pos, faces=np.array([[0, 1, 2], [0, 2, 3]]), uv=uv, source="quad")


def test_flat_quad_stretch_is_mm_per_texel():
    sm = stretch_map(_quad(), 64, 32)
    assert sm.mask.all()
    assert np.allclose(sm.stretch_mm_per_texel[..., 0], 40.0 / 64)
    assert np.allclose(sm.stretch_mm_per_texel[..., 1], 20.0 / 32)
    ca = chart_areas(sm, _quad())
    assert len(ca.mesh_mm2) == 1
    assert ca.mesh_mm2[0] == pytest.approx(800.0)
    assert ca.raster_mm2[0] == pytest.approx(800.0, rel=1e-6)  # full coverage: exact
    assert ca.stretch_mm2[0] == pytest.approx(800.0, rel=1e-6)  # orthogonal UVs: su * sv = area


def test_uvs_at_half_scale_double_the_stretch():
    # The chart occupies half the texels along U: each texel covers twice the mm.
    sm = stretch_map(_quad(uv_scale=(0.5, 1.0)), 64, 32)
    inside = sm.stretch_mm_per_texel[sm.mask]
    assert np.allclose(inside[:, 0], 2 * 40.0 / 64)
    assert np.allclose(inside[:, 1], 20.0 / 32)
    ca = chart_areas(sm, _quad(uv_scale=(0.5, 1.0)))
    assert ca.raster_mm2[0] == pytest.approx(800.0, rel=0.02)
    assert ca.relative_error[0] < 0.02


def test_shear_keeps_the_area_and_inflates_the_stretch_product():
    mesh = _quad(shear=15.0)
    sm = stretch_map(mesh, 64, 32)
    ca = chart_areas(sm, mesh)
    assert ca.raster_mm2[0] == pytest.approx(800.0, rel=1e-6)
    assert ca.stretch_mm2[0] > ca.raster_mm2[0] * 1.05  # |a x b| < |a| |b| under shear


def test_jacobian_of_a_known_triangle():
    p = np.array([[[0, 0, 0], [3, 0, 0], [0, 4, 0]]], dtype=np.float64)
    t = np.array([[[0, 0], [0.5, 0], [0, 0.25]]], dtype=np.float64)
    jac = face_jacobians(p, t)[0]
    assert np.allclose(jac[:, 0], [6, 0, 0])  # 3 mm per 0.5 UV
    assert np.allclose(jac[:, 1], [0, 16, 0])  # 4 mm per 0.25 UV


def test_degenerate_triangles_do_not_break_the_map():
    pos = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [5, 5, 0], [5, 5, 0], [5, 5, 0]], dtype=np.float64)
    uv = np.array([[0, 0], [1, 0], [0, 1], [0.6, 0.6], [0.9, 0.6], [0.6, 0.9]], dtype=np.float64)
    faces = np.array([[0, 1, 2], [3, 4, 5], [0, 0, 1]])  # good, zero-area in 3D, zero-area in UV
    mesh = SkinMesh(positions_mm=pos, faces=faces, uv=uv)
    sm = stretch_map(mesh, 32, 32)
    assert np.isfinite(sm.stretch_mm_per_texel).all()
    collapsed = sm.face == 1
    assert collapsed.any() and np.all(sm.stretch_mm_per_texel[collapsed] == 0.0)
    assert not np.any(sm.face == 2)  # zero UV area covers no texel
    chart_areas(sm, mesh)


def test_mesh_without_uvs_is_an_input_error():
    mesh = SkinMesh(positions_mm=np.zeros((3, 3)), faces=np.array([[0, 1, 2]]), source="nouv.obj")
    with pytest.raises(InputError, match="no UVs"):
        stretch_map(mesh, 8, 8)


@pytest.mark.parametrize("size", [(0, 8), (8, -1), (64.0, 64), (8, "8"), (True, 8)])
def test_a_stretch_map_size_that_is_not_a_positive_integer_is_a_parameter_error(size):
    """(64.0, 64) raised numba's TypeError from the rasteriser; 0 and negative sizes were refused."""
    from skinbake.errors import ParameterError

    with pytest.raises(ParameterError, match="positive integers"):
        stretch_map(_quad(), *size)
    assert stretch_map(_quad(), np.int64(8), 4).mask.shape == (4, 8)


def test_head_chart_areas():
    if not HEAD.is_file():
        pytest.skip(f"shared asset {HEAD} absent")
    from skinbake.io.meshes import load_mesh

    mesh = load_mesh(HEAD, 50.35)
    sm = stretch_map(mesh, 512, 512)
    ca = chart_areas(sm, mesh)
    good = ca.relative_error < 0.05
    # all charts but the two eyeballs (flipped, overlapping UV triangles) match their mesh area
    assert good.sum() >= len(good) - 2
    big = ca.texels > 5000
    assert np.all(ca.relative_error[big] < 0.02)
    assert np.isfinite(sm.stretch_mm_per_texel).all()


@pytest.mark.parametrize("size", [(96, 64), (200, 200)])
def test_chart_sums_borders_and_face_charts_match_scipy(bunny_obj, size):
    # The one-pass chart sums against scipy's labelled sums and binary erosion, and each face whose
    # UV centroid texel is empty against the Euclidean distance transform: the chart it joins holds
    # a mask texel at the distance of the nearest one (tie-robust: equidistant charts may differ).
    from scipy import ndimage

    from skinbake.io.meshes import load_mesh

    mesh = load_mesh(bunny_obj, 100.0)
    w, h = size
    sm = stretch_map(mesh, w, h)
    ca = chart_areas(sm, mesh)
    labels, count = ndimage.label(sm.mask)
    assert np.array_equal(ca.labels, labels) and len(ca.texels) == count > 1
    idx = np.arange(1, count + 1)
    np.testing.assert_array_equal(ca.texels, ndimage.sum(np.ones_like(labels), labels, idx))
    np.testing.assert_allclose(ca.raster_mm2, ndimage.sum(sm.area_mm2_per_texel.astype(np.float64), labels, idx),
                               rtol=1e-12)
    s = sm.stretch_mm_per_texel.astype(np.float64)
    np.testing.assert_allclose(ca.stretch_mm2, ndimage.sum(s[..., 0] * s[..., 1], labels, idx), rtol=1e-12)
    interior = ndimage.binary_erosion(sm.mask, border_value=0)
    np.testing.assert_array_equal(ca.border_texels, np.bincount(labels[sm.mask & ~interior], minlength=count + 1)[1:])
    # faces: recompute the centroid texels and the distance to the nearest mask texel
    cen = np.nanmean(mesh.corner_uv, axis=1)
    x = np.clip(np.floor(cen[:, 0] * w).astype(int), 0, w - 1)
    y = np.clip(np.floor((1.0 - cen[:, 1]) * h).astype(int), 0, h - 1)
    off = labels[y, x] == 0
    assert off.any()  # the case under test
    dist = ndimage.distance_transform_edt(labels == 0)
    fc = ca.face_chart
    assert np.array_equal(fc[~off], labels[y, x][~off]) and (fc[off] > 0).all()
    for f in np.flatnonzero(off):  # its chart holds a mask texel at the nearest mask texel's distance
        ly, lx = np.nonzero(labels == fc[f])
        assert np.sqrt((ly - y[f]) ** 2 + (lx - x[f]) ** 2).min() == pytest.approx(dist[y[f], x[f]], abs=1e-9)
    fa = np.where(np.isfinite(sm.face_area_mm2), sm.face_area_mm2, 0.0)
    np.testing.assert_allclose(ca.mesh_mm2, np.bincount(fc, weights=fa, minlength=count + 1)[1:], rtol=1e-12)
