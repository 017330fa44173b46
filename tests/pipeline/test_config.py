"""Each bad config gives its specific error naming the file and the key."""

from __future__ import annotations

import pytest

from skinbake.errors import ConfigError
from skinbake.pipeline.config import load_config

from tests.pipeline.fake_passes import make_character, registry

BASE = """
[mesh]
path = "mesh.obj"
mm_per_unit = 10.0
[textures.albedo]
path = "albedo.png"
"""


@pytest.fixture()
def char(tmp_path):
    return make_character(tmp_path / "c")


def write(char, text):
    (char / "skinbake.toml").write_text(text)
    return char


@pytest.mark.parametrize(
    "text, pattern",
    [
        (BASE + "\n[output]\nresolutoin = 8\n", r"key 'output.resolutoin': unknown key"),
        (BASE.replace("mm_per_unit = 10.0\n", ""), r"key 'mesh.mm_per_unit': required value is missing"),
        (BASE.replace("10.0", "-1"), r"key 'mesh.mm_per_unit': expected a number > 0, got -1"),
        (BASE.replace("10.0", '"ten"'), r"key 'mesh.mm_per_unit': .*number.*got 'ten'"),
        (BASE + '\n[scene]\neffects = ["glow"]\n', r"key 'scene\.effects\[0\]': expected .*preintegrated_skin"),
        (BASE + "\n[output]\nresolution = 0\n", r"key 'output.resolution"),
        (BASE + '\n[output]\ndata_format = "jpg"\n', r"key 'output.data_format': expected 'exr-half'"),
        (BASE + '\n[output]\nexr_compression = "lz4"\n', r"key 'output.exr_compression': expected 'zip' or 'zip-fast'"),
        (BASE.replace('"albedo.png"', '"../albedo.png"'), r"key 'textures.albedo.path': path '../albedo.png' leaves"),
        (BASE.replace('"albedo.png"', '"/etc/passwd"'), r"key 'textures.albedo.path': .*relative"),
        (BASE.replace('"albedo.png"', '"missing.png"'), r"key 'textures.albedo.path': file not found"),
        (BASE.replace('"mesh.obj"', '"nope.obj"'), r"key 'mesh.path': file not found"),
        (BASE.replace('"albedo.png"', '"."'), r"key 'textures.albedo.path': is a folder, not a file"),
        (BASE + '\n[textures.albedo2]\npath = "a.png"\n', r"key 'textures.albedo2': unknown key"),
        (BASE + '\n[textures.normal]\npath = "normal.png"\ngreen = "up"\n', r"key 'textures.normal.green': expected 'opengl' or 'directx'"),
        ("[mesh\npath=", r"not valid TOML"),
        (BASE + '\n[[scene.lights]]\nrole = "sun"\n', r"key 'scene\.lights\[0\]\.role'"),
        (BASE + '\n[[scene.lights]]\ndirection = [0, 0, 0]\n',
         r"key 'scene\.lights\[0\]\.direction': light direction \[0\.0, 0\.0, 0\.0\] has no usable direction"),
        # a length far beyond any scene, or so small that normalising it is lost (the bake went on:
        # the preview's own check refused it, and the dot products overflowed)
        (BASE + '\n[[scene.lights]]\ndirection = [1e308, 1e308, 1e308]\n',
         r"key 'scene\.lights\[0\]\.direction': .* no usable direction \(length 1\.73e\+308\)"),
        (BASE + '\n[[scene.lights]]\ndirection = [1e-320, 0, 0]\n',
         r"key 'scene\.lights\[0\]\.direction': .* no usable direction \(length 1e-320\); .* length 1e-06 to 1e\+06"),
        (BASE.replace("10.0", "1e300"), r"key 'mesh.mm_per_unit': expected a number <= 1000000"),
        (BASE + '\n[[scene.lights]]\ndirection = [nan, 0, 1]\n',
         r"key 'scene\.lights\[0\]\.direction\[0\]': expected a finite number, got nan"),
        # every schema float is finite (an inf or nan was accepted, then the bake failed: exit 3)
        (BASE.replace("mm_per_unit = 10.0", "mm_per_unit = inf"),
         r"key 'mesh\.mm_per_unit': expected a finite number, got inf"),
        (BASE + '\n[[scene.lights]]\nintensity = nan\n', r"key 'scene\.lights\[0\]\.intensity': expected a finite number"),
        # no type coercion (pydantic's lax mode took true as 1, "8" as 8 and 1 as true)
        (BASE + '\n[output]\nresolution = "64"\n', r"key 'output\.resolution': expected an integer"),
        (BASE + '\n[[scene.lights]]\nintensity = true\n', r"key 'scene\.lights\[0\]\.intensity': expected a number, got True"),
        (BASE + '\n[[scene.lights]]\nshadows = 1\n', r"key 'scene\.lights\[0\]\.shadows': expected true or false, got 1"),
        (BASE + '\n[scene]\ncamera_distance_mm = "400"\n', r"key 'scene\.camera_distance_mm': expected a number, got '400'"),
        (BASE + '\n[output]\nresolution = 200\npower_of_two = true\n',
         r"key 'output\.resolution': 200x200 is not a power of two \(output\.power_of_two = true\)"),
    ],
)
def test_bad_config_names_file_and_key(char, text, pattern):
    write(char, text)
    with pytest.raises(ConfigError, match=pattern) as info:
        load_config(char, registry())
    assert str(char / "skinbake.toml") in str(info.value)


