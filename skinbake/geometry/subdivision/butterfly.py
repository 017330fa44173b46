"""Butterfly subdivision (interpolating).

N. Dyn, D. Levin, J. A. Gregory, "A butterfly subdivision scheme for surface
interpolation with tension control", ACM Transactions on Graphics 9(2),
1990: old vertices stay, each edge gets the 8-point stencil (1/2, 1/2, 2w,
2w, -w, -w, -w, -w) with w = 1/16. pymeshlab
``meshing_surface_subdivision_butterfly`` (VCG ``MidPointButterfly``).
"""

from __future__ import annotations

from skinbake.geometry.subdivision._scheme import SubdivisionScheme

SCHEME = SubdivisionScheme(
    name="butterfly",
    filter_name="meshing_surface_subdivision_butterfly",
    face_factor=4,
    interpolating=True,
    reference="Dyn, Levin, Gregory 1990, A butterfly subdivision scheme for surface interpolation "
              "with tension control, ACM TOG 9(2)",
)
