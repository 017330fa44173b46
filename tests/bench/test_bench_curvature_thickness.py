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
