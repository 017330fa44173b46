"""The profile, lut_curvature and lut_penumbra passes end to end, the `skinbake lut` command and its bench."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from skinbake.errors import ConfigError
from skinbake.io.images import read_image, read_metadata
from skinbake.lut import DEFAULT_QUALITY, curvature_lut, penumbra_lut
from skinbake.passes import default_registry
from skinbake.passes.lut_curvature import LutSettings
from skinbake.passes.lut_penumbra import PenumbraSettings
from skinbake.pipeline.runner import bake
from skinbake.profiles import make_profile

ONLY = ["lut_curvature", "lut_penumbra"]
PROFILE_KEYS = {"model", "variances_mm2", "weights_rgb", "fit_relative_error_rgb", "total_reflectance_rgb",
                "radial_mm", "profile_rgb", "fit_rgb"}


def _character(root: Path, extra: str = "") -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    (root / "skinbake.toml").write_text(
        '[mesh]\npath = "m.obj"\nmm_per_unit = 10\n'
        '[scene]\neffects = ["preintegrated_skin", "soft_shadows"]\n'
        '[lut]\nsize = [24, 12]\n[penumbra]\nsize = [16, 8]\n' + extra)
    return root


def _bake(char: Path, out: Path):
    return bake(char, out, registry=default_registry(), only=ONLY, echo=lambda line: None, progress=False)


def test_registered_first_in_order():
    from skinbake.passes import PASS_MODULES

    assert PASS_MODULES[:3] == ["skinbake.passes.profile", "skinbake.passes.lut_curvature",
                                "skinbake.passes.lut_penumbra"]
    reg = default_registry()
    assert not reg["profile"].effects
    assert "preintegrated_skin" in reg["lut_curvature"].effects and reg["lut_curvature"].needs == ("profile",)
    assert "soft_shadows" in reg["lut_penumbra"].effects and reg["lut_penumbra"].needs == ("profile",)
    assert LutSettings().quality == DEFAULT_QUALITY and PenumbraSettings().quality == DEFAULT_QUALITY


def test_bake_writes_luts_with_axes_in_manifest_and_metadata(tmp_path):
    char = _character(tmp_path / "c")
    res = _bake(char, tmp_path / "out")
    assert res.baked == ["profile", "lut_curvature", "lut_penumbra"]
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    outs = {o["name"]: o for o in man["outputs"]}
    assert set(outs) == {"profile", "lut_curvature", "lut_curvature_png16", "lut_penumbra", "lut_penumbra_png16"}

    record = json.loads((tmp_path / "out" / outs["profile"]["path"]).read_text())
    assert PROFILE_KEYS <= set(record) and PROFILE_KEYS <= set(outs["profile"]["data"])
    assert len(record["variances_mm2"]) == 6 and all(len(v) == 3 for v in record["weights_rgb"])
    np.testing.assert_allclose(np.round(record["weights_rgb"], 3), make_profile({}).weights_rgb)

    exr = outs["lut_curvature"]
    assert (exr["format"], exr["encoding"], exr["width"], exr["height"]) == ("exr-half", "linear", 24, 12)
    data = exr["data"]
    assert data["curvature_range_per_mm"] == [0.01, 1.0] and data["nl_range"] == [-1.0, 1.0]
    assert data["size"] == [24, 12] and data["quality"] == DEFAULT_QUALITY
    assert "N.L = 2u - 1" in data["axes"] and "divided by its total reflectance" in data["normalization"]
    expect = curvature_lut(make_profile({}), (24, 12))
    got = read_image(tmp_path / "out" / exr["path"])
    np.testing.assert_allclose(got, expect, rtol=1e-3, atol=1e-4)          # half float
    png = read_image(tmp_path / "out" / outs["lut_curvature_png16"]["path"])
    np.testing.assert_allclose(png, expect, atol=1.0 / 65535)              # 16-bit
    meta = read_metadata(tmp_path / "out" / exr["path"])
    assert meta["data"]["curvature_range_per_mm"] == [0.01, 1.0]

    pen = outs["lut_penumbra"]
    assert pen["data"]["width_range_mm"] == [8.0, 100.0] and pen["data"]["v_axis"] == "inverse_width"
    got = read_image(tmp_path / "out" / pen["path"])
    np.testing.assert_allclose(got, penumbra_lut(make_profile({}), (16, 8)), rtol=1e-3, atol=1e-4)


def test_cache_and_profile_change(tmp_path):
    char = _character(tmp_path / "c")
    _bake(char, tmp_path / "out")
    assert _bake(char, tmp_path / "out").cached == ["profile", "lut_curvature", "lut_penumbra"]
    before = read_image(tmp_path / "out" / "lut_curvature.exr")
    _character(char, '[profile]\nmodel = "dipole"\npreset = "skin1"\n')
    res = _bake(char, tmp_path / "out")
    assert res.baked == ["profile", "lut_curvature", "lut_penumbra"]
    after = read_image(tmp_path / "out" / "lut_curvature.exr")
    assert np.abs(after - before).max() > 1e-2
    record = json.loads((tmp_path / "out" / "profile.json").read_text())
    assert record["model"] == "dipole"


def test_faceworks_delta_and_float_format(tmp_path):
    char = _character(tmp_path / "c", "[output]\ndata_format = \"exr-float\"\n")
    (char / "skinbake.toml").write_text((char / "skinbake.toml").read_text().replace(
        "[lut]\n", "[lut]\nfaceworks_delta = true\ncurvature_range_per_mm = [0.01, 0.5]\n"))
    res = _bake(char, tmp_path / "out")
    man = res.manifest
    outs = {o["name"]: o for o in man["outputs"]}
    assert outs["lut_curvature"]["format"] == "exr-float"
    assert outs["lut_curvature_delta8"]["format"] == "png8"
    assert "encoding_formula" in outs["lut_curvature_delta8"]["data"]
    assert outs["lut_curvature_delta8"]["data"]["storage"] == "faceworks_delta"
    assert outs["lut_curvature"]["data"]["storage"] == "direct"


@pytest.mark.parametrize("old, new, key", [
    ("size = [24, 12]", "size = [0, 12]", "lut.size"),
    ("[lut]\n", "[lut]\ncurvature_range_per_mm = [0.5, 0.5]\n", "lut.curvature_range_per_mm"),
    ("[lut]\n", "[lut]\nquality = \"ultra\"\n", "lut.quality"),
    ("[penumbra]\n", "[penumbra]\nsharpening = 0.5\n", "penumbra.sharpening"),
    ("[lut]\n", "[profile]\nmodel = \"multipole\"\n[lut]\n", "profile"),
    ("[lut]\n", "[profile]\nmodel = \"dipole\"\npreset = \"skin1\"\nsigma_a_per_mm = [-1, 0, 0]\n[lut]\n",
     "sigma_a_per_mm"),
])
def test_bad_settings_are_config_errors(tmp_path, old, new, key):
    char = _character(tmp_path / "c")
    text = (char / "skinbake.toml").read_text()
    assert old in text
    (char / "skinbake.toml").write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        _bake(char, tmp_path / "out")


def test_lut_command(tmp_path, capsys):
    from skinbake.cli import main

    out = tmp_path / "lut.png"
    assert main(["lut", "--profile", "dipole:skin2", "--size", "16", "8", "--curvature-range", "0.02", "0.5",
                 "--quality", "high", "-o", str(out)]) == 0
    img = read_image(out)
    assert img.shape == (8, 16, 3)
    meta = read_metadata(out)
    assert meta["data"]["curvature_range_per_mm"] == [0.02, 0.5] and meta["data"]["quality"] == "high"
    np.testing.assert_allclose(img, curvature_lut(make_profile({"model": "dipole", "preset": "skin2"}), (16, 8),
                                                  (0.02, 0.5), quality="high"), atol=1 / 65535)
    assert main(["lut", "--kind", "penumbra", "--size", "8", "8", "-o", str(tmp_path / "s.exr")]) == 0
    assert main(["lut", "--delta", "--size", "8", "8", "--format", "png8", "-o", str(tmp_path / "d.png")]) == 0
    capsys.readouterr()
    assert main(["lut", "--profile", "multipole", "-o", str(out)]) == 2
    assert "valid: sum_of_gaussians" in capsys.readouterr().err
    assert main(["lut", "--size", "0", "8", "-o", str(out)]) == 2
    assert "--size" in capsys.readouterr().err
    assert main(["lut", "--curvature-range", "1", "1", "-o", str(out)]) == 2
    assert main(["lut", "-o", str(tmp_path / "x.tif")]) == 2
    assert main(["lut", "--config", str(_character(tmp_path / "c", '[profile]\nmodel = "dipole"\n') / "skinbake.toml"),
                 "-o", str(tmp_path / "cfg.exr")]) == 0
    assert read_metadata(tmp_path / "cfg.exr")["data"]["profile_model"] == "dipole"


def test_lut_command_explicit_profile_wins_over_the_config(tmp_path, capsys):
    """``--profile`` given with ``--config`` is used (it was silently replaced by the config's [profile]);
    the config's [lut] settings still apply; without ``--profile`` the config's profile is used."""
    from skinbake.cli import main

    toml = _character(tmp_path / "c", '[profile]\nmodel = "normalized_diffusion"\n') / "skinbake.toml"
    out = tmp_path / "lut.exr"
    assert main(["lut", "--config", str(toml), "--profile", "dipole:skin2", "-o", str(out)]) == 0
    assert "profile dipole" in capsys.readouterr().out
    data = read_metadata(out)["data"]
    assert data["profile_model"] == "dipole" and data["size"] == [24, 12]  # the config's [lut] size
    assert main(["lut", "--config", str(toml), "--profile", "sum_of_gaussians", "-o", str(out)]) == 0
    assert read_metadata(out)["data"]["profile_model"] == "sum_of_gaussians"
    assert main(["lut", "--config", str(toml), "-o", str(out)]) == 0
    assert read_metadata(out)["data"]["profile_model"] == "normalized_diffusion"


def test_lut_command_rejects_an_empty_preset(tmp_path, capsys):
    from skinbake.cli import main

    out = tmp_path / "lut.exr"
    assert main(["lut", "--profile", "dipole:", "-o", str(out)]) == 2
    assert capsys.readouterr().err.strip() == ("skinbake: error: --profile: empty preset in profile 'dipole:'; "
                                               "valid: dipole, dipole:skin1, dipole:skin2")
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--sharpening", "5"], "--sharpening: applies to --kind penumbra only (this is --kind curvature)"),
    (["--width-range", "8", "100"], "--width-range: applies to --kind penumbra only (this is --kind curvature)"),
    (["--kind", "penumbra", "--curvature-range", "0.1", "1"],
     "--curvature-range: applies to --kind curvature only (this is --kind penumbra)"),
    (["--size", "0", "8"], "--size: each dimension must be 1..16384, got [0, 8]"),
    (["--curvature-range", "1", "0.1"], "--curvature-range: expected 0 <= lo < hi <= 1000 (1/mm), got [1.0, 0.1]"),
    # physical bounds (1e308 gave a constant LUT after raw overflow warnings; 1e-300..1e300 widths a
    # non-finite texel that only the writer caught, naming its temporary file)
    (["--curvature-range", "0", "1e308"], "--curvature-range: expected 0 <= lo < hi <= 1000 (1/mm), got [0.0, 1e+308]"),
    (["--kind", "penumbra", "--width-range", "1e-300", "1e300"],
     "--width-range: expected 0.001 <= lo < hi <= 10000 (mm), got [1e-300, 1e+300]"),
    (["--kind", "penumbra", "--sharpening", "0.5"], "--sharpening: expected a number >= 1, got 0.5"),
    (["--scattered-ends"], "--scattered-ends: applies to --kind penumbra only (this is --kind curvature)"),
])
def test_lut_command_rejects_options_it_would_ignore_or_cannot_use(tmp_path, capsys, args, message):
    """An option of the other LUT kind is an error, not silently dropped (``--sharpening`` on a curvature
    LUT used to bake the curvature LUT and say nothing); messages name the option, once, in plain words
    (no pydantic "Value error, " prefix)."""
    from skinbake.cli import main

    out = tmp_path / "lut.exr"
    assert main(["lut", *args, "-o", str(out)]) == 2
    assert capsys.readouterr().err.strip() == f"skinbake: error: {message}"
    assert not out.exists()


def test_bench_lut_quick(tmp_path, capsys):
    from skinbake.cli import main

    plot = tmp_path / "b.png"
    assert main(["bench", "lut", "--quick", "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    for word in ("draft", "default", "high", "reference", "numpy midpoint 200", "time ratio", "cheapest level"):
        assert word in text
    assert plot.is_file() and plot.stat().st_size > 1000


def test_lut_command_penumbra_ends_are_exact_unless_asked_otherwise(tmp_path):
    """The default penumbra LUT maps the shadow values 0 and 1 to exactly 0 and 1 (a lit texel keeps its light);
    ``--scattered-ends`` writes the integral as it is, and each file's metadata says which."""
    from skinbake.cli import main
    from skinbake.lut import penumbra_lut, preintegrate_penumbra
    from skinbake.lut.penumbra import penumbra_lut_axes

    a, b = tmp_path / "a.exr", tmp_path / "b.exr"
    for path, extra in ((a, []), (b, ["--scattered-ends"])):
        assert main(["lut", "--kind", "penumbra", "--profile", "normalized_diffusion", "--size", "16", "8",
                     "--format", "exr-float", *extra, "-o", str(path)]) == 0
    prof = make_profile({"model": "normalized_diffusion"})
    np.testing.assert_allclose(read_image(a), penumbra_lut(prof, (16, 8)), atol=1e-7)
    p, w = penumbra_lut_axes((16, 8))
    np.testing.assert_allclose(read_image(b), preintegrate_penumbra(prof, p, w), atol=1e-6)
    assert read_metadata(a)["data"]["exact_ends"] is True and read_metadata(b)["data"]["exact_ends"] is False
    assert "exactly 0 and 1" in read_metadata(a)["data"]["normalization"]
