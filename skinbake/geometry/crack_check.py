"""Verification that a subdivided, displaced mesh has no cracks.

Four checks, all on arrays (the mesh_fix pass runs them on what it writes):

1. seam gap: the largest distance between output vertices that are one
   position (the copies that coincided before the fix: both sides of a UV
   seam, stray duplicates, and the edge vertices subdivision put between
   them). Must be exactly 0.0, not merely small.
2. no new boundary edges: the output, welded *exactly* (bit-identical
   coordinates only), has the boundary edges of the welded input, each split
   into 2**N by N iterations, and no others. A crack anywhere would show up
   as extra boundary edges here, independently of check 1's bookkeeping.
3. natural openings preserved: the number of boundary loops (eyes, mouth,
   neck on an open head; 0 on a closed one) equals the welded input's.
4. face count: F * face_factor**N (F * 4**N for every registered scheme).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from skinbake.errors import PipelineError
from skinbake.geometry.unique_rows import unique_rows


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """(B, 2) int64 edges used by exactly one face (undirected, sorted endpoints)."""
    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    lo, hi = e.min(axis=1), e.max(axis=1)
    n = int(hi.max()) + 1
    key = np.sort(lo * n + hi)
    start = np.concatenate([[True], key[1:] != key[:-1]])
    count = np.diff(np.concatenate([np.nonzero(start)[0], [len(key)]]))
    key = key[start][count == 1]
    return np.stack([key // n, key % n], axis=1)


def boundary_loops(faces: np.ndarray) -> int:
    """Number of boundary loops: connected components of the boundary-edge graph."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    b = boundary_edges(faces)
    if len(b) == 0:
        return 0
    verts, inv = np.unique(b.reshape(-1), return_inverse=True)
    inv = inv.reshape(-1, 2)
    g = coo_matrix((np.ones(len(b)), (inv[:, 0], inv[:, 1])), shape=(len(verts), len(verts)))
    n, _ = connected_components(g, directed=False)
    return int(n)


def group_gap_mm(positions_mm: np.ndarray, groups: np.ndarray) -> float:
    """Largest distance between a vertex and the first vertex of its group.

    positions_mm : (N, 3); groups : (N,) int labels (vertices meant to coincide).
    0.0 exactly when every group is bit-identical.
    """
    pos = np.asarray(positions_mm, dtype=np.float64)
    g = np.asarray(groups, dtype=np.int64)
    if len(g) == 0:
        return 0.0
    first = np.full(int(g.max()) + 1, len(g), dtype=np.int64)
    np.minimum.at(first, g, np.arange(len(g)))
    return float(np.linalg.norm(pos - pos[first[g]], axis=1).max())


