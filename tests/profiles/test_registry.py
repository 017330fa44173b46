"""Registry, entry function, config validation."""

from __future__ import annotations

import pytest

from skinbake.errors import ConfigError, ParameterError
from skinbake.profiles import PROFILE_MODELS, make_profile, parse_profile_name, profile_names, validate_profile_config


def test_every_model_builds_from_its_defaults():
    for model in PROFILE_MODELS:
        if model == "tabulated":
            continue
        p = make_profile({"model": model})
        assert p.model == model
        assert (p.total_reflectance_rgb > 0).all()


def test_unknown_model_lists_valid_ones():
    with pytest.raises(ParameterError, match="model.*valid: sum_of_gaussians, normalized_diffusion, dipole, tabulated"):
        make_profile({"model": "multipole"})


def test_unknown_key_is_named():
    with pytest.raises(ParameterError, match="albedo_rgb: unknown key"):
        validate_profile_config({"model": "dipole", "albedo_rgb": [1, 1, 1]})
    with pytest.raises(ParameterError, match="fit_variances"):
        validate_profile_config({"model": "dipole", "fit_variances": "loose"})


def test_names():
    assert "dipole:skin2" in profile_names()
    assert parse_profile_name("dipole:skin2") == {"model": "dipole", "preset": "skin2"}
    with pytest.raises(ParameterError, match="valid: .*dipole:skin1"):
        parse_profile_name("dipole:skin7")
    with pytest.raises(ParameterError, match="empty preset in profile 'dipole:'; valid: dipole, dipole:skin1"):
        parse_profile_name("dipole:")  # was accepted as plain "dipole"


def test_config_loader_reports_the_profile_key(tmp_path):
    from skinbake.pipeline.config import load_config

    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    (tmp_path / "skinbake.toml").write_text('[mesh]\npath = "m.obj"\nmm_per_unit = 1\n'
                                            '[profile]\nmodel = "normalized_diffusion"\nalbedo_rgb = [2, 0, 0]\n'
                                            'length_mm_rgb = [1, 1, 1]\n')
    with pytest.raises(ConfigError, match="key 'profile.albedo_rgb': "):
        load_config(tmp_path)


def test_n_gaussians_other_than_six_needs_free_variances():
    """With the six published variances the fit has six Gaussians whatever n_gaussians says: asking
    for another count without fit_variances = "free" is an error, not silently six."""
    with pytest.raises(ParameterError, match='n_gaussians: 4 needs fit_variances = "free"'):
        validate_profile_config({"model": "dipole", "preset": "skin1", "n_gaussians": 4})
    validate_profile_config({"model": "dipole", "preset": "skin1", "n_gaussians": 4, "fit_variances": "free"})
    validate_profile_config({"model": "dipole", "preset": "skin1", "n_gaussians": 6})
