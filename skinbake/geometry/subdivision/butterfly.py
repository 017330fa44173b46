"""Butterfly subdivision (interpolating).

N. Dyn, D. Levin, J. A. Gregory, "A butterfly subdivision scheme for surface
interpolation with tension control", ACM Transactions on Graphics 9(2),
1990: old vertices stay, each interior edge (a, b) gets the 8-point stencil
``(a + b) / 2 + (c + d) / 8 - (sum of the 4 wing vertices) / 16`` (tension
w = 1/16), a boundary edge the 4-point rule ``9/16 (a + b) - 1/16 (a' + b')``.
pymeshlab ``meshing_surface_subdivision_butterfly`` runs VCG's
``MidPointButterfly``, whose comment cites Zorin and Schröder's SIGGRAPH 2000
course notes but which applies this 8-point stencil at every edge, without
the modified scheme's extraordinary-vertex rules (checked by brute force in
tests/geometry/test_subdivision.py).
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
