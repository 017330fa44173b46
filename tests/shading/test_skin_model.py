"""The combined model: its Lambert limit and switches."""

import numpy as np

from skinbake.preview.synthetic import ring_integral_lut
from skinbake.shading.lut_mapping import LutMapping
from skinbake.shading.skin_model import Light, SkinModel, SkinSurface, shade_lambert, shade_skin


def _surface(n=200, curvature=None):
    ang = np.linspace(-np.pi / 2, np.pi / 2, n)
    normal = np.stack([np.sin(ang), np.zeros(n), np.cos(ang)], 1)
    return SkinSurface(albedo=np.tile([0.6, 0.4, 0.3], (n, 1)), normal=normal, position_mm=normal * 10,
                       curvature_per_mm=curvature if curvature is None else np.full(n, curvature))


def test_without_assets_the_diffuse_term_is_lambert():
    s = _surface()
    lights = [Light((1.0, 0.0, 0.0), (2.0, 2.0, 2.0))]
    terms = shade_skin(s, lights, SkinModel(use_specular=False), np.array([0, 0, 100.0]))
    np.testing.assert_allclose(terms.total, shade_lambert(s.albedo, s.normal, lights), atol=1e-12)


def test_flat_lut_row_is_lambert_and_curved_row_wraps():
    lut = ring_integral_lut(128, 16, (0.0, 0.5), steps=2000)
    mapping = LutMapping((0.0, 0.5))
    lights = [Light((1.0, 0.0, 0.0))]
    eye = np.array([0, 0, 100.0])
    flat = shade_skin(_surface(curvature=0.0), lights, SkinModel(lut=lut, mapping=mapping, use_specular=False,
                                                                 ambient=0.0), eye)
    s = _surface(curvature=0.0)
    lam = shade_lambert(s.albedo, s.normal, lights, ambient=0.0)
    np.testing.assert_allclose(flat.total, lam, atol=0.02)  # bilinear over 128 columns of sat(N.L)
    curved = shade_skin(_surface(curvature=0.5), lights, SkinModel(lut=lut, mapping=mapping, use_specular=False,
                                                                   ambient=0.0), eye)
    past = (s.normal[:, 0] < -0.02) & (s.normal[:, 0] > -0.3)  # just beyond the terminator
    assert past.sum() > 5
    assert (lam[past] == 0).all() and (curved.total[past][:, 0] > 1e-3).all()  # red wraps farthest
