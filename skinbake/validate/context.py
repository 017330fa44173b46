"""The state of one validation run: the character, what loaded, the report.

Checks are plain functions ``check(v: Validation, ...)`` that call
:meth:`Validation.add`. :meth:`Validation.run` times each check, records it (a
JUnit test case) and turns an unexpected exception into finding SB-VAL-001,
so one broken check never hides the others; the report is then marked
``crashed`` and the command exits 2 (validation could not fully run).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from skinbake.validate.codes import code_info
from skinbake.validate.findings import FILE, CheckRecord, Finding, Location, Report, Severity


class Validation:
    def __init__(self, character: Path, output_dir: Path | None = None, registry: Any = None):
        self.root = Path(character).resolve()
        self.output_dir = None if output_dir is None else Path(output_dir).resolve()
        self.registry = registry
        self.report = Report(character=self.root, output_dir=self.output_dir)
        self.config: Any = None  # CharacterConfig when the config validated
        self.raw: dict[str, Any] | None = None  # the parsed TOML, even when the schema failed
        self.mesh: Any = None  # SkinMesh (no automatic unwrap) when the mesh loaded
        self.plan: Any = None  # the bake plan when the config validated
        self.manifest: dict[str, Any] | None = None  # the output folder's manifest when it read
        self.chart_masks: dict[tuple[int, int], Any] = {}  # (W, H) -> texels inside UV charts
        self.output_ok: dict[str, Any] = {}  # output name -> (manifest entry, path) of files that hash right
        self._check = ""

    # ------------------------------------------------------------------ paths
    def rel(self, path: Path | str | None) -> str | None:
        """``path`` relative to the character or output folder when inside one."""
        if path is None:
            return None
        p = Path(path)
        for base in (self.root, self.output_dir):
            if base is None:
                continue
            try:
                return p.resolve().relative_to(base).as_posix()
            except ValueError:
                continue
        return str(p)

    # --------------------------------------------------------------- findings
    def add(
        self,
        code: str,
        message: str,
        *,
        file: Path | str | None = None,
        location: Location = FILE,
        count: int = 1,
        severity: Severity | None = None,
    ) -> Finding:
        info = code_info(code)
        finding = Finding(
            code=code,
            severity=info.severity if severity is None else severity,
            message=message,
            file=self.rel(file),
            location=location,
            check=self._check,
            count=int(count),
        )
        self.report.findings.append(finding)
        return finding

    def run(self, name: str, file: Path | str | None, check: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """Run one check, recording it; an exception becomes SB-VAL-001."""
        previous, self._check = self._check, name
        t0 = time.perf_counter()
        try:
            return check(self, *args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - reported as a finding, never hidden
            self.report.crashed = True
            self.add("SB-VAL-001", f"check {name!r} failed: {type(exc).__name__}: {exc}", file=file)
            return None
        finally:
            self.report.checks.append(CheckRecord(name, self.rel(file), time.perf_counter() - t0))
            self._check = previous
