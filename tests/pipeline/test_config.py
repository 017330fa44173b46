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
        (BASE + '\n[scene]\neffects = ["glow"]\n', r"key 'scene.effects.0': expected .*preintegrated_skin"),
        (BASE + "\n[output]\nresolution = 0\n", r"key 'output.resolution"),
        (BASE + '\n[output]\ndata_format = "jpg"\n', r"key 'output.data_format': expected 'exr-half'"),
        (BASE.replace('"albedo.png"', '"../albedo.png"'), r"key 'textures.albedo.path': path '../albedo.png' leaves"),
        (BASE.replace('"albedo.png"', '"/etc/passwd"'), r"key 'textures.albedo.path': .*relative"),
        (BASE.replace('"albedo.png"', '"missing.png"'), r"key 'textures.albedo.path': file not found"),
        (BASE.replace('"mesh.obj"', '"nope.obj"'), r"key 'mesh.path': file not found"),
        (BASE + '\n[textures.albedo2]\npath = "a.png"\n', r"key 'textures.albedo2': unknown key"),
        (BASE + '\n[textures.normal]\npath = "normal.png"\ngreen = "up"\n', r"key 'textures.normal.green': expected 'opengl' or 'directx'"),
        ("[mesh\npath=", r"not valid TOML"),
        (BASE + '\n[[scene.lights]]\nrole = "sun"\n', r"key 'scene.lights.0.role'"),
    ],
)
def test_bad_config_names_file_and_key(char, text, pattern):
    write(char, text)
    with pytest.raises(ConfigError, match=pattern) as info:
        load_config(char, registry())
    assert str(char / "skinbake.toml") in str(info.value)


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path, registry())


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
