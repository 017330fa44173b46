"""Welding the positions that UV seams and stray duplicates split.

A mesh as stored is split wherever one of its files' vertex records cannot be
shared: along UV seams (one position, one UV per chart), along normal creases,
and sometimes for no reason at all (stray duplicates left by an exporter).
Subdividing or displacing such a mesh treats every split as an open boundary,
and the two sides of a seam move apart: the crack. The fix (REFERENCE.md
section 6) is to merge the *positions* and keep everything that legitimately
differs across a seam per face corner (a "wedge" attribute, in the sense of
Hoppe, "Efficient implementation of progressive meshes", Computers & Graphics
22(1), 1998, section 3: wedges are the corners that share a vertex and its
attributes).

:func:`weld_seams` does this and classifies every merged position:

- seam split: its copies carry different UVs (a UV seam passes through it);
- crease split: its copies carry the same UV but different normals;
- stray duplicate: its copies carry the same UV and normal (no reason to split).

Positions are grouped by a radius test (``scipy.spatial.cKDTree.query_pairs``
plus connected components), not by rounding to a grid, so two copies a hair
apart on either side of a grid line still merge. The welded position is the
coordinate of the group's first source vertex, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from skinbake.errors import InputError, ParameterError
from skinbake.geometry.crack_check import boundary_edges
from skinbake.geometry.unique_rows import unique_rows

#: Default weld radius in millimetres: far below any real edge of a skin mesh
#: (the scanned head's shortest edge is ~0.05 mm), far above float32 noise of
#: a mesh stored in metres (~1e-4 mm at 1 m).
DEFAULT_WELD_TOLERANCE_MM = 1e-3


@dataclass(frozen=True)
class WeldedMesh:
    """A position-welded mesh with per-corner (wedge) attributes.

    positions_mm : (P, 3) float64, one per distinct position
    faces : (F', 3) int64 into ``positions_mm`` (source face order, minus any
        face that welding collapsed; ``kept_faces`` says which)
    corner_uv : (F', 3, 2) float64 or None, UV per face corner (v = 0 at the bottom)
    corner_normals : (F', 3, 3) float64 or None, the source normal per face corner
    corner_tangents : (F', 3, C) float64 or None, the source tangent per face corner
    vertex_to_position : (V,) int64, source vertex -> welded position
    kept_faces : (F',) int64, source face index of every face kept
    seam_splits : positions whose copies carry different UVs
    crease_splits : positions whose copies share a UV but not a normal
    stray_duplicates : positions whose copies share UV and normal
    collapsed_faces : source faces dropped because welding merged two of their corners
    tolerance_mm : the weld radius used
    zero_area_faces : faces dropped afterwards by :func:`drop_zero_area_faces`
        (distinct corners on one line within ``tolerance_mm``)
    opened_edges : boundary edges that dropping them added (0 when every T-junction closed)
    """

    positions_mm: np.ndarray
    faces: np.ndarray
    corner_uv: np.ndarray | None
    corner_normals: np.ndarray | None
    corner_tangents: np.ndarray | None
    vertex_to_position: np.ndarray
    kept_faces: np.ndarray
    seam_splits: int
    crease_splits: int
    stray_duplicates: int
    collapsed_faces: int
    tolerance_mm: float
    zero_area_faces: int = 0
    opened_edges: int = 0

    @property
    def split_vertices(self) -> int:
        """Source vertices removed by the weld (V - P)."""
        return int(len(self.vertex_to_position) - len(self.positions_mm))

    def counts(self) -> dict[str, int | float]:
        """The weld's numbers, JSON-able (for the manifest and the bench)."""
        return {
            "source_vertices": int(len(self.vertex_to_position)),
            "welded_positions": int(len(self.positions_mm)),
            "split_vertices": self.split_vertices,
            "seam_splits": self.seam_splits,
            "crease_splits": self.crease_splits,
            "stray_duplicates": self.stray_duplicates,
            "collapsed_faces": self.collapsed_faces,
            "zero_area_faces": self.zero_area_faces,
            "opened_edges": self.opened_edges,
            "faces": int(len(self.faces)),
            "tolerance_mm": float(self.tolerance_mm),
        }


def group_coincident(positions_mm: np.ndarray, tol_mm: float) -> np.ndarray:
    """Label positions that lie within ``tol_mm`` of each other (transitively).

    positions_mm : (V, 3) float
    Returns (V,) int64 labels numbered in order of first appearance, so the
    first vertex of the file gets label 0 and labels are stable.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pos = np.asarray(positions_mm, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ParameterError(f"positions_mm must have shape (V, 3); got {pos.shape}")
    if not np.isfinite(tol_mm) or tol_mm < 0:
        raise ParameterError(f"weld tolerance must be a finite number >= 0 mm; got {tol_mm}")
    n = len(pos)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    pairs = cKDTree(pos).query_pairs(r=float(tol_mm), output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    # Renumber components in order of their first vertex.
    _, first = np.unique(comp, return_index=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[comp]


def _distinct_per_group(groups: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(G,) number of distinct rows of ``values`` (bit-exact) within each group."""
    key = np.concatenate([groups[:, None].astype(np.float64), values.astype(np.float64)], axis=1)
    uniq = unique_rows(key)
    return np.bincount(uniq[:, 0].astype(np.int64), minlength=int(groups.max()) + 1)


def weld_seams(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    *,
    uv: np.ndarray | None = None,
    normals: np.ndarray | None = None,
    tangents: np.ndarray | None = None,
    tol_mm: float = DEFAULT_WELD_TOLERANCE_MM,
) -> WeldedMesh:
    """Merge positions split by UV seams and stray duplicates; keep wedge attributes.

    positions_mm : (V, 3) float64 source vertices in mm
    faces : (F, 3) int into the source vertices
    uv, normals, tangents : (V, 2), (V, 3), (V, C) per source vertex, or None
    tol_mm : weld radius in mm (>= 0; 0 merges bit-identical positions only)

    Returns a :class:`WeldedMesh`. A face two of whose corners merge into one
    position is dropped (and counted): it had zero area within ``tol_mm``.
    """
    pos = np.asarray(positions_mm, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ParameterError(f"faces must have shape (F, 3); got {f.shape}")
    if len(f) and (f.min() < 0 or f.max() >= len(pos)):
        raise InputError(f"face indices out of range 0..{len(pos) - 1}")
    for name, arr in (("uv", uv), ("normals", normals), ("tangents", tangents)):
        if arr is not None and len(arr) != len(pos):
            raise ParameterError(f"{name} must have one row per vertex ({len(pos)}); got {len(arr)}")
    v2p = group_coincident(pos, tol_mm)
    n_pos = int(v2p.max()) + 1 if len(v2p) else 0
    first = np.full(n_pos, len(pos), dtype=np.int64)
    np.minimum.at(first, v2p, np.arange(len(pos)))
    welded_pos = pos[first]

    wf = v2p[f]
    ok = (wf[:, 0] != wf[:, 1]) & (wf[:, 1] != wf[:, 2]) & (wf[:, 2] != wf[:, 0])
    kept = np.nonzero(ok)[0].astype(np.int64)

    # Classify every position that more than one source vertex maps to.
    copies = np.bincount(v2p, minlength=n_pos)
    split = copies > 1
    seam = crease = stray = 0
    if split.any():
        members = split[v2p]
        g = v2p[members]
        n_uv = _distinct_per_group(g, uv[members]) if uv is not None else np.ones(n_pos, dtype=np.int64)
        n_nrm = _distinct_per_group(g, normals[members]) if normals is not None else np.ones(n_pos, dtype=np.int64)
        n_uv = np.pad(n_uv, (0, n_pos - len(n_uv)), constant_values=1)[split]
        n_nrm = np.pad(n_nrm, (0, n_pos - len(n_nrm)), constant_values=1)[split]
        seam = int(np.count_nonzero(n_uv > 1))
        crease = int(np.count_nonzero((n_uv == 1) & (n_nrm > 1)))
        stray = int(np.count_nonzero((n_uv == 1) & (n_nrm == 1)))

    src_corners = f[kept]
    return WeldedMesh(
        positions_mm=welded_pos,
        faces=wf[kept],
        corner_uv=None if uv is None else np.asarray(uv, dtype=np.float64)[src_corners],
        corner_normals=None if normals is None else np.asarray(normals, dtype=np.float64)[src_corners],
        corner_tangents=None if tangents is None else np.asarray(tangents, dtype=np.float64)[src_corners],
        vertex_to_position=v2p,
        kept_faces=kept,
        seam_splits=seam,
        crease_splits=crease,
        stray_duplicates=stray,
        collapsed_faces=int(len(f) - len(kept)),
        tolerance_mm=float(tol_mm),
    )


def zero_area_faces(positions_mm: np.ndarray, faces: np.ndarray, tol_mm: float) -> np.ndarray:
    """(F,) bool: faces whose corners lie on one line, to within ``tol_mm``.

    positions_mm : (P, 3) float; faces : (F, 3) int; tol_mm >= 0
    The test is the face's height over its longest edge, ``h = |(b - a) x (c - a)| / l_max``
    (twice the area divided by the base): h <= tol_mm means the corner opposite the
    longest edge is within ``tol_mm`` of that edge, so the face has zero area at the
    weld's resolution (exactly collinear corners give h = 0). A face with a zero-length
    edge counts too.
    """
    pos = np.asarray(positions_mm, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if not np.isfinite(tol_mm) or tol_mm < 0:
        raise ParameterError(f"zero-area tolerance must be a finite number >= 0 mm; got {tol_mm}")
    if len(f) == 0:
        return np.zeros(0, dtype=bool)
    a, b, c = pos[f[:, 0]], pos[f[:, 1]], pos[f[:, 2]]
    twice_area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    longest = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                               np.linalg.norm(a - c, axis=1)]), axis=0)
    return twice_area <= tol_mm * longest


def drop_zero_area_faces(welded: WeldedMesh) -> WeldedMesh:
    """``welded`` without its :func:`zero_area_faces` (at its weld tolerance), counted, with the
    T-junctions they leave closed.

    Welding only drops a face two of whose corners merge; a face with three
    distinct corners on one line (e.g. a flap (a, b, m) with m the midpoint of
    edge a-b, a scan's filler triangle) survives it. Subdividing such a face puts
    a new vertex exactly on an existing one (the midpoint of a-b is m), which an
    exact weld of the output then merges: a false crack. So the face is dropped;
    but its neighbour across the long edge a-b still has the edge a-b, while the
    neighbours across a-m and m-b have those: a slit. The neighbour across a-b
    is therefore split at m, ``(a, b, c) -> (a, m, c), (m, b, c)``, its corner
    attributes at m interpolated along a-b (the classic T-junction repair, e.g.
    Botsch et al. 2010, "Polygon Mesh Processing", sec. 3.4; a flap on the open
    boundary, with no neighbour across a-b, only reroutes the boundary through
    m). ``opened_edges`` counts the boundary edges dropping still added (a
    neighbour itself flat, or a non-manifold long edge): the caller refuses
    them. Positions only such faces used stay here; the export leaves them out.
    """
    flat = zero_area_faces(welded.positions_mm, welded.faces, welded.tolerance_mm)
    if not flat.any():
        return welded
    pos = welded.positions_mm
    faces = [tuple(int(v) for v in f) for f in welded.faces]
    attrs = {name: arr for name, arr in (("corner_uv", welded.corner_uv), ("corner_normals", welded.corner_normals),
                                         ("corner_tangents", welded.corner_tangents)) if arr is not None}
    corner = {name: [a[i] for i in range(len(a))] for name, a in attrs.items()}
    source = [int(k) for k in welded.kept_faces]
    alive = [not f for f in flat]
    by_edge: dict[tuple[int, int], list[int]] = {}
    for i, f in enumerate(faces):
        for a, b in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0])):
            by_edge.setdefault((min(a, b), max(a, b)), []).append(i)
    before = len(boundary_edges(welded.faces))
    rerouted = 0
    for i in np.flatnonzero(flat):
        f = faces[i]
        lengths = [np.linalg.norm(pos[f[(k + 1) % 3]] - pos[f[k]]) for k in range(3)]
        k = int(np.argmax(lengths))
        p, q, r = f[k], f[(k + 1) % 3], f[(k + 2) % 3]
        others = [g for g in by_edge.get((min(p, q), max(p, q)), []) if g != i and alive[g]]
        if not others and len([g for g in by_edge.get((min(p, q), max(p, q)), []) if g != i]) == 0:
            rerouted += 1  # a flap on the open boundary: the boundary now runs p - r - q
            continue
        if len(others) != 1:
            continue  # non-manifold long edge, or its neighbour is flat too: counted in opened_edges
        g = others[0]
        fg = faces[g]
        ja = fg.index(p)
        jb = fg.index(q)
        if (ja + 1) % 3 != jb:  # g runs q -> p
            ja, jb = jb, ja
        u_a, u_b = fg[ja], fg[jb]
        jc = 3 - ja - jb
        c = fg[jc]
        d = pos[u_b] - pos[u_a]
        t = float(np.clip(np.dot(pos[r] - pos[u_a], d) / max(float(np.dot(d, d)), 1e-300), 0.0, 1.0))
        alive[g] = False
        for tri, at in (((u_a, r, c), (ja, None, jc)), ((r, u_b, c), (None, jb, jc))):
            faces.append(tri)
            alive.append(True)
            source.append(source[g])
            for name, vals in corner.items():
                old = vals[g]
                mid = (1.0 - t) * old[ja] + t * old[jb]
                if name != "corner_uv":
                    length = np.linalg.norm(mid[:3])
                    if length > 0:
                        mid = mid.copy()
                        mid[:3] = mid[:3] / length
                vals.append(np.stack([old[j] if j is not None else mid for j in at]))
            n = len(faces) - 1
            for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                by_edge.setdefault((min(a, b), max(a, b)), []).append(n)
    keep = np.flatnonzero(alive)
    new_faces = np.asarray([faces[j] for j in keep], dtype=np.int64).reshape(-1, 3)
    opened = max(0, len(boundary_edges(new_faces)) - before - rerouted)

    def _kept(name):
        if name not in corner:
            return None
        return np.asarray([corner[name][j] for j in keep], dtype=attrs[name].dtype).reshape(
            (len(keep),) + attrs[name].shape[1:])

    return replace(welded, faces=new_faces, corner_uv=_kept("corner_uv"),
                   corner_normals=_kept("corner_normals"), corner_tangents=_kept("corner_tangents"),
                   kept_faces=np.asarray([source[j] for j in keep], dtype=np.int64),
                   zero_area_faces=welded.zero_area_faces + int(np.count_nonzero(flat)),
                   opened_edges=welded.opened_edges + opened)


