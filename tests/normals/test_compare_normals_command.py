"""`skinbake compare-normals` and `skinbake bench normals --quick` (smoke runs)."""

from __future__ import annotations

import json

import pytest

from skinbake.cli import main
from skinbake.io.images import read_image, write_image
from skinbake.normals.codec import pack_normals
from skinbake.normals.compare import synthetic_pair


def test_synthetic(tmp_path, capsys):
    assert main(["compare-normals", "--size", "48", "--repeats", "1", "--crop", "24", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "synthetic height fields" in out and "rnm" in out and "exact for partial_derivative" in out
    report = json.loads((tmp_path / "normal_comparison.json").read_text())
    assert [m["method"] for m in report["methods"]][-1] == "rnm"
    sheet = read_image(tmp_path / "normal_comparison_sheet.png", encoding="srgb")
    assert sheet.shape[2] == 3


def test_character(tmp_path, capsys):
    root = tmp_path / "c"
    root.mkdir()
    (root / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    write_image(root / "n.png", pack_normals(synthetic_pair(32).base), fmt="png16")
    write_image(root / "d.png", pack_normals(synthetic_pair(16).detail), fmt="png8")
    (root / "skinbake.toml").write_text('[mesh]\npath = "m.obj"\nmm_per_unit = 10\n'
                                        '[textures.normal]\npath = "n.png"\n'
                                        '[textures.detail_normal]\npath = "d.png"\ntiling = 2\n'
                                        '[output]\nresolution = 32\n')
    assert main(["compare-normals", str(root), "--repeats", "1", "--crop", "16", "-o", str(tmp_path / "o")]) == 0
    assert "c's normal maps (32x32)" in capsys.readouterr().out
    report = json.loads((tmp_path / "o" / "normal_comparison.json").read_text())
    assert report["tiling"] == 2.0 and report["inputs"]["normal"]["verdict"] == "ok"
    # without a detail map: one clear line, exit 1
    (root / "skinbake.toml").write_text('[mesh]\npath = "m.obj"\nmm_per_unit = 10\n'
                                        '[textures.normal]\npath = "n.png"\n')
    assert main(["compare-normals", str(root), "-o", str(tmp_path / "o")]) == 1
    assert "needs textures.detail_normal" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--crop", "0"], "--crop: expected an integer 16..1024 texels, got 0"),  # was internal error: zero-size array
    (["--crop", "-5"], "--crop: expected an integer 16..1024 texels, got -5"),
    (["--crop", "4096"], "--crop: expected an integer 16..1024 texels, got 4096"),
    (["--repeats", "0"], "--repeats: expected an integer >= 1, got 0"),
    (["--size", "4"], "--size: expected an integer 8..8192 texels, got 4"),
])
def test_bad_options_fail_before_any_work(tmp_path, capsys, args, message):
    """Each numeric option is range-checked first (the sheet's crop as [normals] sheet_crop_px): one line,
    exit 1, no table, no output folder."""
    out = tmp_path / "cmp"
    assert main(["compare-normals", "--size", "16", "--repeats", "1", *args, "-o", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip() == f"skinbake: error: {message}" and captured.out == ""
    assert not out.exists()


def test_a_failure_leaves_no_partial_set_of_outputs(tmp_path, capsys, monkeypatch):
    """The JSON and the sheet are written only once both are computed, and replace the previous pair
    together: a failure rendering or writing the sheet leaves no new JSON beside an old (or no) sheet."""
    import skinbake.io.images
    import skinbake.normals.compare
    from skinbake.errors import OutputError

    out = tmp_path / "cmp"

    def fail(*args, **kwargs):
        raise OutputError("sheet: cannot render")

    monkeypatch.setattr(skinbake.normals.compare, "render_comparison_sheet", fail)
    assert main(["compare-normals", "--size", "16", "--repeats", "1", "--crop", "16", "-o", str(out)]) == 1
    assert sorted(p.name for p in out.iterdir()) == []
    monkeypatch.undo()
    assert main(["compare-normals", "--size", "16", "--repeats", "1", "--crop", "16", "-o", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert sorted(before) == ["normal_comparison.json", "normal_comparison_sheet.png"]
    monkeypatch.setattr(skinbake.io.images, "write_image", fail)
    assert main(["compare-normals", "--size", "24", "--repeats", "1", "--crop", "16", "-o", str(out)]) == 1
    assert "skinbake: error: sheet: cannot render" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the previous pair, untouched; no temporaries


def test_bench_quick(capsys):
    assert main(["bench", "normals", "--quick"]) == 0
    out = capsys.readouterr().out
    for name in ("linear", "overlay", "partial_derivative", "whiteout", "udn", "unity_basis", "rnm"):
        assert name in out
    assert "numpy ms/MP" in out
