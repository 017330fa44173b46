"""What a subdivision scheme declares (one module per scheme, one registry)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SubdivisionScheme:
    """A uniform triangle subdivision scheme run through pymeshlab.

    name : registry name (``"loop"``)
    filter_name : the pymeshlab filter (``meshing_surface_subdivision_loop``)
    face_factor : faces per input face after one iteration (4 for 1-to-4 splits)
    interpolating : True when the input vertices stay where they were
        (midpoint, butterfly); False for approximating schemes (Loop, LS3)
    reference : the publication the scheme comes from
    extra_params : constant keyword arguments for the filter
    """

    name: str
    filter_name: str
    face_factor: int
    interpolating: bool
    reference: str
    extra_params: tuple[tuple[str, object], ...] = ()

    def expected_faces(self, faces: int, iterations: int) -> int:
        """Face count after ``iterations``: ``faces * face_factor ** iterations``."""
        return int(faces) * self.face_factor ** int(iterations)