@pytest.mark.parametrize(
    "value, message",
    [
        ('"big"', "key 'output.resolution': expected an integer or a list of 2 integers, got 'big'"),
        ("2.5", "key 'output.resolution': expected an integer or a list of 2 integers, got 2.5"),
        ("[1, 2, 3]", "key 'output.resolution': expected an integer or a list of 2 integers, got [1, 2, 3]"),
        ('[64, "x"]', "key 'output.resolution': expected an integer or a list of 2 integers, got [64, 'x']"),
        ("-4", "key 'output.resolution': each dimension must be 1..16384, got -4"),
        ("true", "key 'output.resolution': expected an integer or a list of 2 integers, got True"),
        ("[64, 0]", "key 'output.resolution': each dimension must be 1..16384, got [64, 0]"),
    ],
)
def test_union_key_gives_one_error_in_the_files_terms(char, value, message):
    """A value that fits neither form of ``resolution`` (N or [width, height]) is one error at the
    key, saying both forms: not one per union member at pydantic's member tags
    ('output.resolution.int', 'output.resolution.tuple[int, int]'), and no value named twice."""
    write(char, BASE + f"\n[output]\nresolution = {value}\n")
    with pytest.raises(ConfigError) as info:
        load_config(char, registry())
    assert str(info.value) == f"{char / 'skinbake.toml'}: {message}"


@pytest.mark.parametrize(
    "value, message",
    [
        ("[1, 0]", "key 'scene.lights[0].direction': expected a list of 3 numbers, got [1, 0]"),
        ("[1, 0, 0, 0]", "key 'scene.lights[0].direction': expected a list of 3 numbers, got [1, 0, 0, 0]"),
        ("5", "key 'scene.lights[0].direction': expected a list of 3 numbers, got 5"),
        ('[1, "a", 0]', "key 'scene.lights[0].direction[1]': expected a number, got 'a'"),
    ],
)
def test_list_of_the_wrong_length_names_the_key_and_the_length(char, value, message):
    write(char, BASE + f'\n[[scene.lights]]\nrole = "key"\ndirection = {value}\n')
    with pytest.raises(ConfigError) as info:
        load_config(char, registry())
    assert str(info.value) == f"{char / 'skinbake.toml'}: {message}"


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path, registry())


@pytest.mark.parametrize("name, kind", [("mesh.obj", "a mesh file"), ("albedo.png", "an image file"),
                                        ("notes.txt", None)])
def test_a_file_that_is_not_toml_is_refused_naming_what_it_is(char, name, kind):
    # (a mesh given instead of its folder was read as TOML: "not valid TOML: Expected '=' ...")
    f = char / name
    if not f.exists():
        f.write_text("x")
    with pytest.raises(ConfigError) as info:
        load_config(f, registry())
    msg = str(info.value)
    assert msg.startswith(f"{f}: expected a character folder or its skinbake.toml"), msg
    assert "TOML:" not in msg
    if kind:
        assert f"this is {kind}: pass its folder {char}" in msg
    else:
        assert "pass its folder" not in msg
    other = char / "other.TOML"  # any .toml name is a config (relative paths from its folder)
    other.write_text((char / "skinbake.toml").read_text())
    assert load_config(other, registry()).mesh.mm_per_unit == 10.0


