"""The bundled sample characters and the real scanned head, through the validator."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from skinbake.pipeline.pass_api import Registry
from skinbake.validate import validate_character

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["sample_head", "sample_head_b"])
def test_sample_characters_are_clean(name):
    # Empty registry: the inputs alone (the plan, which needs the passes, is the pipeline tests' concern).
    report = validate_character(REPO / "sample_assets" / name, registry=Registry())
    found = [f for f in report.errors + report.warnings if f.check != "config.plan"]
    assert not found, [f.describe() for f in found]
    mesh = report.info["mesh"]
    assert mesh["boundary_edges"] == 0  # closed
    assert mesh["uv_charts"] >= 2  # real seams
    assert 200 <= max(mesh["extent_mm"]) <= 260  # head-sized


LPS_TOML = """\
[mesh]
path = "LeePerrySmith.glb"
mm_per_unit = {mm_per_unit}
flip_v = true
[textures.albedo]
path = "Map-COL.jpg"
[textures.normal]
path = "Infinite-Level_02_Tangent_SmoothUV.jpg"
[textures.displacement]
path = "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"
scale_mm = 2.0
[textures.specular]
path = "Map-SPEC.jpg"
[output]
resolution = 1024
[scene]
camera_distance_mm = 400
diffusion = "texture_space"
[[scene.lights]]
role = "key"
"""


@pytest.fixture(scope="module")
def lps_folder(lee_perry_smith, tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("lps")
    for f in ("LeePerrySmith.glb", "Map-COL.jpg", "Map-SPEC.jpg", "Infinite-Level_02_Tangent_SmoothUV.jpg",
              "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"):
        shutil.copy(lee_perry_smith / f, d / f)  # copies in a temporary folder only
    return d


def test_real_scan_known_defects(lps_folder):
    """The README of the asset lists its defects; the validator finds exactly those kinds."""
    (lps_folder / "skinbake.toml").write_text(LPS_TOML.format(mm_per_unit=50.35))
    report = validate_character(lps_folder, registry=Registry())
    codes = {f.code for f in report.findings if f.severity < 2}
    assert "SB-MSH-007" in codes  # collapsed inner-eye UVs
    assert "SB-MSH-005" in codes  # flipped eyeball triangles
    assert "SB-MSH-006" in codes  # mirrored shoulder charts
    assert "SB-TEX-017" in codes  # 8-bit displacement
    assert "SB-MSH-021" in codes  # a sheared layout: U and V meet below 60 degrees on a third of the UV area
    assert not codes & {"SB-MSH-015", "SB-TEX-013", "SB-TEX-008", "SB-TEX-009", "SB-TEX-010", "SB-MSH-011",
                        "SB-MSH-012"}, codes
    mirrored = report.by_code("SB-MSH-006")[0]
    assert mirrored.count == 2
    assert report.info["mesh"]["uv_charts"] == 11 and report.info["mesh"]["boundary_edges"] == 0


def test_real_scan_without_scale_is_caught(lps_folder):
    mesh_only = LPS_TOML.format(mm_per_unit=1.0).split("[textures.albedo]")[0] + "[scene]\n"
    (lps_folder / "skinbake.toml").write_text(mesh_only)
    report = validate_character(lps_folder, registry=Registry())
    assert report.by_code("SB-MSH-015")
