"""The input-texture checks report what the bake does with the same texture (skinbake.validate.texture_checks).

Each case is the clean corpus character (make_corpus.write_clean) with one texture
changed. The bake-side cases bake it with the passes that read the textures
cheaply (profile, stretch, diffuse_blur: the albedo or irradiance; blurred_normals:
the base normal map, through the same read_normal_map as detail_normals).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from skinbake.errors import SkinbakeError
from skinbake.normals.codec import EMPTY_BLUE, PACKED_CHANNELS
from skinbake.passes.diffuse_blur import GREY_CHANNELS
from skinbake.pipeline.pass_api import Registry
from skinbake.pipeline.runner import bake
from skinbake.validate import Severity, validate_character
from skinbake.validate.texture_checks import ROLES

from . import make_corpus as corpus

CORPUS = Path(__file__).resolve().parent / "corpus"
SIZE = corpus.SIZE


def _registry() -> Registry:
    reg = Registry()
    for name in ("profile", "stretch", "diffuse_blur", "blurred_normals"):
        reg.register(importlib.import_module(f"skinbake.passes.{name}").PASS)
    return reg


def _character(tmp_path: Path, edit: Callable[[Path], None] | None = None, **toml) -> Path:
    d = tmp_path / "c"
    corpus.write_clean(d, **toml)
    if edit is not None:
        edit(d)
    return d


def _rename(d: Path, old: str, new: str) -> None:
    """Point the config at ``new`` instead of ``old`` (the file ``old`` is removed)."""
    (d / old).unlink()
    text = (d / "skinbake.toml").read_text()
    assert f'path = "{old}"' in text
    (d / "skinbake.toml").write_text(text.replace(f'path = "{old}"', f'path = "{new}"'))


def _findings(char: Path, file: str) -> list[tuple[str, str]]:
    """(code, message) of every finding on ``file``; the validation must have run every check."""
    report = validate_character(char, registry=Registry())
    assert not report.crashed, [f.describe() for f in report.by_code("SB-VAL-001")]
    return [(f.code, f.message) for f in report.findings if f.file == file]


def _bake_warnings(char: Path, out: Path) -> list[str]:
    res = bake(char, out, registry=_registry(), echo=lambda line: None, progress=False)
    assert "diffuse_blur" in res.baked and "blurred_normals" in res.baked
    return [w["message"] for w in res.manifest["warnings"]]


# ------------------------------------------------------------ inputs the bake takes


def _grey_albedo(channels: int) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        grey = corpus.albedo_linear(SIZE)[..., :1]
        img = grey if channels == 1 else np.concatenate([grey, np.ones_like(grey)], axis=2)
        corpus.write_image(d / "albedo.png", img, fmt="png8", encoding="srgb")
    return edit


def _albedo_exr_5_channels(d: Path) -> None:
    a = corpus.albedo_linear(SIZE)
    corpus._write_raw_exr(d / "albedo.exr", np.concatenate([a, np.full_like(a[..., :2], 0.25)], axis=2))
    _rename(d, "albedo.png", "albedo.exr")
    toml = d / "skinbake.toml"  # (a float file holds linear values)
    toml.write_text(toml.read_text().replace('path = "albedo.exr"\nencoding = "srgb"',
                                             'path = "albedo.exr"\nencoding = "linear"'))


def _normal_rg(d: Path) -> None:
    corpus.write_image(d / "normal.png", corpus.normal_map(SIZE)[..., :2], fmt="png8")


def _normal_blue(value: float) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        n = corpus.normal_map(SIZE)
        n[..., 2] = value
        corpus.write_image(d / "normal.png", n, fmt="png8")
    return edit


def _hdr_irradiance(d: Path) -> None:
    irr = 3.0 + corpus.albedo_linear(SIZE)  # linear light, 3.3 .. 3.7: HDR, not a reflectance
    corpus._write_raw_exr(d / "irradiance.exr", irr)
    (d / "skinbake.toml").write_text((d / "skinbake.toml").read_text()
                                     + '\n[textures.irradiance]\npath = "irradiance.exr"\n')


def _tiny(name: str, width: int, height: int) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        corpus.write_image(d / name, corpus.normal_map(SIZE)[:height, :width], fmt="png8")
    return edit


TAKEN = {
    # name: (edit, the file, the findings validate gives on it)
    "albedo_grey": (_grey_albedo(1), "albedo.png", set()),
    "albedo_grey_alpha": (_grey_albedo(2), "albedo.png", set()),
    "albedo_exr_5_channels": (_albedo_exr_5_channels, "albedo.exr", set()),
    "normal_rg_bc5": (_normal_rg, "normal.png", set()),
    "normal_blue_empty": (_normal_blue(0.0), "normal.png", set()),
    "normal_blue_one_8bit_step": (_normal_blue(EMPTY_BLUE), "normal.png", set()),
    "irradiance_hdr": (_hdr_irradiance, "irradiance.exr", set()),
    # 1 texel: constant by construction; both enlarged 32x to the 32 x 32 output, as the bake warns
    "normal_1x1": (_tiny("normal.png", 1, 1), "normal.png", {"SB-TEX-004", "SB-TEX-016", "SB-TEX-019"}),
    "normal_2x1": (_tiny("normal.png", 2, 1), "normal.png", {"SB-TEX-004", "SB-TEX-019"}),
}


@pytest.mark.parametrize("case", TAKEN, ids=list(TAKEN))
def test_an_input_the_bake_takes_is_no_error(tmp_path, case):
    """Validate gives no error (and no crash, SB-VAL-001) on a texture the bake reads, and its
    enlargement findings are the bake's own warnings, word for word."""
    edit, file, expected = TAKEN[case]
    char = _character(tmp_path, edit)
    found = _findings(char, file)
    assert {code for code, _ in found} == expected, found
    warnings = _bake_warnings(char, tmp_path / "out")
    enlarged = sorted({w for w in warnings if " enlarged " in w})
    assert sorted(m for code, m in found if code == "SB-TEX-019") == enlarged


