"""Smoke run of ``skinbake bench mesh --quick`` (a small generated sphere)."""

from __future__ import annotations

import argparse

from skinbake.bench import mesh


def test_quick_bench_runs_and_reports_the_naive_crack(capsys):
    parser = argparse.ArgumentParser()
    mesh.add_arguments(parser)
    assert mesh.run(parser.parse_args(["--quick"])) == 0
    text = capsys.readouterr().out
    assert "weld+subdivide+displace" in text and "naive (pymeshlab as stored)" in text
    ours = next(line for line in text.splitlines() if line.startswith("skinbake (weld, reconcile)"))
    assert ours.split()[-2:] == ["0", "0"]  # crack gap 0 mm, 0 open edges
