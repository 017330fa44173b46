"""The detail_normals and blurred_normals passes, end to end through the runner."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from skinbake.errors import ConfigError, InputError
from skinbake.io.images import read_image, write_image
from skinbake.normals.blend import blend_normals
from skinbake.normals.codec import pack_normals, unpack_normals
from skinbake.normals.compare import angular_error_rad, synthetic_pair
from skinbake.normals.tiling import tile_detail
from skinbake.pipeline.pass_api import BakePass, Output, Registry
from skinbake.pipeline.runner import bake

HALF_RAD = 2e-3  # direction error of a unit vector stored as half floats (10-bit mantissa)

QUAD_OBJ = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""


def _write_character(root: Path, *, normals_section: str = "", base_file: str = "base.png",
                     base_encoding: str = "linear", mask: bool = True, extra: str = "") -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "quad.obj").write_text(QUAD_OBJ)
    pair = synthetic_pair(64)
    if not (root / base_file).exists():
        write_image(root / base_file, pack_normals(pair.base), fmt="png16")
    detail = synthetic_pair(32).detail
    write_image(root / "pores.png", pack_normals(detail), fmt="png8")
    m = np.zeros((64, 64, 1), np.float32)
    m[:, :32] = 1.0
    write_image(root / "mask.png", m, fmt="png8")
    mask_line = 'mask = "mask.png"' if mask else ""
    (root / "skinbake.toml").write_text(f"""
[mesh]
path = "quad.obj"
mm_per_unit = 100.0

[textures.normal]
path = "{base_file}"
encoding = "{base_encoding}"

[textures.detail_normal]
path = "pores.png"
tiling = 2.0
strength = 0.8
{mask_line}

[scene]
effects = ["detail_normals"]

[output]
resolution = 64