@pytest.mark.parametrize("width, height", [(1, 1), (2, 1), (1, 2), (2, 2)])
def test_a_tiny_tiling_detail_map_is_only_small(tmp_path, width, height):
    """np.gradient needs 2 texels a side: the green-convention test has no interior texel there
    (it raised ValueError: SB-VAL-001); the tiling test has no neighbours on a 1-texel side.
    The detail map is tiled, not enlarged: no SB-TEX-019."""
    found = _findings(_character(tmp_path, _tiny("detail_normal.png", width, height)), "detail_normal.png")
    assert {code for code, _ in found} - {"SB-TEX-016"} == {"SB-TEX-004"}, found


def test_the_roles_take_the_passes_channel_counts():
    """The ROLES table is derived from the constants the passes use (not a second copy)."""
    for nc in range(1, 9):
        assert ROLES["normal"].accepts(nc) == ROLES["detail_normal"].accepts(nc) == (nc in PACKED_CHANNELS)
        assert ROLES["albedo"].accepts(nc) == ROLES["irradiance"].accepts(nc) == (nc >= min(GREY_CHANNELS))
        assert ROLES["displacement"].accepts(nc) and ROLES["detail_normal.mask"].accepts(nc)


# ------------------------------------------------------------ inputs the bake refuses


def _normal_channels(channels: int) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        n = corpus.normal_map(SIZE)
        corpus._write_raw_exr(d / "normal.exr", np.concatenate([n, np.ones_like(n)], axis=2)[..., :channels])
        _rename(d, "normal.png", "normal.exr")
    return edit


