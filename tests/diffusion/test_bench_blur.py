"""``skinbake bench blur --quick`` runs and prints its tables."""

from __future__ import annotations

import argparse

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
