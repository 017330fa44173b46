"""UV charts of a mesh: faces connected through edges that are continuous in UV.

Used by validate (chart counts, flips, overlaps) and by the texel passes that interpolate only
within a chart (:mod:`skinbake.texture.subgrid`).
"""

from __future__ import annotations

import numpy as np

from skinbake.geometry.orientation import directed_edges as _edges
from skinbake.geometry.unique_rows import unique_rows


def uv_charts(mesh, welded_v2p: np.ndarray) -> np.ndarray:
    """(F,) chart label (0 ..) of each face: the connected components of faces sharing an edge whose
    two corners have the same welded position (``welded_v2p``, per stored vertex) and the same UV on
    both faces; a face with a repeated corner joins none."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    faces = mesh.faces
    quant = np.round(mesh.uv * (1 << 24)).astype(np.int64)
    key = np.stack([welded_v2p, quant[:, 0], quant[:, 1]], axis=1)
    _, uvvert = unique_rows(key, return_inverse=True)
    uvvert = uvvert.reshape(-1)
    fu = uvvert[faces]
    edges = np.sort(_edges(fu), axis=1)
    face_of = np.tile(np.arange(len(faces)), 3)
    # a face with a repeated corner (a triangle strip's degenerate join) joins no charts: through
    # it, charts on either side became one, and the flip check then counted one of them as flipped
    proper = np.tile((fu[:, 0] != fu[:, 1]) & (fu[:, 1] != fu[:, 2]) & (fu[:, 2] != fu[:, 0]), 3)
    if not proper.all():
        edges, face_of = edges[proper], face_of[proper]
    _, einv = unique_rows(edges, return_inverse=True)
    einv = einv.reshape(-1)
    order = np.argsort(einv, kind="stable")
    e_sorted, f_sorted = einv[order], face_of[order]
    same = e_sorted[1:] == e_sorted[:-1]
    a, b = f_sorted[:-1][same], f_sorted[1:][same]
    n = len(faces)
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
    _, label = connected_components(g, directed=False)
    return label