{normals_section}
{extra}
""")
    return root


@pytest.fixture
def quiet():
    lines: list[str] = []
    return lines.append


def test_detail_normals_bake(tmp_path, quiet):
    char = _write_character(tmp_path / "char", normals_section='[normals]\nmethod = "rnm"\noutput_green = "directx"')
    res = bake(char, tmp_path / "out", echo=quiet)
    assert res.baked == ["detail_normals"] and res.warnings == []
    entries = {o["name"]: o for o in res.manifest["outputs"]}
    assert set(entries) == {"detail_normals", "normal_comparison", "normal_comparison_sheet"}
    e = entries["detail_normals"]
    assert e["data"]["method"] == "rnm" and e["data"]["green"] == "directx" and e["format"] == "exr-half"
    assert e["data"]["masked"] is True
    packed = read_image(tmp_path / "out" / e["path"])
    got = unpack_normals(packed, green="directx")
    # the same computation from the library, on the files as read back
    base = unpack_normals(read_image(char / "base.png"))
    detail = tile_detail(unpack_normals(read_image(char / "pores.png")), 2.0, (64, 64))
    mask = read_image(char / "mask.png")[..., 0]
    expect = blend_normals(base, detail, "rnm", strength=0.8, mask=mask)
    assert angular_error_rad(got, expect).max() < HALF_RAD
    assert angular_error_rad(got[:, 32:], base[:, 32:]).max() < HALF_RAD  # masked out: the base
    assert angular_error_rad(got[:, :32], base[:, :32]).max() > 0.05  # detail applied
    # the green convention: stored green is flipped relative to OpenGL
    gl = unpack_normals(packed, green="opengl")
    assert np.allclose(gl[..., 1], -got[..., 1], atol=1e-6)

    cmp = json.loads((tmp_path / "out" / entries["normal_comparison"]["path"]).read_text())
    by = {m["method"]: m for m in cmp["methods"]}
    assert len(by) == 7 and cmp["chosen_method"] == "rnm"
    assert by["partial_derivative"]["errors"]["height"]["max_deg"] < np.degrees(1e-5)
    assert by["rnm"]["errors"]["rotation"]["max_deg"] < np.degrees(1e-5)
    assert by["linear"]["flat_detail_shift_deg"]["max_deg"] > 1.0
    assert "exact for rnm" in cmp["truths"]["rotation"]["definition"]
    sheet = entries["normal_comparison_sheet"]
    assert sheet["format"] == "png8" and sheet["encoding"] == "srgb" and sheet["path"].endswith(".png")
    # a second bake is cached
    assert bake(char, tmp_path / "out", echo=quiet).cached == ["detail_normals"]


def test_detail_normals_without_comparison_and_in_png8(tmp_path, quiet):
    char = _write_character(tmp_path / "c", mask=False, normals_section='[normals]\nmethod = "whiteout"\n'
                            'comparison = false', extra="")
    toml = (char / "skinbake.toml").read_text().replace("resolution = 64", 'resolution = 64\ndata_format = "png8"')
    (char / "skinbake.toml").write_text(toml)
    res = bake(char, tmp_path / "out", echo=quiet)
    entries = {o["name"]: o for o in res.manifest["outputs"]}
    assert set(entries) == {"detail_normals"}
    p = read_image(tmp_path / "out" / entries["detail_normals"]["path"])
    n = (p * 2.0 - 1.0).astype(np.float64)
    # 8-bit storage of unit vectors: length within the published 0.0065 of 1
    assert np.abs(np.linalg.norm(n, axis=-1) - 1).max() < 0.0066


def test_two_channel_base_map(tmp_path, quiet):
    root = tmp_path / "c"
    root.mkdir()
    base = synthetic_pair(64).base
    write_image(root / "base_bc5.png", pack_normals(base)[..., :2], fmt="png16")
    char = _write_character(root, base_file="base_bc5.png")
    res = bake(char, tmp_path / "out", echo=quiet)
    e = {o["name"]: o for o in res.manifest["outputs"]}["normal_comparison"]
    cmp = json.loads((tmp_path / "out" / e["path"]).read_text())
    assert cmp["inputs"]["normal"]["two_channel"] is True
    assert cmp["inputs"]["normal"]["verdict"] == "ok"


def test_colour_photo_as_normal_map_is_an_error(tmp_path, quiet):
    root = tmp_path / "c"
    root.mkdir()
    rng = np.random.default_rng(0)
    photo = np.clip(np.array([0.55, 0.32, 0.22]) * (1 + 0.3 * rng.normal(size=(64, 64, 3))), 0, 1)
    write_image(root / "face.png", photo.astype(np.float32), fmt="png8", encoding="srgb")
    char = _write_character(root, base_file="face.png", base_encoding="srgb")
    with pytest.raises(InputError, match=r"textures\.normal \(face\.png\): does not look like a tangent-space") as info:
        bake(char, tmp_path / "out", echo=lambda s: None)
    # (checked before the first pass: the declared encoding is named in the error, not in a warning)
    assert "declared encoding = 'srgb'; normal maps store vectors and should be 'linear'" in str(info.value)
    assert not (tmp_path / "out" / "normals" / "detail_normals.exr").exists()


def test_unknown_method_is_a_config_error(tmp_path):
    char = _write_character(tmp_path / "c", normals_section='[normals]\nmethod = "reoriented"')
    with pytest.raises(ConfigError, match=r"normals.method.*valid: linear, overlay, partial_derivative"):
        bake(char, tmp_path / "out")


def test_real_scan_base_map(tmp_path, lee_perry_smith, quiet):
    root = tmp_path / "lps"
    root.mkdir()
    (root / "base.jpg").symlink_to(lee_perry_smith / "Infinite-Level_02_Tangent_SmoothUV.jpg")
    char = _write_character(root, base_file="base.jpg", mask=False)
    toml = (char / "skinbake.toml").read_text().replace("resolution = 64", "resolution = 256")
    (char / "skinbake.toml").write_text(toml)
    res = bake(char, tmp_path / "out", echo=quiet)
    assert res.warnings == []
    entries = {o["name"]: o for o in res.manifest["outputs"]}
    out = unpack_normals(read_image(tmp_path / "out" / entries["detail_normals"]["path"]))
    assert out.shape == (256, 256, 3) and np.isfinite(out).all()
    cmp = json.loads((tmp_path / "out" / entries["normal_comparison"]["path"]).read_text())
    by = {m["method"]: m for m in cmp["methods"]}
    assert by["rnm"]["errors"]["rotation"]["max_deg"] < np.degrees(1e-5)


# --- blurred normals ---------------------------------------------------------------------------

DEON_V = [0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41]
DEON_W = [[0.233, 0.455, 0.649], [0.100, 0.336, 0.344], [0.118, 0.198, 0.000],
          [0.113, 0.007, 0.007], [0.358, 0.004, 0.000], [0.078, 0.000, 0.000]]
TEXEL_MM = 0.5


def _fake_stretch(ctx) -> None:
    w, h = ctx.resolution()
    ctx.write_image("stretch", np.full((h, w, 2), TEXEL_MM, np.float32))
    mask = np.ones((h, w, 1), np.float32)
    mask[:, :4] = 0.0
    ctx.write_image("chart_mask", mask)


def _fake_profile(ctx) -> None:
    ctx.write_json("profile", {"model": "sum_of_gaussians", "variances_mm2": [[v] * 3 for v in DEON_V],
                               "weights_rgb": DEON_W})


def _registry() -> Registry:
    from skinbake.passes import blurred_normals, detail_normals

    reg = Registry()
    reg.register(BakePass("stretch", 1, "fake uniform stretch", _fake_stretch,
                          (Output("stretch", "stretch"), Output("chart_mask", "chart_mask"))))
    reg.register(BakePass("profile", 1, "fake d'Eon profile", _fake_profile,
                          (Output("profile", "profile.json", "json", encoding="none"),)))
    reg.register(detail_normals.PASS)
    reg.register(blurred_normals.PASS)
    return reg


def test_blurred_normals_bake(tmp_path, quiet):
    char = _write_character(tmp_path / "c", normals_section="[normals]\nblur_quality = \"reference\"")
    toml = (char / "skinbake.toml").read_text().replace('effects = ["detail_normals"]', 'effects = ["blurred_normals"]')
    (char / "skinbake.toml").write_text(toml)
    res = bake(char, tmp_path / "out", registry=_registry(), echo=quiet)
    assert res.baked == ["stretch", "profile", "blurred_normals"]
    entries = {o["name"]: o for o in res.manifest["outputs"]}
    base = unpack_normals(read_image(char / "base.png"))
    spread = {}
    for c in "rgb":
        e = entries[f"blurred_normals_{c}"]
        assert e["data"]["channel"] == c and e["data"]["green"] == "opengl"
        assert len(e["data"]["weights"]) == 6
        n = unpack_normals(read_image(tmp_path / "out" / e["path"]))
        assert np.isfinite(n).all()
        assert angular_error_rad(n[:, :4], base[:, :4]).max() < HALF_RAD  # outside the chart: unblurred
        spread[c] = float(np.std(n[:, 8:, 0]))
    assert entries["blurred_normals_r"]["data"]["variance_matched_sigma_mm"] > \
        entries["blurred_normals_b"]["data"]["variance_matched_sigma_mm"]
    assert spread["r"] < spread["g"] < spread["b"] < float(np.std(base[:, 8:, 0]))  # red is the smoothest


def test_blurred_normals_sheared_reads_the_mesh(tmp_path, quiet):
    """blur_quality = "sheared" bakes the three maps with the shear-aware blur: the mesh is one of the
    pass's inputs then (a mesh change rebakes it), and red is still the smoothest."""
    char = _write_character(tmp_path / "c", normals_section="[normals]\nblur_quality = \"sheared\"")
    toml = (char / "skinbake.toml").read_text().replace('effects = ["detail_normals"]', 'effects = ["blurred_normals"]')
    (char / "skinbake.toml").write_text(toml)
    res = bake(char, tmp_path / "out", registry=_registry(), echo=quiet)
    assert "blurred_normals" in res.baked
    entries = {o["name"]: o for o in res.manifest["outputs"]}
    base = unpack_normals(read_image(char / "base.png"))
    spread = {}
    for c in "rgb":
        n = unpack_normals(read_image(tmp_path / "out" / entries[f"blurred_normals_{c}"]["path"]))
        assert np.isfinite(n).all()
        assert angular_error_rad(n[:, :4], base[:, :4]).max() < HALF_RAD  # outside the chart: unblurred
        spread[c] = float(np.std(n[:, 8:, 0]))
    assert spread["r"] < spread["g"] < spread["b"] < float(np.std(base[:, 8:, 0]))
    from skinbake.passes import blurred_normals
    from skinbake.pipeline.config import load_config

    cfg = load_config(char)
    assert "mesh" in blurred_normals.PASS.input_keys(cfg)
    (char / "skinbake.toml").write_text(toml.replace('blur_quality = "sheared"', 'blur_quality = "reference"'))
    assert "mesh" not in blurred_normals.PASS.input_keys(load_config(char))
    (char / "quad.obj").write_text(QUAD_OBJ.replace("v 1 1 0", "v 1 1 0.01"))  # the mesh changes
    (char / "skinbake.toml").write_text(toml)
    assert "blurred_normals" in bake(char, tmp_path / "out", registry=_registry(), echo=quiet).baked


