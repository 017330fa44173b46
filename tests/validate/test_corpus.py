"""Every folder of the broken-character corpus gives its specific finding code.

Validated with an empty pass registry, so the result depends only on the
validator (not on which passes exist yet); the pipeline-dependent findings are
covered in test_outputs.py and test_command.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from skinbake.pipeline.pass_api import Registry
from skinbake.validate import CODES, Severity, validate_character

CORPUS = Path(__file__).resolve().parent / "corpus"
FOLDERS = sorted(p for p in CORPUS.iterdir() if (p / "EXPECT").is_file())
DEFECTS = [p for p in FOLDERS if (p / "EXPECT").read_text().strip()]


def test_corpus_is_large_enough():
    assert len(DEFECTS) >= 30
    assert len({(p / "EXPECT").read_text().strip() for p in DEFECTS}) >= 30  # distinct codes, not only folders


@pytest.mark.parametrize("folder", DEFECTS, ids=[p.name for p in DEFECTS])
def test_defect_gives_its_code(folder: Path):
    code = (folder / "EXPECT").read_text().strip()
    report = validate_character(folder, registry=Registry())
    found = report.by_code(code)
    assert found, f"{folder.name}: expected {code}; got " + "; ".join(f.describe() for f in report.findings)
    assert found[0].severity == CODES[code].severity
    assert found[0].file, "every finding names its file"
    assert not report.crashed, [f.describe() for f in report.by_code("SB-VAL-001")]
    if found[0].severity == Severity.ERROR:
        assert report.exit_code() == 1


def test_clean_character_has_no_errors_or_warnings():
    report = validate_character(CORPUS / "clean", registry=Registry())
    assert not report.errors and not report.warnings, [f.describe() for f in report.findings]
    assert report.exit_code() == 0
    assert report.info["mesh"]["uv_charts"] == 2


def test_locations_point_at_the_defect():
    r = validate_character(CORPUS / "cfg_wrong_type", registry=Registry())
    f = r.by_code("SB-CFG-005")[0]
    assert (f.location.kind, f.location.value, f.location.pointer()) == ("key", "mesh.mm_per_unit", "/mesh/mm_per_unit")
    r = validate_character(CORPUS / "tex_nan", registry=Registry())
    f = r.by_code("SB-TEX-006")[0]
    assert f.location.kind == "pixel" and f.location.value == (7, 5) and f.count == 2
    r = validate_character(CORPUS / "msh_degenerate_face", registry=Registry())
    f = r.by_code("SB-MSH-010")[0]
    assert f.location.kind == "face" and f.location.value == 168  # the appended face (0-based)
    r = validate_character(CORPUS / "msh_unreferenced_vertex", registry=Registry())
    f = r.by_code("SB-MSH-017")[0]
    assert f.location.kind == "vertex" and f.location.value == 122  # the appended v line (0-based)


def test_scale_finding_suggests_the_unit():
    r = validate_character(CORPUS / "msh_scale_wrong", registry=Registry())
    assert "cm (mm_per_unit = 10)" in r.by_code("SB-MSH-015")[0].message
    r = validate_character(CORPUS / "msh_scale_metres", registry=Registry())
    assert "cm (mm_per_unit = 10)" in r.by_code("SB-MSH-015")[0].message


def test_every_schema_error_is_reported(tmp_path):
    import shutil

    d = tmp_path / "c"
    shutil.copytree(CORPUS / "clean", d)
    toml = d / "skinbake.toml"
    toml.write_text(toml.read_text().replace("mm_per_unit = 10.0", 'mm_per_unit = "x"\ncolour = 1')
                    + "\n[output2]\nx = 1\n")
    codes = [f.code for f in validate_character(d, registry=Registry()).findings]
    assert codes.count("SB-CFG-003") == 2 and codes.count("SB-CFG-005") == 1


def _clean_with(tmp_path, old: str, new: str):
    """A copy of the clean corpus character whose skinbake.toml has ``old`` replaced by ``new``."""
    import shutil

    d = tmp_path / "c"
    shutil.copytree(CORPUS / "clean", d)
    toml = d / "skinbake.toml"
    text = toml.read_text()
    assert old in text
    toml.write_text(text.replace(old, new))
    return d


def test_union_schema_error_is_one_finding_at_its_key(tmp_path):
    """``resolution = "big"`` fits neither N nor [width, height]: one SB-CFG-005 at
    ``output.resolution`` naming both forms (pydantic reports one error per union member)."""
    d = _clean_with(tmp_path, "resolution = 32\n", 'resolution = "big"\n')
    findings = validate_character(d, registry=Registry()).by_code("SB-CFG-005")
    assert [(f.location.value, f.message) for f in findings] == [
        ("output.resolution", "expected an integer or a list of 2 integers, got 'big'")]


def test_texture_path_naming_a_folder_says_so(tmp_path):
    d = _clean_with(tmp_path, 'path = "albedo.png"', 'path = "maps"')
    (d / "maps").mkdir()
    findings = validate_character(d, registry=Registry()).by_code("SB-CFG-007")
    assert [(f.location.value, f.message) for f in findings] == [
        ("textures.albedo.path", "is a folder, not a file: maps")]


def test_corpus_matches_its_generator(tmp_path):
    """The committed corpus is byte for byte what make_corpus.py writes."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_corpus", CORPUS.parent / "make_corpus.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    made = mod.generate(tmp_path / "corpus")
    assert sorted(p.name for p in made) == [p.name for p in FOLDERS]
    for p in made:
        committed = CORPUS / p.name
        assert sorted(f.name for f in p.iterdir()) == sorted(f.name for f in committed.iterdir()), p.name
        for f in p.iterdir():
            assert f.read_bytes() == (committed / f.name).read_bytes(), f"{p.name}/{f.name}: rerun make_corpus.py"


