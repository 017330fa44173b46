"""``skinbake validate CHARACTER [--output OUT]``: findings about a character and its bake.

Exit status: 0 no errors; 1 errors (or warnings with ``--warnings-as-errors``);
2 validation itself could not run (no such folder, a check crashed, the
report could not be written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from skinbake.commands import path_arg

NAME = "validate"
HELP = "check a character folder (and its bake output) and report findings with stable codes"
DESCRIPTION = (
    "Validate a character folder: config schema, textures, mesh and UVs; with --output, the bake output "
    "folder too (complete, consistent with manifest.json, up to date, LUTs, blur weights, crack-free mesh). "
    "Exit 0 without errors, 1 with errors, 2 when validation could not run."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("character", type=path_arg, nargs="?", help="character folder (holds skinbake.toml)")
    p.add_argument("--output", type=path_arg, default=None, metavar="OUT_DIR", help="bake output folder to check too")
    p.add_argument("--format", choices=("text", "json", "junit"), default="text", help="report format")
    p.add_argument("--warnings-as-errors", action="store_true", help="exit 1 on warnings too")
    p.add_argument("-o", "--report", type=path_arg, default=None, metavar="REPORT_FILE",
                   help="write the report to this file instead of stdout")
    p.add_argument("-v", "--verbose", action="store_true", help="text format: list info findings too")
    p.add_argument("--ignore", action="append", default=[], metavar="CODE[,CODE]",
                   help="drop findings with these codes (repeatable), e.g. a known defect of a scanned asset")
    p.add_argument("--list-codes", action="store_true",
                   help="print every finding code with its severity and title and exit (--format text or json)")


def run(args: argparse.Namespace) -> int:
    from skinbake.errors import SkinbakeError, check_choice
    from skinbake.validate import Finding, Report, Severity, validate_character
    from skinbake.validate.codes import CODES
    from skinbake.validate.reporters import codes_to_json, codes_to_text, render

    if args.list_codes:
        if args.format == "junit":  # a list of codes is not a test report
            print("skinbake: error: --list-codes: --format junit is not supported; use text or json", file=sys.stderr)
            return 2
        text = codes_to_json(CODES.values()) if args.format == "json" else codes_to_text(CODES.values())
        return _emit(args.report, text)
    if args.character is None:
        print("skinbake validate: error: the CHARACTER folder is required", file=sys.stderr)
        return 2
    ignored = {c.strip() for item in args.ignore for c in item.split(",") if c.strip()}
    try:
        for code in ignored:
            check_choice("finding code", code, CODES)
    except SkinbakeError as exc:
        print(f"skinbake: error: {exc}", file=sys.stderr)
        return 2
    try:
        report = validate_character(args.character, args.output)
    except SkinbakeError as exc:
        # Still write a report (CI collects it), with the reason as its one finding.
        print(f"skinbake: error: validation could not run: {exc}", file=sys.stderr)
        report = Report(character=args.character.resolve(), output_dir=args.output, crashed=True,
                        findings=[Finding("SB-VAL-001", Severity.ERROR, f"validation could not run: {exc}",
                                          file=str(args.character), check="validate")])
    report.findings = [f for f in report.findings if f.code not in ignored]
    text = render(report, args.format, warnings_as_errors=args.warnings_as_errors, verbose=args.verbose)
    if _emit(args.report, text):
        return 2
    if args.report is not None and args.format != "text":
        print(render(report, "text", warnings_as_errors=args.warnings_as_errors), end="", file=sys.stderr)
    return report.exit_code(warnings_as_errors=args.warnings_as_errors)


def _emit(report_file: Path | None, text: str) -> int:
    """Write ``text`` atomically to ``report_file`` (creating its folder), or to stdout when None;
    0, or 2 (with the reason on stderr) when the file cannot be written."""
    from skinbake.errors import OutputError
    from skinbake.io.atomic import write_text_atomic

    if report_file is None:
        sys.stdout.write(text)
        return 0
    try:
        write_text_atomic(report_file, text)  # (creates its folder: make_folder)
    except OutputError as exc:  # the folder cannot be created
        print(f"skinbake: error: cannot write report {report_file}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"skinbake: error: cannot write report {report_file}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return 0
