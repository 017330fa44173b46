"""The mesh container every geometry pass works on.

Positions are in **millimetres** (the loader applies ``mm_per_unit``). Vertices
are kept as stored: split wherever the file splits them (UV seams, normal
creases, stray duplicates), so per-vertex UVs are per-corner (wedge) UVs.
:meth:`SkinMesh.weld` gives the position-welded topology that curvature and
crack-free displacement need.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Welded:
    """Position-welded topology.

    positions_mm : (P, 3) float64, unique positions
    faces : (F, 3) int64 into ``positions_mm`` (same face order as the source)
    vertex_to_position : (V,) int64, source vertex -> welded position
    """

    positions_mm: np.ndarray
    faces: np.ndarray
    vertex_to_position: np.ndarray


@dataclass(frozen=True)
class SkinMesh:
    """A triangle mesh in millimetres with optional per-vertex (= per-wedge) UVs.

    positions_mm : (V, 3) float64
    faces : (F, 3) int64
    uv : (V, 2) float64 or None; v = 0 at the bottom of the texture
    normals : (V, 3) float64 or None, unit length where given
    uv_generated : True when UVs came from an automatic unwrap (xatlas)
    source : file the mesh came from (for messages)
    """

    positions_mm: np.ndarray
    faces: np.ndarray
    uv: np.ndarray | None = None
    normals: np.ndarray | None = None
    uv_generated: bool = False
    source: str = ""
    tangents: np.ndarray | None = None
    extras: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Faces must index the vertices (a face past the last one raised a bare IndexError deep in
        whatever used the mesh first)."""
        from skinbake.errors import ParameterError
        from skinbake.geometry.curvature._mesh import check_face_indices

        f = np.asarray(self.faces)
        if f.ndim != 2 or f.shape[1] != 3 or not (np.issubdtype(f.dtype, np.integer) or f.size == 0):
            raise ParameterError(f"{self.source or 'mesh'}: faces must be (F, 3) integers; got {f.dtype} {f.shape}")
        check_face_indices(f, len(np.asarray(self.positions_mm)), self.source or "mesh")

    @property
    def corner_uv(self) -> np.ndarray:
        """(F, 3, 2) UV of each face corner."""
        if self.uv is None:
            raise ValueError(f"{self.source or 'mesh'} has no UVs")
        return self.uv[self.faces]

    @property
    def corner_positions_mm(self) -> np.ndarray:
        """(F, 3, 3) position of each face corner in mm."""
        return self.positions_mm[self.faces]

    def weld(self, tol_mm: float = 1e-6) -> Welded:
        """Merge vertices whose positions lie within ``tol_mm`` of each other (UV seams, duplicates).

        The grouping is :func:`skinbake.geometry.seams.group_coincident` (a radius
        test, transitive), the same as the mesh_fix pass's weld, so curvature,
        thickness and the fixed mesh agree on which copies are one position
        (rounding to a grid would split copies on either side of a grid line).
        Welded positions are numbered in order of first appearance and each is
        the coordinate of its group's first source vertex, so a position shared
        by both sides of a seam is bit-identical afterwards. Faces keep the
        source order (none is dropped, even where two corners merge).
        """
        from skinbake.geometry.seams import group_coincident

        if len(self.positions_mm) == 0:
            return Welded(self.positions_mm.copy(), self.faces.copy(), np.zeros(0, dtype=np.int64))
        v2p = group_coincident(self.positions_mm, tol_mm)
        first = np.full(int(v2p.max()) + 1, len(v2p), dtype=np.int64)
        np.minimum.at(first, v2p, np.arange(len(v2p)))
        return Welded(positions_mm=self.positions_mm[first], faces=v2p[self.faces], vertex_to_position=v2p)

    @property
    def bounds_mm(self) -> np.ndarray:
        """(2, 3) min and max corner of the bounding box in mm."""
        return np.stack([self.positions_mm.min(axis=0), self.positions_mm.max(axis=0)])
