"""Welding seams and stray duplicates: counts from the asset's README, wedge attributes kept."""

from __future__ import annotations

import numpy as np
import pytest

from skinbake.bench.mesh import uv_sphere
from skinbake.errors import ParameterError
from skinbake.geometry.crack_check import boundary_edges, boundary_loops
from skinbake.geometry.seams import group_coincident, weld_seams, weld_skinmesh
from skinbake.io.meshes import load_mesh


@pytest.fixture(scope="module")
def head(lee_perry_smith):
    return load_mesh(lee_perry_smith / "LeePerrySmith.glb", 50.35)


def test_head_counts_match_the_measured_splits(head):
    # README of the asset: 8,844 positions; 362 seam-split positions, 52 stray duplicates.
    w = weld_skinmesh(head)
    assert len(head.positions_mm) == 9279
    assert len(w.positions_mm) == 8844
    assert w.seam_splits == 362
    assert w.stray_duplicates == 52
    assert w.crease_splits == 0
    assert w.collapsed_faces == 0 and len(w.faces) == 17684


def test_head_welds_into_one_closed_piece(head):
    # README: 858 open edges in 22 loops as stored; merged by position, closed and watertight.
    assert len(boundary_edges(head.faces)) == 858
    assert boundary_loops(head.faces) == 22
    w = weld_skinmesh(head)
    assert len(boundary_edges(w.faces)) == 0
    assert boundary_loops(w.faces) == 0


def test_head_wedge_attributes_are_the_source_corners(head):
    w = weld_skinmesh(head)
    np.testing.assert_array_equal(w.corner_uv, head.uv[head.faces])
    np.testing.assert_array_equal(w.corner_normals, head.normals[head.faces])
    # every welded position is bit-identical to each source vertex mapped to it
    np.testing.assert_array_equal(w.positions_mm[w.vertex_to_position], head.positions_mm)


def test_head_weld_is_stable_across_tolerances(head):
    # The shortest real edge is far above 1e-3 mm and the duplicates are exact.
    for tol in (0.0, 1e-6, 1e-2):
        assert len(weld_skinmesh(head, tol).positions_mm) == 8844


def test_bunny_seams(bunny_obj):
    m = load_mesh(bunny_obj, 1.0)
    w = weld_skinmesh(m)
    # Brute force: distinct positions and, per position, distinct UVs.
    uniq, inv = np.unique(m.positions_mm, axis=0, return_inverse=True)
    assert len(w.positions_mm) == len(uniq)
    n_uv = np.array([len(np.unique(m.uv[inv.reshape(-1) == p], axis=0)) for p in range(len(uniq))])
    assert w.seam_splits == int(np.count_nonzero(n_uv > 1))
    n_split = int(np.count_nonzero(np.bincount(inv.reshape(-1)) > 1))
    assert w.seam_splits + w.stray_duplicates + w.crease_splits == n_split
    # The bunny has natural holes (its base): welding must not close them, and must close all UV seams.
    assert boundary_loops(w.faces) > 0
    assert len(boundary_edges(w.faces)) < len(boundary_edges(m.faces))


def test_sphere_seam_and_poles():
    n_lat, n_lon = 6, 10
    pos, faces, uv = uv_sphere(n_lat, n_lon)
    w = weld_seams(pos, faces, uv=uv)
    assert w.seam_splits == (n_lat - 1) + 2  # seam column + two poles
    assert w.stray_duplicates == 0
    assert len(w.positions_mm) == (n_lat - 1) * n_lon + 2
    assert len(boundary_edges(w.faces)) == 0


def test_stray_duplicate_and_crease_are_told_apart():
    # Two triangles sharing an edge stored twice. Vertex 2/3 duplicate with the same UV
    # (stray); vertex 1/4 duplicate with the same UV and a different normal (crease).
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0]], float)
    uv = np.array([[0, 0], [1, 0], [0, 1], [0, 1], [1, 0], [1, 1]], float)
    nrm = np.tile([0.0, 0.0, 1.0], (6, 1))
    nrm[4] = (0.0, 0.6, 0.8)
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    w = weld_seams(pos, faces, uv=uv, normals=nrm)
    assert (w.seam_splits, w.crease_splits, w.stray_duplicates) == (0, 1, 1)
    assert w.corner_normals[1, 1, 1] == 0.6  # the crease normal stays on its corner


