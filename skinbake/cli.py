"""The ``skinbake`` command line. Errors reach the user as one line and an exit status.

Exit status: 0 success; 1 a user error (bad config, bad input, failed pass);
2 bad command-line usage; 3 an internal error (a bug: rerun with
``SKINBAKE_DEBUG=1`` for the traceback); 130 interrupted.
Subcommands live in :mod:`skinbake.commands` (one module each, discovered).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

from skinbake import __version__
from skinbake.errors import SkinbakeError, located


class _UsageError(SystemExit):
    """argparse's exit 2, carrying its message (for ``--json``'s failure object)."""

    def __init__(self, message: str) -> None:
        super().__init__(2)
        self.message = message


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump on stderr spam
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise _UsageError(f"{self.prog}: {message}")


def _command_modules():
    import skinbake.commands as pkg

    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        try:
            yield importlib.import_module(f"skinbake.commands.{info.name}")
        except Exception as exc:  # noqa: BLE001 - one broken command must not break the others
            yield _broken_command(info.name, exc)


def _broken_command(name: str, exc: Exception):
    class Broken:
        NAME = name.replace("_", "-")
        HELP = f"(unavailable: {type(exc).__name__})"

        @staticmethod
        def add_arguments(p) -> None:
            p.add_argument("rest", nargs=argparse.REMAINDER)

        @staticmethod
        def run(args) -> int:
            raise SkinbakeError(f"command {name!r} is unavailable: {type(exc).__name__}: {exc}")

    return Broken


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="skinbake", description="Bake the assets of a real-time skin shader.")
    parser.add_argument("--version", action="version", version=f"skinbake {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for mod in _command_modules():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP))
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _json_failure(args: argparse.Namespace | None, message: str, code: int, exc: Exception | None = None) -> None:
    """With ``--json``, a failure is JSON on stdout too (``{"status": "failed", ...}``): a CI step that
    parses stdout gets an object, not nothing; with the ``file`` and config ``key`` the error is
    about, where it names one (:class:`~skinbake.errors.SkinbakeError`)."""
    if args is not None and getattr(args, "json", False):
        import json

        print(json.dumps({"status": "failed", "command": getattr(args, "command", None), "error": message,
                          "exit_status": code, **located(exc)}, indent=2))


def _note_first_compile(args: argparse.Namespace) -> None:
    """One stderr line before a command that runs the kernels when numba's cache does not hold them yet
    (a first run after an install sat silent for 2 to 3 minutes, :func:`skinbake.runtime.kernels_cached`)."""
    if getattr(args, "command", None) not in ("bake", "batch", "bench", "compare-normals"):
        return
    from skinbake.runtime import kernels_cached

    if kernels_cached() is False:
        print("skinbake: compiling the numba kernels once for this install (2 to 3 minutes on 2 cores; "
              "later runs load them from the cache)", file=sys.stderr)


def _cancelled() -> int | None:
    """Exit status of a cancellation received during the command (:mod:`skinbake.signals`), after
    saying so; None without one."""
    import signal

    from skinbake import signals

    sig = signals.received()
    if sig is None:
        return None
    if sig == signal.SIGTERM:
        print("skinbake: terminated", file=sys.stderr)
        return 143
    print("skinbake: interrupted", file=sys.stderr)
    return 130


def main(argv: list[str] | None = None) -> int:
    from skinbake import signals

    argv = sys.argv[1:] if argv is None else argv
    args = None
    previous_handlers = signals.install()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        from skinbake.runtime import tune_memory

        tune_memory()  # before the first large array (skinbake.runtime)
        _note_first_compile(args)
        rc = args._run(args)
        cancelled = _cancelled()  # a library swallowed the signal's exception: still a cancellation
        return cancelled if cancelled is not None else int(rc or 0)
    except SkinbakeError as exc:
        cancelled = _cancelled()  # (an error the signal caused, e.g. a half-imported module)
        if cancelled is not None:
            return cancelled
        print(f"skinbake: error: {exc}", file=sys.stderr)
        _json_failure(args, str(exc), exc.exit_code, exc)
        return exc.exit_code
    except signals.Terminated:
        print("skinbake: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("skinbake: interrupted", file=sys.stderr)
        return 130
    except SystemExit as exc:
        if isinstance(exc.code, str):  # SystemExit("message"): the message, as any other error's, then exit 2
            print(f"skinbake: error: {exc.code}", file=sys.stderr)
            return 2
        if isinstance(exc, _UsageError) and "--json" in argv:  # a usage error, asked for as JSON too
            command = next((a for a in argv if not a.startswith("-")), None)
            _json_failure(argparse.Namespace(json=True, command=command), exc.message, 2)
        return int(exc.code or 0)
    except BrokenPipeError:
        return 1
    except Exception as exc:  # noqa: BLE001 - last line of defence: no traceback unless asked
        cancelled = _cancelled()
        if cancelled is not None:
            return cancelled
        if os.environ.get("SKINBAKE_DEBUG"):
            raise
        cause = exc.__cause__ or exc
        print(f"skinbake: internal error: {type(cause).__name__}: {cause} (set SKINBAKE_DEBUG=1 for details)",
              file=sys.stderr)
        _json_failure(args, f"internal error: {type(cause).__name__}: {cause}", 3)
        return 3
    finally:
        signals.restore(previous_handlers)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