@pytest.mark.parametrize("channels", [1, 5])
def test_a_normal_map_of_other_than_2_to_4_channels_is_refused_by_both(tmp_path, channels):
    char = _character(tmp_path, _normal_channels(channels))
    assert _findings(char, "normal.exr") == [
        ("SB-TEX-002", f"normal has {channels} channel(s); expected 2 to 4")]
    with pytest.raises(SkinbakeError, match=f"a normal map needs 2-4 channels; this image has {channels}"):
        _bake_warnings(char, tmp_path / "out")


@pytest.mark.parametrize("value, code", [(-0.5, "SB-TEX-007"), (np.nan, "SB-TEX-006")])
def test_negative_or_non_finite_irradiance_is_still_a_finding(tmp_path, value, code):
    def edit(d: Path) -> None:
        _hdr_irradiance(d)
        irr = 3.0 + corpus.albedo_linear(SIZE)
        irr[16, 8, 1] = value  # inside the front chart
        corpus._write_raw_exr(d / "irradiance.exr", irr)

    found = _findings(_character(tmp_path, edit), "irradiance.exr")
    assert [c for c, _ in found] == [code], found
    if code == "SB-TEX-007":
        assert found[0][1] == "irradiance has 1 texel(s) below 0.0 (first: -0.5)"


def test_an_albedo_above_one_is_still_out_of_range(tmp_path):
    found = _findings(CORPUS / "tex_albedo_above_one", "albedo.exr")
    assert [c for c, _ in found] == ["SB-TEX-007"]
    assert found[0][1].startswith("albedo has 16 texel(s) outside [0.0, 1.0]")


def test_a_normal_map_with_blue_above_one_8bit_step_is_not_two_channel(tmp_path):
    """The empty-blue rule is the codec's EMPTY_BLUE: two 8-bit steps of blue is a stored z near -1."""
    found = _findings(_character(tmp_path, _normal_blue(2 / 255)), "normal.png")
    assert {c for c, _ in found} & {"SB-TEX-010", "SB-TEX-012"}, found


# ------------------------------------------------------------ enlargement


@pytest.mark.parametrize("resolution, irradiance, expected", [
    ("64", False, {"albedo.png"}),  # 16 -> 64 (4x); the 32 x 32 maps are 2x: not reported
    ("[64, 32]", False, {"albedo.png"}),  # 4x along u only
    ("96", False, {"albedo.png", "normal.png"}),  # the normal map 3x; the detail map is tiled, not enlarged
    ("32", False, set()),
    ("64", True, {"irradiance.exr"}),  # the blur takes the irradiance: the albedo is not resampled
])
def test_enlargement_is_reported_for_the_textures_the_bake_enlarges(tmp_path, resolution, irradiance, expected):
    def edit(d: Path) -> None:
        corpus.write_image(d / "albedo.png", corpus.albedo_linear(16), fmt="png8", encoding="srgb")
        if irradiance:
            _hdr_irradiance(d)
            corpus._write_raw_exr(d / "irradiance.exr", 3.0 + corpus.albedo_linear(16))

    char = _character(tmp_path, edit, resolution=resolution)
    report = validate_character(char, registry=Registry())
    found = report.by_code("SB-TEX-019")
    assert {f.file for f in found} == expected
    assert all(f.severity == Severity.WARNING for f in found)
    assert sorted(f.message for f in found) == sorted({w for w in _bake_warnings(char, tmp_path / "out")
                                                       if " enlarged " in w})


# ------------------------------------------------------------ messages


def test_a_decode_error_says_cannot_decode_once():
    (code, message), = _findings(CORPUS / "tex_truncated", "normal.png")
    assert code == "SB-TEX-001"
    assert message.startswith("cannot decode normal: ") and message.count("cannot decode") == 1, message


def test_an_open_error_says_cannot_open_once():
    (code, message), = _findings(CORPUS / "tex_corrupt", "albedo.png")
    assert code == "SB-TEX-001"
    assert message.startswith("albedo: cannot open as an image (") and message.count("cannot open") == 1, message


def _normal_pixels(pixels_of: Callable[[np.ndarray], np.ndarray]) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        corpus._write_raw_exr(d / "normal.exr", pixels_of(corpus.normal_map(SIZE)))
        _rename(d, "normal.png", "normal.exr")
    return edit


