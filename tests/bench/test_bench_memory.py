"""Smoke run of ``skinbake bench memory --quick``: both settings, fresh processes, a table and ratios."""

from __future__ import annotations

import argparse
import os
import platform

from skinbake.bench import memory


def test_memory_bench_quick_times_both_settings_in_fresh_processes(capsys, monkeypatch):
    for k in [k for k in os.environ if k.startswith("MALLOC_")]:  # (a dask Nanny in this process sets one)
        monkeypatch.delenv(k)
    parser = argparse.ArgumentParser()
    memory.add_arguments(parser)
    assert memory.run(parser.parse_args(["--quick", "--no-head"])) == 0
    text = capsys.readouterr().out
    rows = [line for line in text.splitlines() if line.startswith("uniform, full square ")]
    assert [r.split()[3] for r in rows] == ["system", "tuned"]
    for r in rows:
        first, second, peak = float(r.split()[4]), float(r.split()[7]), float(r.split()[9])
        assert 0 < first < 60 and 0 < second < 60 and 0 < peak < 3
    assert "uniform, full square: tuned / system, best of 1: first stack " in text
    if platform.libc_ver()[0] == "glibc":
        assert "tuned child:  memory: tuned; freed arrays kept for reuse; NumPy huge pages off" in text
