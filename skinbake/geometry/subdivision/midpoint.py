"""Midpoint (linear 1-to-4) subdivision: the surface does not change shape.

Each edge gets its midpoint and each triangle is split into four; the
piecewise-linear surface is reproduced exactly, so only displacement adds
detail (the split step shared by Loop 1987 and every primal triangle scheme).
pymeshlab ``meshing_surface_subdivision_midpoint``.
"""

from __future__ import annotations

from skinbake.geometry.subdivision._scheme import SubdivisionScheme

SCHEME = SubdivisionScheme(
    name="midpoint",
    filter_name="meshing_surface_subdivision_midpoint",
    face_factor=4,
    interpolating=True,
    reference="linear 1-to-4 triangle split (the refinement step of Loop 1987)",
)
