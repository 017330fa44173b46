"""Normal-map decoding and tangent frames."""

import numpy as np

from skinbake.shading.normals import tangent_to_world, unpack_normal, vertex_tangents


def test_unpack_flat_directx_and_two_channel():
    np.testing.assert_allclose(unpack_normal(np.array([0.5, 0.5, 1.0])), [0, 0, 1], atol=1e-12)
    n = unpack_normal(np.array([0.5, 0.75, 0.9]), green="directx")
    assert n[1] < 0
    n2 = unpack_normal(np.array([0.5 + 0.3, 0.5]))  # BC5: z reconstructed
    np.testing.assert_allclose(np.linalg.norm(n2), 1.0)
    np.testing.assert_allclose(n2, [0.6, 0, 0.8], atol=1e-12)
    np.testing.assert_allclose(unpack_normal(np.array([0.5, 0.5, 0.5])), [0, 0, 1])  # zero vector -> +Z


def test_tangent_follows_u_on_a_planar_quad_and_flips_with_mirrored_uv():
    p = np.array([[0, 0, 0], [2, 0, 0], [2, 3, 0], [0, 3, 0.0]])
    f = np.array([[0, 1, 2], [0, 2, 3]])
    n = np.tile([0, 0, 1.0], (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    t = vertex_tangents(p, f, uv, n)
    np.testing.assert_allclose(t[:, :3], np.tile([1, 0, 0], (4, 1)), atol=1e-12)
    np.testing.assert_allclose(t[:, 3], 1)
    t_m = vertex_tangents(p, f, uv * [1, -1], n)  # v mirrored: handedness flips
    np.testing.assert_allclose(t_m[:, 3], -1)
    # tangent-space +Y is the direction of increasing v
    world = tangent_to_world(np.tile([0, 1, 0.0], (4, 1)), n, t)
    np.testing.assert_allclose(world, np.tile([0, 1, 0], (4, 1)), atol=1e-12)


def test_degenerate_uvs_give_a_finite_perpendicular_tangent():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    t = vertex_tangents(p, np.array([[0, 1, 2]]), np.zeros((3, 2)), np.tile([0, 0, 1.0], (3, 1)))
    assert np.isfinite(t).all()
    np.testing.assert_allclose(t[:, :3] @ [0, 0, 1], 0, atol=1e-12)
