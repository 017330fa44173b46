"""``skinbake batch DIR -o OUT``: bake every character folder under DIR."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from skinbake.commands import path_arg

NAME = "batch"
HELP = "bake every character folder under DIR (local processes, or a dask.distributed cluster)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", type=path_arg, help="folder whose sub-folders hold skinbake.toml files")
    p.add_argument("-o", "--output", type=path_arg, default=Path("build"), help="output root (default: build/)")
    p.add_argument("-j", "--jobs", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="dask.distributed scheduler address (tcp://host:8786), or 'local' for a LocalCluster")
    p.add_argument("--force", action="store_true", help="rebake everything")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument("--summary", type=path_arg, help="also write the JSON summary to this file")


def run(args: argparse.Namespace) -> int:
    from skinbake import batch
    from skinbake.errors import OutputError, UsageError
    from skinbake.io.atomic import make_folder, write_text_atomic

    def stream(r: dict) -> None:
        state = "ok" if r["status"] == "ok" else f"FAILED: {r['error']}"
        print(f"skinbake batch: {r['character']}: {state}", file=sys.stderr)

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"-j/--jobs must be >= 1; got {args.jobs}")
    if args.summary:  # before the batch: a summary that cannot be written should not cost one
        if args.summary.is_dir():
            raise OutputError(f"{args.summary}: cannot write the summary: it is a folder")
        make_folder(args.summary.parent, f"the folder of the summary {args.summary.name}")
    if args.scheduler:
        results = batch.run_dask(args.folder, args.output, args.scheduler, force=args.force, on_result=stream)
    else:
        results = batch.run_local(args.folder, args.output, workers=args.jobs, force=args.force, on_result=stream)
    summary = batch.summarise(results)
    if args.summary:
        write_text_atomic(args.summary, json.dumps(summary, indent=2) + "\n")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for line in batch.iter_summary_lines(summary):
            print(line)
    return 0 if summary["failed"] == 0 else 1
