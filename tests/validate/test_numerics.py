"""The numeric helpers of the validator against brute force and analytic cases."""

from __future__ import annotations

import numpy as np

from skinbake.validate.texture_checks import green_curl_energies
from skinbake.validate.uv_overlap import uv_coverage


def _brute_coverage(corner_uv, w, h, eps=1e-6):
    count = np.zeros((h, w), int)
    for y in range(h):
        for x in range(w):
            p = np.array([(x + 0.5) / w, 1 - (y + 0.5) / h])
            for tri in corner_uv:
                a, b, c = tri
                m = np.array([b - a, c - a]).T
                if abs(np.linalg.det(m)) < 1e-15:
                    continue
                l1, l2 = np.linalg.solve(m, p - a)
                if min(1 - l1 - l2, l1, l2) > eps:
                    count[y, x] += 1
    return count


def test_coverage_matches_brute_force():
    rng = np.random.default_rng(0)
    tris = rng.random((12, 3, 2))
    count, first, second = uv_coverage(tris, 16, 12)
    np.testing.assert_array_equal(count, _brute_coverage(tris, 16, 12))
    assert ((first >= 0) == (count >= 1)).all() and ((second >= 0) == (count >= 2)).all()


def test_shared_edge_is_not_an_overlap():
    # a unit square split along its diagonal, texel centres exactly on the diagonal
    quad = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]], float)
    count, _, _ = uv_coverage(quad, 8, 8)
    assert count.max() == 1
    assert count.sum() == 64 - 8  # only the 8 diagonal centres are on the shared edge, counted by neither


def _normals(hx, hy, green):
    n = np.stack([-hx, hy if green == "opengl" else -hy, np.ones_like(hx)], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def test_green_convention_from_integrability():
    y, x = np.mgrid[0:64, 0:64] + 0.5
    k = 2 * np.pi / 20
    hx, hy = k * np.cos(k * x) * np.sin(k * y), k * np.sin(k * x) * np.cos(k * y)  # h = sin(kx) sin(ky)
    region = np.ones((64, 64), bool)
    e_gl, e_dx, signal = green_curl_energies(_normals(hx, hy, "opengl"), region)
    assert e_gl < 0.05 * e_dx and signal > 0
    e_gl, e_dx, _ = green_curl_energies(_normals(hx, hy, "directx"), region)
    assert e_dx < 0.05 * e_gl


def test_separable_relief_is_undecidable():
    # h = sin(kx) + sin(ky): h_xy = 0, both readings integrable: no verdict possible
    y, x = np.mgrid[0:64, 0:64] + 0.5
    k = 2 * np.pi / 20
    e_gl, e_dx, _ = green_curl_energies(_normals(k * np.cos(k * x), k * np.cos(k * y), "opengl"),
                                        np.ones((64, 64), bool))
    assert abs(e_gl - e_dx) <= 0.2 * max(e_gl, e_dx, 1e-12)


def test_a_map_too_small_for_an_interior_texel_has_no_curl_energy():
    """Under 3 texels a side no texel has its 3x3 neighbourhood inside (np.gradient would raise
    below 2): no verdict, and no error."""
    for h, w in [(1, 1), (1, 2), (2, 1), (2, 2), (2, 8), (8, 2)]:
        flat = np.zeros((h, w, 3))
        flat[..., 2] = 1.0
        assert green_curl_energies(flat, np.ones((h, w), bool)) == (0.0, 0.0, 0.0)
