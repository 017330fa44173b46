"""``skinbake bench blur --quick`` runs and prints its tables."""

from __future__ import annotations

import argparse

import pytest

from skinbake.bench import blur
from skinbake.diffusion.blur import QUALITY_LEVELS


def test_bench_blur_quick(capsys):
    parser = argparse.ArgumentParser()
    blur.add_arguments(parser)
    args = parser.parse_args(["--quick", "--samples", "4"])
    assert blur.run(args) == 0
    out = capsys.readouterr().out
    for text in (f"{QUALITY_LEVELS['default']} (default)", "opencv GaussianBlur", "default/opencv", "stretch/uniform",
                 "ns/texel", "peak memory", "cost vs sigma"):
        assert text in out
    import re

    peak, before = (float(g) for g in re.search(r"input included\): ([0-9.]+) GiB .*?; ([0-9.]+) GiB resident when it "
                                                r"started", out).groups())
    assert 0 < before <= peak  # (the peak since the reset includes what was resident at it)


def _flat_quad(path, angle_deg: float):
    """A flat 40 mm parallelogram whose UVs are the unit square's middle: U and V meet at ``angle_deg``."""
    from skinbake.io.meshes import load_mesh

    from tests.conftest import parallelogram_obj

    path.write_text(parallelogram_obj(angle_deg, 0.1))
    return load_mesh(path, 1.0)


def test_surface_accuracy_separates_the_model_from_the_levels(tmp_path):
    """On a flat chart the reference level is the surface Gaussian up to the kernel's truncation
    where U and V are perpendicular, and is not where they meet at 55 degrees (the texture-space
    model's shear error), while each level's distance to the reference stays the same kind of small
    in both: the two columns of the bench's head rows measure different things."""
    flat = blur.surface_accuracy(_flat_quad(tmp_path / "flat.obj", 90.0), 128, 24)
    shear = blur.surface_accuracy(_flat_quad(tmp_path / "shear.obj", 55.0), 128, 24)
    assert flat["angle_p5_p25_p50_deg"] == [pytest.approx(90.0, abs=0.01)] * 3
    assert shear["texels_below_60_deg"] == 1.0 and flat["texels_below_60_deg"] == 0.0
    assert flat["surface_texels"] >= 24 and shear["surface_texels"] >= 24  # maps 5 and 6: >= 3 texels wide
    assert flat["rms_vs_surface"]["reference"] < 1e-3
    assert shear["rms_vs_surface"]["reference"] > 10 * flat["rms_vs_surface"]["reference"]
    for acc in (flat, shear):
        assert acc["rms_vs_reference"]["reference"] == 0.0
        assert 0 < acc["rms_vs_reference"]["high"] < acc["rms_vs_reference"]["draft"] < 1e-2
    # the shear-aware reference is the surface Gaussian in both (its own interpolation and truncation aside)
    sheared = blur.SHEARED
    assert flat["rms_vs_surface"][sheared] < 1e-3 and shear["rms_vs_surface"][sheared] < 1e-3
    assert shear["rms_vs_surface"][sheared] < shear["rms_vs_surface"]["reference"] / 10
    assert flat["rms_vs_reference"][sheared] < 1e-4 < shear["rms_vs_reference"][sheared]
