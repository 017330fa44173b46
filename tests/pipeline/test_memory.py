"""The memory check before a texture pass: the estimate, the limits it reads, and the bake refusing
to start a pass that will not fit (instead of the OOM killer part-way)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from skinbake.errors import PipelineError
from skinbake.pipeline import memory

REPO = Path(__file__).resolve().parents[2]


def test_the_estimate_is_the_base_plus_the_texels(tmp_path):
    assert memory.estimate_bytes(240, 4096, 4096) == memory.BASE_BYTES + 240 * 4096 * 4096
    with pytest.raises(PipelineError, match=r"pass 'p' at output.resolution 8192x4096 needs about 8.\d GiB") as info:
        memory.check_fits("p", 240, 8192, 4096, environ={}, available=4 << 30, resident=0)
    assert info.value.key == "output.resolution" and "SKINBAKE_MEMORY_CHECK=off" in str(info.value)
    memory.check_fits("p", 240, 8192, 4096, environ={}, available=9 << 30, resident=0)  # fits
    memory.check_fits("p", 240, 8192, 4096, environ={}, available=5 << 30, resident=4 << 30)  # held counts
    memory.check_fits("p", 240, 8192, 4096, environ={"SKINBAKE_MEMORY_CHECK": "off"}, available=1, resident=0)
    memory.check_fits("p", 0, 8192, 4096, environ={}, available=1, resident=0)  # not a texture pass


def test_available_memory_is_the_least_of_meminfo_and_the_cgroup(tmp_path):
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       32000000 kB\nMemAvailable:   20000000 kB\n")
    root = tmp_path / "cg"
    proc = tmp_path / "proc_cgroup"
    proc.write_text("0::/job\n")
    (root / "job").mkdir(parents=True)
    (root / "job" / "memory.max").write_text("max\n")
    (root / "job" / "memory.current").write_text("1000\n")
    assert memory.available_bytes(meminfo, root, proc) == 20000000 * 1024  # v2 without a limit
    (root / "job" / "memory.max").write_text(str(8 << 30))
    (root / "job" / "memory.current").write_text(str(3 << 30))
    assert memory.available_bytes(meminfo, root, proc) == 5 << 30  # the cgroup's room is less
    proc.write_text("4:memory:/farm/slot1\n0::/\n")  # v1
    (root / "memory" / "farm" / "slot1").mkdir(parents=True)
    (root / "memory" / "farm" / "slot1" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    (root / "memory" / "farm" / "slot1" / "memory.usage_in_bytes").write_text("0\n")
    assert memory.available_bytes(meminfo, root, proc) == 20000000 * 1024  # v1 "unlimited"
    (root / "memory" / "farm" / "slot1" / "memory.limit_in_bytes").write_text(str(6 << 30))
    (root / "memory" / "farm" / "slot1" / "memory.usage_in_bytes").write_text(str(1 << 30))
    assert memory.available_bytes(meminfo, root, proc) == 5 << 30
    assert memory.available_bytes(tmp_path / "none", tmp_path / "none", tmp_path / "none") is None


def test_a_bake_too_big_for_the_machine_fails_before_any_pass(tmp_path, monkeypatch):
    from skinbake.pipeline.runner import bake

    char = tmp_path / "char"
    shutil.copytree(REPO / "sample_assets" / "sample_head", char)
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace("resolution = 512", "resolution = 64"))
    monkeypatch.setattr(memory, "available_bytes", lambda *a, **k: 1 << 20)  # a machine with 1 MiB to spare
    monkeypatch.setattr(memory, "resident_bytes", lambda: 0)  # (a test worker may already hold more than the base)
    out = tmp_path / "out"
    # the plan's largest pass is named (diffuse_blur's 190 B per texel, not stretch's 35, which runs first)
    with pytest.raises(PipelineError, match=r"pass 'diffuse_blur' at output.resolution 64x64 needs about") as info:
        bake(char, out, only=["diffuse_blur"], echo=lambda s: None)
    assert info.value.key == "output.resolution"
    assert not any(out.rglob("*.exr")) and not (out / "manifest.json").exists()  # nothing baked
    monkeypatch.setenv("SKINBAKE_MEMORY_CHECK", "off")
    res = bake(char, out, only=["diffuse_blur"], echo=lambda s: None)
    assert "diffuse_blur" in res.baked and json.loads((out / "manifest.json").read_text())["outputs"]


def _sample_config(tmp_path, resolution: int, extra: str = ""):
    from skinbake.passes import default_registry
    from skinbake.pipeline.config import load_config

    char = tmp_path / f"char{len(list(tmp_path.iterdir()))}"
    shutil.copytree(REPO / "sample_assets" / "sample_head", char)
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace("resolution = 512", f"resolution = {resolution}") + extra)
    registry = default_registry()
    return char, load_config(char, registry), registry


def test_the_reference_blur_level_declares_its_larger_peak(tmp_path, monkeypatch):
    """diffuse_blur at quality "reference" peaks higher than the other levels (the scanned head at
    4096^2: 222 B per texel above the base, the default level 162, measured; blurred_normals likewise): the plan's estimate and
    the bake's check take the figure for the config's level, so a machine that fits the default bake
    refuses the reference one before any pass instead of meeting the OOM killer part-way."""
    from skinbake.passes import diffuse_blur
    from skinbake.pipeline.planner import make_plan
    from skinbake.pipeline.runner import bake

    _, cfg, registry = _sample_config(tmp_path, 4096)
    _, ref, _ = _sample_config(tmp_path, 4096, '\n[diffuse_blur]\nquality = "reference"\n')
    assert registry["diffuse_blur"].memory_per_texel(cfg) == 190
    assert registry["diffuse_blur"].memory_per_texel(ref) == diffuse_blur.REFERENCE_BYTES_PER_TEXEL > 240
    assert registry["stretch"].memory_per_texel(ref) == 35  # (a pass without a per-config figure)
    from skinbake.passes import blurred_normals

    _, nref, _ = _sample_config(tmp_path, 4096, '\n[normals]\nblur_quality = "reference"\n')
    assert registry["blurred_normals"].memory_per_texel(cfg) == 240
    assert registry["blurred_normals"].memory_per_texel(nref) == blurred_normals.REFERENCE_BYTES_PER_TEXEL > 240
    peak_default = memory.plan_peak(make_plan(cfg, registry).passes, cfg)
    peak_ref = memory.plan_peak(make_plan(ref, registry).passes, ref)
    assert peak_default == (memory.estimate_bytes(240, 4096, 4096), "blurred_normals")
    assert peak_ref == (memory.estimate_bytes(diffuse_blur.REFERENCE_BYTES_PER_TEXEL, 4096, 4096), "diffuse_blur")
    # the bake: room for 250 B per texel (above every default-level figure), not for the reference's
    char, _, _ = _sample_config(tmp_path, 64, '\n[diffuse_blur]\nquality = "reference"\n')
    monkeypatch.setattr(memory, "available_bytes", lambda *a, **k: memory.estimate_bytes(250, 64, 64))
    monkeypatch.setattr(memory, "resident_bytes", lambda: 0)
    out = tmp_path / "out"
    with pytest.raises(PipelineError, match=r"pass 'diffuse_blur' at output.resolution 64x64 needs about"):
        bake(char, out, only=["diffuse_blur"], echo=lambda s: None)
    assert not (out / "manifest.json").exists()
