"""End to end with the real runner: bake, report, preview and shaders on the bundled sample head
(small and fast: 128 texels, without the mesh fix) and, when present, on the real scanned head."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from skinbake.pipeline.runner import bake
from skinbake.preview.assets import load_preview_assets
from skinbake.preview.camera import frame_mesh
from skinbake.preview.render import render_preview
from skinbake.report import build_report
from skinbake.shading.skin_model import Light
from tests.conftest import SAMPLE_HEAD
from .test_report import _parse

PREVIEW_PASSES = ["lut_curvature", "lut_penumbra", "curvature", "curvature_map", "thickness", "diffuse_blur", "blurred_normals",
                  "detail_normals"]


def _small_character(folder: Path, source: Path, files, toml: str) -> Path:
    folder.mkdir(parents=True)
    for name in files:
        os.symlink(source / name, folder / name)
    (folder / "skinbake.toml").write_text(toml)
    return folder


@pytest.fixture(scope="module")
def sample_bake(tmp_path_factory):
    root = tmp_path_factory.mktemp("e2e")
    toml = (SAMPLE_HEAD / "skinbake.toml").read_text().replace("resolution = 512", "resolution = 128")
    assert "resolution = 128" in toml
    toml += "\n[normals]\ncomparison_max_px = 64\nsheet_crop_px = 32\n"  # keep the comparison small and fast
    files = [p.name for p in SAMPLE_HEAD.iterdir() if p.name != "skinbake.toml"]
    char = _small_character(root / "sample_head", SAMPLE_HEAD, files, toml)
    out = root / "out"
    bake(char, out, only=PREVIEW_PASSES, echo=lambda s: None, progress=False)
    return out


def test_report_on_a_real_bake(sample_bake):
    path = build_report(sample_bake, render_preview=True)
    page = _parse(path)
    manifest = json.loads((sample_bake / "manifest.json").read_text())
    assert {p for p in manifest["passes"]} >= set(PREVIEW_PASSES)
    for out in manifest["outputs"]:
        assert f"out-{out['name']}" in page.ids, out["name"]
    for src in page.imgs:
        assert (sample_bake / src).is_file(), src
    text = " ".join(page.text)
    assert "failed" not in text and "could not be drawn" not in text, text[:2000]
    assert "report_files/preview.png" in page.imgs


def test_preview_uses_every_baked_asset(sample_bake):
    assets = load_preview_assets(sample_bake)
    for name in ("lut", "mapping", "diffuse_blurs", "diffuse_weights", "detail_normal", "blurred_normals",
                 "curvature_map", "thickness_map", "specular_mask", "albedo", "base_normal"):
        assert getattr(assets, name) is not None, name
    r = render_preview(assets, [Light((0.5, 0.4, 0.75)), Light((-0.2, 0.3, -0.93))], size=(96, 96))
    assert np.isfinite(r.skin).all() and np.isfinite(r.lambert).all()
    assert np.abs(r.skin - r.lambert)[r.mask].mean() > 1e-3


def test_generated_shaders_compile_against_a_real_manifest(sample_bake, tmp_path):
    from skinbake.shaders.generate import write_shader_files

    write_shader_files(sample_bake)
    exe = shutil.which("glslangValidator")
    assert exe, "glslangValidator not found: install the Debian package glslang-tools"
    for args in (["skin_example.frag"], ["-D", "-e", "main", "-S", "frag", "skin_example.hlsl"]):
        r = subprocess.run([exe, "-V", "-o", str(tmp_path / "x.spv"), *args], cwd=sample_bake / "shaders",
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stdout + r.stderr


LPS_TOML = """
name = "lee_perry_smith"
[mesh]
path = "LeePerrySmith.glb"
mm_per_unit = 50.35
flip_v = true  # the scan's textures are painted for the other V origin (tests/io/test_meshes.py)
[textures.albedo]
path = "Map-COL.jpg"
encoding = "srgb"
[output]
resolution = 128
[scene]
effects = ["preintegrated_skin", "translucency"]
"""


def test_real_head_thin_parts_glow_under_a_back_light(tmp_path, lee_perry_smith):
    char = _small_character(tmp_path / "lps", lee_perry_smith, ["LeePerrySmith.glb", "Map-COL.jpg"], LPS_TOML)
    out = tmp_path / "out"
    bake(char, out, echo=lambda s: None, progress=False)
    assets = load_preview_assets(out)
    assert assets.thickness_map is not None and assets.lut is not None
    cam = frame_mesh(assets.mesh.positions_mm, view_direction=(1.0, 0.1, 0.3), zoom=1.6,
                     target_mm=(0.0, 50.0, 0.0))  # side view of the head: ear, cheek, nose
    r = render_preview(assets, [Light((-0.4, 0.1, -1.0), (2.0, 2.0, 2.0))], size=(128, 128), camera=cam)
    assert np.isfinite(r.skin).all()
    d = r.surface.thickness_mm
    trans = r.terms.translucency.sum(axis=1)
    thin, thick = d < 6.0, d > 25.0
    assert thin.sum() > 20 and thick.sum() > 20
    assert trans[thin].mean() > 5 * trans[thick].mean()
    # and the light that comes through is red (skin's red travels farthest)
    rgb = r.terms.translucency[thin].sum(axis=0)
    assert rgb[0] > rgb[1] > rgb[2]
