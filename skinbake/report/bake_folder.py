"""Reading a bake output folder through its ``manifest.json`` (format in contracts.md).

Used by the report, the preview renderer and the shader-constant generator.
Only reads; the runner owns writing. Every error names the folder or file. A manifest
without the format's structure, or naming a file outside its folder, is refused when the
folder is opened; an output whose content no longer matches its manifest hash (replaced or
damaged since the bake) is refused when it is loaded, as validate's SB-OUT-005 reports it:
nothing presents a file the bake did not write as its output.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from skinbake.errors import InputError, OutputError

MANIFEST_NAME = "manifest.json"


@dataclass(frozen=True)
class BakeFolder:
    """A bake output folder and its manifest."""

    root: Path
    manifest: dict[str, Any]
    #: outputs whose hash :meth:`load` checked, by (name, mtime_ns, size): the report's sections, the
    #: preview and the shader generator load the same outputs again
    _verified: set = field(default_factory=set, compare=False, repr=False)
    #: names whose loaded content :meth:`load` keeps (:meth:`keep_loaded`), and what it kept, by name:
    #: (stamp, content)
    _keep: set = field(default_factory=set, compare=False, repr=False)
    _kept: dict = field(default_factory=dict, compare=False, repr=False)

    def keep_loaded(self, names) -> None:
        """Keep the content of these outputs once loaded, and return it (read-only) on later loads of
        an unchanged file: the report's output cards load every image, and the preview loads many of
        them again (the scanned head's report at 4096^2 read 36 images, 7.1 s of a 13.3 s cProfile run;
        keeping them took the report from 11.2 to 8.4 s, Dec 25 2026)."""
        self._keep.update(names)

    @classmethod
    def open(cls, out_dir: Path | str) -> "BakeFolder":
        root = Path(out_dir)
        path = root / MANIFEST_NAME
        if not root.is_dir():
            raise InputError(f"{root}: " + ("a file, not a bake output folder" if root.exists()
                                            else "bake output folder not found"))
        if not path.is_file():
            raise InputError(f"{path}: no manifest; is {root} a skinbake output folder? (run `skinbake bake` first)")
        try:
            manifest = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"{path}: not a valid manifest: {exc}") from None
        if not isinstance(manifest, dict) or manifest.get("format") != "skinbake-manifest":
            raise InputError(f"{path}: not a skinbake manifest (format {manifest.get('format')!r})"
                             if isinstance(manifest, dict) else f"{path}: not a skinbake manifest")
        from skinbake.pipeline.manifest import output_path, structure_problem

        problem = structure_problem(manifest)
        if problem is not None:
            raise InputError(f"{path}: key {problem[0]!r}: {problem[1]}", file=path, key=problem[0])
        for i, o in enumerate(manifest.get("outputs") or []):
            if output_path(root, o.get("path")) is None:
                raise InputError(f"{path}: key 'outputs[{i}].path': {o.get('path')!r} is not a file of the output "
                                 "folder (a relative path inside it)", file=path, key=f"outputs[{i}].path")
        return cls(root=root, manifest=manifest)

    @property
    def outputs(self) -> list[dict[str, Any]]:
        return list(self.manifest.get("outputs") or [])

    @property
    def passes(self) -> dict[str, dict[str, Any]]:
        return dict(self.manifest.get("passes") or {})

    @property
    def warnings(self) -> list[dict[str, Any]]:
        return list(self.manifest.get("warnings") or [])

    def output(self, name: str) -> dict[str, Any] | None:
        for o in self.outputs:
            if o.get("name") == name:
                return o
        return None

    def missing_outputs(self) -> list[Path]:
        """Files of outputs the manifest lists that are not in the folder (deleted, or an interrupted
        copy): a reader that skipped them would present an incomplete bake as a complete one."""
        return [self.root / o["path"] for o in self.outputs if not (self.root / o["path"]).exists()]

    def require_complete(self, what: str) -> None:
        """Raise :class:`InputError` naming the first missing output file (:meth:`missing_outputs`)."""
        missing = self.missing_outputs()
        if missing:
            more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
            raise InputError(f"{missing[0]}: output listed in {self.root / MANIFEST_NAME} is missing{more}: the "
                             f"bake is incomplete; {what}; bake again (skinbake bake CHARACTER -o {self.root})",
                             file=missing[0])

    def has(self, name: str) -> bool:
        out = self.output(name)
        return out is not None and self.path(name).exists()

    def path(self, name: str) -> Path:
        out = self.output(name)
        if out is None:
            raise OutputError(f"{self.root}: the manifest has no output {name!r}")
        return self.root / out["path"]

    def data(self, name: str) -> dict[str, Any]:
        out = self.output(name)
        return dict((out or {}).get("data") or {})

    def params(self, name: str) -> dict[str, Any]:
        out = self.output(name)
        return dict((out or {}).get("params") or {})

    def load(self, name: str) -> Any:
        """An output's content: image -> float32 (H, W, C); array -> ndarray; json -> object; file -> Path."""
        out = self.output(name)
        path = self.path(name)
        if not path.exists():
            raise InputError(f"{path}: output {name!r} listed in the manifest is missing")
        want = (out or {}).get("hash")
        st = path.stat()
        stamp = (name, st.st_mtime_ns, st.st_size)
        kept = self._kept.get(name)
        if kept is not None and kept[0] == stamp:
            return kept[1]
        value = self._load(name, out, path, want, stamp)
        if name in self._keep and hasattr(value, "flags"):
            value.flags.writeable = False  # (shared between readers: none may change it)
            self._kept[name] = (stamp, value)
        return value

    def _load(self, name: str, out: dict[str, Any] | None, path: Path, want: str | None, stamp: tuple) -> Any:
        if want and stamp not in self._verified:
            from skinbake.io.atomic import file_hash

            if file_hash(path) != want:
                raise InputError(f"{path}: output {name!r} does not match its manifest hash: replaced or damaged "
                                 "since the bake (validate: SB-OUT-005); bake again")
            self._verified.add(stamp)
        kind = (out or {}).get("kind", "image")
        if kind == "image":
            from skinbake.io.images import read_image

            enc = out.get("encoding", "linear")
            return read_image(path, encoding="srgb" if enc == "srgb" else "linear", what=name)
        try:
            if kind == "array":
                import numpy as np

                return np.load(path, allow_pickle=False)
            if kind == "json":
                return json.loads(path.read_text(encoding="utf-8"))
        except (ValueError, OSError, UnicodeDecodeError) as exc:  # (JSONDecodeError is a ValueError)
            raise InputError(f"{path}: output {name!r} cannot be read as {kind}: {exc}") from None
        return path

    def config_path(self) -> Path | None:
        cfg = self.manifest.get("config")
        if not cfg:
            return None
        p = Path(cfg)
        if not p.is_absolute() and not p.exists():
            p = self.root / p
        return p
