"""The surface-space brute force: analytic moments on a plane, agreement with the texture-space
reference where the UV map is orthogonal, and the texture-space model's error where it shears."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.diffusion.blur import blur_mm
from skinbake.diffusion.brute_force import brute_force_at, surface_brute_force_at


def _plane(n: int, a: float, b: float, angle_deg: float):
    """Positions (mm) of a flat chart whose texel steps along U and V are ``a`` and ``b`` mm long and
    meet at ``angle_deg``; the area per texel; the stretch map (mm per texel along U and V)."""
    t = np.radians(angle_deg)
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float64)
    pos = np.stack([xx * a + yy * b * np.cos(t), yy * b * np.sin(t), np.zeros_like(xx)], axis=-1)
    area = np.full((n, n), a * b * np.sin(t))
    st = np.zeros((n, n, 2), np.float32)
    st[..., 0], st[..., 1] = a, b
    return pos, area, st


@pytest.mark.parametrize("angle", [90.0, 55.0])
def test_moments_on_a_plane_are_the_isotropic_gaussians_whatever_the_shear(angle):
    """On a plane a linear function of position comes back unchanged and |X - X0|^2 gains the 2D
    Gaussian's second moment, 2 sigma^2 (truncated at 8 sigma: exact to float rounding), whatever
    the angle between the UV axes: the kernel is isotropic on the surface, not in texel space."""
    n, sigma = 161, 1.0
    pos, area, _ = _plane(n, 0.3, 0.25, angle)
    x0 = np.array([3.0, -2.0, 0.0])
    img = np.stack([pos[..., 0] * 0.7 - pos[..., 1] * 0.3 + 5.0, ((pos - x0) ** 2).sum(-1)], axis=-1)
    labels = np.ones((n, n), np.int32)
    pts = np.array([[80, 80], [75, 83]])
    got = surface_brute_force_at(img, sigma, pos, area, labels, pts, radius_texels=60, truncate=8.0)
    for k, (y, x) in enumerate(pts):
        assert got[k, 0] == pytest.approx(img[y, x, 0], abs=1e-9)
        assert got[k, 1] == pytest.approx(img[y, x, 1] + 2.0 * sigma**2, rel=1e-7)


def test_matches_the_texture_space_reference_where_the_uv_axes_are_perpendicular():
    n = 128
    pos, area, st = _plane(n, 0.2, 0.35, 90.0)
    img = np.random.default_rng(3).random((n, n, 2))
    mask = np.ones((n, n), bool)
    pts = np.random.default_rng(4).integers(56, 72, size=(12, 2))
    for sigma in (0.9, 1.4):  # 4.5 .. 7 texels along U: the sampled Gaussian in both references
        tex = brute_force_at(img, sigma, st, mask, pts, truncate=8.0)
        surf = surface_brute_force_at(img, sigma, pos, area, np.ones((n, n), np.int32), pts, radius_texels=60,
                                      truncate=8.0)
        np.testing.assert_allclose(surf, tex, atol=1e-12)


def test_other_charts_do_not_contribute_and_a_small_window_gives_nan():
    n = 64
    pos, area, _ = _plane(n, 0.1, 0.1, 90.0)
    labels = np.ones((n, n), np.int32)
    labels[:, 32:] = 2  # a second chart beside the first, at the same place on the surface
    img = np.where(labels[..., None] == 1, 0.25, 7.0)
    got = surface_brute_force_at(img, 0.3, pos, area, labels, np.array([[30, 31], [30, 32]]), radius_texels=20)
    np.testing.assert_allclose(got[:, 0], [0.25, 7.0], atol=1e-12)
    labels0 = labels.copy()
    labels0[0, 0] = 0  # a texel outside every chart is returned as it is
    assert surface_brute_force_at(img, 0.3, pos, area, labels0, np.array([[0, 0]]), radius_texels=4)[0, 0] == 0.25
    # 0.3 mm at 4 sigma is 12 texels: a 5-texel window cannot hold it
    assert np.isnan(surface_brute_force_at(img, 0.3, pos, area, labels, np.array([[30, 10]]), radius_texels=5)).all()


def test_the_stretch_corrected_blur_misses_uv_shear():
    """The texture-space model (a pass along U, then V, each at its own stretch: GPU Gems 3 sec.
    14.4.2) matches the surface Gaussian where U and V are perpendicular on the surface and not
    where they shear: there the surface kernel is a tilted ellipse in texel space. Measured on white
    noise, relative to the blurred signal's spread: what the scanned head's layout (median angle
    70 deg, a quarter of its texels below 57 deg) costs, stated in skinbake.diffusion.blur."""
    n, sigma = 160, 1.0
    img = np.random.default_rng(5).random((n, n, 1))
    mask = np.ones((n, n), bool)
    pts = np.random.default_rng(6).integers(60, 100, size=(40, 2))
    rel = {}
    for angle in (90.0, 60.0):
        pos, area, st = _plane(n, 0.2, 0.15, angle)
        tex = blur_mm(img, sigma, st, mask, quality="reference").astype(np.float64)
        surf = surface_brute_force_at(img, sigma, pos, area, np.ones((n, n), np.int32), pts, radius_texels=60)
        err = tex[pts[:, 0], pts[:, 1]] - surf
        rel[angle] = float(np.sqrt(np.mean(err**2)) / tex[40:120, 40:120].std())
    assert rel[90.0] < 2e-3  # (the 4-sigma truncation of the surface kernel)
    assert rel[60.0] > 0.15
