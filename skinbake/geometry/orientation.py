"""Face orientation of a triangle mesh: consistent winding, and inward or outward.

Two rules of an oriented 2-manifold (e.g. Botsch et al. 2010, "Polygon Mesh
Processing", sec. 1.3.1: a mesh is orientable when its faces can be wound so
that every interior edge is traversed once in each direction):

- consistency: an edge traversed in the same direction by two faces has
  neighbours wound oppositely;
- inward or outward: for a closed, consistently wound mesh the signed volume
  (divergence theorem, ``V = sum_f p0 . (p1 x p2) / 6`` over the faces) is
  positive when the faces are wound counter-clockwise seen from outside (the
  normals point out) and negative when they are wound inward.

Thickness rays, displacement along the normal and the exported normals all
follow the winding, so an inward mesh bakes silently wrong; the bake flips it
(:func:`mesh_orientation`, from the runner's mesh loading) and validate
reports it (SB-MSH-014, SB-MSH-018). :func:`orientation` takes faces that are
welded (seam copies merged) and free of degenerate faces.

Edges are counted by one integer key per edge (``a V + b``, V the position
count): a 1-D ``np.unique``. On a 1.3 M-face icosphere :func:`orientation`
took 6.6-7.0 s counting rows with ``np.unique(axis=0)`` and takes 0.39 s with
the keys, 0.17 s of it the signed volume (best of 3, Dec 17 2026); it runs on
every mesh load of a bake.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Orientation:
    """inconsistent : edges traversed in the same direction by two faces (and the first, as two
    vertex indices); closed : every edge is shared by exactly two faces; volume_mm3 : the signed
    volume where the mesh is closed and consistently wound, else None; inward_faces : from
    :func:`mesh_orientation`, the faces (indices into the mesh's faces) of its closed, consistently
    wound parts that are wound inward and lie inside no other closed part (:func:`inward_parts`),
    and how many such parts."""

    inconsistent: int
    first_inconsistent: tuple[int, int] | None
    closed: bool
    volume_mm3: float | None
    inward_faces: np.ndarray | None = None
    inward_part_count: int = 0


def directed_edges(faces: np.ndarray) -> np.ndarray:
    """(3F, 2) the edges of each face in its winding order."""
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def signed_volume(positions: np.ndarray, faces: np.ndarray) -> float:
    """``sum_f p0 . (p1 x p2) / 6`` (mm^3 for positions in mm)."""
    q = positions[faces]
    return float(np.einsum("ij,ij->i", q[:, 0], np.cross(q[:, 1], q[:, 2])).sum() / 6.0)


def orientation(positions: np.ndarray, faces: np.ndarray) -> Orientation:
    """The :class:`Orientation` of ``faces`` (F, 3) over ``positions`` (V, 3)."""
    directed = directed_edges(np.asarray(faces, dtype=np.int64))
    n = np.int64(max(len(positions), 1))
    a, b = directed[:, 0], directed[:, 1]
    dir_keys, dir_counts = np.unique(a * n + b, return_counts=True)  # (a, b) in lexicographic order
    twice = dir_counts > 1
    inconsistent = int(twice.sum())
    first = divmod(int(dir_keys[np.argmax(twice)]), int(n)) if inconsistent else None
    _, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_counts=True)
    closed = bool(len(counts)) and bool((counts == 2).all())
    volume = signed_volume(positions, faces) if closed and inconsistent == 0 else None
    return Orientation(inconsistent, first, closed, volume)


def winding_number(positions: np.ndarray, faces: np.ndarray, point: np.ndarray) -> float:
    """Generalised winding number of ``point`` with respect to the triangles (Jacobson et al. 2013,
    "Robust inside-outside segmentation using generalized winding numbers", ACM TOG 32(4), eq. 3):
    the sum of the triangles' signed solid angles over 4 pi, each from Van Oosterom and Strackee
    1983 (IEEE Trans. Biomed. Eng. 30(2), eq. 8): ``tan(Omega / 2) = a . (b x c) / (|a||b||c| +
    (a . b)|c| + (b . c)|a| + (c . a)|b|)``, a, b, c the corners relative to the point. 1 inside a
    closed, outward-wound surface, 0 outside, -1 inside an inward-wound one."""
    q = np.asarray(positions, dtype=np.float64)[np.asarray(faces, dtype=np.int64)] - np.asarray(point, float)
    a, b, c = q[:, 0], q[:, 1], q[:, 2]
    la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la
           + np.einsum("ij,ij->i", c, a) * lb)
    return float(2.0 * np.arctan2(det, den).sum() / (4.0 * np.pi))


def inward_parts(positions: np.ndarray, faces: np.ndarray) -> list[np.ndarray]:
    """The face indices of each connected part (faces sharing a position) that is closed,
    consistently wound, of negative signed volume, and not inside another closed part.

    The whole-mesh signed volume misses a separate part wound inward (an eye, teeth: the
    head's volume outweighs it) and, when the larger part is the inward one, flips the whole
    mesh and so the part that was right. A closed part inside another (a point of it at
    :func:`winding_number` magnitude over 1/2 of the other) may be a cavity of that solid,
    whose faces rightly point into it: it is left as it is.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0:
        return []
    n = int(f.max()) + 1
    rows = np.concatenate([f[:, 0], f[:, 1]])
    cols = np.concatenate([f[:, 1], f[:, 2]])
    graph = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    face_part = label[f[:, 0]]
    closed_parts = []
    for k in range(count):
        idx = np.flatnonzero(face_part == k)
        if len(idx) < 4:
            continue
        o = orientation(positions, f[idx])
        if o.volume_mm3 is not None:
            closed_parts.append((idx, o.volume_mm3))
    out = []
    for idx, vol in closed_parts:
        if vol >= 0:
            continue
        probe = np.asarray(positions)[f[idx[0], 0]]
        nested = any(abs(winding_number(positions, f[other], probe)) > 0.5
                     for other, _ in closed_parts if other is not idx)
        if not nested:
            out.append(idx)
    return out


#: Weld radius (mm) of the orientation check: seam copies closer than this are one position
#: (validate's mesh checks weld alike: skinbake.validate.mesh_checks.WELD_TOL_MM).
WELD_TOL_MM = 1e-4


def mesh_orientation(mesh, weld_mm: float = WELD_TOL_MM) -> Orientation:
    """The :class:`Orientation` of a :class:`~skinbake.geometry.skinmesh.SkinMesh`: welded at
    ``weld_mm``, without its zero-area faces (:func:`skinbake.geometry.seams.zero_area_faces`)."""
    from skinbake.geometry.seams import zero_area_faces

    welded = mesh.weld(weld_mm)
    keep = np.flatnonzero(~zero_area_faces(welded.positions_mm, welded.faces, 0.0))
    whole = orientation(welded.positions_mm, welded.faces[keep])
    parts = inward_parts(welded.positions_mm, welded.faces[keep])
    inward = None
    if parts:
        inward = keep[np.concatenate(parts)]
        # the parts' zero-area faces turn with them (all corners on a part that turns)
        on_part = np.zeros(len(welded.positions_mm), dtype=bool)
        on_part[welded.faces[inward].reshape(-1)] = True
        flat = np.setdiff1d(np.arange(len(welded.faces)), keep)
        inward = np.sort(np.concatenate([inward, flat[on_part[welded.faces[flat]].all(axis=1)]]))
    return Orientation(whole.inconsistent, whole.first_inconsistent, whole.closed, whole.volume_mm3,
                       inward, len(parts))
