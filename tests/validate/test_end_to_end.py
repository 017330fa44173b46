"""``skinbake bake`` then ``skinbake validate --output`` on the small sample character,
with the real passes (the Makefile and CI examples run exactly this)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from skinbake.cli import main

SAMPLE_B = Path(__file__).resolve().parents[2] / "sample_assets" / "sample_head_b"


def test_bake_then_validate(tmp_path, capsys):
    char, out = tmp_path / "sample_head_b", tmp_path / "build"
    shutil.copytree(SAMPLE_B, char)
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace("resolution = 512", "resolution = 128"))  # keep the test fast
    assert main(["bake", str(char), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["validate", str(char), "--output", str(out), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["issues"]["numErrors"] == 0 and report["info"]["complete"]
    assert any(c["name"].startswith("outputs.lut") for c in report["info"]["checks"])

    # an input edited after the bake: the passes that read it are out of date
    with open(char / "albedo.png", "ab") as fh:
        fh.write(b"\0")
    capsys.readouterr()
    assert main(["validate", str(char), "--output", str(out)]) == 1
    text = capsys.readouterr().out
    assert "SB-OUT-006" in text and "albedo" in text
