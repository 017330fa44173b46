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
    assert main(["bake", str(char), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["validate", str(char), "--output", str(out), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["issues"]["numErrors"] == 0 and report["info"]["complete"]
    assert any(c["name"].startswith("outputs.lut") for c in report["info"]["checks"])

    # no pass of this scene reads the albedo: editing it leaves the bake up to date
    with open(char / "albedo.png", "ab") as fh:
        fh.write(b"\0")
    assert main(["validate", str(char), "--output", str(out)]) == 0
    # the mesh is read (curvature): editing it makes the output folder stale
    with open(char / "head.obj", "a") as fh:
        fh.write("# edited\n")
    capsys.readouterr()
    assert main(["validate", str(char), "--output", str(out)]) == 1
    assert "SB-OUT-006" in capsys.readouterr().out
