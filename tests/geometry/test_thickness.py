"""Local thickness by inverted-normal cosine-distributed rays (Embree).

References: a slab of thickness T gives T for every ray (exit depth is T in
any direction); a sphere of radius R gives R (depth 2 R cos^2 averaged over
the cosine density, see skinbake.geometry.thickness). Real head: regions are
found geometrically (see _head_regions).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.geometry.curvature import vertex_normals
from skinbake.geometry.curvature.surfaces import latlong_sphere
from skinbake.geometry.thickness import (
    QUALITY_RAYS,
    cosine_hemisphere,
    inward_rays,
    local_thickness_mm,
    orthonormal_basis,
    rays_for_quality,
)

HEAD = Path(__file__).resolve().parents[3] / "shared" / "assets" / "lee_perry_smith" / "LeePerrySmith.glb"


def _box(sx: float, sy: float, sz: float) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    box = trimesh.creation.box(extents=[sx, sy, sz])
    return np.asarray(box.vertices, dtype=np.float64), np.asarray(box.faces, dtype=np.int64)


def test_cosine_hemisphere_has_cosine_density():
    d = cosine_hemisphere(4096)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    assert (d[:, 2] > 0).all()
    # under p(w) = cos(theta) / pi: E[cos] = 2/3, E[cos^2] = 1/2, E[x] = E[y] = 0
    assert d[:, 2].mean() == pytest.approx(2 / 3, abs=1e-3)
    assert (d[:, 2] ** 2).mean() == pytest.approx(0.5, abs=1e-6)
    assert abs(d[:, 0].mean()) < 1e-3 and abs(d[:, 1].mean()) < 1e-3


def test_orthonormal_basis_is_orthonormal_including_the_minus_z_branch():
    rng = np.random.default_rng(0)
    n = rng.normal(size=(100, 3))
    n = np.vstack([n, [[0, 0, -1.0], [0, 0, 1.0]]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    t, b = orthonormal_basis(n)
    for u, v in [(t, b), (t, n), (b, n)]:
        np.testing.assert_allclose(np.einsum("ij,ij->i", u, v), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(t, b), n, atol=1e-12)


def test_inward_rays_point_into_the_surface_at_the_pattern_angles():
    rng = np.random.default_rng(5)
    n = rng.normal(size=(7, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    p = rng.normal(size=(7, 3)) * 10
    pattern = cosine_hemisphere(32)
    o, d, far, cos_theta = inward_rays(p, n, pattern, rng, 0.01, 20.0, centre_mm=np.array([1.0, 2.0, 3.0]))
    assert o.dtype == np.float32 and d.shape == (7 * 32, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-6)
    # the angle to the inward normal is the pattern's (rotation about n keeps it)
    np.testing.assert_allclose(-(d.reshape(7, 32, 3) * n[:, None, :]).sum(-1), np.tile(cos_theta, (7, 1)), atol=1e-6)
    np.testing.assert_allclose(o.reshape(7, 32, 3)[:, 0], p - 0.01 * n - [1.0, 2.0, 3.0], atol=1e-5)
    np.testing.assert_allclose(far.reshape(7, 32)[0] * cos_theta, 20.0 - 0.01, rtol=1e-6)


@pytest.mark.parametrize("quality", sorted(QUALITY_RAYS))
@pytest.mark.parametrize("thickness_mm", [1.0, 4.0, 12.0])
def test_slab_gives_its_thickness(quality, thickness_mm):
    # a 400 x 400 mm slab: from near its centre the side walls are out of reach
    pos, faces = _box(400.0, 400.0, thickness_mm)
    pts = np.array([[0.0, 0.0, thickness_mm / 2], [40.0, -25.0, thickness_mm / 2]])
    top = local_thickness_mm(pos, faces, pts, np.tile([0, 0, 1.0], (2, 1)),
                             rays=rays_for_quality(quality), max_distance_mm=50.0)
    bottom = local_thickness_mm(pos, faces, pts * [1, 1, -1], np.tile([0, 0, -1.0], (2, 1)),
                                rays=rays_for_quality(quality), max_distance_mm=50.0)
    # float32 distances, and the few grazing rays (cos^2 theta < (T / 160 mm)^2 of
    # them, 0.6 % at T = 12 mm) that leave through a side wall at a smaller depth
    np.testing.assert_allclose(top, thickness_mm, rtol=2e-3)
    np.testing.assert_allclose(bottom, thickness_mm, rtol=2e-3)


def test_slab_thicker_than_max_distance_saturates():
    pos, faces = _box(400.0, 400.0, 30.0)
    t = local_thickness_mm(pos, faces, np.array([[0, 0, 15.0]]), np.array([[0, 0, 1.0]]),
                           rays=64, max_distance_mm=10.0)
    assert t[0] == pytest.approx(10.0)


@pytest.mark.parametrize("radius_mm", [5.0, 20.0])
def test_sphere_gives_its_radius(radius_mm):
    pos, faces = latlong_sphere(radius_mm, 48, 96)
    n = vertex_normals(pos, faces)
    t = local_thickness_mm(pos, faces, pos, n, rays=128, max_distance_mm=100.0)
    # the tessellated sphere is inscribed: chords are slightly short; 1 %
    np.testing.assert_allclose(t, radius_mm, rtol=0.01)


def test_results_are_deterministic_for_a_seed():
    pos, faces = latlong_sphere(10.0, 30, 60)
    n = vertex_normals(pos, faces)
    a = local_thickness_mm(pos, faces, pos[:50], n[:50], rays=64, seed=3)
    b = local_thickness_mm(pos, faces, pos[:50], n[:50], rays=64, seed=3)
    assert np.array_equal(a, b)


def test_zero_normals_and_open_meshes_stay_finite():
    pos, faces = latlong_sphere(10.0, 10, 20)
    n = vertex_normals(pos, faces)
    n[:5] = 0.0
    open_faces = faces[pos[faces][:, :, 2].min(axis=1) > -5]  # bottom cut off: rays escape
    t = local_thickness_mm(pos, open_faces, pos, n, rays=16, max_distance_mm=30.0)
    assert np.isfinite(t).all() and (t >= 0).all() and (t <= 30.0).all()
    assert (t[:5] == 30.0).all()


def test_bad_parameters_raise():
    pos, faces = _box(1, 1, 1)
    with pytest.raises(ParameterError, match="max_distance_mm"):
        local_thickness_mm(pos, faces, pos, pos, max_distance_mm=0)
    with pytest.raises(ParameterError, match="rays"):
        local_thickness_mm(pos, faces, pos, pos, rays=0)
    with pytest.raises(ParameterError, match="draft"):
        rays_for_quality("ultra")


def _head_regions(p: np.ndarray, n: np.ndarray) -> dict[str, np.ndarray]:
    """Ears, nostrils and cheeks of the head, found from geometry alone.

    Axes of this scan (measured): +y up, +z forward (face), x lateral. The nose
    tip is the most forward vertex. Ears: the head is widest (|x| > 80 mm from
    the nose's x) in the band 30-100 mm above the origin, which holds the eyes
    and the nose, while the skull is at most 75 mm wide above and below it and
    the much wider shoulders are 100+ mm lower: the lateral extremes of that
    band are the ears. Nostrils: vertices within 20 mm of the nose tip and
    below it (alae, columella). Cheeks: forward-facing (n_z > 0.5) vertices
    35-55 mm to either side of the nose, 5-40 mm below the tip.
    """
    tip = p[np.argmax(p[:, 2])]
    dx = np.abs(p[:, 0] - tip[0])
    return {
        "ears": (p[:, 1] > 30) & (p[:, 1] < 100) & (dx > 80),
        "nostrils": (np.linalg.norm(p - tip, axis=1) < 20) & (p[:, 1] < tip[1]),
        "cheeks": (p[:, 1] > tip[1] - 40) & (p[:, 1] < tip[1] - 5) & (dx > 35) & (dx < 55) & (n[:, 2] > 0.5),
    }


def test_real_head_ears_and_nostrils_are_thinner_than_cheeks():
    if not HEAD.is_file():
        pytest.skip(f"real head asset absent: {HEAD}")
    from skinbake.io.meshes import load_mesh

    welded = load_mesh(HEAD, 50.35).weld()
    p, f = welded.positions_mm, welded.faces
    n = vertex_normals(p, f)
    regions = _head_regions(p, n)
    assert all(m.sum() >= 20 for m in regions.values()), {k: int(m.sum()) for k, m in regions.items()}
    t = local_thickness_mm(p, f, p, n, rays=64, max_distance_mm=60.0)
    med = {k: float(np.median(t[m])) for k, m in regions.items()}
    # measured: ears 6.9 mm, nostrils 17 mm, cheeks 32 mm
    assert med["ears"] < 0.5 * med["cheeks"], med
    assert med["nostrils"] < 0.75 * med["cheeks"], med


def test_a_face_past_the_last_vertex_or_a_non_finite_vertex_is_named():
    """A face index out of range raised a bare IndexError; a NaN vertex made the default ray offset NaN
    and the message named offset_mm, a parameter the caller never passed."""
    pos, faces = latlong_sphere(10.0, 6, 12)
    bad = faces.copy()
    bad[5, 1] = len(pos) + 3
    pts, nrm = pos[:2], pos[:2] / 10.0
    with pytest.raises(ParameterError, match=rf"face 5 .* refers to a vertex outside 0\.\.{len(pos) - 1}"):
        local_thickness_mm(pos, bad, pts, nrm)
    nan = pos.copy()
    nan[7, 2] = np.nan
    with pytest.raises(ParameterError, match=r"positions_mm: vertex 7 is not finite"):
        local_thickness_mm(nan, faces, pts, nrm)
