"""``skinbake bench pass_memory``: each pass's peak in a fresh process against the estimate the memory
check makes from the figure the pass declares."""

from __future__ import annotations

import argparse

import pytest

from skinbake.bench import pass_memory
from skinbake.errors import UsageError


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    pass_memory.add_arguments(parser)
    return parser.parse_args(list(argv))


def test_set_key_replaces_inserts_or_adds_the_table():
    text = '[output]\nresolution = 512\nformat = "exr"\n[scene]\nenvironment = true\n'
    assert pass_memory._set_key(text, "output", "resolution", "64") == \
        '[output]\nresolution = 64\nformat = "exr"\n[scene]\nenvironment = true\n'
    # a key of the same name in another table is left alone; the table gets its own
    out = pass_memory._set_key(text, "scene", "resolution", "7")
    assert out == '[output]\nresolution = 512\nformat = "exr"\n[scene]\nresolution = 7\nenvironment = true\n'
    assert pass_memory._set_key(text, "normals", "blur_quality", '"reference"').endswith(
        '\n\n[normals]\nblur_quality = "reference"\n')


def test_quick_run_measures_every_declaring_pass_of_the_sample(capsys):
    """The sample at 256^2 with the reference blur levels: one row per planned pass that declares a
    figure, each baked in its own process; at that size the peak is the base, well inside the
    estimate (the per-texel column is negative there: the sample's base is below BASE_BYTES)."""
    from skinbake.passes import diffuse_blur

    assert pass_memory.run(_args("--quick", "--blur-quality", "reference")) == 0
    out = capsys.readouterr().out
    rows = {ln.split()[0]: ln.split() for ln in out.splitlines()
            if ln.split() and ln.split()[0] in ("stretch", "diffuse_blur", "curvature_map", "thickness",
                                                "detail_normals", "blurred_normals")}
    assert set(rows) == {"stretch", "diffuse_blur", "curvature_map", "thickness", "detail_normals",
                         "blurred_normals"}
    for name, cols in rows.items():
        peak, est, ratio = float(cols[1]), float(cols[2]), float(cols[3])
        assert 0.05 < peak < est and ratio == pytest.approx(peak / est, abs=0.03), name  # (printed to 2 decimals)
    assert float(rows["diffuse_blur"][5]) == diffuse_blur.REFERENCE_BYTES_PER_TEXEL  # the level's figure
    assert "output 256x256" in out and "largest peak / estimate" in out and "target <= 1: met" in out


def test_bad_options_are_usage_errors(tmp_path):
    with pytest.raises(UsageError, match=r"--passes: nope not in this character's plan \(planned: profile, "):
        pass_memory.run(_args("--quick", "--passes", "nope"))
    with pytest.raises(UsageError, match=r"--character .*: no skinbake.toml there"):
        pass_memory.run(_args("--quick", "--character", str(tmp_path)))
