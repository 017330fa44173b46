"""``skinbake report OUT``: (re)build OUT/report.html from the bake's manifest and outputs."""

from __future__ import annotations

import argparse

from skinbake.commands import path_arg

NAME = "report"
HELP = "rebuild the HTML bake report (OUT/report.html) and the generated shader constants"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", type=path_arg, help="bake output folder (holds manifest.json)")
    p.add_argument("--no-preview", action="store_true", help="do not render the preview image into the report")


def run(args: argparse.Namespace) -> int:
    import contextlib
    import sys

    from skinbake.io.atomic import folder_lock
    from skinbake.report import build_report
    from skinbake.report.bake_folder import BakeFolder

    # a bake of the folder rewrites the report too: one at a time (no lock file in a folder that is
    # not a bake's: build_report names what is wrong with it)
    held = folder_lock(args.out) if (args.out / "manifest.json").is_file() else contextlib.nullcontext()
    with held:
        path = build_report(args.out, render_preview=not args.no_preview,
                            on_note=lambda n: print(f"skinbake: warning: report: {n}", file=sys.stderr))
    print(f"wrote {path}")
    # the report marks missing outputs MISSING (a diagnostic); the command still fails, naming the first
    BakeFolder.open(args.out).require_complete(f"{path} lists them as MISSING")
    return 0
