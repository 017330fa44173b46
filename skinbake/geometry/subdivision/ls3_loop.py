"""LS3 Loop: Loop's topology with least-squares subdivision of point normals.

S. Boyé, G. Guennebaud, C. Schlick, "Least squares subdivision surfaces",
Computer Graphics Forum 29(7) (Pacific Graphics), 2010: each new vertex is
projected onto an algebraic sphere fitted (least squares) to the Loop
stencil's points and normals, which rounds the limit surface and removes
Loop's shrinkage. pymeshlab ``meshing_surface_subdivision_ls3_loop``.
"""

from __future__ import annotations

from skinbake.geometry.subdivision._scheme import SubdivisionScheme

SCHEME = SubdivisionScheme(
    name="ls3_loop",
    filter_name="meshing_surface_subdivision_ls3_loop",
    face_factor=4,
    interpolating=False,
    reference="Boyé, Guennebaud, Schlick 2010, Least squares subdivision surfaces, CGF 29(7)",
    extra_params=(("loopweight", 0),),
)
