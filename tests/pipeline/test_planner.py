"""Planning: the scene selects passes; reasons say why; dependencies are closed and ordered."""

from __future__ import annotations

import pytest

from skinbake.errors import ConfigError
from skinbake.pipeline.config import load_config
from skinbake.pipeline.planner import make_plan

from tests.pipeline.fake_passes import make_character, registry


def plan_for(tmp_path, scene, **kw):
    reg = registry()
    root = make_character(tmp_path / "c", scene=scene, **kw)
    return make_plan(load_config(root, reg), reg)


def test_empty_scene_plans_nothing(tmp_path):
    assert plan_for(tmp_path, "").names == []


def test_key_light_with_preintegrated_diffusion_selects_mesh_pass_only(tmp_path):
    plan = plan_for(tmp_path, "[[scene.lights]]\nrole = 'key'\n")
    assert plan.names == ["mesh_stats"]
    assert "1 light" in plan.passes[0].reason and "preintegrated" in plan.passes[0].reason


def test_close_camera_selects_detail_pass_and_its_dependency_first(tmp_path):
    plan = plan_for(tmp_path, "camera_distance_mm = 300\n")
    assert plan.names == ["half", "combine"]
    assert plan.passes[0].reason == "needed by combine"
    assert "camera at 300 mm" in plan.passes[1].reason


def test_far_camera_does_not_select_detail(tmp_path):
    assert "combine" not in plan_for(tmp_path, "camera_distance_mm = 5000\n").names


def test_back_light_selects_translucency(tmp_path):
    plan = plan_for(tmp_path, "[[scene.lights]]\nrole = 'back'\n")
    assert "boom" in plan.names
    assert "back light" in dict((p.name, p.reason) for p in plan.passes)["boom"]


def test_texture_space_diffusion_scene(tmp_path):
    plan = plan_for(tmp_path, "diffusion = 'texture_space'\n[[scene.lights]]\nrole = 'key'\n")
    assert plan.names == ["half"]


def test_implied_effect_with_missing_texture_is_skipped_with_reason(tmp_path):
    plan = plan_for(tmp_path, "camera_distance_mm = 300\n", textures=False)
    assert plan.names == []
    assert any("textures.normal" in r or "textures.albedo" in r for _, r in plan.skipped)


def test_explicit_effect_with_missing_texture_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="detail_normals.*textures"):
        plan_for(tmp_path, "effects = ['detail_normals']\n", textures=False)


def test_explicit_effects_list(tmp_path):
    plan = plan_for(tmp_path, "effects = ['translucency', 'preintegrated_skin']\n")
    assert sorted(plan.names) == ["boom", "mesh_stats"]
    assert all(p.reason.endswith("requested in scene.effects") for p in plan.passes)


def _sample_without_displacement(tmp_path, scene: str):
    import re
    import shutil
    from pathlib import Path

    root = tmp_path / "head"
    shutil.copytree(Path(__file__).resolve().parents[2] / "sample_assets" / "sample_head", root)
    text = (root / "skinbake.toml").read_text()
    text = re.sub(r"\[textures\.displacement\][^\[]*", "", text)
    text = re.sub(r"\[scene\][\s\S]*", scene, text)
    (root / "skinbake.toml").write_text(text)
    return load_config(root)


def test_explicit_displacement_without_a_displacement_map_is_an_error(tmp_path):
    """README: an explicitly requested effect whose input is missing fails naming the key; mesh_fix serves
    displacement without a map only as a subdivided mesh (it baked, exit 0, with a warning)."""
    from skinbake.passes import default_registry

    cfg = _sample_without_displacement(tmp_path, "[scene]\neffects = ['displacement']\n")
    with pytest.raises(ConfigError, match="effect 'displacement' requested but pass 'mesh_fix' needs "
                                          "textures.displacement") as err:
        make_plan(cfg, default_registry())
    assert err.value.key == "scene.effects"
    # implied by a close camera, it is still planned (subdivided, with a warning at bake time)
    cfg = _sample_without_displacement(tmp_path / "b", "[scene]\ncamera_distance_mm = 400\n")
    assert "mesh_fix" in make_plan(cfg, default_registry()).names
