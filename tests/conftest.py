"""Shared test fixtures: paths to the real scanned head and pymeshlab's sample meshes."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def parallelogram_obj(angle_deg: float, uv_lo: float, side_mm: float = 40.0) -> str:
    """OBJ text of a flat parallelogram (sides ``side_mm`` along x and at ``angle_deg`` from it, in
    z = 0) whose UVs are the square ``[uv_lo, 1 - uv_lo]^2``: U and V meet at ``angle_deg`` on the
    surface at every texel (two triangles)."""
    import math

    c, s = side_mm * math.cos(math.radians(angle_deg)), side_mm * math.sin(math.radians(angle_deg))
    hi = 1.0 - uv_lo
    return (f"v 0 0 0\nv {side_mm:g} 0 0\nv {side_mm + c:.9f} {s:.9f} 0\nv {c:.9f} {s:.9f} 0\n"
            f"vt {uv_lo:g} {uv_lo:g}\nvt {hi:g} {uv_lo:g}\nvt {hi:g} {hi:g}\nvt {uv_lo:g} {hi:g}\n"
            "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
SHARED_HEAD = REPO.parent / "shared" / "assets" / "lee_perry_smith"
SAMPLE_HEAD = REPO / "sample_assets" / "sample_head"


@pytest.fixture(scope="session")
def lee_perry_smith() -> Path:
    """The real scanned head folder; skips (with the reason) when it is absent."""
    if not (SHARED_HEAD / "LeePerrySmith.glb").is_file():
        pytest.skip(f"real-scan asset absent: {SHARED_HEAD} (shared/assets is not checked out here)")
    return SHARED_HEAD


@pytest.fixture(scope="session")
def bunny_obj() -> Path:
    import pymeshlab

    p = Path(pymeshlab.__file__).parent / "tests" / "sample_meshes" / "bunny10k_textured.obj"
    assert p.is_file(), f"pymeshlab sample mesh missing: {p}"
    return p