def exact_weld_faces(vertex_positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces re-indexed so vertices with bit-identical coordinates are one vertex."""
    pos = np.asarray(vertex_positions)
    if len(pos) == 0:
        return np.asarray(faces, dtype=np.int64)
    order = np.lexsort((pos[:, 2], pos[:, 1], pos[:, 0]))
    p = pos[order]
    start = np.ones(len(p), dtype=bool)
    start[1:] = np.any(p[1:] != p[:-1], axis=1)  # == on floats: bit-identical up to -0.0 == 0.0
    label = np.empty(len(p), dtype=np.int64)
    label[order] = np.cumsum(start) - 1
    return label[np.asarray(faces, dtype=np.int64)]


@dataclass(frozen=True)
class CrackReport:
    """The verification numbers (JSON-able through :meth:`as_dict`)."""

    seam_gap_mm: float
    boundary_edges_in: int
    boundary_edges_out: int
    boundary_edges_expected: int
    boundary_loops_in: int
    boundary_loops_out: int
    faces_in: int
    faces_out: int
    faces_expected: int

    @property
    def problems(self) -> list[str]:
        out = []
        if self.seam_gap_mm != 0.0:
            out.append(f"seam gap {self.seam_gap_mm:.6g} mm between copies of one position (must be exactly 0)")
        if self.boundary_edges_out != self.boundary_edges_expected:
            out.append(f"{self.boundary_edges_out} boundary edges after the fix, expected "
                       f"{self.boundary_edges_expected} (input {self.boundary_edges_in}): cracks or new holes")
        if self.boundary_loops_out != self.boundary_loops_in:
            out.append(f"{self.boundary_loops_out} boundary loops after the fix, input has "
                       f"{self.boundary_loops_in} natural openings")
        if self.faces_out != self.faces_expected:
            out.append(f"{self.faces_out} faces, expected {self.faces_expected}")
        return out

    @property
    def ok(self) -> bool:
        return not self.problems

    def as_dict(self) -> dict:
        return dict(asdict(self), ok=self.ok)


def verify_crack_free(
    *,
    input_faces: np.ndarray,
    output_vertex_positions: np.ndarray,
    output_vertex_groups: np.ndarray,
    output_faces: np.ndarray,
    iterations: int,
    face_factor: int = 4,
) -> CrackReport:
    """Run the four checks of the module docstring.

    input_faces : (F, 3) faces of the *welded* input (its boundary = natural openings)
    output_vertex_positions : (Vo, 3) coordinates as written (e.g. float32 GLB
        vertices, or float64 before writing)
    output_vertex_groups : (Vo,) the welded position each output vertex belongs to
    output_faces : (Fo, 3) into the output vertices
    """
    b_in = len(boundary_edges(input_faces))
    welded_out = exact_weld_faces(output_vertex_positions, output_faces)
    return CrackReport(
        seam_gap_mm=group_gap_mm(output_vertex_positions, output_vertex_groups),
        boundary_edges_in=b_in,
        boundary_edges_out=len(boundary_edges(welded_out)),
        boundary_edges_expected=b_in * 2 ** int(iterations),
        boundary_loops_in=boundary_loops(input_faces),
        boundary_loops_out=boundary_loops(welded_out),
        faces_in=int(len(input_faces)),
        faces_out=int(len(output_faces)),
        faces_expected=int(len(input_faces)) * face_factor ** int(iterations),
    )


def require_crack_free(report: CrackReport, what: str = "mesh") -> None:
    """Raise :class:`PipelineError` listing every failed check."""
    if not report.ok:
        raise PipelineError(f"{what} failed the crack check: " + "; ".join(report.problems))


def near_coincident_gap(vertex_positions: np.ndarray, tol: float) -> tuple[int, float]:
    """(pairs, largest gap) of vertex pairs closer than ``tol`` that are not bit-identical.

    The check for a mesh read back from a file, where no bookkeeping survives:
    after a correct fix, copies of a position are exactly equal, so any pair
    that is near but not equal is a crack (``tol`` well below the shortest edge).
    """
    from scipy.spatial import cKDTree

    p = np.asarray(vertex_positions, dtype=np.float64)
    pairs = cKDTree(p).query_pairs(float(tol), output_type="ndarray")
    if len(pairs) == 0:
        return 0, 0.0
    d = np.linalg.norm(p[pairs[:, 0]] - p[pairs[:, 1]], axis=1)
    bad = d > 0.0
    return int(np.count_nonzero(bad)), float(d.max())


def check_mesh_file(path, *, tol: float) -> dict:
    """Crack numbers of a mesh file (OBJ or GLB), for the validator.

    The file is welded exactly (bit-identical coordinates). Its boundary is
    then the natural openings plus any crack; a crack shows as boundary
    vertices that are near (within ``tol``, in the file's length units) but
    not equal to another boundary vertex. Returns {"vertices", "faces",
    "boundary_edges", "boundary_loops" (both of the exact weld),
    "crack_pairs", "max_crack_gap"}. Raises whatever trimesh raises for an
    unreadable file.
    """
    import trimesh

    loaded = trimesh.load(str(path), process=False)
    meshes = list(loaded.geometry.values()) if isinstance(loaded, trimesh.Scene) else [loaded]
    pos = np.concatenate([np.asarray(m.vertices, dtype=np.float64) for m in meshes])
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    faces = np.concatenate([np.asarray(m.faces, dtype=np.int64) + o for m, o in zip(meshes, offsets)])
    uniq, inv = unique_rows(pos, return_inverse=True)
    welded = inv.reshape(-1)[faces]
    b = boundary_edges(welded)
    n_bad, gap = near_coincident_gap(uniq[np.unique(b.reshape(-1))], tol) if len(b) else (0, 0.0)
    return {"vertices": int(len(pos)), "faces": int(len(faces)), "boundary_edges": int(len(b)),
            "boundary_loops": boundary_loops(welded), "crack_pairs": n_bad, "max_crack_gap": gap}
