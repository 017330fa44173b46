"""The shear-aware reference blur: the surface Gaussian on sheared planes and meshes, the exact 2D
normalised convolution where it does not shear, charts kept apart."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from skinbake.diffusion.blur import blur_mm
from skinbake.diffusion.brute_force import surface_brute_force_at
from skinbake.diffusion.fir_sheared import blur_sheared, blur_sheared_stack, texel_shear
from skinbake.diffusion.stretch import face_jacobians, stretch_map
from skinbake.io.meshes import load_mesh
from skinbake.texture.raster import rasterize_uv

from tests.conftest import parallelogram_obj
from tests.diffusion.test_brute_force import _plane


@pytest.mark.parametrize("angle", [75.0, 60.0, 45.0])
def test_a_sheared_plane_gets_the_surface_gaussian(angle):
    """U and V at ``angle`` on a plane: the slanted second pass (mu = -F / E, spacing area / stretch_u)
    is the surface Gaussian within 1 % of the blurred white noise's spread, where the per-axis
    stretch-corrected blur is 19-58 % off (tests/diffusion/test_brute_force.py)."""
    n, sigma, a, b = 160, 1.0, 0.2, 0.15
    img = np.random.default_rng(5).random((n, n, 1))
    pos, area, st = _plane(n, a, b, angle)
    t = np.radians(angle)
    mu = np.full((n, n), -(b / a) * np.cos(t))
    spt = np.full((n, n), b * np.sin(t))
    got = blur_sheared(img, [sigma], st[..., 0], mu, spt, np.ones((n, n), np.int32))
    pts = np.random.default_rng(6).integers(60, 100, size=(40, 2))
    surf = surface_brute_force_at(img, sigma, pos, area, np.ones((n, n), np.int32), pts, radius_texels=60)
    err = got[pts[:, 0], pts[:, 1]] - surf
    assert np.sqrt(np.mean(err**2)) < 0.01 * got[40:120, 40:120].std()


def test_without_shear_it_is_the_exact_normalised_convolution_of_the_reference_level():
    """mu = 0 and the V spacing: the per-axis blur, and at a chart's border the 2D normalised
    convolution over the chart, which the reference level computes its own way (chart_borders)."""
    n = 96
    yy, xx = np.mgrid[0:n, 0:n]
    mask = (xx - 44) ** 2 / 30.0**2 + (yy - 50) ** 2 / 24.0**2 < 1  # an ellipse: curved borders
    st = np.zeros((n, n, 2), np.float32)
    st[..., 0] = 0.2 + 0.002 * xx
    st[..., 1] = 0.25
    img = np.random.default_rng(1).random((n, n, 2)).astype(np.float32)
    ref = blur_mm(img, [0.9, 1.3], st, mask, quality="reference")
    got = blur_sheared(img, [0.9, 1.3], st[..., 0], np.zeros((n, n)), st[..., 1], mask.astype(np.int32))
    assert np.abs(got - ref)[mask].max() < 2e-5
    assert np.array_equal(got[~mask], img[~mask])


def test_no_other_chart_leaks_in():
    n = 64
    labels = np.zeros((n, n), np.int32)
    labels[8:56, 4:30] = 1
    labels[8:56, 31:60] = 2  # one texel apart
    img = np.where(labels[..., None] == 2, 50.0, 0.5).astype(np.float32)
    st = np.full((n, n), 0.1, np.float32)
    got = blur_sheared(img, [1.0], st, np.full((n, n), 0.7), st, labels)
    np.testing.assert_allclose(got[labels == 1], 0.5, rtol=1e-6)
    np.testing.assert_allclose(got[labels == 2], 50.0, rtol=1e-6)
    assert np.isfinite(got).all()


def test_texel_shear_of_a_mesh_gets_the_surface_gaussian(tmp_path):
    """A flat parallelogram mesh whose UVs are a square (U and V at 50 degrees): mu and the slanted
    spacing from the face Jacobians in the raster's conventions (row 0 at v = 1), so that the blur
    matches the surface Gaussian of the rasterised positions; with mu's sign flipped it does not."""
    (tmp_path / "p.obj").write_text(parallelogram_obj(50.0, 0.05))
    mesh = load_mesh(tmp_path / "p.obj", 1.0)
    n = 128
    sm = stretch_map(mesh, n, n)
    mu, spt = texel_shear(face_jacobians(mesh.corner_positions_mm, mesh.corner_uv), sm.face, n, n)
    inside = sm.mask
    # U and V steps of 40 / (0.9 n) mm at 50 degrees: mu = cos(50), spacing = (40 / (0.9 n)) sin(50)
    np.testing.assert_allclose(mu[inside], np.cos(np.radians(50.0)), rtol=1e-5)
    np.testing.assert_allclose(spt[inside], 40 / (0.9 * n) * np.sin(np.radians(50.0)), rtol=1e-5)
    assert (mu[~inside] == 0).all() and np.isinf(spt[~inside]).all()
    pos = rasterize_uv(mesh.corner_uv, n, n).interpolate(mesh.corner_positions_mm)
    labels, _ = ndimage.label(inside)
    img = np.random.default_rng(2).random((n, n, 1)).astype(np.float32)
    pts = np.random.default_rng(3).integers(50, 78, size=(30, 2))
    surf = surface_brute_force_at(img, 1.2, pos, sm.area_mm2_per_texel, labels, pts, radius_texels=50)
    spread = None
    errs = {}
    for sign in (1.0, -1.0):
        got = blur_sheared(img, [1.2], sm.stretch_mm_per_texel[..., 0], sign * mu, spt, labels)
        spread = got[40:88, 40:88].std()
        errs[sign] = float(np.sqrt(np.mean((got[pts[:, 0], pts[:, 1]] - surf) ** 2)))
    assert errs[1.0] < 0.01 * spread < errs[-1.0] / 10


