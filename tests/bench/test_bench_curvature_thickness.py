"""Smoke runs of ``skinbake bench curvature --quick`` and ``skinbake bench thickness --quick``."""

from __future__ import annotations

import argparse

from skinbake.bench import curvature, thickness


def _run(module, argv: list[str]) -> int:
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)
    return module.run(parser.parse_args(argv))


def test_curvature_bench_quick_reports_every_estimator_and_ratios(capsys):
    assert _run(curvature, ["--quick"]) == 0
    text = capsys.readouterr().out
    for label in ("faceworks (2 passes)", "rusinkiewicz2004", "pymeshlab mean (cotangent)",
                  "pymeshlab quadric fitting", "ratio pymeshlab"):
        assert label in text, label
    row = next(line for line in text.splitlines() if line.startswith("rusinkiewicz2004 "))
    assert float(row.split()[3]) < 0.01  # median error vs the analytic torus


def test_thickness_bench_quick_reports_levels_and_raw_embree(capsys):
    assert _run(thickness, ["--quick"]) == 0
    text = capsys.readouterr().out
    for label in ("draft", "default", "high", "reference", "Embree raw, same rays", "Embree raw, incoherent"):
        assert label in text, label


def test_thickness_bench_on_the_head_reports_the_texel_step_table(capsys, lee_perry_smith):
    """The texel_step table: steps 1..16, the texels given rays falling with the step (at 128^2 less than
    4x per step: the texels at chart edges, more of them the coarser the step, take finer grids),
    finite errors, step 1's speed-up 1.0x (small sizes: a smoke run of the real table)."""
    assert _run(thickness, ["--head", str(lee_perry_smith), "--reference-rays", "64", "--texel-size", "128",
                            "--texel-reference-rays", "32"]) == 0
    text = capsys.readouterr().out
    assert "texel_step at 128 x 128" in text
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("step"))
    rows = [line.split() for line in lines[start + 1:start + 6]]
    assert [int(r[0]) for r in rows] == [1, 2, 4, 8, 16]
    texels = [int(r[2].replace(",", "")) for r in rows]
    assert texels[0] > 3 * texels[1] > 6 * texels[2]
    edge = [float(r[8]) for r in rows]
    assert edge[0] == 0 < edge[1] < edge[2] < edge[3] < edge[4] < 100
    assert all(0 <= float(r[3]) < 50 and 0 <= float(r[10]) < 50 for r in rows) and rows[0][12] == "1.0x"
    auto = lines[start + 6].split()  # the auto step with the refinement of stretched charts
    step = int(auto[0].removesuffix("+ref"))
    assert auto[0].endswith("+ref") and int(auto[2].replace(",", "")) >= texels[[1, 2, 4, 8, 16].index(step)]
