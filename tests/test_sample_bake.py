"""End to end: the bundled sample character and the real scanned head bake completely."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skinbake.io.images import read_image
from skinbake.passes import default_registry
from skinbake.pipeline.config import load_config
from skinbake.pipeline.runner import bake
from tests.conftest import SAMPLE_HEAD


@pytest.fixture(scope="module")
def sample_bake(tmp_path_factory):
    out = tmp_path_factory.mktemp("sample") / "sample_head"
    r = subprocess.run([sys.executable, "-m", "skinbake", "bake", str(SAMPLE_HEAD), "-o", str(out), "--json"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return out, json.loads(r.stdout)


def _check_outputs(out: Path, manifest: dict) -> None:
    for entry in manifest["outputs"]:
        path = out / entry["path"]
        assert path.is_file(), entry
        assert entry["encoding"] in ("linear", "srgb", "none")
        if entry["kind"] == "image":
            img = read_image(path, encoding="srgb" if entry["encoding"] == "srgb" else "linear")
            assert np.isfinite(img).all(), entry["name"]
            assert img.shape[:2] == (entry["height"], entry["width"])


def test_sample_bake_runs_every_registered_pass(sample_bake):
    out, summary = sample_bake
    registry = default_registry()
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["passes"]) == {p.name for p in registry}, "the sample scene calls for every pass"
    config = load_config(SAMPLE_HEAD, registry)
    declared = {o.name for p in registry for o in p.outputs_for(config)}
    assert {o["name"] for o in manifest["outputs"]} == declared
    _check_outputs(out, manifest)
    assert summary["cached"] == []


def test_sample_noop_rebake_touches_nothing(sample_bake):
    out, _ = sample_bake
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    r = subprocess.run([sys.executable, "-m", "skinbake", "bake", str(SAMPLE_HEAD), "-o", str(out), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["baked"] == []
    after = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    assert after == before


def _real_scan_character(folder: Path, head: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("LeePerrySmith.glb", "Map-COL.jpg", "Map-SPEC.jpg", "Infinite-Level_02_Tangent_SmoothUV.jpg",
                 "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"):
        os.symlink(head / name, folder / name)
    (folder / "skinbake.toml").write_text(
        """
name = "lee_perry_smith"
[mesh]
path = "LeePerrySmith.glb"
mm_per_unit = 50.35
flip_v = true  # the scan's textures are painted for the other V origin (tests/io/test_meshes.py)
[textures.albedo]
path = "Map-COL.jpg"
encoding = "srgb"
[textures.normal]
path = "Infinite-Level_02_Tangent_SmoothUV.jpg"
green = "opengl"
[textures.detail_normal]
path = "Infinite-Level_02_Tangent_SmoothUV.jpg"
tiling = 4.0
strength = 0.5
[textures.displacement]
path = "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"
scale_mm = 1.5
[textures.specular]
path = "Map-SPEC.jpg"
[output]
resolution = 256
[scene]
effects = ["preintegrated_skin", "soft_shadows", "texture_space_diffusion", "blurred_normals",
           "detail_normals", "translucency", "displacement"]
"""
    )
    return folder


def test_real_scan_bakes_completely(tmp_path, lee_perry_smith):
    char = _real_scan_character(tmp_path / "lps", lee_perry_smith)
    out = tmp_path / "out"
    res = bake(char, out, echo=lambda s: None, progress=False)
    registry = default_registry()
    assert set(res.manifest["passes"]) == {p.name for p in registry}
    _check_outputs(out, res.manifest)
