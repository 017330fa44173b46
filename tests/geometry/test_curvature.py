"""Curvature estimators against analytic surfaces (sphere, cylinder, torus, plane, saddle).

Reference values are the analytic curvatures of the generated surfaces, not
outputs of the code under test. Tolerances are stated per test.
"""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.errors import ParameterError
from skinbake.geometry.curvature import (
    ESTIMATORS,
    curvature_pymeshlab_meyer2003,
    curvature_pymeshlab_quadric,
    curvature_tensors_rusinkiewicz2004,
    mesh_curvature,
    vertex_curvature,
)
from skinbake.geometry.curvature.surfaces import height_field, latlong_sphere, torus, torus_curvatures, tube
from skinbake.geometry.skinmesh import SkinMesh

OWN = sorted(ESTIMATORS)
PYMESHLAB = {"pymeshlab_meyer2003": curvature_pymeshlab_meyer2003, "pymeshlab_quadric": curvature_pymeshlab_quadric}
ALL = OWN + sorted(PYMESHLAB)


def _estimate(name: str, pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """A registered estimator, or one of pymeshlab's baselines."""
    if name in PYMESHLAB:
        return PYMESHLAB[name](pos, faces)
    return vertex_curvature(pos, faces, estimator=name)


@pytest.mark.parametrize("estimator", ALL)
@pytest.mark.parametrize("radius_mm", [2.0, 20.0, 150.0])
def test_sphere_gives_one_over_radius_within_1_percent(estimator, radius_mm):
    # irregular (jittered) triangles, every vertex exactly on the sphere
    pos, faces = latlong_sphere(radius_mm, 40, 80, jitter=0.3)
    k = _estimate(estimator, pos, faces)
    away_from_poles = np.abs(pos[:, 2]) < 0.8 * radius_mm
    # 1 % on the median for every estimator; own estimators are 1 % pointwise
    assert np.median(k[away_from_poles]) * radius_mm == pytest.approx(1.0, rel=0.01)
    if estimator in OWN:
        np.testing.assert_allclose(k * radius_mm, 1.0, rtol=0.01)


@pytest.mark.parametrize("estimator", ALL)
def test_cylinder_gives_mean_curvature_one_over_2r(estimator):
    # principal curvatures 1/r and 0: H = 1/(2r) (FaceWorks: 0.5 (min + max) edge curvature = the same)
    r = 10.0
    pos, faces = tube(r, 100.0, 64, 101)
    k = _estimate(estimator, pos, faces)
    inner = np.abs(pos[:, 2]) < 30.0  # away from the open ends
    np.testing.assert_allclose(k[inner], 1.0 / (2 * r), rtol=0.01)
    assert np.isfinite(k).all()


@pytest.mark.parametrize("estimator", ALL)
def test_plane_gives_zero(estimator):
    # a tilted, irregularly tessellated plane
    pos, faces = height_field(lambda x, y: 0.3 * x + 0.2 * y, 50.0, 41, jitter=0.6)
    k = _estimate(estimator, pos, faces)
    if estimator in OWN:
        assert np.abs(k).max() < 1e-9  # boundary vertices included
    else:
        # pymeshlab's filters are wrong on boundary vertices (0.56-0.58 /mm on
        # this plane, measured); interior only, and the cotangent sum is noisier
        inner = (np.abs(pos[:, 0]) < 45) & (np.abs(pos[:, 1]) < 45)
        assert np.abs(k[inner]).max() < 1e-4


def test_saddle_sign_rusinkiewicz():
    # z = a x^2 - b y^2 with normals towards +z: the surface bends towards the
    # normal along x (concave, -2a) and away along y (convex, +2b) at the origin,
    # so k1 = 2b, k2 = -2a, K = -4ab < 0, H = b - a (our sign: convex > 0).
    a, b = 0.02, 0.01
    pos, faces = height_field(lambda x, y: a * x**2 - b * y**2, 10.0, 81)
    c = int(np.argmin(np.linalg.norm(pos[:, :2], axis=1)))
    pc = curvature_tensors_rusinkiewicz2004(pos, faces)
    assert pc.k1_per_mm[c] == pytest.approx(2 * b, rel=0.01)
    assert pc.k2_per_mm[c] == pytest.approx(-2 * a, rel=0.01)
    assert pc.gaussian_per_mm2[c] < 0
    assert pc.mean_per_mm[c] == pytest.approx(b - a, rel=0.01)


@pytest.mark.parametrize("estimator", [n for n in ALL if n in PYMESHLAB or ESTIMATORS[n].signed])
def test_signed_estimators_agree_on_saddle_and_bowl_sign(estimator):
    pos, faces = height_field(lambda x, y: 0.02 * x**2 - 0.01 * y**2, 10.0, 81)
    c = int(np.argmin(np.linalg.norm(pos[:, :2], axis=1)))
    assert _estimate(estimator, pos, faces)[c] == pytest.approx(-0.01, rel=0.02)
    # a dome (normals up, bending away from them) is convex: H = +1/r
    pos, faces = height_field(lambda x, y: -0.5 * 0.05 * (x**2 + y**2), 10.0, 81)
    assert _estimate(estimator, pos, faces)[c] == pytest.approx(0.05, rel=0.02)


def test_faceworks_is_unsigned():
    pos, faces = height_field(lambda x, y: 0.02 * x**2 - 0.01 * y**2, 10.0, 41)
    assert (vertex_curvature(pos, faces, estimator="faceworks") >= 0).all()


@pytest.mark.parametrize("estimator", OWN)
def test_torus_matches_analytic_curvature(estimator):
    # signed: H = (k1 + k2) / 2; FaceWorks (grid-aligned edges): (|k1| + |k2|) / 2
    R, r = 60.0, 20.0
    pos, faces, v = torus(R, r, 240, 80)
    k1, k2 = torus_curvatures(R, r, v)
    ref = 0.5 * (k1 + k2) if ESTIMATORS[estimator].signed else 0.5 * (np.abs(k1) + np.abs(k2))
    k = _estimate(estimator, pos, faces)
    assert np.abs(k - ref).max() < 0.02 * np.abs(ref).max()


@pytest.mark.parametrize("estimator", OWN)
def test_tessellation_density_changes_result_by_less_than_2_percent(estimator):
    # the same torus at 1x and 2x density, compared at the coarse vertices
    # (every coarse vertex is also a fine one). Tolerance: 2 % of max |k|.
    R, r = 60.0, 20.0
    coarse, fc, _ = torus(R, r, 120, 40)
    fine, ff, _ = torus(R, r, 240, 80)
    kc = vertex_curvature(coarse, fc, estimator=estimator)
    kf = vertex_curvature(fine, ff, estimator=estimator).reshape(240, 80)[::2, ::2].reshape(-1)
    assert np.abs(kc - kf).max() < 0.02 * np.abs(kf).max()


@pytest.mark.parametrize("estimator", ALL)
def test_scaling_the_mesh_scales_curvature_inversely(estimator):
    pos, faces = latlong_sphere(7.0, 20, 40, jitter=0.3)
    k1 = _estimate(estimator, pos, faces)
    k2 = _estimate(estimator, pos * 13.0, faces)
    # own estimators: float64 round-off; pymeshlab computes part of it in float32
    np.testing.assert_allclose(k2 * 13.0, k1, rtol=1e-9 if estimator in OWN else 1e-4)


def test_unit_scale_independence_through_the_loader(tmp_path):
    # the same sphere stored in metres and in millimetres, loaded with the matching mm_per_unit
    import trimesh

    from skinbake.io.meshes import load_mesh

    pos, faces = latlong_sphere(25.0, 20, 40, jitter=0.3)
    uv = np.c_[pos[:, 0], pos[:, 1]] / 60 + 0.5
    results = []
    for name, scale in [("m", 1000.0), ("mm", 1.0), ("unit", 50.35)]:
        mesh = trimesh.Trimesh(pos / scale, faces, process=False,
                               visual=trimesh.visual.TextureVisuals(uv=uv))
        path = tmp_path / f"sphere_{name}.obj"
        mesh.export(path)
        sm = load_mesh(path, scale)
        results.append(mesh_curvature(sm, estimator="faceworks"))
    for r in results[1:]:  # OBJ stores about 8 significant digits
        np.testing.assert_allclose(r, results[0], rtol=1e-4)
    np.testing.assert_allclose(results[0], 1 / 25.0, rtol=1e-3)


@pytest.mark.parametrize("estimator", OWN)
def test_uv_seam_is_not_a_boundary(estimator):
    # a sphere split along a meridian (as a UV seam splits it): estimated on the
    # unwelded topology the seam is a boundary and goes wrong; mesh_curvature welds.
    r = 20.0
    pos, faces = latlong_sphere(r, 30, 60, jitter=0.3, seam=True)
    split = _estimate(estimator, pos, faces)
    assert np.abs(split * r - 1).max() > 0.05  # the boundary artefact exists
    mesh = SkinMesh(positions_mm=pos, faces=faces)
    k = mesh_curvature(mesh, estimator=estimator)
    np.testing.assert_allclose(k * r, 1.0, rtol=0.01)
    # both copies of each seam vertex carry bit-identical values
    n_cols = 61
    ring = k[: 30 * n_cols].reshape(30, n_cols)
    assert np.array_equal(ring[:, 0], ring[:, -1])


def test_unknown_estimator_lists_valid_names():
    pos, faces = latlong_sphere(1.0, 4, 8)
    with pytest.raises(ParameterError, match="faceworks"):
        vertex_curvature(pos, faces, estimator="nope")


def test_bad_parameters_raise_parameter_error():
    pos, faces = latlong_sphere(1.0, 4, 8)
    with pytest.raises(ParameterError, match="smoothing_mm"):
        vertex_curvature(pos, faces, smoothing_mm=-1)
    with pytest.raises(ParameterError, match="smoothing_passes"):
        vertex_curvature(pos, faces, smoothing_passes=-1)
    with pytest.raises(ParameterError, match="positions_mm"):
        vertex_curvature(pos[:, :2], faces)
    with pytest.raises(ParameterError, match="faces"):
        vertex_curvature(pos, faces + 1000)


@pytest.mark.parametrize("estimator", ["faceworks", "rusinkiewicz2004"])
def test_faces_with_a_repeated_corner_do_not_change_the_curvature(estimator):
    """A triangle strip's degenerate joins (f k k k+1) have no area; their fake edges moved the
    FaceWorks estimate of the vertices they touch by 5-9 % on a strip-encoded glTF. An isolated
    vertex (only in such faces) reads 0, finite. Exact sphere: 1/20 mm^-1."""
    import trimesh

    from skinbake.geometry.curvature import mesh_curvature
    from skinbake.geometry.skinmesh import SkinMesh

    s = trimesh.creation.icosphere(3, radius=20.0)
    pos, faces = np.asarray(s.vertices), np.asarray(s.faces)
    ref = mesh_curvature(SkinMesh(positions_mm=pos, faces=faces, uv=np.zeros((len(pos), 2))), estimator=estimator)
    k = np.arange(0, 200, 3)
    pos2 = np.vstack([pos, [[100.0, 100.0, 100.0]]])
    faces2 = np.vstack([faces, np.stack([k, k, k + 1], 1), [[len(pos), len(pos), 0]]])
    got = mesh_curvature(SkinMesh(positions_mm=pos2, faces=faces2, uv=np.zeros((len(pos2), 2))), estimator=estimator)
    np.testing.assert_array_equal(got[:len(pos)], ref)
    assert got[-1] == 0.0
    assert abs(np.median(ref) - 1 / 20) < 1e-3
