"""Checks of ``skinbake.toml``: syntax, schema, paths, and what the scene asks for.

Unlike :func:`skinbake.pipeline.config.load_config`, which stops at the first
error, these checks report every schema error (pydantic collects them all),
every bad path, and then the semantic problems a schema cannot see (a zero
light direction, an explicitly requested effect that cannot be baked, a
power-of-two requirement the resolution breaks).
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from skinbake.errors import SkinbakeError
from skinbake.validate.context import Validation
from skinbake.validate.findings import at_key, at_line

CONFIG_NAME = "skinbake.toml"
TEXTURE_KEYS = ("albedo", "irradiance", "normal", "detail_normal", "displacement", "specular")

#: Displacement scales beyond this are not skin relief (mm per unit map value).
MAX_PLAUSIBLE_DISPLACEMENT_MM = 20.0


def _split_key(message: str) -> tuple[str, str]:
    """(the key a ``key '<key>': <what>`` message names, or "", the message without that prefix)."""
    m = re.match(r"key '([^']*)': ", message)
    return (m.group(1), message[m.end():]) if m else ("", message)


def _without_file(message: str) -> str:
    """A backbone error message without its leading ``<file>: `` (the finding names the file)."""
    head, sep, tail = message.partition(": ")
    return tail if sep and (head.endswith(CONFIG_NAME) or "/" in head) else message


def referenced_paths(raw: dict[str, Any]) -> list[tuple[str, str]]:
    """(config key, relative path) of every file the raw config names."""
    out: list[tuple[str, str]] = []
    mesh = raw.get("mesh")
    if isinstance(mesh, dict) and isinstance(mesh.get("path"), str):
        out.append(("mesh.path", mesh["path"]))
    textures = raw.get("textures")
    if isinstance(textures, dict):
        for key in TEXTURE_KEYS:
            tc = textures.get(key)
            if isinstance(tc, dict):
                for field in ("path", "mask"):
                    if isinstance(tc.get(field), str):
                        out.append((f"textures.{key}.{field}", tc[field]))
    return out


def check_syntax(v: Validation) -> None:
    file = v.root / CONFIG_NAME
    if not file.is_file():
        v.add("SB-CFG-001", f"no {CONFIG_NAME} in {v.root}", file=CONFIG_NAME)
        return
    try:
        v.raw = tomllib.loads(file.read_text(encoding="utf-8-sig"))  # (a BOM: Notepad)
    except UnicodeDecodeError:
        v.add("SB-CFG-002", "not UTF-8 text", file=CONFIG_NAME)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        loc = at_line(int(m.group(1))) if m else at_key("")
        v.add("SB-CFG-002", f"not valid TOML: {exc}", file=CONFIG_NAME, location=loc)


def check_schema(v: Validation) -> bool:
    """Every schema error; True when the raw config satisfies the schema."""
    from pydantic import ValidationError

    from skinbake.pipeline.config import error_message, key_path, schema_errors, schema_model, validate_strict

    model = schema_model(v.registry)
    try:
        validate_strict(model, v.raw)
    except ValidationError as exc:
        for err in schema_errors(exc, model):
            key = key_path(err["loc"])
            code = {"extra_forbidden": "SB-CFG-003", "missing": "SB-CFG-004"}.get(err["type"], "SB-CFG-005")
            v.add(code, error_message(err), file=CONFIG_NAME, location=at_key(key))
        return False
    return True


def check_paths(v: Validation) -> bool:
    """Paths stay inside the folder and name existing files; True when all do."""
    from skinbake.pipeline.config import leaves_folder

    ok = True
    for key, rel in referenced_paths(v.raw or {}):
        if Path(rel).is_absolute():
            v.add("SB-CFG-006", f"path {rel!r} must be relative to the character folder",
                  file=CONFIG_NAME, location=at_key(key))
            ok = False
            continue
        if leaves_folder(v.root, rel):  # (lexically, as the bake: a symlink inside is allowed)
            v.add("SB-CFG-006", f"path {rel!r} leaves the character folder", file=CONFIG_NAME, location=at_key(key))
            ok = False
            continue
        target = v.root / rel
        if not target.is_file():
            what = "is a folder, not a file" if target.is_dir() else "file not found"
            v.add("SB-CFG-007", f"{what}: {rel}", file=CONFIG_NAME, location=at_key(key))
            ok = False
        elif key == "mesh.path":
            ok = _check_buffers(v, target, rel) and ok
    return ok


def _check_buffers(v: Validation, mesh: Path, rel: str) -> bool:
    """A ``.gltf``'s external buffers (:func:`skinbake.io.meshes.mesh_companions`) stay inside the
    folder and exist, as the bake requires (:func:`skinbake.pipeline.config.load_config`)."""
    import os

    from skinbake.io.meshes import mesh_companions
    from skinbake.pipeline.config import leaves_folder

    ok = True
    for buf in mesh_companions(mesh):
        if leaves_folder(v.root, str(buf)):
            v.add("SB-CFG-006", f"a buffer {rel} refers to leaves the character folder: {os.path.normpath(buf)}",
                  file=CONFIG_NAME, location=at_key("mesh.path"))
            ok = False
        elif not buf.is_file():
            v.add("SB-CFG-007", f"a buffer {rel} refers to: file not found: {os.path.normpath(buf)}",
                  file=CONFIG_NAME, location=at_key("mesh.path"))
            ok = False
    return ok


def check_load(v: Validation) -> None:
    """Load the validated config (runs the profile's own parameter checks)."""
    from skinbake.pipeline.config import load_config

    try:
        v.config = load_config(v.root, v.registry)
    except SkinbakeError as exc:
        key, what = _split_key(_without_file(str(exc)))
        if key.startswith("scene.lights[") and key.endswith("].direction"):
            code = "SB-CFG-013"
        elif key == "output.resolution" and "power of two" in what:
            code = "SB-CFG-009"
        else:
            profile = key == "profile" or key.startswith("profile.")
            code = "SB-CFG-008" if profile else "SB-CFG-005"
            key = key if profile else ""
        v.add(code, what, file=CONFIG_NAME, location=at_key(key))


def check_semantics(v: Validation) -> None:
    cfg = v.config
    disp = cfg.textures.displacement
    if disp is not None:
        if disp.scale_mm == 0:
            v.add("SB-CFG-014", "scale_mm = 0: the displacement map has no effect",
                  file=CONFIG_NAME, location=at_key("textures.displacement.scale_mm"))
        elif abs(disp.scale_mm) > MAX_PLAUSIBLE_DISPLACEMENT_MM:
            v.add("SB-CFG-014", f"scale_mm = {disp.scale_mm} mm is not skin relief "
                  f"(expected |scale_mm| <= {MAX_PLAUSIBLE_DISPLACEMENT_MM}); check the units",
                  file=CONFIG_NAME, location=at_key("textures.displacement.scale_mm"))
    detail = cfg.textures.detail_normal
    if detail is not None:
        from skinbake.normals.tiling import tiling_note

        note = tiling_note(detail.tiling, cfg.output.size)
        if note:
            v.add("SB-CFG-016", note, file=CONFIG_NAME, location=at_key("textures.detail_normal.tiling"))


def check_plan(v: Validation) -> None:
    from skinbake.pipeline.planner import make_plan

    try:
        v.plan = make_plan(v.config, v.registry)
    except SkinbakeError as exc:
        key, what = _split_key(_without_file(str(exc)))
        profile = key.startswith("profile")
        v.add("SB-CFG-008" if profile else "SB-CFG-010", what, file=CONFIG_NAME,
              location=at_key(key if profile else "scene"))
        return
    for effect, reason in v.plan.skipped:
        v.add("SB-CFG-011", f"effect {effect} not baked: {reason}", file=CONFIG_NAME, location=at_key("scene"))
    if not v.plan.effects:
        v.add("SB-CFG-012", "no lights, no effects, no environment: nothing would be baked",
              file=CONFIG_NAME, location=at_key("scene"))
    elif v.plan.passes:
        from skinbake.pipeline import memory

        w, h = v.config.output.size
        summary = f"{len(v.plan.passes)} pass(es): {', '.join(v.plan.names)}"
        peak = memory.plan_peak(v.plan.passes, v.config)
        if peak is not None:
            summary += f"; estimated peak memory {peak[0] / memory.GIB:.1f} GiB ({peak[1]} at {w}x{h})"
        v.add("SB-CFG-015", summary, file=CONFIG_NAME)
        avail = memory.available_bytes() if peak is not None else None
        if peak is not None and avail is not None and peak[0] > avail:
            v.add("SB-CFG-017", f"pass {peak[1]!r} at output.resolution {w}x{h} needs about {peak[0] / memory.GIB:.1f} "
                  f"GiB of memory and this machine has {avail / memory.GIB:.1f} GiB available: a bake here fails "
                  "before that pass starts (lower output.resolution, or bake on a machine with more memory)",
                  file=CONFIG_NAME, location=at_key("output.resolution"))


def check_config(v: Validation) -> None:
    """All config checks, in order; leaves ``v.config`` set when the config is valid."""
    v.run("config.syntax", CONFIG_NAME, check_syntax)
    if v.raw is None:
        return
    schema_ok = v.run("config.schema", CONFIG_NAME, check_schema)
    paths_ok = v.run("config.paths", CONFIG_NAME, check_paths)
    if not (schema_ok and paths_ok):
        return
    v.run("config.load", CONFIG_NAME, check_load)
    if v.config is None:
        return
    v.run("config.semantics", CONFIG_NAME, check_semantics)
    v.run("config.plan", CONFIG_NAME, check_plan)