@pytest.mark.parametrize("name, pixels_of", [
    ("into the surface", lambda n: np.concatenate([n[..., :2], 1.0 - n[..., 2:3]], axis=2)),
    ("tilted 80 deg", lambda n: np.broadcast_to(
        np.array([np.sin(np.radians(80)), 0.0, np.cos(np.radians(80))]) * 0.5 + 0.5, n.shape).astype(np.float32)),
])
def test_a_normal_map_the_bake_refuses_is_an_error_in_validate_too(tmp_path, name, pixels_of):
    """validate exited 0 (a warning, SB-TEX-012, or none) on maps the bake refuses (a tester's probe)."""
    char = _character(tmp_path, _normal_pixels(pixels_of))
    found = _findings(char, "normal.exr")
    assert "SB-TEX-020" in [c for c, _ in found], found
    with pytest.raises(SkinbakeError, match="does not look like a tangent-space normal map"):
        _bake_warnings(char, tmp_path / "out")


def test_an_hdr_irradiance_with_a_png_colour_format_is_an_error_in_validate_too(tmp_path):
    char = _character(tmp_path, _hdr_irradiance, output_extra='color_format = "png16"\n',
                      effects='"texture_space_diffusion"')
    report = validate_character(char)  # (the passes' registry: the rule holds where diffuse_blur is planned)
    found = [(f.code, f.message) for f in report.findings if f.file == "irradiance.exr"]
    assert [c for c, _ in found] == ["SB-TEX-021"], found
    assert "values up to 3.7" in found[0][1] and "'png16'" in found[0][1]
    with pytest.raises(SkinbakeError, match="stores \\[0, 1\\]"):
        _bake_warnings(char, tmp_path / "out")


def test_a_float_albedo_tagged_srgb_but_declared_linear_is_flagged(tmp_path):
    """SB-TEX-009 read only skinbake's own tag; a float EXR whose oiio:ColorSpace says sRGB got no finding."""
    import OpenImageIO as oiio

    def edit(d: Path) -> None:
        a = corpus.albedo_linear(SIZE).astype(np.float32)
        spec = oiio.ImageSpec(SIZE, SIZE, 3, oiio.FLOAT)
        spec.attribute("oiio:ColorSpace", "srgb_rec709_scene")
        out = oiio.ImageOutput.create(str(d / "albedo.exr"))
        out.open(str(d / "albedo.exr"), spec)
        out.write_image(a)
        out.close()
        _rename(d, "albedo.png", "albedo.exr")
        toml = d / "skinbake.toml"
        toml.write_text(toml.read_text().replace('path = "albedo.exr"\nencoding = "srgb"',
                                                 'path = "albedo.exr"\nencoding = "linear"'))

    found = _findings(_character(tmp_path, edit), "albedo.exr")
    assert [c for c, _ in found] == ["SB-TEX-009"], found
    assert "oiio:ColorSpace srgb_rec709_scene" in found[0][1]


def test_an_hdr_irradiance_declared_srgb_with_a_png_colour_format_is_an_error_too(tmp_path):
    """The sRGB branch returned before the PNG-range rule (a reviewer's repro): validate exited 0."""
    def edit(d: Path) -> None:
        _hdr_irradiance(d)
        toml = d / "skinbake.toml"
        toml.write_text(toml.read_text().replace('path = "irradiance.exr"\n', 'path = "irradiance.exr"\nencoding = "srgb"\n'))

    char = _character(tmp_path, edit, output_extra='color_format = "png16"\n', effects='"texture_space_diffusion"')
    report = validate_character(char)
    codes = [f.code for f in report.findings if f.file == "irradiance.exr"]
    assert "SB-TEX-021" in codes, codes
    with pytest.raises(SkinbakeError, match=r"stores \[0, 1\]"):
        _bake_warnings(char, tmp_path / "out")
