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