@pytest.mark.parametrize("effect", ["detail_normals", "blurred_normals"])
def test_small_base_normal_map_enlarged_fourfold_warns(tmp_path, quiet, effect):
    """A 16^2 base normal map baked at 64^2 (4x): the pass warns, naming the texture and the sizes."""
    root = tmp_path / "c"
    root.mkdir()
    write_image(root / "small.png", pack_normals(synthetic_pair(16).base), fmt="png16")
    char = _write_character(root, base_file="small.png")
    toml = (char / "skinbake.toml").read_text().replace('effects = ["detail_normals"]', f'effects = ["{effect}"]')
    (char / "skinbake.toml").write_text(toml)
    res = bake(char, tmp_path / "out", registry=_registry(), echo=quiet)
    assert [w["message"] for w in res.manifest["warnings"] if w["pass"] == effect] == [
        "textures.normal is 16x16 texels, enlarged 4x to the output's 64x64: the baked maps hold no detail "
        "finer than the source's texels"]
    assert not [w for w in res.manifest["warnings"] if "enlarged" in w["message"] and w["pass"] != effect]


def test_base_normal_map_at_the_output_size_does_not_warn(tmp_path, quiet):
    res = bake(_write_character(tmp_path / "c"), tmp_path / "out", registry=_registry(), echo=quiet)
    assert not [w for w in res.manifest["warnings"] if "enlarged" in w["message"]]


