"""Typed errors. Each reaches the user as one clear line and a non-zero exit.

Library code raises these; only :mod:`skinbake.cli` turns them into an exit
status. A message names the file, the key or the pixel and what was expected.
"""

from __future__ import annotations

import math


class SkinbakeError(Exception):
    """Base class for every error skinbake reports to a user.

    ``file`` and ``key``: the file and the config key the error is about, where it is about one (the
    message names them too); ``--json`` failure objects carry them for a CI step to point at.
    """

    exit_code: int = 1

    def __init__(self, message: str = "", *, file: object = None, key: str | None = None) -> None:
        super().__init__(message)
        self.file = None if file is None else str(file)
        self.key = key


def located(exc: BaseException | None) -> dict:
    """``{"file": ..., "key": ...}`` of a :class:`SkinbakeError` (only the ones it has), for a JSON
    failure object; {} for anything else."""
    return {k: v for k in ("file", "key") if (v := getattr(exc, k, None)) is not None} \
        if isinstance(exc, SkinbakeError) else {}


class ConfigError(SkinbakeError):
    """The character's ``skinbake.toml`` is missing, malformed or invalid."""


class InputError(SkinbakeError):
    """An input file (mesh, texture) is missing, corrupt or unusable."""


class ParameterError(SkinbakeError, ValueError):
    """A numeric parameter is outside its valid range or of the wrong kind."""


class UsageError(ParameterError):
    """A command-line option's value is out of its range or of the wrong kind: bad usage (exit 2, as
    argparse's own errors), not bad input."""

    exit_code: int = 2


class PipelineError(SkinbakeError):
    """A pass failed, or the bake graph cannot be built."""


class OutputError(SkinbakeError):
    """A bake output cannot be written or read back."""


def check_choice(name: str, value: str, valid: "list[str] | tuple[str, ...] | set[str]") -> str:
    """Return ``value`` if it is one of ``valid``, else raise :class:`ParameterError`.

    The message lists the valid choices, as an unknown method name should; for an option (a
    ``name`` starting with ``-``) the error is a :class:`UsageError`.
    """
    if value not in valid:
        choices = ", ".join(sorted(valid))
        error = UsageError if name.startswith("-") else ParameterError  # an option (bad usage), or a key
        raise error(f"unknown {name} {value!r}; valid: {choices}")
    return value


def check_number(name: str, value: float, *, minimum: float | None = None, maximum: float | None = None,
                 above: float | None = None, below: float | None = None, integer: bool = False,
                 unit: str = "") -> float:
    """Return ``value`` if it is finite and within the bounds, else raise :class:`ParameterError`.

    ``minimum`` / ``maximum`` are inclusive bounds, ``above`` / ``below`` exclusive ones;
    ``integer`` asks for an int (bools are not). The message names ``name`` (an option such
    as ``--repeat``, or a key) and says what was expected; for an option (a name starting with
    ``-``) the error is a :class:`UsageError`::

        --repeat: expected an integer >= 1, got 0
        --fov: expected a finite number in (0, 180) degrees, got 0.0
    """
    lo = f"[{minimum:g}" if minimum is not None else f"({above:g}" if above is not None else None
    hi = f"{maximum:g}]" if maximum is not None else f"{below:g})" if below is not None else None
    if lo is not None and hi is not None:
        closed = minimum is not None and maximum is not None
        bounds = f"{minimum:g}..{maximum:g}" if integer and closed else f"in {lo}, {hi}"
    elif lo is not None:
        bounds = f">= {minimum:g}" if minimum is not None else f"> {above:g}"
    elif hi is not None:
        bounds = f"<= {maximum:g}" if maximum is not None else f"< {below:g}"
    else:
        bounds = ""
    kind = "an integer" if integer else "a finite number"
    expected = " ".join(s for s in (kind, bounds, unit) if s) if bounds or not unit else f"{kind} ({unit})"
    ok = (isinstance(value, int) and not isinstance(value, bool)) if integer else (
        isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value))
    ok = ok and (minimum is None or value >= minimum) and (maximum is None or value <= maximum)
    ok = ok and (above is None or value > above) and (below is None or value < below)
    if not ok:
        error = UsageError if name.startswith("-") else ParameterError  # an option, or a key / argument
        raise error(f"{name}: expected {expected}, got {value!r}")
    return value
