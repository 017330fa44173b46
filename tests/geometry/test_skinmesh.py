"""SkinMesh.weld: the same coincidence grouping as the mesh_fix weld, and its return contract."""

from __future__ import annotations

import numpy as np

from skinbake.bench.mesh import uv_sphere
from skinbake.geometry.seams import weld_seams
from skinbake.geometry.skinmesh import SkinMesh


def _jittered_seam_sphere(radius_mm: float = 100.0, jitter_mm: float = 2e-4):
    """The split UV sphere with every seam and pole copy moved by +-jitter_mm (below the 1e-3 mm weld)."""
    pos, faces, uv = uv_sphere(16, 32, radius_mm)
    pos = pos.copy()
    labels = weld_seams(pos, faces, tol_mm=0.0).vertex_to_position  # exact copies before the jitter
    copies = np.bincount(labels)[labels] > 1
    first = np.zeros(len(pos), dtype=bool)
    first[np.unique(labels, return_index=True)[1]] = True
    pos[copies, 0] += np.where(first, jitter_mm, -jitter_mm)[copies]  # first copy one way, the others back
    return pos, faces, uv


def test_weld_merges_copies_on_either_side_of_a_grid_line():
    # rounding to a 1e-3 grid puts these in cells 0 and 1; they are 2e-8 mm apart
    pos = np.array([[0.00049999, 0, 0], [0.00050001, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    w = SkinMesh(positions_mm=pos, faces=np.array([[0, 2, 3], [1, 2, 3]])).weld(1e-3)
    np.testing.assert_array_equal(w.vertex_to_position, [0, 0, 1, 2])
    np.testing.assert_array_equal(w.faces, [[0, 1, 2], [0, 1, 2]])
    assert w.positions_mm[0].tolist() == pos[0].tolist()  # the group's first source vertex, bit for bit


def test_weld_groups_like_the_mesh_fix_weld_on_a_jittered_seam():
    pos, faces, uv = _jittered_seam_sphere()
    mesh = SkinMesh(positions_mm=pos, faces=faces, uv=uv)
    w = mesh.weld(1e-3)
    ref = weld_seams(pos, faces, uv=uv, tol_mm=1e-3)
    np.testing.assert_array_equal(w.vertex_to_position, ref.vertex_to_position)
    np.testing.assert_array_equal(w.positions_mm, ref.positions_mm)
    assert len(w.positions_mm) == 15 * 32 + 2  # every ring position once, one per pole
    np.testing.assert_array_equal(w.faces, w.vertex_to_position[faces])  # source face order, none dropped


def test_weld_numbers_positions_in_order_of_first_appearance():
    pos = np.array([[5, 0, 0], [0, 0, 0], [5, 0, 0], [0, 1, 0], [0, 0, 0]], float)
    w = SkinMesh(positions_mm=pos, faces=np.array([[0, 1, 3], [2, 4, 3]])).weld()
    np.testing.assert_array_equal(w.vertex_to_position, [0, 1, 0, 2, 1])
    np.testing.assert_array_equal(w.positions_mm, pos[[0, 1, 3]])


def test_weld_of_an_empty_mesh():
    w = SkinMesh(positions_mm=np.zeros((0, 3)), faces=np.zeros((0, 3), dtype=np.int64)).weld()
    assert w.positions_mm.shape == (0, 3) and len(w.vertex_to_position) == 0


def test_faces_must_index_the_vertices():
    """A face past the last vertex raised a bare IndexError wherever the mesh was first used
    (stretch_map, the thickness pass); it is refused where the mesh is made."""
    import pytest

    from skinbake.errors import ParameterError
    from skinbake.geometry.skinmesh import SkinMesh

    pos = np.zeros((3, 3))
    with pytest.raises(ParameterError, match=r"head\.obj: face 1 \[0, 1, 5\] refers to a vertex outside 0\.\.2"):
        SkinMesh(pos, np.array([[0, 1, 2], [0, 1, 5]]), source="head.obj")
    with pytest.raises(ParameterError, match="faces must be"):
        SkinMesh(pos, np.array([[0.0, 1.0, 2.0]]))
    assert len(SkinMesh(pos, np.zeros((0, 3), np.int64)).faces) == 0