def test_near_duplicates_across_a_grid_line_merge():
    # Rounding to a 1e-3 grid would split these (they straddle 0.0005); the radius test merges them.
    pos = np.array([[0.00049999, 0, 0], [0.00050001, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    labels = group_coincident(pos, 1e-3)
    assert labels[0] == labels[1] and len(set(labels.tolist())) == 3


def test_collapsed_face_is_dropped_and_counted():
    pos = np.array([[0, 0, 0], [1e-5, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    w = weld_seams(pos, faces, tol_mm=1e-3)
    assert w.collapsed_faces == 1 and len(w.faces) == 1
    np.testing.assert_array_equal(w.kept_faces, [1])


def test_bad_arguments():
    pos = np.zeros((3, 3))
    with pytest.raises(ParameterError, match="tolerance"):
        weld_seams(pos, np.array([[0, 1, 2]]), tol_mm=-1.0)
    with pytest.raises(ParameterError, match="uv"):
        weld_seams(pos, np.array([[0, 1, 2]]), uv=np.zeros((2, 2)))


def test_zero_area_faces_are_those_with_corners_on_one_line():
    from skinbake.geometry.seams import zero_area_faces

    pos = np.array([[0, 0, 0], [2, 0, 0], [1, 0, 0], [0, 1, 0], [1, 4e-4, 0], [1, 2e-3, 0]], float)
    faces = np.array([[0, 1, 2],    # exactly collinear (a flap onto an edge's midpoint)
                      [0, 1, 3],    # a real triangle
                      [0, 1, 4],    # 4e-4 mm high over a 2 mm base: flat within 1e-3 mm
                      [0, 1, 5]])   # 2e-3 mm high: kept
    np.testing.assert_array_equal(zero_area_faces(pos, faces, 1e-3), [True, False, True, False])
    np.testing.assert_array_equal(zero_area_faces(pos, faces, 0.0), [True, False, False, False])
    with pytest.raises(ParameterError, match="tolerance"):
        zero_area_faces(pos, faces, -1.0)


def test_drop_zero_area_faces_keeps_wedges_in_step():
    from skinbake.geometry.seams import drop_zero_area_faces

    pos = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [1, 0, 0]], float)
    uv = pos[:, :2] / 2
    faces = np.array([[0, 1, 2], [1, 0, 3]])  # face 1: a flap onto the midpoint of edge 0-1
    w = drop_zero_area_faces(weld_seams(pos, faces, uv=uv))
    assert w.zero_area_faces == 1 and w.counts()["zero_area_faces"] == 1 and w.collapsed_faces == 0
    # face 0 is split at the flap's corner 3 (the T-junction closed): same boundary as the input
    np.testing.assert_array_equal(w.faces, [[0, 3, 2], [3, 1, 2]])
    np.testing.assert_array_equal(w.kept_faces, [0, 0])
    np.testing.assert_allclose(w.corner_uv, uv[[[0, 3, 2], [3, 1, 2]]])
    assert w.opened_edges == 0 and len(w.positions_mm) == 4


def test_a_sliver_in_a_closed_mesh_is_dropped_without_opening_it():
    """A closed sphere with one edge a-b split by m (0.5 um off its midpoint) and the gap filled by
    the sliver (a, b, m), a scan's filler triangle: dropping the sliver used to leave a slit (6 open
    edges) that the crack check, given the mesh after the drop, counted as the input's own opening.
    The neighbour across a-b is split at m: the mesh stays closed, UVs interpolated along a-b."""
    import trimesh

    from skinbake.geometry.orientation import orientation
    from skinbake.geometry.crack_check import boundary_edges
    from skinbake.geometry.seams import drop_zero_area_faces

    sph = trimesh.creation.icosphere(subdivisions=2, radius=100.0)
    pos = np.asarray(sph.vertices, float)
    faces = np.asarray(sph.faces, np.int64)
    f0 = faces[0]
    a, b = int(f0[0]), int(f0[1])
    m = len(pos)
    pos = np.vstack([pos, 0.5 * (pos[a] + pos[b]) + 5e-4 * np.array([0.0, 0.0, 1.0])])
    c = int(f0[2])
    faces = np.vstack([faces[1:], [[a, m, c], [m, b, c]]])  # face 0 split at m ...
    # ... and the other neighbour of a-b keeps the long edge; the sliver fills the gap
    faces = np.vstack([faces, [[a, b, m]]])
    uv = (pos[:, :2] / 250.0 + 0.5)
    assert len(boundary_edges(faces)) == 0 and orientation(pos, faces).inconsistent == 0
    w = drop_zero_area_faces(weld_seams(pos, faces, uv=uv))
    assert w.zero_area_faces == 1 and w.opened_edges == 0
    assert len(boundary_edges(w.faces)) == 0
    assert orientation(w.positions_mm, w.faces).inconsistent == 0  # the split keeps the winding
    assert len(w.faces) == len(faces)  # one sliver out, its neighbour in two
    u = w.corner_uv.reshape(-1, 2)
    assert np.isfinite(u).all() and u.min() >= 0.0 and u.max() <= 1.0


def test_a_weld_tolerance_near_the_edge_length_is_refused_naming_the_key():
    """The weld's radius test is transitive: at a tolerance near the edge length it chains a whole
    part into one point, and curvature read 0 and thickness its maximum there, with exit 0. A weld
    that makes more than a sliver or two of real faces degenerate is an error naming the key; a
    tolerance that merges seam copies only passes, and so does a handful of slivers."""
    import trimesh

    from skinbake.errors import InputError
    from skinbake.geometry.seams import check_weld_damage, group_coincident

    sph = trimesh.creation.icosphere(subdivisions=3, radius=20.0)
    pos, faces = np.asarray(sph.vertices, float), np.asarray(sph.faces, np.int64)
    edges = np.linalg.norm(pos[faces] - pos[np.roll(faces, 1, axis=1)], axis=2)
    shortest = float(edges.min())

    def weld(p, f, tol):
        v2p = group_coincident(p, tol)
        first = np.full(int(v2p.max()) + 1, len(v2p))
        np.minimum.at(first, v2p, np.arange(len(v2p)))
        return v2p, p[first]

    v2p, wpos = weld(pos, faces, 0.5 * shortest)
    assert check_weld_damage(pos, faces, v2p, wpos, 0.5 * shortest, "where", flat_too=True) == 0
    tol = 1.05 * shortest
    v2p, wpos = weld(pos, faces, tol)
    with pytest.raises(InputError, match=r"^cfg: key 'x.weld_tolerance_mm': welding at .* degenerate that are not "
                                         r"in the file .*shortest"):
        check_weld_damage(pos, faces, v2p, wpos, tol, "cfg: key 'x.weld_tolerance_mm'")
    # seam copies (a duplicated vertex) and one real sliver of the file are not the weld's doing
    dup = np.vstack([pos, pos[:1]])
    faces2 = np.vstack([faces, [[len(pos), 1, 2]], [[0, 1, 0]]])
    v2p, wpos = weld(dup, faces2, 1e-3)
    assert check_weld_damage(dup, faces2, v2p, wpos, 1e-3, "where", flat_too=True) == 0