def test_pass_section_is_validated_by_its_settings_model(char):
    write(char, BASE + "\n[boom]\nvalue = 'x'\n")
    with pytest.raises(ConfigError, match="key 'boom.value'"):
        load_config(char, registry())
    write(char, BASE + "\n[boom]\nvalu = 2\n")
    with pytest.raises(ConfigError, match="key 'boom.valu': unknown key"):
        load_config(char, registry())


def test_good_config_resolves_paths(char):
    cfg = load_config(char, registry())
    assert cfg.name == "tiny" and cfg.mesh.mm_per_unit == 10.0
    assert cfg.texture_path("albedo") == (char / "albedo.png").resolve()
    assert cfg.textures.albedo.encoding == "srgb"  # albedo defaults to sRGB
    assert cfg.output.size == (8, 8)


def test_pass_settings_take_no_coerced_values(tmp_path):
    """``[lut] size = [true, "8"]`` baked a 1x8 LUT and validated clean."""
    from skinbake.passes import default_registry

    char = make_character(tmp_path / "c")
    write(char, BASE + '\n[lut]\nsize = [true, "8"]\n')
    with pytest.raises(ConfigError, match=r"key 'lut\.size\[0\]': expected an integer, got True"):
        load_config(char, default_registry())
    write(char, BASE + "\n[penumbra]\nsharpening = true\n")
    with pytest.raises(ConfigError, match=r"key 'penumbra\.sharpening': expected a number, got True"):
        load_config(char, default_registry())


@pytest.mark.parametrize("profile, message", [
    ('model = "sum_of_gaussians"\nvariances_mm2 = [1.0]\nweights_rgb = [[0, 1, 1]]',
     "weights_rgb: channel r has total weight 0"),  # passed the config check, failed in the bake
    ('model = "sum_of_gaussians"\nvariances_mm2 = "abc"\nweights_rgb = [[1, 1, 1]]',
     "variances_mm2: expected K numbers or K lists of 3 numbers"),  # numpy's "could not convert"
    ('model = "sum_of_gaussians"\nvariances_mm2 = [1, 2]\nweights_rgb = [[1, 1, 1], [1, 1]]',
     "weights_rgb: expected K lists of 3 numbers"),  # numpy's "inhomogeneous shape"
    ('model = "dipole"\nsigma_a_per_mm = [true, false, true]\nsigma_s_prime_per_mm = [1, 1, 1]',
     r"sigma_a_per_mm: expected 3 numbers \[r, g, b\], got \[True, False, True\]"),
    ('model = "dipole"\npreset = "skin1"\neta = true', "eta: expected a relative index of refraction in"),
    ('model = "tabulated"\nradius_mm = "abc"\nreflectance_rgb = [[1, 1, 1]]', "radius_mm: expected a list of"),
    ('model = "tabulated"\nradius_mm = [0, 1]\nreflectance_rgb = [[0, 0, 0], [0, 0, 0]]',
     "reflectance_rgb: channel r integrates to 0"),
])
def test_bad_profile_values_are_config_errors_naming_the_key(tmp_path, profile, message):
    from skinbake.passes import default_registry

    char = make_character(tmp_path / "c")
    write(char, BASE + f"\n[profile]\n{profile}\n")
    sub, rest = message.split(": ", 1)  # the loader names the key inside [profile]
    with pytest.raises(ConfigError, match=f"key 'profile.{sub}': {rest}") as err:
        load_config(char, default_registry())
    assert err.value.key == f"profile.{sub}"


def test_a_config_saved_with_a_byte_order_mark_loads(char):
    # Windows Notepad saves UTF-8 with a BOM; tomllib alone reads it as "line 1: Invalid statement"
    (char / "skinbake.toml").write_bytes(b"\xef\xbb\xbf" + BASE.encode("utf-8"))
    cfg = load_config(char, registry())
    assert cfg.raw["mesh"]["mm_per_unit"] == 10.0
    from skinbake.validate import validate_character

    report = validate_character(char, registry=registry())
    assert not [f for f in report.findings if f.code.startswith("SB-CFG") and int(f.severity) == 0]