#: A weld may make this share of the faces degenerate, and at least :data:`WELD_DAMAGE_MIN` faces,
#: before its tolerance is taken as wrong: a scan's slivers are a handful of faces, a tolerance near
#: the edge length takes whole parts (a 5 mm eyeball of 0.4 mm edges welded at 0.45 mm: every face).
WELD_DAMAGE_SHARE = 0.01
WELD_DAMAGE_MIN = 10

#: Faces this flat in the file itself (mm) are degenerate there, not made so by the weld.
FILE_DEGENERATE_MM = 1e-6


def weld_damage(positions_mm: np.ndarray, faces: np.ndarray, vertex_to_position: np.ndarray,
                welded_positions_mm: np.ndarray, tol_mm: float, *, flat_too: bool = False) -> np.ndarray:
    """(F,) bool: source faces the weld made degenerate (two corners merged; with ``flat_too`` also
    flat within ``tol_mm``, :func:`zero_area_faces`) that are not degenerate in the file
    (:data:`FILE_DEGENERATE_MM`)."""
    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0:
        return np.zeros(0, dtype=bool)
    wf = np.asarray(vertex_to_position, dtype=np.int64)[f]
    made = (wf[:, 0] == wf[:, 1]) | (wf[:, 1] == wf[:, 2]) | (wf[:, 2] == wf[:, 0])
    if flat_too:
        made |= zero_area_faces(welded_positions_mm, wf, tol_mm)
    return made & ~zero_area_faces(positions_mm, f, FILE_DEGENERATE_MM)


