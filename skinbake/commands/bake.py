"""``skinbake bake CHARACTER -o OUT``: plan, bake incrementally, write the manifest."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from skinbake.commands import path_arg

NAME = "bake"
HELP = "bake a character folder (only the passes its scene calls for; incremental)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("character", type=path_arg, help="character folder (holds skinbake.toml)")
    p.add_argument("-o", "--output", type=path_arg, required=True, help="output folder")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    p.add_argument("--depfile", type=path_arg, help="write a make/ninja depfile listing every file the bake read")
    p.add_argument("--depfile-target", type=path_arg,
                   help="target named in the depfile (default: OUT/manifest.json, whose modification time a bake "
                        "that rewrites nothing still brings up to its newest input's, so that make and ninja "
                        "see it up to date; a Makefile may use a stamp file it touches itself)")
    p.add_argument("--force", action="store_true", help="rebake every pass, ignoring the cache")
    p.add_argument("--only", nargs="+", metavar="PASS", help="bake only these passes (and what they need)")
    p.add_argument("--no-report", action="store_true", help="do not write report.html")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress or summary on stderr")


def run(args: argparse.Namespace) -> int:
    from skinbake.errors import OutputError
    from skinbake.pipeline.runner import bake, write_depfile
    from skinbake.report import build_report_if_stale

    quiet = args.quiet

    def echo(line: str) -> None:
        if not quiet or "warning" in line:
            print(line, file=sys.stderr)

    if args.depfile:  # before the bake: a depfile that cannot be written should not cost one
        _depfile_folder(args.depfile)

    def finish(result) -> None:  # (with the output folder still locked)
        if not args.no_report:
            build_report_if_stale(result.out_dir, on_note=lambda n: echo(f"skinbake: warning: report: {n}"))
        if args.depfile:
            target = args.depfile_target or (result.out_dir / "manifest.json")
            try:
                write_depfile(args.depfile, target, result.inputs_read)
                if args.depfile_target is None:
                    _not_older_than_inputs(target, result.inputs_read)
            except OSError as exc:
                raise OutputError(f"{args.depfile}: cannot write the depfile: {exc.strerror or exc}") from None

    result = bake(args.character, args.output, force=args.force, only=args.only, echo=echo,
                  progress=None if not quiet else False, after=finish)
    if args.json:
        print(json.dumps(result.summary(), indent=2))
    elif not quiet:
        for pr in result.passes:
            print(f"  {pr.status:6s} {pr.name:18s} {pr.seconds:7.2f} s  ({pr.reason})", file=sys.stderr)
        for e, r in result.plan.skipped:
            print(f"  skip   {e}: {r}", file=sys.stderr)
        if not result.plan.passes:  # (validate: SB-CFG-012; it baked silently, "up to date")
            print("  note   the scene calls for no effect: nothing to bake (add [scene] effects, lights, a camera "
                  "distance or environment = true)", file=sys.stderr)
        state = "up to date" if not result.baked else f"baked {len(result.baked)} pass(es)"
        print(f"skinbake: {result.config.name}: {state}; manifest {result.out_dir / 'manifest.json'}",
              file=sys.stderr)
    return 0


def _not_older_than_inputs(target: Path, inputs) -> None:
    """Bring ``target``'s modification time up to the newest input's when it is older (contents
    untouched). A bake whose inputs were touched but not changed rewrites nothing; make and ninja
    would then find the manifest older than an input and run the bake again at every build."""
    import os

    newest = max((Path(p).stat().st_mtime_ns for p in inputs if Path(p).exists()), default=0)
    if target.stat().st_mtime_ns < newest:
        os.utime(target, ns=(newest, newest))


def _depfile_folder(path: Path) -> None:
    """Create the depfile's folder (as ``-o`` creates the output's); an error naming the path if it
    cannot be, or if the depfile's path is a folder."""
    from skinbake.errors import OutputError
    from skinbake.io.atomic import make_folder

    if path.is_dir():
        raise OutputError(f"{path}: cannot write the depfile: it is a folder")
    make_folder(path.parent, f"the folder of the depfile {path.name}")
