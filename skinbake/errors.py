"""Typed errors. Each reaches the user as one clear line and a non-zero exit.

Library code raises these; only :mod:`skinbake.cli` turns them into an exit
status. A message names the file, the key or the pixel and what was expected.
"""

from __future__ import annotations


class SkinbakeError(Exception):
    """Base class for every error skinbake reports to a user."""

    exit_code: int = 1


class ConfigError(SkinbakeError):
    """The character's ``skinbake.toml`` is missing, malformed or invalid."""


class InputError(SkinbakeError):
    """An input file (mesh, texture) is missing, corrupt or unusable."""


class ParameterError(SkinbakeError, ValueError):
    """A numeric parameter is outside its valid range or of the wrong kind."""


class PipelineError(SkinbakeError):
    """A pass failed, or the bake graph cannot be built."""


class OutputError(SkinbakeError):
    """A bake output cannot be written or read back."""


def check_choice(name: str, value: str, valid: "list[str] | tuple[str, ...] | set[str]") -> str:
    """Return ``value`` if it is one of ``valid``, else raise :class:`ParameterError`.

    The message lists the valid choices, as an unknown method name should.
    """
    if value not in valid:
        choices = ", ".join(sorted(valid))
        raise ParameterError(f"unknown {name} {value!r}; valid: {choices}")
    return value
