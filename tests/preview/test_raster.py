"""The preview rasteriser: coverage, depth test, perspective-correct interpolation (checked by ray casting)."""

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.preview.camera import Camera, frame_mesh
from skinbake.preview.raster import rasterize


def test_target_projects_to_the_image_centre():
    cam = Camera((10.0, 20.0, 300.0), (10.0, 20.0, 0.0))
    xy, depth = cam.project(np.array([[10.0, 20.0, 0.0]]), 64, 48)
    np.testing.assert_allclose(xy[0], [32, 24], atol=1e-9)
    assert depth[0] == pytest.approx(300.0)


def test_nearer_triangle_wins_regardless_of_order():
    cam = Camera((0.0, 0.0, 100.0), (0.0, 0.0, 0.0), fov_y_deg=40)
    tri = np.array([[-20, -20, 0], [20, -20, 0], [0, 20, 0.0]])
    pos = np.concatenate([tri, tri + [0, 0, 10]])  # second is nearer
    for faces in (np.array([[0, 1, 2], [3, 4, 5]]), np.array([[3, 4, 5], [0, 1, 2]])):
        xy, depth = cam.project(pos, 32, 32)
        g = rasterize(xy, depth, faces, 32, 32)
        near_face = int(np.where((faces == 3).any(1))[0][0])
        assert (g.face[16, 14:18] == near_face).all()
        assert g.depth_mm[16, 16] == pytest.approx(90.0, rel=1e-9)


def test_perspective_correct_positions_match_ray_plane_intersections():
    # A quad tilted in depth: the interpolated world position at each pixel must equal where that pixel's
    # ray meets the plane (brute force), which plain screen-space interpolation does not give.
    cam = Camera((0.0, 0.0, 60.0), (0.0, 0.0, 0.0), fov_y_deg=60)
    pos = np.array([[-40, -30, -80], [40, -30, -80], [40, 30, 30], [-40, 30, 30.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    w = h = 48
    xy, depth = cam.project(pos, w, h)
    g = rasterize(xy, depth, faces, w, h)
    got = g.interpolate(faces, pos)
    ys, xs = np.nonzero(g.mask)
    f = 1 / np.tan(np.radians(30))
    dirs = np.stack([((xs + 0.5) / w * 2 - 1) / f, (1 - (ys + 0.5) / h * 2) / f, -np.ones_like(xs, float)], 1)
    normal = np.cross(pos[1] - pos[0], pos[2] - pos[0])
    eye = np.array([0.0, 0.0, 60.0])
    t = ((pos[0] - eye) @ normal) / (dirs @ normal)
    ref = eye + dirs * t[:, None]
    assert g.mask.sum() > 500
    np.testing.assert_allclose(got, ref, atol=1e-4)


def test_empty_and_bad_sizes():
    with pytest.raises(ParameterError):
        rasterize(np.zeros((3, 2)), np.ones(3), np.array([[0, 1, 2]]), 0, 10)
    g = rasterize(np.full((3, 2), np.nan), np.ones(3), np.array([[0, 1, 2]]), 8, 8)
    assert not g.mask.any()


def test_frame_mesh_keeps_the_mesh_in_view():
    p = np.random.default_rng(0).normal(size=(500, 3)) * [80, 100, 60]
    cam = frame_mesh(p, view_direction=(1.0, 0.2, 0.5))
    xy, depth = cam.project(p, 100, 100)
    assert (depth > 0).all() and (xy >= 0).all() and (xy <= 100).all()


def test_texture_sampling_matches_the_backbone_sampler():
    from skinbake.preview.render import sample_texture
    from skinbake.texture.sampling import sample_bilinear

    rng = np.random.default_rng(3)
    img = rng.random((13, 17, 3)).astype(np.float32)
    uv = rng.uniform(-0.2, 1.2, (400, 2))
    np.testing.assert_allclose(sample_texture(img, uv), sample_bilinear(img, uv), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sample_texture(img[..., 0], uv)[:, 0], sample_bilinear(img[..., 0], uv), atol=1e-12)
