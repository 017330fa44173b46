"""OBJ/GLB export read back by independent readers (pymeshlab, trimesh); tangents; crack check."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.bench.mesh import uv_sphere
from skinbake.errors import OutputError, ParameterError, PipelineError
from skinbake.geometry.crack_check import (CrackReport, boundary_edges, boundary_loops, group_gap_mm,
                                           require_crack_free, verify_crack_free)
from skinbake.geometry.mesh_export import (CURVATURE_ATTRIBUTE, build_export_mesh, read_glb_attributes,
                                           read_obj_curvature, write_glb, write_obj)
from skinbake.geometry.seams import weld_seams
from skinbake.geometry.subdivision import subdivide


@pytest.fixture(scope="module")
def exported():
    pos, faces, uv = uv_sphere(6, 12, 10.0)
    w = weld_seams(pos, faces, uv=uv)
    s = subdivide(w.positions_mm, w.faces, scheme="loop", iterations=1, corner_uv=w.corner_uv,
                  vertex_values=np.linspace(0.0, 1.0, len(w.positions_mm)))
    return build_export_mesh(s.positions_mm, s.faces, s.corner_uv, curvature_per_mm=s.vertex_values[:, 0],
                             with_tangents=True)


def test_obj_stores_each_position_once(exported, tmp_path):
    import pymeshlab

    write_obj(tmp_path / "m.obj", exported, unit_per_mm=0.1)
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(tmp_path / "m.obj"))
    m = ms.current_mesh()
    assert m.vertex_number() == len(exported.positions_mm) and m.face_number() == len(exported.faces)
    np.testing.assert_allclose(m.vertex_matrix(), exported.positions_mm * 0.1, rtol=1e-8, atol=1e-9)
    wuv = m.wedge_tex_coord_matrix().reshape(-1, 3, 2)
    np.testing.assert_allclose(wuv, exported.wedge_uv[exported.corner_wedge], atol=1e-6)
    np.testing.assert_allclose(read_obj_curvature(tmp_path / "m.obj"), exported.curvature_per_mm, rtol=1e-6,
                               atol=1e-7)


def test_glb_read_by_trimesh(exported, tmp_path):
    import trimesh

    write_glb(tmp_path / "m.glb", exported, unit_per_mm=0.1)
    tm = next(iter(trimesh.load(tmp_path / "m.glb", process=False).geometry.values()))
    wp = exported.wedge_position
    np.testing.assert_allclose(tm.vertices, exported.positions_mm[wp] * 0.1, rtol=1e-6)
    np.testing.assert_array_equal(tm.faces, exported.corner_wedge)
    np.testing.assert_allclose(tm.visual.uv, exported.wedge_uv, atol=1e-6)  # v flipped and back
    np.testing.assert_allclose(tm.vertex_attributes[CURVATURE_ATTRIBUTE].reshape(-1),
                               exported.curvature_per_mm[wp], rtol=1e-6)
    doc, attrs = read_glb_attributes(tmp_path / "m.glb")
    assert set(doc["meshes"][0]["primitives"][0]["attributes"]) == {
        "POSITION", "NORMAL", "TEXCOORD_0", "TANGENT", CURVATURE_ATTRIBUTE}
    np.testing.assert_allclose(np.linalg.norm(attrs["NORMAL"], axis=1), 1.0, atol=1e-6)


def _square(u_of_x):
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    uv = np.stack([u_of_x(pos[:, 0]), pos[:, 1]], axis=1)[faces]
    return build_export_mesh(pos, faces, uv, with_tangents=True)


def test_tangents_follow_u_and_flip_for_mirrored_uvs():
    # Lengyel 2001: T = dP/du. u = x gives T = +x, w = +1; mirrored u = 1 - x gives T = -x and
    # w = -1 (n x T = -y is opposite to the bitangent dP/dv = +y).
    t = _square(lambda x: x).wedge_tangents
    np.testing.assert_allclose(t, [[1, 0, 0, 1]] * len(t), atol=1e-12)
    t = _square(lambda x: 1 - x).wedge_tangents
    np.testing.assert_allclose(t, [[-1, 0, 0, -1]] * len(t), atol=1e-12)


def test_collapsed_uvs_give_finite_unit_tangents():
    t = _square(lambda x: 0 * x + 0.5).wedge_tangents  # the head's inner-eye charts are like this
    assert np.isfinite(t).all()
    np.testing.assert_allclose(np.linalg.norm(t[:, :3], axis=1), 1.0)
    np.testing.assert_allclose(t[:, 2], 0.0, atol=1e-12)  # perpendicular to the normal +z


def test_export_refuses_bad_values():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    faces = np.array([[0, 1, 2]])
    uv = np.zeros((1, 3, 2))
    with pytest.raises(OutputError, match="curvature"):
        build_export_mesh(pos, faces, uv, curvature_per_mm=np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ParameterError, match="one value per position"):
        build_export_mesh(pos, faces, uv, curvature_per_mm=np.zeros(2))
    bad = pos.copy()
    bad[1, 0] = np.inf
    with pytest.raises(OutputError, match="non-finite position"):
        build_export_mesh(bad, faces, uv)


def test_boundary_loops_counted():
    tet = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]])
    assert len(boundary_edges(tet)) == 0 and boundary_loops(tet) == 0
    assert boundary_loops(np.array([[0, 1, 2]])) == 1
    assert boundary_loops(np.array([[0, 1, 2], [3, 4, 5]])) == 2
    assert boundary_loops(tet[1:]) == 1 and len(boundary_edges(tet[1:])) == 3


def test_group_gap_and_report():
    pos = np.array([[0, 0, 0], [0, 0, 0], [3, 4, 0], [1, 1, 1]], float)
    assert group_gap_mm(pos, np.array([0, 0, 1, 2])) == 0.0
    assert group_gap_mm(pos, np.array([0, 0, 0, 1])) == 5.0
    faces = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]])
    cracked = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1e-9, 0, 0]], float)
    # the last face uses a copy of vertex 1 displaced by 1e-9: a crack, however tiny
    report = verify_crack_free(input_faces=faces, output_vertex_positions=cracked,
                               output_vertex_groups=np.array([0, 1, 2, 3, 0]),
                               output_faces=np.array([[0, 1, 2], [4, 2, 3], [0, 3, 1], [1, 3, 2]]),
                               iterations=0)
    assert not report.ok and report.seam_gap_mm == 1e-9 and report.boundary_edges_out == 4
    with pytest.raises(PipelineError, match="seam gap"):
        require_crack_free(report)
    ok = CrackReport(0.0, 0, 0, 0, 0, 0, 4, 16, 16)
    assert ok.ok and ok.as_dict()["ok"] is True


def test_file_check_finds_the_naive_crack_and_passes_the_fix(exported, tmp_path):
    import trimesh

    from skinbake.bench.mesh import naive_subdivide_displace, seam_ramp_map
    from skinbake.geometry.crack_check import check_mesh_file

    write_glb(tmp_path / "fixed.glb", exported)
    write_obj(tmp_path / "fixed.obj", exported)
    for name in ("fixed.glb", "fixed.obj"):
        r = check_mesh_file(tmp_path / name, tol=0.01)
        assert r["crack_pairs"] == 0 and r["boundary_edges"] == 0, (name, r)
    pos, faces, uv = uv_sphere(6, 12, 10.0)
    naive = naive_subdivide_displace(pos, faces, uv, seam_ramp_map(32), scheme="loop", iterations=1,
                                     scale_mm=0.005, midlevel=0.0)
    trimesh.Trimesh(naive["positions_mm"], naive["faces"], process=False).export(tmp_path / "naive.glb")
    r = check_mesh_file(tmp_path / "naive.glb", tol=0.01)
    assert r["crack_pairs"] > 0 and r["boundary_edges"] > 0
    # the displacement's seam tear (~0.005 mm) is found; the poles, which Loop's boundary rule
    # tears by millimetres on a split mesh, are too far apart for a near-coincidence test
    assert 0.0 < r["max_crack_gap"] <= 0.01 <= naive["crack_gap_mm"]


def test_positions_no_face_uses_are_left_out_of_the_export(tmp_path):
    """A zero-area face that mesh_fix drops left its lone position as a 'v' line no face uses
    (an unreferenced vertex: SB-MSH-017 on the bake's own output). The export leaves such
    positions out and renumbers the faces; the surface, its UVs and curvature are unchanged."""
    pos, faces, uv = uv_sphere(6, 12, 10.0)
    w = weld_seams(pos, faces, uv=uv)
    curv = np.linspace(0.0, 1.0, len(w.positions_mm))
    plain = build_export_mesh(w.positions_mm, w.faces, w.corner_uv, curvature_per_mm=curv)
    extra_pos = np.vstack([w.positions_mm[:5], [[99.0, 99.0, 99.0]], w.positions_mm[5:]])
    extra_faces = np.where(w.faces >= 5, w.faces + 1, w.faces)
    extra_curv = np.concatenate([curv[:5], [7.0], curv[5:]])
    got = build_export_mesh(extra_pos, extra_faces, w.corner_uv, curvature_per_mm=extra_curv)
    np.testing.assert_array_equal(got.positions_mm, plain.positions_mm)
    np.testing.assert_array_equal(got.faces, plain.faces)
    np.testing.assert_array_equal(got.curvature_per_mm, plain.curvature_per_mm)
    np.testing.assert_array_equal(got.wedge_position, plain.wedge_position)
    write_obj(tmp_path / "m.obj", got)
    text = (tmp_path / "m.obj").read_text()
    assert text.count("\nv ") == len(w.positions_mm) and "\nv 99 99 99\n" not in text
    with pytest.raises(ParameterError, match="one value per position"):
        build_export_mesh(extra_pos, extra_faces, w.corner_uv, curvature_per_mm=curv)
