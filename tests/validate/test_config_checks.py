"""validate's config checks (mirrors skinbake/validate/config_checks.py)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from skinbake.pipeline.pass_api import Registry
from skinbake.validate import validate_character

CORPUS = Path(__file__).parent / "corpus"


def test_a_symlink_inside_the_folder_is_allowed_as_the_bake_allows_it(tmp_path):
    """A texture linked from a shared library (``albedo.png -> /library/albedo.png``): the bake takes
    it (its rule is lexical), validate called it SB-CFG-006 "leaves the character folder"."""
    char = tmp_path / "char"
    shutil.copytree(CORPUS / "clean", char)
    library = tmp_path / "library"
    library.mkdir()
    (char / "albedo.png").rename(library / "albedo.png")
    os.symlink(library / "albedo.png", char / "albedo.png")
    report = validate_character(char, registry=Registry())
    assert not report.by_code("SB-CFG-006"), [f.describe() for f in report.findings]
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace('"albedo.png"', '"../library/albedo.png"'))
    found = validate_character(char, registry=Registry()).by_code("SB-CFG-006")
    assert [f.message for f in found] == ["path '../library/albedo.png' leaves the character folder"]


def test_the_plan_summary_estimates_the_peak_memory_and_warns_where_it_will_not_fit(tmp_path, monkeypatch):
    # SB-CFG-015 states the estimate of skinbake.pipeline.memory for the largest planned texture pass;
    # SB-CFG-017 warns where this machine has less available (the bake would refuse that pass)
    from skinbake.passes import default_registry
    from skinbake.pipeline import memory

    char = tmp_path / "char"
    shutil.copytree(CORPUS / "clean", char)
    registry = default_registry()
    monkeypatch.setattr(memory, "available_bytes", lambda *a, **k: 64 << 30)
    report = validate_character(char, registry=registry)
    (summary,) = report.by_code("SB-CFG-015")
    planned = [p for p in summary.message.split(": ", 1)[1].split(";")[0].split(", ")]
    largest = max((registry[n].memory_bytes_per_texel, n) for n in planned)
    assert largest[0] > 0 and f"({largest[1]} at " in summary.message
    assert "estimated peak memory" in summary.message and not report.by_code("SB-CFG-017")
    monkeypatch.setattr(memory, "available_bytes", lambda *a, **k: 1 << 20)
    (warn,) = validate_character(char, registry=registry).by_code("SB-CFG-017")
    assert warn.location.value == "output.resolution" and f"pass {largest[1]!r} at output.resolution" in warn.message
    assert "GiB of memory and this machine has 0.0 GiB available" in warn.message
