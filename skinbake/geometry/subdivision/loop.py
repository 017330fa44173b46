"""Loop subdivision.

C. Loop, "Smooth Subdivision Surfaces Based on Triangles", M.S. thesis,
University of Utah, 1987: every edge gets a new vertex (3/8, 3/8, 1/8, 1/8
stencil), every old vertex moves to ``(1 - n beta) v + beta sum(neighbours)``
with Warren's/Loop's ``beta``; boundaries follow the cubic B-spline rule.
Implemented by VCG's ``RefineOddEven`` with ``OddPointLoop``/``EvenPointLoop``
(pymeshlab ``meshing_surface_subdivision_loop``, ``loopweight=0`` = Loop's weights).
"""

from __future__ import annotations

from skinbake.geometry.subdivision._scheme import SubdivisionScheme

SCHEME = SubdivisionScheme(
    name="loop",
    filter_name="meshing_surface_subdivision_loop",
    face_factor=4,
    interpolating=False,
    reference="Loop 1987, Smooth Subdivision Surfaces Based on Triangles (M.S. thesis, Univ. of Utah)",
    extra_params=(("loopweight", 0),),
)
