"""Crack-free displacement: a map that disagrees across a seam tears the naive path, not ours."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.bench.mesh import naive_subdivide_displace, seam_ramp_map, uv_sphere
from skinbake.errors import ParameterError
from skinbake.geometry.crack_check import (boundary_edges, exact_weld_faces, group_gap_mm, require_crack_free,
                                           verify_crack_free)
from skinbake.geometry.displacement import (displace, position_normals, reconcile_per_position, wedges)
from skinbake.geometry.mesh_export import build_export_mesh, read_glb_attributes, write_glb
from skinbake.geometry.seams import weld_seams, weld_skinmesh
from skinbake.geometry.subdivision import subdivide
from skinbake.io.meshes import load_mesh
from skinbake.texture.sampling import sample_bilinear

SCALE_MM = 0.5
RAMP = seam_ramp_map(64)  # h = u: 1/128 at the u = 0 side of the seam, 127/128 at the u = 1 side


@pytest.fixture(scope="module")
def sphere():
    return uv_sphere(8, 16, 10.0)


def fixed_path(pos, faces, uv, height, *, scheme="loop", iterations=2, scale_mm=SCALE_MM, midlevel=0.0):
    w = weld_seams(pos, faces, uv=uv)
    s = subdivide(w.positions_mm, w.faces, scheme=scheme, iterations=iterations, corner_uv=w.corner_uv)
    d = displace(s.positions_mm, s.faces, s.corner_uv, height, scale_mm=scale_mm, midlevel=midlevel)
    return w, s, d


def test_without_the_fix_the_seam_cracks(sphere):
    # Independent naive computation: each stored vertex moves along its own (split-mesh)
    # normal by the map at its own UV. Across the seam the map differs by 126/128.
    pos, faces, uv = sphere
    n = position_normals(pos, faces)  # on the unwelded mesh: per stored vertex
    moved = pos + n * (SCALE_MM * sample_bilinear(RAMP, uv))[:, None]
    groups = weld_seams(pos, faces, uv=uv).vertex_to_position
    gap = group_gap_mm(moved, groups)
    assert gap >= 126 / 128 * SCALE_MM * 0.95
    # and through pymeshlab, as a user would: subdivide as stored, displace per vertex
    naive = naive_subdivide_displace(pos, faces, uv, RAMP, scheme="loop", iterations=2, scale_mm=SCALE_MM,
                                     midlevel=0.0)
    assert naive["crack_gap_mm"] >= 0.9 * SCALE_MM
    assert naive["boundary_edges"] > 0


def test_with_the_fix_the_gap_is_exactly_zero(sphere, tmp_path):
    pos, faces, uv = sphere
    w, s, d = fixed_path(pos, faces, uv, RAMP)
    assert d.seam_spread_mm >= 0.9 * SCALE_MM  # the map really disagrees at the seam
    export = build_export_mesh(d.positions_mm, s.faces, s.corner_uv)
    write_glb(tmp_path / "s.glb", export)
    _, attrs = read_glb_attributes(tmp_path / "s.glb")
    report = verify_crack_free(input_faces=w.faces, output_vertex_positions=attrs["POSITION"],
                               output_vertex_groups=export.wedge_position, output_faces=attrs["indices"],
                               iterations=2)
    require_crack_free(report)
    assert report.seam_gap_mm == 0.0
    assert report.boundary_edges_out == 0 and report.boundary_loops_out == 0
    # Independent of the bookkeeping: as read back, every pair of vertices closer than
    # 1e-3 mm is bit-identical (a crack would leave near-but-not-equal pairs).
    from scipy.spatial import cKDTree

    p = attrs["POSITION"].astype(np.float64)
    pairs = cKDTree(p).query_pairs(1e-3, output_type="ndarray")
    assert len(pairs) > 0
    np.testing.assert_array_equal(p[pairs[:, 0]], p[pairs[:, 1]])


def test_seam_positions_get_the_mean_of_their_wedges(sphere):
    pos, faces, uv = sphere
    w = weld_seams(pos, faces, uv=uv)
    d = displace(w.positions_mm, w.faces, w.corner_uv, RAMP, scale_mm=SCALE_MM, midlevel=0.0)
    w_pos, w_uv, _ = wedges(w.faces, w.corner_uv)
    n_wedges = np.bincount(w_pos)
    seam_ring = (n_wedges == 2) & (np.abs(w.positions_mm[:, 2]) < 9.999)  # meridian seam, not poles
    assert seam_ring.sum() == 7
    # (1/128 + 127/128) / 2 = 1/2 of the scale, analytically
    np.testing.assert_allclose(d.offset_mm[seam_ring], 0.5 * SCALE_MM, atol=1e-12)
    # interior positions keep their own sample; bilinear reproduces the linear ramp h = u
    inner = (n_wedges == 1)
    u = np.zeros(len(w.positions_mm))
    u[w_pos] = w_uv[:, 0]
    np.testing.assert_allclose(d.offset_mm[inner], SCALE_MM * u[inner], atol=1e-6)


def test_constant_map_moves_a_sphere_radially():
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=3, radius=10.0)
    pos = np.asarray(ico.vertices, dtype=np.float64)
    faces = np.asarray(ico.faces, dtype=np.int64)
    uv = np.zeros((len(faces), 3, 2)) + 0.5
    d = displace(pos, faces, uv, np.full((4, 4), 0.75, np.float32), scale_mm=2.0, midlevel=0.25)
    r = np.linalg.norm(d.positions_mm, axis=1)
    np.testing.assert_allclose(r, 10.0 + 1.0, rtol=1e-3)  # offset (0.75 - 0.25) * 2 mm
    # midlevel value: no displacement at all
    d0 = displace(pos, faces, uv, np.full((4, 4), 0.25, np.float32), scale_mm=2.0, midlevel=0.25)
    np.testing.assert_array_equal(d0.positions_mm, pos)


def test_head_real_map_crack_free(lee_perry_smith):
    from skinbake.io.images import read_image

    m = load_mesh(lee_perry_smith / "LeePerrySmith.glb", 50.35, flip_v=True)  # (its textures' V origin)
    height = read_image(lee_perry_smith / "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg", what="displacement")
    w = weld_skinmesh(m)
    s = subdivide(w.positions_mm, w.faces, scheme="loop", iterations=1, corner_uv=w.corner_uv)
    d = displace(s.positions_mm, s.faces, s.corner_uv, height, scale_mm=2.0, midlevel=0.5)
    export = build_export_mesh(d.positions_mm, s.faces, s.corner_uv)
    report = verify_crack_free(input_faces=w.faces, output_vertex_positions=export.positions_mm[export.wedge_position],
                               output_vertex_groups=export.wedge_position, output_faces=export.corner_wedge,
                               iterations=1)
    assert report.ok, report.problems
    assert report.faces_out == 17684 * 4
    naive = naive_subdivide_displace(m.positions_mm, m.faces, m.uv, height, scheme="loop", iterations=1,
                                     scale_mm=2.0, midlevel=0.5)
    assert naive["crack_gap_mm"] > 0.05
    # Loop's boundary rule alone tears the split scan where three or four charts meet (measured 6.1 mm)
    assert naive["subdivision_gap_mm"] > 1.0
    assert naive["boundary_edges"] == 2 * 858  # every stored open edge stays open


def test_bunny_noise_map_crack_free(bunny_obj):
    m = load_mesh(bunny_obj, 1.0)
    noise = np.random.default_rng(3).random((64, 64)).astype(np.float32)
    w = weld_skinmesh(m)
    s = subdivide(w.positions_mm, w.faces, scheme="butterfly", iterations=1, corner_uv=w.corner_uv)
    d = displace(s.positions_mm, s.faces, s.corner_uv, noise, scale_mm=0.2, midlevel=0.5)
    export = build_export_mesh(d.positions_mm, s.faces, s.corner_uv)
    vx = export.positions_mm[export.wedge_position]
    report = verify_crack_free(input_faces=w.faces, output_vertex_positions=vx,
                               output_vertex_groups=export.wedge_position, output_faces=export.corner_wedge,
                               iterations=1)
    assert report.ok, report.problems
    assert report.boundary_loops_out == report.boundary_loops_in > 0
    assert len(boundary_edges(exact_weld_faces(vx, export.corner_wedge))) == 2 * len(boundary_edges(w.faces))


def test_normals_are_finite_on_degenerate_input():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [5, 5, 5]], float)  # vertex 4 isolated
    faces = np.array([[0, 1, 2], [0, 1, 3]])  # second face has zero area
    n = position_normals(pos, faces)
    assert np.isfinite(n).all()
    np.testing.assert_allclose(n[:3], [[0, 0, 1]] * 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)


def test_reconcile_counts_each_wedge_once():
    # Position 0 has two wedges (values 1 and 3), one of them used by three corners.
    out = reconcile_per_position(np.array([0, 0, 1]), np.array([1.0, 3.0, 5.0]), 3)
    np.testing.assert_array_equal(out, [2.0, 5.0, 0.0])


def test_bad_maps_are_refused(sphere):
    pos, faces, uv = sphere
    w = weld_seams(pos, faces, uv=uv)
    bad = RAMP.copy()
    bad[3, 5] = np.nan
    with pytest.raises(ParameterError, match="x=5, y=3"):
        displace(w.positions_mm, w.faces, w.corner_uv, bad, scale_mm=1.0)
    with pytest.raises(ParameterError, match="height_map"):
        displace(w.positions_mm, w.faces, w.corner_uv, np.zeros(5), scale_mm=1.0)
    with pytest.raises(ParameterError, match="finite"):
        displace(w.positions_mm, w.faces, w.corner_uv, RAMP, scale_mm=np.inf)


def test_wedges_match_brute_force(sphere):
    pos, faces, uv = sphere
    w = weld_seams(pos, faces, uv=uv)
    s = subdivide(w.positions_mm, w.faces, scheme="loop", iterations=1, corner_uv=w.corner_uv)
    w_pos, w_uv, corner_wedge = wedges(s.faces, s.corner_uv)
    key = np.concatenate([s.faces.reshape(-1, 1).astype(float), s.corner_uv.reshape(-1, 2)], axis=1)
    assert len(w_pos) == len(np.unique(key, axis=0))
    np.testing.assert_array_equal(w_pos[corner_wedge], s.faces)
    np.testing.assert_array_equal(w_uv[corner_wedge], s.corner_uv)


def test_even_a_constant_map_cracks_without_one_normal_per_position():
    # REFERENCE.md section 6: on a split unit sphere, displacing by 0.05 without welding opened
    # gaps of 7-11 % of the amplitude (split normals alone: each stored vertex's normal sees only
    # its own chart's faces). Measured here on a 32 x 64 latitude-longitude sphere: 10.3 %.
    pos, faces, uv = uv_sphere(32, 64, 1.0)
    amplitude = 0.05
    flat = np.ones((8, 8), np.float32)
    moved = pos + position_normals(pos, faces) * amplitude
    w = weld_seams(pos, faces, uv=uv)
    assert 0.07 <= group_gap_mm(moved, w.vertex_to_position) / amplitude <= 0.11
    d = displace(w.positions_mm, w.faces, w.corner_uv, flat, scale_mm=amplitude, midlevel=0.0)
    export = build_export_mesh(d.positions_mm, w.faces, w.corner_uv)
    assert group_gap_mm(export.positions_mm[export.wedge_position], export.wedge_position) == 0.0
    np.testing.assert_allclose(d.offset_mm, amplitude)


def test_a_midlevel_outside_the_map_and_outside_0_1_is_named():
    """one_sided_note: midlevel 7 on a map of 0.3 .. 0.7 moves everything inward by 6.3-6.7 map units
    (x scale); 0 or 1 with a map on one side is a convention (no warning), so is a midlevel inside."""
    from skinbake.geometry.displacement import one_sided_note

    note = one_sided_note(0.3, 0.7, 7.0, 2.0)
    assert note is not None and "midlevel = 7" in note and "inward" in note
    assert "12.6 to 13.4 mm" in note  # (7 - 0.7) * 2 .. (7 - 0.3) * 2
    assert "outward" in one_sided_note(0.3, 0.7, -0.5, 1.0)
    assert "inward" in one_sided_note(0.3, 0.7, -0.5, -1.0)  # a negative scale turns the direction
    for mid in (0.0, 1.0, 0.5, 0.3):
        assert one_sided_note(0.3, 0.7, mid, 2.0) is None, mid
    assert one_sided_note(0.3, 0.7, 7.0, 0.0) is None  # nothing moves
    assert one_sided_note(100.0, 200.0, 150.0, 1.0) is None  # float heights around their own midlevel


def test_displace_reports_the_range_of_map_values_its_wedges_read():
    from skinbake.geometry.displacement import displace

    pos = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    faces = np.array([[0, 1, 2]])
    uv = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
    ramp = np.tile(np.linspace(0.2, 0.6, 8, dtype=np.float32), (8, 1))  # u = 0 -> 0.2 .. u = 1 -> 0.6
    d = displace(pos, faces, uv, ramp, scale_mm=1.0, midlevel=0.5)
    assert d.height_range == pytest.approx((0.2, 0.6))


@pytest.mark.parametrize("scale", [1e200, 1e-200])
def test_position_normals_do_not_depend_on_the_coordinates_scale(scale):
    """Coordinates near 1e200 overflowed the cross products (NaN normals, where the docstring
    promises (0, 0, 1) at worst); the normals of a scaled mesh are the mesh's own."""
    pos, faces, _ = uv_sphere(8, 16, 10.0)
    want = position_normals(pos, faces)
    got = position_normals(pos * scale, faces)
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got, want, atol=1e-12)
