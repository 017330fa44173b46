"""Uniform triangle subdivision of a welded mesh, wedge UVs carried through.

One module per scheme (:mod:`.loop`, :mod:`.ls3_loop`, :mod:`.butterfly`,
:mod:`.midpoint`), registered in :data:`SCHEMES`; :func:`subdivide` is the
single entry point. The work is pymeshlab's (REFERENCE.md section 6): the
filter is given ``threshold = PercentageValue(0)`` so that *every* edge is
split (its default, 1 % of the bounding box, skips short edges and the result
is not a uniform 1-to-4 refinement).

The mesh must be welded (:func:`skinbake.geometry.seams.weld_seams`) first:
pymeshlab keeps UVs per face corner (wedge texture coordinates) and moves
positions only, so a welded input stays welded and both sides of a seam get
the very same new vertices.

pymeshlab appends the new vertices after the old ones. Per iteration the new
vertex of edge (a, b) is recognised from the output topology alone (it is the
only new vertex whose old neighbours are exactly a and b), which lets
per-position values such as curvature follow the refinement (linear
interpolation along the split edge) without relying on pymeshlab's vertex
attributes, which only its midpoint filter interpolates.

VCG stores texture coordinates as float32, so wedge UVs come back rounded to
float32 (about 6e-8 of the UV square: far below a texel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skinbake.errors import InputError, ParameterError, PipelineError, check_choice
from skinbake.geometry.subdivision import butterfly, loop, ls3_loop, midpoint
from skinbake.geometry.subdivision._scheme import SubdivisionScheme

#: Registered schemes by name.
SCHEMES: dict[str, SubdivisionScheme] = {
    m.SCHEME.name: m.SCHEME for m in (loop, ls3_loop, butterfly, midpoint)
}

#: Largest iteration count accepted (4 ** 6 = 4096 faces per input face).
MAX_ITERATIONS = 6


@dataclass(frozen=True)
class SubdividedMesh:
    """The refined mesh.

    positions_mm : (P', 3) float64; the first P rows are the input positions
        (moved by approximating schemes), the rest are edge vertices
    faces : (F * 4**N, 3) int64 into ``positions_mm``
    corner_uv : (F * 4**N, 3, 2) float64 or None, wedge UVs
    vertex_values : (P', K) float64 or None, per-position values carried along
    scheme : scheme name; iterations : N
    input_positions : P, input_faces : F
    """

    positions_mm: np.ndarray
    faces: np.ndarray
    corner_uv: np.ndarray | None
    vertex_values: np.ndarray | None
    scheme: str
    iterations: int
    input_positions: int
    input_faces: int


def unique_edges(faces: np.ndarray) -> np.ndarray:
    """(E, 2) int64 undirected edges of a triangle mesh, each once, ``[:, 0] < [:, 1]``."""
    f = np.asarray(faces, dtype=np.int64)
    if len(f) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    lo = e.min(axis=1)
    hi = e.max(axis=1)
    n = int(hi.max()) + 1
    key = np.sort(lo * n + hi)  # 1-D keys, sorted: much faster than np.unique(axis=0) or hashing
    key = key[np.concatenate([[True], key[1:] != key[:-1]])]
    return np.stack([key // n, key % n], axis=1)


def edge_parents(faces_out: np.ndarray, n_old: int, n_out: int) -> np.ndarray:
    """(n_out - n_old, 2) the old-vertex endpoints of the edge each new vertex split.

    In a 1-to-4 split every new vertex ``m`` of edge (a, b) is adjacent to a
    and b and otherwise only to new vertices. Raises :class:`PipelineError`
    when the output is not such a split.
    """
    f = np.asarray(faces_out, dtype=np.int64)
    a = f.reshape(-1)
    b = f[:, [1, 2, 0]].reshape(-1)  # directed face edges a -> b
    if np.any((a < n_old) & (b < n_old)):
        raise PipelineError("subdivision output keeps an edge between two input vertices: not a uniform 1-to-4 split")
    mixed = (a < n_old) != (b < n_old)
    old = np.where(a < n_old, a, b)[mixed]
    new = np.where(a < n_old, b, a)[mixed] - n_old
    n_new = n_out - n_old
    lo = np.full(n_new, np.iinfo(np.int64).max)
    hi = np.full(n_new, -1, dtype=np.int64)
    np.minimum.at(lo, new, old)
    np.maximum.at(hi, new, old)
    # every new vertex has exactly two distinct old neighbours: its edge's endpoints
    if np.any(hi < 0) or np.any(lo == hi) or np.any((old != lo[new]) & (old != hi[new])):
        raise PipelineError("subdivision output has a new vertex that is not on exactly one input edge")
    return np.stack([lo, hi], axis=1)


def _to_pymeshlab(positions_mm: np.ndarray, faces: np.ndarray, corner_uv: np.ndarray | None):
    from skinbake.geometry.meshlab import pymeshlab_module

    pymeshlab = pymeshlab_module()

    kwargs = {"vertex_matrix": np.ascontiguousarray(positions_mm, dtype=np.float64),
              "face_matrix": np.ascontiguousarray(faces, dtype=np.int32)}
    if corner_uv is not None:
        kwargs["w_tex_coords_matrix"] = np.ascontiguousarray(corner_uv.reshape(-1, 2), dtype=np.float64)
    return pymeshlab.Mesh(**kwargs)


def subdivide(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    *,
    scheme: str = "loop",
    iterations: int = 2,
    corner_uv: np.ndarray | None = None,
    vertex_values: np.ndarray | None = None,
) -> SubdividedMesh:
    """Subdivide a welded triangle mesh ``iterations`` times with ``scheme``.

    positions_mm : (P, 3) float64, welded (one row per distinct position)
    faces : (F, 3) int into ``positions_mm``
    scheme : a name in :data:`SCHEMES`
    iterations : 0..:data:`MAX_ITERATIONS` (0 returns the input unchanged)
    corner_uv : (F, 3, 2) wedge UVs, carried by pymeshlab
    vertex_values : (P,) or (P, K) per-position values, linearly interpolated
        along each split edge (curvature for the exported mesh)

    Raises :class:`ParameterError` for an unknown scheme or bad iteration
    count, :class:`InputError` when pymeshlab refuses the mesh (e.g. non-manifold).
    """
    check_choice("subdivision scheme", scheme, SCHEMES)
    sch = SCHEMES[scheme]
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) \
            or not 0 <= iterations <= MAX_ITERATIONS:
        raise ParameterError(f"subdivision iterations must be an integer 0..{MAX_ITERATIONS}; got {iterations!r}")
    pos = np.asarray(positions_mm, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ParameterError(f"positions_mm must have shape (P, 3); got {pos.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        raise ParameterError(f"faces must have shape (F, 3) with F > 0; got {f.shape}")
    uv = None if corner_uv is None else np.asarray(corner_uv, dtype=np.float64)
    if uv is not None and uv.shape != (len(f), 3, 2):
        raise ParameterError(f"corner_uv must have shape (F, 3, 2) = {(len(f), 3, 2)}; got {uv.shape}")
    vals = None
    if vertex_values is not None:
        vals = np.asarray(vertex_values, dtype=np.float64)
        vals = vals[:, None] if vals.ndim == 1 else vals
        if len(vals) != len(pos):
            raise ParameterError(f"vertex_values must have one row per position ({len(pos)}); got {len(vals)}")
    if iterations == 0:
        return SubdividedMesh(pos.copy(), f.copy(), None if uv is None else uv.copy(),
                              None if vals is None else vals.copy(), scheme, 0, len(pos), len(f))

    from skinbake.geometry.meshlab import pymeshlab_module

    pymeshlab = pymeshlab_module()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(_to_pymeshlab(pos, f, uv))
    filt = getattr(ms, sch.filter_name)
    n_v, n_f = len(pos), len(f)
    n_e = len(unique_edges(f))
    out_faces = f
    for it in range(iterations):
        try:
            filt(iterations=1, threshold=pymeshlab.PercentageValue(0), selected=False, **dict(sch.extra_params))
        except pymeshlab.PyMeshLabException as exc:
            detail = " ".join(str(exc).split())  # pymeshlab's message spans lines
            raise InputError(f"{scheme} subdivision refused the mesh (iteration {it + 1}): {detail}") from None
        m = ms.current_mesh()
        out_faces = np.asarray(m.face_matrix(), dtype=np.int64)
        n_v_out = m.vertex_number()
        if len(out_faces) != n_f * sch.face_factor or n_v_out != n_v + n_e:
            raise PipelineError(
                f"{scheme} subdivision iteration {it + 1}: got {n_v_out} vertices / {len(out_faces)} faces, "
                f"expected {n_v + n_e} / {n_f * sch.face_factor} (input {n_v} vertices, {n_e} edges, {n_f} faces)")
        if vals is not None:
            parents = edge_parents(out_faces, n_v, n_v_out)
            vals = np.concatenate([vals, 0.5 * (vals[parents[:, 0]] + vals[parents[:, 1]])])
        # Euler: each old edge becomes 2, each old face adds 3 interior edges.
        n_e = 2 * n_e + 3 * n_f
        n_v, n_f = n_v_out, len(out_faces)
    m = ms.current_mesh()
    out_pos = np.asarray(m.vertex_matrix(), dtype=np.float64)
    out_uv = None
    if uv is not None:
        if not m.has_wedge_tex_coord():
            raise PipelineError(f"{scheme} subdivision dropped the wedge UVs")
        out_uv = np.asarray(m.wedge_tex_coord_matrix(), dtype=np.float64).reshape(-1, 3, 2)
    return SubdividedMesh(out_pos, out_faces, out_uv, vals, scheme, int(iterations), len(pos), len(f))