def check_weld_damage(positions_mm: np.ndarray, faces: np.ndarray, vertex_to_position: np.ndarray,
                      welded_positions_mm: np.ndarray, tol_mm: float, where: str, *, flat_too: bool = False) -> int:
    """Raise :class:`~skinbake.errors.InputError` (``where``: the file and key) when the weld at
    ``tol_mm`` makes more faces degenerate than a sliver or two (:data:`WELD_DAMAGE_SHARE`): its
    radius test is transitive, so a tolerance near the edge length chains a whole part into one
    point, and curvature read 0 and thickness its maximum there, silently. Returns the count."""
    bad = weld_damage(positions_mm, faces, vertex_to_position, welded_positions_mm, tol_mm, flat_too=flat_too)
    n = int(bad.sum())
    if n > max(WELD_DAMAGE_MIN, WELD_DAMAGE_SHARE * len(faces)):
        pos = np.asarray(positions_mm, dtype=np.float64)
        f = np.asarray(faces, dtype=np.int64)[bad]
        edges = np.linalg.norm(pos[f] - pos[np.roll(f, 1, axis=1)], axis=2).reshape(-1)
        raise InputError(f"{where}: welding at {tol_mm:g} mm makes {n} of {len(faces)} faces "
                         f"({100.0 * n / len(faces):.1f} %) degenerate that are not in the file (their edges: "
                         f"median {np.median(edges):.3g} mm, shortest {edges.min():.3g} mm); the tolerance only has "
                         "to merge the copies of a UV seam: use one well below the shortest edge")
    return n


def weld_skinmesh(mesh, tol_mm: float = DEFAULT_WELD_TOLERANCE_MM) -> WeldedMesh:
    """:func:`weld_seams` on a :class:`skinbake.geometry.skinmesh.SkinMesh`."""
    return weld_seams(mesh.positions_mm, mesh.faces, uv=mesh.uv, normals=mesh.normals,
                      tangents=mesh.tangents, tol_mm=tol_mm)
