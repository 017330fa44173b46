"""Output-folder checks against bakes made by the real runner with small fake passes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from skinbake.pipeline.runner import bake
from skinbake.validate import validate_character
from . import fake_bake


def _bake(tmp_path: Path, fake: str = "", reg=None) -> tuple[Path, Path]:
    char = fake_bake.character(tmp_path, fake)
    out = tmp_path / "out"
    bake(char, out, registry=reg or fake_bake.registry(), echo=lambda line: None, progress=False)
    return char, out


def _codes(char: Path, out: Path, reg=None) -> set[str]:
    report = validate_character(char, out, registry=reg or fake_bake.registry())
    return {f.code for f in report.findings if f.severity < 2}


def _rewrite_manifest(out: Path, edit) -> None:
    m = json.loads((out / "manifest.json").read_text())
    edit(m)
    (out / "manifest.json").write_text(json.dumps(m))


def _entry(out: Path, name: str) -> dict:
    m = json.loads((out / "manifest.json").read_text())
    return next(o for o in m["outputs"] if o["name"] == name)


def test_fresh_bake_has_no_findings(tmp_path):
    char, out = _bake(tmp_path)
    report = validate_character(char, out, registry=fake_bake.registry())
    assert not report.errors and not report.warnings, [f.describe() for f in report.findings]
    assert not report.crashed
    assert any(c.name.startswith("outputs.lut") for c in report.checks)
    assert any(c.name.startswith("outputs.seams") for c in report.checks)
    assert any(c.name == "outputs.blur_weights" for c in report.checks)


def test_missing_folder_and_manifest(tmp_path):
    char = fake_bake.character(tmp_path)
    assert "SB-OUT-001" in _codes(char, tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    assert "SB-OUT-001" in _codes(char, tmp_path / "empty")
    (tmp_path / "afile").write_text("x")  # said "does not exist (not baked yet?)"
    report = validate_character(char, tmp_path / "afile")
    assert [f.message for f in report.by_code("SB-OUT-001")] == [f"output folder {tmp_path / 'afile'} is a file, "
                                                                 "not a folder"]


@pytest.mark.parametrize("edit", [
    lambda m: m.update(format="something-else"),
    lambda m: m.update(format_version=99),
    lambda m: m.pop("outputs"),
    lambda m: m["outputs"].append(3),
    lambda m: m["passes"].update(profile={"inputs": [1, 2]}),
])
def test_unsupported_manifest(tmp_path, edit):
    char, out = _bake(tmp_path)
    _rewrite_manifest(out, edit)
    assert "SB-OUT-002" in _codes(char, out)


def test_unreadable_manifest(tmp_path):
    char, out = _bake(tmp_path)
    (out / "manifest.json").write_text("{not json")
    assert "SB-OUT-002" in _codes(char, out)


@pytest.mark.parametrize("version, severity", [("9.0.0", 0), ("0.99.0", 0), ("0.1.99", 1)])
def test_incompatible_version(tmp_path, version, severity):
    char, out = _bake(tmp_path)
    _rewrite_manifest(out, lambda m: m.update(skinbake_version=version))
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-003")
    assert found and found[0].severity == severity


def test_missing_and_modified_outputs(tmp_path):
    char, out = _bake(tmp_path)
    (out / _entry(out, "profile")["path"]).unlink()
    img = out / _entry(out, "diffuse_blur_1")["path"]
    img.write_bytes(img.read_bytes() + b"\0")
    report = validate_character(char, out, registry=fake_bake.registry())
    missing, changed = report.by_code("SB-OUT-004"), report.by_code("SB-OUT-005")
    assert missing and missing[0].location.value == "profile"
    assert changed and changed[0].location.value == "diffuse_blur_1"


def test_stale_input(tmp_path):
    char, out = _bake(tmp_path)
    from skinbake.io.images import read_image, write_image

    a = read_image(char / "albedo.png", encoding="srgb")
    write_image(char / "albedo.png", a * 0.9, fmt="png8", encoding="srgb")
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-006")
    assert found and "albedo" in found[0].message


def test_changed_parameters_and_config(tmp_path):
    char, out = _bake(tmp_path, "weight_error = 0.0")
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace("weight_error = 0.0", "weight_error = 0.0\nlut_scale = 0.9"))
    codes = _codes(char, out)
    assert {"SB-OUT-006", "SB-OUT-007"} <= codes


def test_pass_version_changed(tmp_path):
    char, out = _bake(tmp_path)
    import dataclasses

    newer = dataclasses.replace(fake_bake.LUT, version=2)
    reg = fake_bake.registry(newer, fake_bake.PROFILE, fake_bake.BLUR, fake_bake.MESH, fake_bake.CURVATURE)
    assert "SB-OUT-009" in _codes(char, out, reg)


def test_incomplete_bake(tmp_path):
    char, out = _bake(tmp_path, reg=fake_bake.registry(fake_bake.PROFILE))
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-008")
    assert {"lut_curvature", "mesh_fix", "diffuse_blur"} <= {f.location.value.split(".")[-1] for f in found}


def test_wrong_character(tmp_path):
    char, out = _bake(tmp_path)
    _rewrite_manifest(out, lambda m: m.update(character="someone_else"))
    assert "SB-OUT-015" in _codes(char, out)


def test_leftovers_and_unlisted(tmp_path):
    char, out = _bake(tmp_path)
    from skinbake.io.atomic import TMP_PREFIX

    (out / "lut" / f"{TMP_PREFIX}x.exr").write_bytes(b"partial")
    (out / "notes.txt").write_text("hello")
    report = validate_character(char, out, registry=fake_bake.registry())
    assert report.by_code("SB-OUT-012") and report.by_code("SB-OUT-012")[0].severity == 1
    unlisted = report.by_code("SB-OUT-013")
    assert [(f.file, f.count) for f in unlisted] == [("notes.txt", 1)]


def test_the_reports_own_files_are_not_unlisted_but_a_stale_shader_is(tmp_path):
    # report.html, report_files/ and the shaders the report writes come from the manifest: a fresh
    # bake with its report must not read as "N files not listed"; an unknown file in shaders/ still does
    from skinbake.shaders.generate import LANGUAGES, SHIPPED

    char, out = _bake(tmp_path)
    (out / "report.html").write_text("<html></html>")
    (out / "report_files" / "fig").mkdir(parents=True)
    (out / "report_files" / "fig" / "a.png").write_bytes(b"png")
    (out / "shaders").mkdir()
    for name in [f"shader_constants.{lang}" for lang in LANGUAGES] + list(SHIPPED):
        (out / "shaders" / name).write_text("// generated")
    assert not validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-013")
    (out / "shaders" / "skin_v0.glsl").write_text("// an older version's file")
    unlisted = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-013")
    assert [(f.file, f.count) for f in unlisted] == [("shaders/skin_v0.glsl", 1)]


def _replace_output(out: Path, name: str, pixels: np.ndarray) -> None:
    """Overwrite an image output with arbitrary values (NaN allowed) and fix its manifest hash."""
    import OpenImageIO as oiio

    from skinbake.io.atomic import file_hash

    path = out / _entry(out, name)["path"]
    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], "float")
    o = oiio.ImageOutput.create(str(path))
    o.open(str(path), spec)
    o.write_image(np.ascontiguousarray(pixels, dtype=np.float32))
    o.close()
    h = file_hash(path)
    _rewrite_manifest(out, lambda m: [e.update(hash=h) for e in m["outputs"] if e["name"] == name])


def test_lut_non_finite(tmp_path):
    char, out = _bake(tmp_path)
    lut = np.full((8, 16, 3), 0.5, np.float32)
    lut[2, 3, 1] = np.nan
    _replace_output(out, "lut_curvature", lut)
    report = validate_character(char, out, registry=fake_bake.registry())
    f = report.by_code("SB-LUT-001")
    assert f and f[0].location.value == (3, 2) and f[0].location.channel == 1
    assert report.by_code("SB-OUT-011")


def test_lut_out_of_range(tmp_path):
    char, out = _bake(tmp_path, "lut_scale = 1.5")
    assert "SB-LUT-002" in _codes(char, out)


def test_lut_not_monotone(tmp_path):
    char, out = _bake(tmp_path, "lut_decreasing = true")
    codes = _codes(char, out)
    assert "SB-LUT-003" in codes and "SB-LUT-002" not in codes


def test_lut_axis_range(tmp_path):
    char, out = _bake(tmp_path, "lut_range = [1.0, 0.01]")
    assert "SB-LUT-004" in _codes(char, out)


def test_blur_weights_that_carry_the_albedo_are_flagged(tmp_path):
    """Weights multiplied by the profile's total reflectance (0.436 red: -56 %) are not a fit of the
    normalised profile; the 10 % a fit with the six published variances may miss is not flagged."""
    char, out = _bake(tmp_path, "weight_error = -0.564")
    assert "SB-BLR-001" in _codes(char, out)
    char, out = _bake(tmp_path / "b", "weight_error = -0.1")
    assert "SB-BLR-001" not in _codes(char, out)


def test_negative_blur_weight(tmp_path):
    char, out = _bake(tmp_path, "negative_weight = true")
    assert "SB-BLR-002" in _codes(char, out)


def test_blur_map_weight_mismatch(tmp_path):
    char, out = _bake(tmp_path, "blur_weight_error = 0.1")
    assert _codes(char, out) & {"SB-BLR-001", "SB-BLR-003"} == {"SB-BLR-003"}


def test_cracked_mesh(tmp_path):
    char, out = _bake(tmp_path, "crack_mm = 0.0005")
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-SEAM-001")
    assert found and found[0].count >= 1


def test_failed_verification_recorded(tmp_path):
    char, out = _bake(tmp_path)
    _rewrite_manifest(out, lambda m: [e.update(data={"verification": {"ok": False}}) for e in m["outputs"]
                                      if e["name"] == "mesh_obj"])
    assert "SB-SEAM-001" in _codes(char, out)


def test_unloadable_fixed_mesh(tmp_path):
    char, out = _bake(tmp_path)
    from skinbake.io.atomic import file_hash

    path = out / _entry(out, "mesh_obj")["path"]
    path.write_text("garbage\n")
    h = file_hash(path)
    _rewrite_manifest(out, lambda m: [e.update(hash=h) for e in m["outputs"] if e["name"] == "mesh_obj"])
    assert "SB-SEAM-002" in _codes(char, out)


def test_image_provenance_mismatch(tmp_path):
    char, out = _bake(tmp_path)
    from skinbake.io.atomic import file_hash
    from skinbake.io.images import read_image, write_image

    path = out / _entry(out, "diffuse_blur_1")["path"]
    pixels = read_image(path)
    write_image(path, pixels, fmt="exr-half", metadata={"output": "lut_curvature", "pass": "diffuse_blur"})
    h = file_hash(path)
    _rewrite_manifest(out, lambda m: [e.update(hash=h) for e in m["outputs"] if e["name"] == "diffuse_blur_1"])
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-016")
    assert found and "output = 'lut_curvature'" in found[0].message


def test_image_without_provenance_is_a_warning(tmp_path):
    char, out = _bake(tmp_path)
    _replace_output(out, "lut_curvature", np.full((8, 16, 3), 0.5, np.float32))  # no skinbake metadata
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-016")
    assert found and found[0].severity == 1


def test_lut_size_differs_from_record(tmp_path):
    char, out = _bake(tmp_path, "lut_size_recorded = [32, 8]")
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-LUT-004")
    assert found and "size [32, 8]" in found[0].message


def test_per_vertex_output_length(tmp_path):
    char, out = _bake(tmp_path, "extra_vertex_values = 3")
    assert "SB-OUT-017" in _codes(char, out)


def test_a_change_the_next_bake_would_rebake_is_stale(tmp_path):
    """validate compares each pass's recorded cache key with the one the next bake computes
    (runner.pass_keys): a change to [output] (or to a pass's settings, or to a pass it needs)
    leaves its parameters and inputs as they were, and validate passed such a folder."""
    char, out = _bake(tmp_path)
    assert "SB-OUT-006" not in _codes(char, out)
    toml = char / "skinbake.toml"
    text = toml.read_text()
    assert "[output]" in text
    toml.write_text(text.replace("[output]", "[output]\ncolor_format = \"png16\""))
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-006")
    assert found and all("the next bake rebakes it" in f.message for f in found)
    bake(char, out, registry=fake_bake.registry(), echo=lambda line: None, progress=False)
    assert "SB-OUT-006" not in _codes(char, out)


def _tamper(out: Path, name: str, data: bytes) -> None:
    """Replace output ``name``'s file by ``data`` and record its hash (the content checks' case)."""
    from skinbake.io.atomic import file_hash

    path = out / _entry(out, name)["path"]
    path.write_bytes(data)
    _rewrite_manifest(out, lambda m: next(o for o in m["outputs"] if o["name"] == name).update(hash=file_hash(path)))


def test_corrupt_array_and_json_outputs_are_findings_not_failures_to_run(tmp_path):
    """An empty .npy was "could not run" (SB-VAL-001, EOFError), a 2-D per-vertex array and a
    profile.json holding a list passed."""
    import io

    char, out = _bake(tmp_path)
    _tamper(out, "curvature_vertex", b"")
    found = validate_character(char, out, registry=fake_bake.registry())
    assert found.by_code("SB-OUT-010") and not found.by_code("SB-VAL-001")
    buf = io.BytesIO()
    np.save(buf, np.zeros((4, 2), np.float32))
    _tamper(out, "curvature_vertex", buf.getvalue())
    assert "SB-OUT-017" in _codes(char, out)
    _tamper(out, "profile", b"[1, 2]")
    found = validate_character(char, out, registry=fake_bake.registry()).by_code("SB-OUT-010")
    assert any("JSON list" in f.message for f in found)


def test_a_normal_map_output_must_decode_to_unit_normals(tmp_path):
    from skinbake.pipeline import effects as fx
    from skinbake.pipeline.pass_api import BakePass, Output

    def _normals(ctx):
        flat = np.zeros((8, 8, 3), np.float32)
        flat[..., :2], flat[..., 2] = 0.5, float(ctx.config.section("fake").lut_scale)
        ctx.write_image("detail_normals", flat)

    normals = BakePass("detail_normals", 1, "fake normals", _normals,
                       (Output("detail_normals", "normals/detail_normals", units="packed tangent-space normal "
                               "(n/2 + 1/2)"),), effects=frozenset({fx.DETAIL_NORMALS}))
    reg = fake_bake.registry(fake_bake.LUT, fake_bake.PROFILE, fake_bake.BLUR, fake_bake.MESH, fake_bake.CURVATURE,
                             normals)
    char, out = _bake(tmp_path, "lut_scale = 1.0", reg=reg)
    assert "SB-OUT-010" not in _codes(char, out, reg)
    path = out / _entry(out, "detail_normals")["path"]
    from skinbake.io.images import write_image

    half = np.full((8, 8, 3), 0.5, np.float32)  # decodes to (0, 0, 0)
    write_image(path, half, fmt="exr-half")
    _tamper(out, "detail_normals", path.read_bytes())
    found = validate_character(char, out, registry=reg).by_code("SB-OUT-010")
    assert found and "unit normal" in found[0].message
