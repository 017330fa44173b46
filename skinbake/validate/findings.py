"""The findings model: what a check reports, where, and how bad it is.

A :class:`Finding` has a stable ``code`` (:mod:`skinbake.validate.codes`), a
``severity``, the ``file`` it concerns (relative to the character folder or
the output folder where possible), a :class:`Location` inside that file
(config key, pixel, vertex, face, edge or output name) and a message. Repeated
occurrences of one defect in one file are one finding with a ``count`` and the
first location, so reports stay short on large meshes.

Severities follow glTF-Validator's numbering (0 error, 1 warning, 2 info).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path
from typing import Any


class Severity(IntEnum):
    ERROR = 0
    WARNING = 1
    INFO = 2

    @property
    def label(self) -> str:
        return self.name.lower()


@dataclass(frozen=True)
class Location:
    """Where in a file. ``kind``: key | pixel | vertex | face | edge | output | file."""

    kind: str
    value: Any = None
    channel: int | None = None

    def describe(self) -> str:
        if self.kind == "key":
            return f"key '{self.value}'"
        if self.kind == "pixel":
            x, y = self.value
            return f"pixel (x={x}, y={y})" + ("" if self.channel is None else f" channel {self.channel}")
        if self.kind == "edge":
            a, b = self.value
            return f"edge (vertex {a}, vertex {b})"
        if self.kind in ("vertex", "face", "output", "line"):
            return f"{self.kind} {self.value}"
        return ""

    def as_json(self) -> dict[str, Any]:
        if self.kind == "file":
            return {}
        out: dict[str, Any] = {self.kind: list(self.value) if isinstance(self.value, tuple) else self.value}
        if self.channel is not None:
            out["channel"] = self.channel
        return out

    def pointer(self) -> str | None:
        """JSON pointer (RFC 6901) for config keys, as glTF-Validator gives for JSON paths."""
        if self.kind != "key":
            return None
        parts = str(self.value).replace("[", ".").replace("]", "").split(".")
        return "/" + "/".join(p.replace("~", "~0").replace("/", "~1") for p in parts if p != "")


FILE = Location("file")


def at_key(key: str) -> Location:
    return Location("key", key)


def at_pixel(x: int, y: int, channel: int | None = None) -> Location:
    return Location("pixel", (int(x), int(y)), None if channel is None else int(channel))


def at_vertex(i: int) -> Location:
    return Location("vertex", int(i))


def at_face(i: int) -> Location:
    return Location("face", int(i))


def at_edge(a: int, b: int) -> Location:
    return Location("edge", (int(a), int(b)))


def at_output(name: str) -> Location:
    return Location("output", name)


def at_line(n: int) -> Location:
    return Location("line", int(n))


@dataclass(frozen=True)
class Finding:
    code: str
    severity: Severity
    message: str
    file: str | None = None
    location: Location = FILE
    check: str = ""
    count: int = 1

    def describe(self) -> str:
        where = ": ".join(s for s in (self.file or "", self.location.describe()) if s)
        return f"{self.severity.label:7s} {self.code} {where + ': ' if where else ''}{self.message}"

    def as_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "code": self.code,
            "message": self.message,
            "severity": int(self.severity),
        }
        ptr = self.location.pointer()
        if ptr is not None:
            d["pointer"] = ptr
        if self.file is not None:
            d["file"] = self.file
        loc = self.location.as_json()
        if loc:
            d["location"] = loc
        if self.count != 1:
            d["count"] = self.count
        d["check"] = self.check
        return d


@dataclass(frozen=True)
class CheckRecord:
    """One check that ran (a JUnit test case): its name, the file it examined, and seconds."""

    name: str
    file: str | None
    seconds: float


@dataclass
class Report:
    """Everything one validation found."""

    character: Path
    output_dir: Path | None = None
    findings: list[Finding] = field(default_factory=list)
    checks: list[CheckRecord] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)
    crashed: bool = False

    def count(self, severity: Severity) -> int:
        return sum(1 for f in self.findings if f.severity == severity)

    @property
    def errors(self) -> list[Finding]:
        return [f for f in self.findings if f.severity == Severity.ERROR]

    @property
    def warnings(self) -> list[Finding]:
        return [f for f in self.findings if f.severity == Severity.WARNING]

    def codes(self) -> set[str]:
        return {f.code for f in self.findings}

    def by_code(self, code: str) -> list[Finding]:
        return [f for f in self.findings if f.code == code]

    def failed(self, *, warnings_as_errors: bool = False) -> bool:
        return bool(self.errors) or (warnings_as_errors and bool(self.warnings))

    def exit_code(self, *, warnings_as_errors: bool = False) -> int:
        """0 no errors, 1 errors (or warnings with ``warnings_as_errors``), 2 a check could not run."""
        if self.crashed:
            return 2
        return 1 if self.failed(warnings_as_errors=warnings_as_errors) else 0
