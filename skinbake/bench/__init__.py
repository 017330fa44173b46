"""Benchmarks: `skinbake bench NAME` runs skinbake/bench/NAME.py (add_arguments(parser), run(args) -> int)."""
