"""Run a plan: cache check, pass execution, atomic commit, manifest.

Cache key of a pass (content hashes, never timestamps): BLAKE2b of the JSON of
its name, version, declared params, its settings section, the output settings,
the config entries of the inputs it reads, the content hash of every input
file it reads, and the keys of the passes it needs. A pass whose key matches
the previous manifest and whose outputs are all present with their recorded
hashes is not rerun and its files are not touched.

Atomicity: a pass's outputs are staged as temporary files in their final
folders and renamed into place only after ``run`` returns; if it raises, the
temporaries are deleted and the previous outputs (and their manifest entries)
stay as they were.

``only`` (``--only``) bakes part of the plan: the passes outside it keep their
previous manifest entries, warnings and files, as a failed pass does; only a
full bake removes the outputs of passes the plan no longer has.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from skinbake import __version__, signals
from skinbake.errors import InputError, OutputError, PipelineError, SkinbakeError
from skinbake.io.atomic import file_hash, folder_lock, make_folder, remove_stale_temps, temp_path_for
from skinbake.pipeline import manifest as mf
from skinbake.pipeline.config import CharacterConfig, NormalMapConfig, load_config
from skinbake.pipeline.pass_api import BakePass, Output, Registry, config_for_pass, image_format
from skinbake.pipeline.planner import Plan, make_plan


def _json_default(obj: Any) -> Any:
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "model_dump"):
        return obj.model_dump(mode="json")
    if isinstance(obj, (set, frozenset, tuple)):
        return list(obj)
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


def to_jsonable(obj: Any) -> Any:
    return json.loads(json.dumps(obj, default=_json_default, allow_nan=False))


def _hash_json(obj: Any) -> str:
    text = json.dumps(obj, default=_json_default, sort_keys=True, allow_nan=False)
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


class _NullProgress:
    def advance(self, n: int = 1) -> None:
        pass

    def describe(self, text: str) -> None:
        pass


@dataclass
class ProgressSink:
    """Progress on stderr through rich, only when stderr is a terminal."""

    enabled: bool = field(default_factory=lambda: sys.stderr.isatty())
    _progress: Any = None

    def __enter__(self) -> "ProgressSink":
        if self.enabled:
            from rich.progress import Progress

            self._progress = Progress(transient=True)
            self._progress.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._progress is not None:
            self._progress.__exit__(*exc)

    def task(self, total: int, description: str) -> Any:
        if self._progress is None:
            return _NullProgress()
        prog = self._progress
        tid = prog.add_task(description, total=total)

        class _Task:
            def advance(self, n: int = 1) -> None:
                prog.advance(tid, n)

            def describe(self, text: str) -> None:
                prog.update(tid, description=text)

        return _Task()


@dataclass
class _Staged:
    output: Output
    tmp: Path
    final: Path
    fmt: str
    data: dict[str, Any]


class BakeContext:
    """The :class:`skinbake.pipeline.pass_api.PassContext` the runner gives a pass."""

    def __init__(self, session: "_Session", bake_pass: BakePass, params: dict[str, Any]):
        self._s = session
        self._pass = bake_pass
        self.config: CharacterConfig = config_for_pass(session.config, bake_pass)
        self.settings = session.config.section(bake_pass.section_name)
        self.params = params
        self.out_dir = session.out_dir
        self._outputs = {o.name: o for o in bake_pass.outputs_for(session.config)}
        self.staged: dict[str, _Staged] = {}

    # ---- inputs ---------------------------------------------------------
    def mesh(self):
        return self._s.mesh()

    def has_texture(self, key: str) -> bool:
        return self.config.texture_config(key) is not None

    def texture(self, key: str):
        return self._s.texture(key)

    def resolution(self) -> tuple[int, int]:
        return self.config.output.size

    def load(self, output_name: str) -> Any:
        return self._s.load(output_name)

    def output_data(self, output_name: str) -> dict[str, Any]:
        entry = self._s.entry(output_name)
        return dict(entry.get("data") or {})

    # ---- outputs --------------------------------------------------------
    def _declared(self, name: str) -> Output:
        out = self._outputs.get(name)
        if out is None:
            raise PipelineError(
                f"pass {self._pass.name!r} wrote undeclared output {name!r}; declared: {', '.join(self._outputs)}"
            )
        if name in self.staged:
            raise PipelineError(f"pass {self._pass.name!r} wrote output {name!r} twice")
        return out

    def _stage(self, out: Output, final: Path, fmt: str, data: dict[str, Any] | None) -> Path:
        # the staged file is made and listed in one step: a cancelling signal between the two left
        # it behind (the list is what a cancelled pass discards; signals.deferred)
        with signals.deferred():
            tmp = temp_path_for(final)
            self.staged[out.name] = _Staged(out, tmp, final, fmt, to_jsonable(data or {}))
        return tmp

    def write_image(self, name: str, array, *, data: dict[str, Any] | None = None) -> None:
        from skinbake.io.images import clamped, image_format_extension, write_image

        out = self._declared(name)
        fmt = image_format(out, self.config)
        final = self.out_dir / (out.filename + image_format_extension(fmt))
        tmp = self._stage(out, final, fmt, data)
        meta = {
            "pass": self._pass.name,
            "pass_version": self._pass.version,
            "output": name,
            "units": out.units,
            "params": to_jsonable(self.params),
            "skinbake_version": __version__,
            "character": self.config.name,
        }
        if data:
            meta["data"] = to_jsonable(data)
        enc = "srgb" if out.encoding == "srgb" else "linear"
        compression = self.config.output.exr_compression if fmt.startswith("exr") else "zip"  # (unused for PNG)
        write_image(tmp, array, fmt=fmt, encoding=enc, metadata=meta, compression=compression)
        lost = clamped(array, fmt)
        if lost is not None:  # written, but not as computed: say so (a wider format stores it)
            key = None if out.format else ("output.color_format" if out.encoding == "srgb" else "output.data_format")
            hint = f"; {key} = \"exr-float\" keeps them" if key else ""
            self.warn(f"{final.relative_to(self.out_dir).as_posix()}: {lost}{hint}")

    def write_array(self, name: str, array, *, data: dict[str, Any] | None = None) -> None:
        import numpy as np

        out = self._declared(name)
        arr = np.asarray(array)
        if arr.dtype.kind == "f" and not np.isfinite(arr).all():
            idx = int(np.argwhere(~np.isfinite(arr.reshape(-1)))[0, 0])
            raise OutputError(f"pass {self._pass.name!r}: output {name!r} has a non-finite value at index {idx}")
        final = self.out_dir / (out.filename if out.filename.endswith(".npy") else out.filename + ".npy")
        tmp = self._stage(out, final, "npy", data)
        with open(tmp, "wb") as fh:
            np.save(fh, arr, allow_pickle=False)

    def write_json(self, name: str, obj: Any, *, data: dict[str, Any] | None = None) -> None:
        out = self._declared(name)
        final = self.out_dir / (out.filename if out.filename.endswith(".json") else out.filename + ".json")
        tmp = self._stage(out, final, "json", data)
        try:
            text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False)
        except ValueError as exc:
            raise OutputError(f"pass {self._pass.name!r}: output {name!r} is not finite JSON: {exc}") from None
        tmp.write_text(text + "\n", encoding="utf-8")

    def write_file(self, name: str, writer: Callable[[Path], None], *, data: dict[str, Any] | None = None) -> None:
        out = self._declared(name)
        final = self.out_dir / out.filename
        tmp = self._stage(out, final, Path(out.filename).suffix.lstrip(".") or "file", data)
        writer(tmp)

    def warn(self, message: str) -> None:
        self._s.warn(self._pass.name, message)

    def progress(self, total: int, description: str = ""):
        return self._s.progress.task(total, description or self._pass.name)

    def discard(self) -> None:
        for st in self.staged.values():
            with contextlib.suppress(FileNotFoundError):
                st.tmp.unlink()
        self.staged.clear()


@dataclass
class PassReport:
    name: str
    status: str  # "baked" | "cached"
    seconds: float
    reason: str
    outputs: list[str]


@dataclass
class BakeResult:
    config: CharacterConfig
    out_dir: Path
    plan: Plan
    passes: list[PassReport]
    manifest: dict[str, Any]
    manifest_written: bool
    warnings: list[dict[str, str]]
    inputs_read: list[Path]

    @property
    def baked(self) -> list[str]:
        return [p.name for p in self.passes if p.status == "baked"]

    @property
    def cached(self) -> list[str]:
        return [p.name for p in self.passes if p.status == "cached"]

    def summary(self) -> dict[str, Any]:
        return {
            "status": "ok",  # (a failed bake's --json is {"status": "failed", "error": ...}: skinbake.cli)
            "character": self.config.name,
            "output_dir": str(self.out_dir),
            "manifest": str(self.out_dir / mf.MANIFEST_NAME),
            "passes": [
                {"pass": p.name, "status": p.status, "seconds": round(p.seconds, 4), "reason": p.reason,
                 "outputs": p.outputs}
                for p in self.passes
            ],
            "skipped": [{"effect": e, "reason": r} for e, r in self.plan.skipped],
            "outputs": [{"name": o["name"], "path": o["path"]} for o in self.manifest["outputs"]],
            "warnings": self.warnings,
            "baked": self.baked,
            "cached": self.cached,
        }


class _Session:
    """State shared by the passes of one bake: loaded inputs, hashes, outputs so far."""

    def __init__(self, config: CharacterConfig, out_dir: Path, progress: ProgressSink, echo: Callable[[str], None]):
        self.config = config
        self.out_dir = out_dir
        self.progress = progress
        self.echo = echo
        self._mesh = None
        self._textures: dict[str, Any] = {}
        self._hashes: dict[Path, str] = {}
        self.entries: dict[str, dict[str, Any]] = {}
        self.warnings: list[dict[str, str]] = []
        self.mesh_info: dict[str, Any] = {}

    def warn(self, pass_name: str, message: str) -> None:
        w = {"pass": pass_name, "message": message}
        if w not in self.warnings:
            self.warnings.append(w)
            self.echo(f"skinbake: warning: {pass_name}: {message}")

    def input_hash(self, path: Path) -> str:
        if path not in self._hashes:
            self._hashes[path] = file_hash(path)
        return self._hashes[path]

    @property
    def mesh_loaded(self) -> bool:
        """Whether a pass of this run loaded the mesh."""
        return self._mesh is not None

    def mesh(self):
        if self._mesh is None:
            from skinbake.io.meshes import load_mesh

            cfg = self.config.mesh
            with _about(self.config.path(cfg.path), "mesh.path"):
                self._mesh = load_mesh(self.config.path(cfg.path), cfg.mm_per_unit, unwrap=cfg.unwrap_if_missing,
                                       flip_v=cfg.flip_v)
            if self._mesh.uv_generated:
                self.warn("mesh", f"{cfg.path} has no UVs: generated a UV unwrap with xatlas (recorded in the manifest)")
            for note in self._mesh.extras.get("load_warnings", []):  # (parts of the file not read)
                self.warn("mesh", note)
            from skinbake.geometry.scale import scale_problem

            self._mesh = self._outward(self._mesh)
            problem = scale_problem(self._mesh.positions_mm, cfg.mm_per_unit)
            if problem:
                self.warn("mesh", f"{self.config.file}: key 'mesh.mm_per_unit': {problem}: every length the bake "
                          "uses (blur widths, curvature, thickness) is scaled by it (validate: SB-MSH-015)")
            self.mesh_info = {"uv_generated": bool(self._mesh.uv_generated),
                              "vertices": int(len(self._mesh.positions_mm)),
                              "faces": int(len(self._mesh.faces))}
        return self._mesh

    def _outward(self, mesh):
        """``mesh`` with its faces wound outward (:mod:`skinbake.geometry.orientation`): a closed,
        consistently wound mesh with a negative signed volume is flipped (its thickness, displacement
        and normals would point into the head), with a warning; inconsistent winding is warned about
        (validate: SB-MSH-018, SB-MSH-014)."""
        import dataclasses

        from skinbake.geometry.orientation import mesh_orientation

        orient = mesh_orientation(mesh)
        name = self.config.mesh.path
        if orient.inconsistent:
            self.warn("mesh", f"{name}: {orient.inconsistent} edge(s) are traversed in the same direction by two "
                      "faces: neighbouring faces are wound oppositely, and thickness, displacement and normals "
                      "follow each face's winding (validate: SB-MSH-014)")
        flip = orient.inward_faces
        if flip is None or not len(flip):
            return mesh
        if len(flip) == len(mesh.faces):
            self.warn("mesh", f"{name}: the faces are wound inward (signed volume {orient.volume_mm3:.4g} mm^3 < 0): "
                      "flipped for the bake, so that thickness, displacement and normals point out "
                      "(validate: SB-MSH-018)")
        else:  # a separate part wound inward (an eye, teeth), not the whole mesh
            self.warn("mesh", f"{name}: {orient.inward_part_count} closed part(s) of the mesh ({len(flip)} of "
                      f"{len(mesh.faces)} faces) are wound inward (negative signed volume): flipped for the bake, so "
                      "that thickness, displacement and normals point out (validate: SB-MSH-018)")
        faces = mesh.faces.copy()
        faces[flip] = faces[flip][:, ::-1]
        normals = mesh.normals
        if normals is not None:  # the vertices of the flipped faces
            normals = normals.copy()
            turned = np.zeros(len(mesh.positions_mm), dtype=bool)
            turned[mesh.faces[flip].reshape(-1)] = True
            normals[turned] = -normals[turned]
        return dataclasses.replace(mesh, faces=np.ascontiguousarray(faces), normals=normals)

    def texture(self, key: str):
        if key not in self._textures:
            from skinbake.io.images import read_image

            if key.endswith(".mask"):
                base = key.split(".")[0]
                path = self.config.path(getattr(self.config.texture_config(base), "mask"))
                cfg_key = f"textures.{base}.mask"
                with _about(path, cfg_key):
                    img = read_image(path, encoding="linear", what=cfg_key)
            else:
                tc = self.config.texture_config(key)
                if tc is None:
                    raise InputError(f"{self.config.file}: textures.{key} is not declared")
                path = self.config.path(tc.path)
                cfg_key = f"textures.{key}.path"
                with _about(path, cfg_key):
                    img = read_image(path, encoding=tc.encoding, what=f"textures.{key}")
            if not np.isfinite(img).all():  # (a float file's NaN or inf: every pass would carry it along)
                y, x, *c = np.argwhere(~np.isfinite(img))[0]
                raise InputError(f"{path}: textures.{key} has a non-finite value at texel (x={x}, y={y})"
                                 + (f" channel {c[0]}" if c else ""), file=path, key=cfg_key)
            self._textures[key] = img
        return self._textures[key]

    def entry(self, name: str) -> dict[str, Any]:
        e = self.entries.get(name)
        if e is None:
            raise PipelineError(f"output {name!r} is not available: the pass producing it did not run in this bake")
        return e

    def load(self, name: str) -> Any:
        e = self.entry(name)
        path = self.out_dir / e["path"]
        kind = e["kind"]
        if kind == "image":
            from skinbake.io.images import read_image

            return read_image(path, encoding="srgb" if e.get("encoding") == "srgb" else "linear", what=name)
        if kind == "array":
            import numpy as np

            return np.load(path, allow_pickle=False)
        if kind == "json":
            return json.loads(path.read_text(encoding="utf-8"))
        return path


def pass_material(config: CharacterConfig, p: BakePass, input_hashes: dict[str, str],
                  keys: dict[str, str]) -> dict[str, Any]:
    """Everything a pass's outputs depend on: its version, parameters, settings section, the
    ``[output]`` keys it reads (:meth:`~skinbake.pipeline.pass_api.BakePass.output_material`), the
    config of the inputs it reads, their content hashes (``input_hashes``, by input key) and the
    keys of the passes it needs (``keys``, by pass name).
    Its hash is the cache key a bake compares (:func:`pass_keys` computes them for a plan)."""
    settings = config.section(p.section_name)
    return {
        "pass": p.name,
        "version": p.version,
        "params": to_jsonable(p.params(config_for_pass(config, p))),
        "settings": settings.model_dump(mode="json") if settings is not None else None,
        "output": p.output_material(config),
        "input_config": _texture_configs(config, p),
        "inputs": input_hashes,
        "needs": {d: keys[d] for d in p.needs if d in keys},
    }


def pass_keys(config: CharacterConfig, plan: Plan, hash_of: Callable[[Path], str]) -> dict[str, str]:
    """The cache key of every pass of ``plan`` (in its order: a key covers those of the passes it
    needs), as the next bake computes them; ``hash_of(path)``: an input's content hash. A pass
    whose parameters cannot be computed is left out (and so are the passes needing it)."""
    keys: dict[str, str] = {}
    planned = {pp.name for pp in plan.passes}
    for pp in plan.passes:
        p = pp.bake_pass
        if any(d not in keys for d in p.needs if d in planned):
            continue
        try:
            hashes = {k: hash_of(v) for k, v in _pass_inputs(config, p).items()}
            keys[p.name] = _hash_json(pass_material(config, p, hashes, keys))
        except Exception:  # noqa: BLE001 - the bake would report it: not this function's concern
            continue
    return keys


def _pass_inputs(config: CharacterConfig, p: BakePass) -> dict[str, Path]:
    paths = config.input_paths()
    keys = list(p.input_keys(config))
    out: dict[str, Path] = {}
    for k in keys:
        for cand, path in paths.items():
            if cand == k or cand.startswith(f"{k}."):  # (a texture's mask, a glTF's buffers)
                out[cand] = path
    return out


@contextlib.contextmanager
def _about(file: Path, key: str):
    """An InputError raised inside that names no file carries ``file`` and the config ``key``
    (``--json`` reports them)."""
    try:
        yield
    except InputError as err:
        if err.file is not None:
            raise
        raise InputError(str(err), file=file, key=key) from None


def _preload_inputs(session: "_Session", config: CharacterConfig, plan: Plan) -> None:
    """Read every texture and the mesh the planned passes read (the session keeps them for the
    passes): a truncated, corrupt or non-finite texture, a normal map that is not one (its channel
    count, :func:`skinbake.passes.detail_normals.check_normal_map`) and a mesh that does not load
    are errors before the first pass, not after the earlier passes have written their outputs into
    a new folder (testers found profile, stretch, the LUTs and the manifest there)."""
    from skinbake.passes.detail_normals import check_normal_map

    reads_mesh = False
    for pp in plan.passes:
        for key in _pass_inputs(config, pp.bake_pass):
            if key == "mesh" or key.startswith("mesh."):
                reads_mesh = True
                continue
            img = session.texture(key)
            tc = None if key.endswith(".mask") else config.texture_config(key)
            if isinstance(tc, NormalMapConfig):
                with _about(config.path(tc.path), f"textures.{key}.path"):
                    check_normal_map(img, f"textures.{key} ({tc.path})", tc.green, tc.encoding)
    if reads_mesh:
        session.mesh()


def _texture_configs(config: CharacterConfig, p: BakePass) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k in p.input_keys(config):
        if k == "mesh":
            out["mesh"] = config.mesh.model_dump(mode="json")
        else:
            tc = config.texture_config(k)
            if tc is not None:
                d = tc.model_dump(mode="json")
                d.pop("path", None)
                out[k] = d
    return out


def _image_shape(path: Path) -> tuple[int | None, int | None, int | None]:
    try:
        from skinbake.io.images import read_info

        info = read_info(path)
        return info.width, info.height, info.channels
    except SkinbakeError:
        return None, None, None


def bake(
    character: Path,
    out_dir: Path,
    *,
    registry: Registry | None = None,
    force: bool = False,
    only: list[str] | None = None,
    echo: Callable[[str], None] | None = None,
    progress: bool | None = None,
    after_pass: Callable[[str], None] | None = None,
    after: Callable[[BakeResult], None] | None = None,
) -> BakeResult:
    """Bake a character folder into ``out_dir``; see the module docstring for caching and atomicity.

    ``echo`` receives user-facing lines (warnings); default prints to stderr.
    ``progress``: None = on when stderr is a terminal.
    ``after``: called with the result while the folder is still locked (the report, the depfile:
    a second bake of the folder waits for them too).
    """
    if registry is None:
        from skinbake.passes import default_registry

        registry = default_registry()
    if echo is None:
        def echo(line: str) -> None:
            print(line, file=sys.stderr)
    config = load_config(character, registry)
    plan = make_plan(config, registry, only=only)
    out_dir = Path(out_dir).resolve()
    if out_dir == config.file.parent.resolve():  # outputs among the inputs: validate and the next bake
        raise OutputError(f"{out_dir}: the output folder is the character folder itself; bake into a folder "
                          f"of its own (-o), e.g. {out_dir / 'build'}")
    make_folder(out_dir, "output folder")
    with folder_lock(out_dir, echo):  # one bake at a time per folder (make, CI jobs, two terminals)
        result = _bake_into(config, plan, out_dir, force=force, only=only, echo=echo, progress=progress,
                            after_pass=after_pass)
        if after is not None:
            after(result)
        return result


def _bake_into(config: CharacterConfig, plan: Plan, out_dir: Path, *, force: bool, only: list[str] | None,
               echo: Callable[[str], None], progress: bool | None,
               after_pass: Callable[[str], None] | None) -> BakeResult:
    """:func:`bake`'s work once it holds ``out_dir``'s lock."""
    remove_stale_temps(out_dir)
    previous = mf.read_manifest(out_dir) or {}
    prev_passes: dict[str, Any] = previous.get("passes", {}) if not force else {}
    prev_outputs = {o["name"]: o for o in previous.get("outputs", [])} if not force else {}
    sink = ProgressSink(enabled=sys.stderr.isatty() if progress is None else progress)
    session = _Session(config, out_dir, sink, echo)
    if previous.get("mesh"):
        session.mesh_info = dict(previous["mesh"])
    reports: list[PassReport] = []
    pass_entries: dict[str, Any] = {}
    keys: dict[str, str] = {}
    inputs_read: set[Path] = {config.file}
    prev_warnings = [w for w in previous.get("warnings", []) if not force]
    carried_mesh: list[dict[str, str]] = []  # the mesh's warnings from the bake of a cached pass

    def warnings_now() -> list[dict[str, str]]:
        # a mesh loaded in this run gave its own warnings (a fixed mm_per_unit gives none): the
        # carried ones stand only for a mesh this run did not load
        if session.mesh_loaded:
            return session.warnings
        return session.warnings + [w for w in carried_mesh if w not in session.warnings]

    # The character's files no planned pass reads (a specular mask only the report's preview
    # reads; validate checks every file): hashed into the manifest, so that a change to one
    # rebuilds the report (keyed on the manifest's hash), and listed in the depfile.
    read_by_passes = {k for pp in plan.passes for k in _pass_inputs(config, pp.bake_pass)}
    other_inputs = {k: {"path": os.path.relpath(v, config.root), "hash": session.input_hash(v)}
                    for k, v in sorted(config.input_paths().items()) if k not in read_by_passes and v.is_file()}
    inputs_read.update(config.root / v["path"] for v in other_inputs.values())

    def current_manifest() -> dict[str, Any]:
        ordered = [session.entries[o.name] for pp in plan.passes if pp.name in pass_entries
                   for o in pp.bake_pass.outputs_for(config) if o.name in session.entries]
        return {
            "format": mf.FORMAT,
            "format_version": mf.FORMAT_VERSION,
            "skinbake_version": __version__,
            "character": config.name,
            "config": str(config.file.resolve()),  # (absolute: preview and report read it from anywhere)
            "config_hash": session.input_hash(config.file),
            "other_inputs": other_inputs,
            "mesh": session.mesh_info,
            "plan": [{"pass": pp.name, "reason": pp.reason} for pp in plan.passes],
            "skipped": [{"effect": e, "reason": r} for e, r in plan.skipped],
            "passes": pass_entries,
            "outputs": ordered,
            "warnings": warnings_now(),
        }

    from skinbake.pipeline.memory import check_fits, plan_peak

    # the largest of the passes sure to run (not baked before) fails before any pass runs if it will not fit
    todo = {pp.name: pp for pp in plan.passes if pp.name not in prev_passes}
    peak = plan_peak(todo.values(), config)
    if peak is not None:
        check_fits(peak[1], todo[peak[1]].bake_pass.memory_per_texel(config), *config.output.size)
    if not prev_passes:  # a first (or forced) bake: an unusable texture fails before any pass writes
        _preload_inputs(session, config, plan)
    written = False
    with sink:
        overall = sink.task(len(plan.passes), f"{config.name}")
        for pp in plan.passes:
            p = pp.bake_pass
            overall.describe(f"{config.name}: {p.name}")
            inputs = _pass_inputs(config, p)
            inputs_read.update(inputs.values())
            input_hashes = {k: {"path": os.path.relpath(v, config.root), "hash": session.input_hash(v)}
                            for k, v in inputs.items()}
            material = pass_material(config, p, {k: v["hash"] for k, v in input_hashes.items()}, keys)
            params = material["params"]
            key = _hash_json(material)
            keys[p.name] = key
            outputs = p.outputs_for(config)
            prev = prev_passes.get(p.name)
            cached = False
            if prev and prev.get("key") == key:
                ok = True
                for o in outputs:
                    pe = prev_outputs.get(o.name)
                    if pe is None or pe.get("pass") != p.name:
                        ok = False
                        break
                    fpath = out_dir / pe["path"]
                    if not fpath.is_file() or file_hash(fpath) != pe.get("hash"):
                        ok = False
                        break
                cached = ok
            if cached:
                for o in outputs:
                    session.entries[o.name] = prev_outputs[o.name]
                # the inputs' current paths (a renamed file of the same content is still cached)
                pass_entries[p.name] = {**prev, "inputs": input_hashes}
                # keep the warnings this pass gave when it was baked
                for w in prev_warnings:
                    if w.get("pass") == p.name and w not in session.warnings:
                        session.warnings.append(w)
                    elif w.get("pass") == "mesh" and w not in carried_mesh:
                        carried_mesh.append(w)
                reports.append(PassReport(p.name, "cached", 0.0, pp.reason, [o.name for o in outputs]))
                overall.advance()
                continue
            per_texel = p.memory_per_texel(config)
            if per_texel:  # before the pass allocates, not part-way (pipeline.memory)
                check_fits(p.name, per_texel, *config.output.size)
            ctx = BakeContext(session, p, params)
            t0 = time.perf_counter()
            try:
                signals.check()  # a cancellation a library swallowed stops the bake here
                p.run(ctx)
                signals.check()  # ... or here, before this pass's outputs are committed
                missing = [o.name for o in outputs if o.name not in ctx.staged]
                if missing:
                    raise PipelineError(f"pass {p.name!r} did not write declared output(s): {', '.join(missing)}")
            except SkinbakeError:
                ctx.discard()
                if written or pass_entries:
                    mf.write_manifest(out_dir, _merge_kept(previous, current_manifest()))
                signals.check()  # the error followed a cancellation (e.g. a half-imported module)
                raise
            except MemoryError:
                ctx.discard()
                raise PipelineError(f"pass {p.name!r} ran out of memory") from None
            except BaseException as exc:
                ctx.discard()
                if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                    raise
                signals.check()
                raise PipelineError(f"pass {p.name!r} failed: {type(exc).__name__}: {exc}") from exc
            seconds = time.perf_counter() - t0
            # commit: hash then rename every staged file into place
            for st in ctx.staged.values():
                h = file_hash(st.tmp)
                width = height = channels = None
                if st.output.kind == "image":
                    width, height, channels = _image_shape(st.tmp)
                os.replace(st.tmp, st.final)
                session.entries[st.output.name] = {
                    "name": st.output.name,
                    "path": st.final.relative_to(out_dir).as_posix(),
                    "pass": p.name,
                    "kind": st.output.kind,
                    "format": st.fmt,
                    "encoding": st.output.encoding if st.output.kind == "image" else "none",
                    "units": st.output.units,
                    "description": st.output.description,
                    "hash": h,
                    "params": params,
                    "data": st.data,
                    "width": width,
                    "height": height,
                    "channels": channels,
                }
            pass_entries[p.name] = {
                "version": p.version,
                "key": key,
                "params": params,
                "settings": material["settings"],
                "inputs": input_hashes,
                "needs": list(p.needs),
                "outputs": [o.name for o in outputs],
                "seconds": round(seconds, 4),
                "status": "baked",
            }
            reports.append(PassReport(p.name, "baked", seconds, pp.reason, [o.name for o in outputs]))
            # (merged: if the bake stops here, the passes not reached keep their entries and files)
            written = mf.write_manifest(out_dir, _merge_kept(previous, current_manifest())) or written
            overall.advance()
            if after_pass is not None:
                after_pass(p.name)
    manifest = current_manifest()
    if only:  # a partial bake: the passes it did not plan keep what they had
        manifest = _merge_kept(previous, manifest)
    written = mf.write_manifest(out_dir, manifest) or written
    # Files of outputs no longer produced (a pass dropped from the plan of a full bake, or an
    # output a planned pass no longer writes) are removed.
    current = {e["path"] for e in manifest["outputs"]}
    for old in previous.get("outputs", []):
        stale = mf.output_path(out_dir, old.get("path"))  # (read_manifest kept only paths inside out_dir)
        if stale is not None and old.get("path") not in current:
            with contextlib.suppress(OSError):
                stale.unlink()
            _remove_empty_parents(stale.parent, out_dir)
    return BakeResult(config, out_dir, plan, reports, manifest, written, manifest["warnings"], sorted(inputs_read))


def _remove_empty_parents(folder: Path, out_dir: Path) -> None:
    """Remove ``folder`` and its parents up to (not including) ``out_dir`` while they are empty (the
    ``thickness/`` of a pass no longer planned stayed behind, empty)."""
    root = out_dir.resolve()
    folder = folder.resolve()
    while folder != root and root in folder.parents:
        try:
            folder.rmdir()  # (only an empty folder; anything else in it keeps it)
        except OSError:
            return
        folder = folder.parent


def _merge_kept(previous: dict[str, Any], current: dict[str, Any]) -> dict[str, Any]:
    """The manifest of a bake that ran part of the passes (a failure, or ``only``): the passes it
    ran, plus the previous entries, outputs, warnings and plan reasons of every pass it did not."""
    merged = dict(current)
    ran = set(current["passes"])
    merged["passes"] = {**{k: v for k, v in previous.get("passes", {}).items() if k not in ran},
                        **current["passes"]}
    merged["warnings"] = current["warnings"] + [w for w in previous.get("warnings", [])
                                                if w.get("pass") not in ran and w not in current["warnings"]]
    planned = {p.get("pass") for p in current.get("plan", [])}
    # outputs and plan in the previous manifest's order (a partial bake that changes nothing rewrites nothing)
    merged["outputs"] = _in_order(
        current["outputs"] + [o for o in previous.get("outputs", []) if o.get("pass") not in ran],
        [o.get("name") for o in previous.get("outputs", [])], "name")
    merged["plan"] = _in_order(
        [p for p in previous.get("plan", []) if p.get("pass") in merged["passes"] and p.get("pass") not in planned]
        + current.get("plan", []), [p.get("pass") for p in previous.get("plan", [])], "pass")
    return merged


def _in_order(items: list[dict[str, Any]], reference: list[Any], key: str) -> list[dict[str, Any]]:
    """``items`` sorted by the position of ``item[key]`` in ``reference``; the others after them, in
    their own order."""
    pos = {k: i for i, k in enumerate(reference)}
    return sorted(items, key=lambda it: pos.get(it.get(key), len(pos)))


def write_depfile(path: Path, target: Path, deps: list[Path]) -> bool:
    """Write a make/ninja depfile (compiler format, with gcc ``-MP``'s empty rule per input) if its
    content changed. Returns True if written.

    ``target`` is written as given (it must match the Makefile's or build.ninja's own name for it);
    the inputs as absolute paths, so that the depfile means the same from any working directory.
    Backslash, space, ``#`` and ``:`` are escaped with a backslash and ``$`` as ``$$``: GNU make and
    ninja both read ``a\\:b`` as the file ``a:b`` (checked with GNU make 4.3 and ninja 1.11).
    """
    from skinbake.io.atomic import write_text_atomic

    def esc(p: Path) -> str:
        s = str(p).replace("\\", "\\\\")
        for ch in " #:":
            s = s.replace(ch, "\\" + ch)
        return s.replace("$", "$$")

    deps = [Path(d).absolute() for d in deps]

    lines = [f"{esc(target)}:"]
    lines += [f"  {esc(d)}" for d in deps]
    text = " \\\n".join(lines) + "\n"
    # an empty rule per input (gcc -MP): an input renamed or dropped from the config is then
    # "remade" by make, not "No rule to make target"
    text += "".join(f"\n{esc(d)}:\n" for d in deps if Path(d) != Path(target))
    path = Path(path)
    try:
        if path.read_text() == text:
            return False
    except OSError:
        pass
    write_text_atomic(path, text)
    return True
