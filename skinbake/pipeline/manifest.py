"""``manifest.json``: what a bake produced, from what, and what the shader needs.

Format (``format_version`` 1)::

    {"format": "skinbake-manifest", "format_version": 1, "skinbake_version": "...",
     "character": "...", "config": "/abs/skinbake.toml", "config_hash": "...",
     "mesh": {"uv_generated": false, ...},
     "plan": [{"pass": ..., "reason": ...}],
     "passes": {name: {"version", "key", "params", "inputs": {key: {"path", "hash"}},
                       "needs", "outputs", "seconds", "status"}},
     "outputs": [{"name", "path", "pass", "kind", "format", "encoding", "units", "hash",
                  "params", "data", "width", "height", "channels", "description"}],
     "warnings": [{"pass", "message"}]}

``path`` is relative to the output folder. The manifest is written atomically
and only when its content changes, so a no-op rebake touches nothing.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from skinbake.io.atomic import write_text_atomic

MANIFEST_NAME = "manifest.json"
FORMAT = "skinbake-manifest"
FORMAT_VERSION = 1


def dumps(manifest: dict[str, Any]) -> str:
    return json.dumps(manifest, indent=2, sort_keys=False, allow_nan=False) + "\n"


def output_path(out_dir: Path, rel: Any) -> Path | None:
    """``out_dir / rel`` when ``rel`` is a relative path that stays inside ``out_dir`` (lexically, and
    after resolving links), else None: a manifest's paths name files of its own folder only."""
    if not isinstance(rel, str) or not rel or Path(rel).is_absolute():
        return None
    root = Path(out_dir).resolve()
    target = (root / rel).resolve()
    if target == root or root not in target.parents:
        return None
    return root / rel


def structure_problem(data: Any) -> tuple[str, str] | None:
    """(key, what is wrong) for the first part of a parsed manifest that does not have the format's
    structure (the types above; ``format`` and ``format_version`` not checked here), or None. A
    hand-edited manifest with ``"warnings": "w"`` or ``"mesh": [1]`` crashed the next bake."""
    if not isinstance(data, dict):
        return "", "the manifest is not a JSON object"
    for key, kind in (("outputs", list), ("passes", dict)):
        if not isinstance(data.get(key), kind):
            return key, f'"{key}" is missing or not {"a list" if kind is list else "an object"}'
    for key, kind in (("warnings", list), ("plan", list), ("mesh", dict)):
        if key in data and not isinstance(data[key], kind):
            return key, f'"{key}" is not {"a list" if kind is list else "an object"}'
    for i, o in enumerate(data["outputs"]):
        if not isinstance(o, dict) or not all(isinstance(o.get(k), str) for k in ("name", "path", "pass")):
            return f"outputs[{i}]", 'is not an object with a "name", a "path" and a "pass" (strings)'
        if not isinstance(o.get("data", {}), dict):
            return f"outputs[{i}].data", "is not an object"
    for name, entry in data["passes"].items():
        inputs = entry.get("inputs", {}) if isinstance(entry, dict) else None
        if not isinstance(inputs, dict) or not all(isinstance(r, dict) for r in inputs.values()):
            return f"passes.{name}", 'is not an object with an "inputs" object of {path, hash}'
    for key, kinds in (("warnings", ("pass", "message")), ("plan", ("pass",))):
        for i, item in enumerate(data.get(key, [])):
            if not isinstance(item, dict) or not all(isinstance(item.get(k), str) for k in kinds):
                return f"{key}[{i}]", f"is not an object with {' and '.join(repr(k) for k in kinds)} (strings)"
    return None


def read_manifest(out_dir: Path) -> dict[str, Any] | None:
    """The manifest in ``out_dir``, or None when absent, unreadable or not of the format's structure
    (:func:`structure_problem`; then nothing is cached and the bake starts afresh).

    Output entries whose path leaves ``out_dir`` (:func:`output_path`: absolute, ``..``, a link out)
    are dropped: the runner deletes the files of stale entries, and a tampered or foreign manifest
    must not make it delete, or trust, a file elsewhere."""
    path = Path(out_dir) / MANIFEST_NAME
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != FORMAT or structure_problem(data) is not None:
        return None
    data["outputs"] = [o for o in data["outputs"] if output_path(out_dir, o["path"])]
    return data


def write_manifest(out_dir: Path, manifest: dict[str, Any]) -> bool:
    """Write the manifest if its content differs from what is on disk. Returns True if written."""
    path = Path(out_dir) / MANIFEST_NAME
    text = dumps(manifest)
    try:
        if path.read_text(encoding="utf-8") == text:
            return False
    except OSError:
        pass
    write_text_atomic(path, text)
    return True


def output_entry(manifest: dict[str, Any], name: str) -> dict[str, Any] | None:
    for entry in manifest.get("outputs", []):
        if entry.get("name") == name:
            return entry
    return None