def test_per_channel_sigmas_and_bad_input():
    from skinbake.errors import ParameterError

    n = 48
    labels = np.zeros((n, n), np.int32)
    labels[4:44, 6:40] = 1
    st = np.full((n, n), 0.1, np.float32)
    mu = np.full((n, n), 0.3)
    img = np.random.default_rng(0).random((n, n, 3)).astype(np.float32)
    both = blur_sheared(img, [0.5, 0.5, 1.0], st, mu, st, labels)
    for c, s in enumerate((0.5, 0.5, 1.0)):  # each channel as if blurred alone
        one = blur_sheared(img[..., c], [s], st, mu, st, labels)
        np.testing.assert_allclose(both[..., c], one[..., 0], atol=1e-6)
    with pytest.raises(ParameterError, match="mu must be"):
        blur_sheared(img, 0.5, st, mu[:-1], st, labels)
    with pytest.raises(ParameterError, match="sigma_mm"):
        blur_sheared(img, -1.0, st, mu, st, labels)
    bad = img.copy()
    bad[3, 3, 0] = np.inf
    with pytest.raises(ParameterError, match="non-finite"):
        blur_sheared(bad, 0.5, st, mu, st, labels)


def test_hard_cases_stay_finite():
    """Zero, infinite and NaN spacings, NaN and huge slopes (a near-degenerate face), a one-texel chart,
    HDR values and sigmas from 0 to far wider than the image: finite, the lone texel unchanged."""
    h, w = 40, 70
    img = np.random.default_rng(0).random((h, w, 3)).astype(np.float32)
    labels = np.zeros((h, w), np.int32)
    labels[5:30, 5:60] = 1
    labels[35, 65] = 2
    su = np.full((h, w), 0.1, np.float32)
    su[10, 10], su[12, 12], su[14, 14] = 0.0, np.inf, np.nan
    mu = np.full((h, w), 0.4)
    mu[15, 15], mu[16, 16], mu[17, 17] = np.nan, 1e6, -1e300
    spt = np.full((h, w), 0.1)
    spt[18, 18], spt[19, 19] = 0.0, np.inf
    for sigma, scale in ((0.0, 1.0), (0.05, 1.0), (1.0, 1e30), (1e9, 1.0)):
        out = blur_sheared(img * np.float32(scale), sigma, su, mu, spt, labels)
        assert np.isfinite(out).all()
        # (to float32 rounding: the passes store their sums in float32)
        np.testing.assert_allclose(out[35, 65], img[35, 65] * np.float32(scale), rtol=1e-6)
        assert np.array_equal(out[labels == 0], (img * np.float32(scale))[labels == 0])


def test_stack_memory_stays_near_its_outputs():
    """A six-map stack holds its six outputs (72 B per texel of an RGB float32 image) and, per chart,
    two float32 box planes (16 B per texel each for 3 channels + the weight plane): about 122 B per
    texel traced. Until Dec 25 2026 it held three float64 planes, a float64 copy of the masked image
    and float64 temporaries, 256 B per texel (5.28 GiB at 4096^2 for the scanned head's pass, past the
    190 B per texel the diffuse_blur pass declares to the memory check, skinbake.pipeline.memory)."""
    import tracemalloc

    n = 192
    img = np.random.default_rng(0).random((n, n, 3), dtype=np.float32)
    labels = np.zeros((n, n), np.int32)
    labels[8:-8, 8:-8] = 1
    su = np.full((n, n), 0.1, np.float32)
    mu = np.full((n, n), 0.3, np.float32)
    spt = np.full((n, n), 0.1, np.float32)
    sig = np.sqrt([0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41])
    blur_sheared_stack(img[:32, :32], sig, su[:32, :32], mu[:32, :32], spt[:32, :32], labels[:32, :32])  # compiled
    tracemalloc.start()
    try:
        outs = blur_sheared_stack(img, sig, su, mu, spt, labels)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(outs) == 6
    assert peak / (n * n) < 140, f"{peak / (n * n):.0f} B per texel"