def test_an_input_texture_off_power_of_two_is_a_warning_the_bake_takes():
    """output.power_of_two constrains the outputs; the bake resamples an input of any size, so
    SB-TEX-005 was an error for an input the bake accepts. It is a warning naming the output size."""
    report = validate_character(CORPUS / "tex_not_pow2", registry=Registry())
    found = report.by_code("SB-TEX-005")
    assert found and all(f.severity == Severity.WARNING for f in found)
    assert "the bake resamples it to" in found[0].message


def test_a_normal_map_declared_srgb_is_judged_as_the_bake_decodes_it():
    """The bake decodes it as sRGB and refuses the result (69 % not unit vectors); validate read the
    stored values and passed it with a warning only."""
    report = validate_character(CORPUS / "tex_normal_declared_srgb", registry=Registry())
    assert report.by_code("SB-TEX-014") and report.by_code("SB-TEX-010")
    assert report.exit_code() == 1


def test_what_the_bake_survives_is_a_warning():
    """A degenerate face (the bake drops it; every output matches the clean bake's) and a bake's own
    recorded warnings are warnings, as the bake gives them: SB-MSH-010 was an error, SB-OUT-014 info."""
    assert CODES["SB-MSH-010"].severity == Severity.WARNING
    assert CODES["SB-OUT-014"].severity == Severity.WARNING
    report = validate_character(CORPUS / "msh_degenerate_face", registry=Registry())
    assert report.by_code("SB-MSH-010") and not report.errors, [f.describe() for f in report.errors]


def test_the_blur_weight_bound_is_the_profile_passs():
    """SB-BLR-001 and the profile pass's warning use one bound (the bake was silent at 62 % kept,
    where validate failed the bake)."""
    from skinbake.passes.profile import MIN_FIT_ENERGY, fit_energy_warning, profile_record
    from skinbake.validate.output_checks import WEIGHT_SUM_TOL

    assert WEIGHT_SUM_TOL == pytest.approx(1.0 - MIN_FIT_ENERGY)
    assert CODES["SB-BLR-001"].severity == Severity.WARNING
    wide = profile_record({"model": "normalized_diffusion", "albedo_rgb": [0.8] * 3, "length_mm_rgb": [25.0] * 3})
    kept = np.asarray(wide["weights_rgb"]).sum(axis=0)
    assert (np.abs(kept - 1.0) > WEIGHT_SUM_TOL).all()  # what SB-BLR-001 flags ...
    assert "keeps only r 62.5 %" in fit_energy_warning(wide)  # ... the bake now warns about
    assert fit_energy_warning(profile_record({"model": "normalized_diffusion"})) is None  # defaults keep 92 %+
