"""Shared test fixtures: paths to the real scanned head and pymeshlab's sample meshes."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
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