def test_a_detail_mask_outside_0_1_is_clamped_with_a_warning(tmp_path, quiet):
    """It was clipped silently (validate errors SB-TEX-007 on it)."""
    char = _write_character(tmp_path / "c")
    m = np.zeros((64, 64, 1), np.float32)
    m[:, :32] = 1.5
    m[0, 40] = -0.5
    write_image(char / "mask.exr", m, fmt="exr-float")
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace('mask = "mask.png"', 'mask = "mask.exr"'))
    res = bake(char, tmp_path / "out", echo=quiet)
    got = [w["message"] for w in res.manifest["warnings"] if "textures.detail_normal.mask" in w["message"]]
    assert len(got) == 1 and "2049 texel(s) outside [0, 1]" in got[0] and "clamped" in got[0], got


def test_a_tiling_whose_repeats_are_under_two_texels_bakes_with_a_warning_naming_the_key(tmp_path, quiet):
    """tiling = 1e9 at 64^2: one repeat is 6.4e-8 texels, the detail averages to its mean and the
    output is the base map; the bake said nothing (a helper's sweep). 32 repeats (2 texels) do not warn."""
    char = _write_character(tmp_path / "char")
    toml = char / "skinbake.toml"
    text = toml.read_text()
    assert "tiling = 2.0" in text
    toml.write_text(text.replace("tiling = 2.0", "tiling = 32.0"))
    assert not [w for w in bake(char, tmp_path / "o1", echo=quiet).warnings if "tiling" in w["message"]]
    toml.write_text(text.replace("tiling = 2.0", "tiling = 1e9"))
    res = bake(char, tmp_path / "o2", echo=quiet)
    got = [w["message"] for w in res.warnings if "textures.detail_normal.tiling = 1e+09" in w["message"]]
    assert len(got) == 1 and "6.4e-08 output texel(s)" in got[0], res.warnings
