"""``skinbake bench TOPIC [options]``: accuracy-versus-time tables (see skinbake/bench/).

The topic module is imported only when chosen, so a benchmark's heavy
imports never slow down the other commands.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil

from skinbake.errors import UsageError

NAME = "bench"
HELP = "run a benchmark: quality levels with measured error and time, against the alternatives"


def topics() -> list[str]:
    import skinbake.bench as pkg

    return sorted(i.name for i in pkgutil.iter_modules(pkg.__path__) if not i.name.startswith("_"))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("topic", help="one of: " + ", ".join(topics()))
    p.add_argument("bench_args", nargs=argparse.REMAINDER, help="options of that benchmark (see TOPIC --help)")


def run(args: argparse.Namespace) -> int:
    from skinbake.cli import _Parser

    valid = topics()
    if args.topic not in valid:
        raise UsageError(f"unknown benchmark {args.topic!r}; valid: {', '.join(valid)}")
    mod = importlib.import_module(f"skinbake.bench.{args.topic}")
    parser = _Parser(prog=f"skinbake bench {args.topic}", description=(mod.__doc__ or "").strip())
    mod.add_arguments(parser)
    return int(mod.run(parser.parse_args(args.bench_args)) or 0)
