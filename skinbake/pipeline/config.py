"""The character config, ``skinbake.toml``, validated against a schema.

Every error names the file, the key and what was expected, e.g.::

    sample_assets/head/skinbake.toml: key 'mesh.mm_per_unit': expected a number > 0, got -1

Paths are relative to the character folder and may not leave it. Passes may
own a config section (``[<pass section>]``); its schema is the pass's
``settings`` model, so the schema grows with the registry.
"""

from __future__ import annotations

import functools
import math
import os
import re
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator

from skinbake.errors import ConfigError
from skinbake.pipeline.effects import ALL_EFFECTS

CONFIG_NAME = "skinbake.toml"


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class MeshConfig(Strict):
    path: str = Field(description="mesh file (OBJ, glTF/GLB, PLY)")
    mm_per_unit: float = Field(gt=0, le=1e6, description="millimetres per mesh unit (required; at most "
                                                         "1e6: a kilometre per unit)")
    unwrap_if_missing: bool = Field(True, description="xatlas-unwrap a mesh without UVs (with a warning)")
    flip_v: bool = Field(False, description="read the mesh's UVs as v -> 1 - v: for a file whose UVs follow "
                                            "the other origin convention than its format's (a glTF converted "
                                            "from OBJ without flipping V: its textures land upside down)")


class TextureConfig(Strict):
    path: str
    encoding: Literal["srgb", "linear"] = "linear"


class AlbedoConfig(TextureConfig):
    encoding: Literal["srgb", "linear"] = "srgb"


class NormalMapConfig(TextureConfig):
    green: Literal["opengl", "directx"] = Field("opengl", description="green channel up (OpenGL) or down (DirectX)")


class DetailNormalConfig(NormalMapConfig):
    tiling: float = Field(8.0, gt=0, description="repeats of the detail map across the UV square")
    strength: float = Field(1.0, ge=0, description="detail strength (0 = none, 1 = as authored)")
    mask: str | None = Field(None, description="optional mask: where the detail applies (white) or not (black)")


class DisplacementConfig(TextureConfig):
    scale_mm: float = Field(description="displacement in mm for a map value of 1 (above midlevel)")
    midlevel: float = Field(0.5, description="map value meaning no displacement")


class TexturesConfig(Strict):
    albedo: AlbedoConfig | None = None
    irradiance: TextureConfig | None = Field(None, description="optional lighting map to blur instead of the albedo")
    normal: NormalMapConfig | None = None
    detail_normal: DetailNormalConfig | None = None
    displacement: DisplacementConfig | None = None
    specular: TextureConfig | None = None


IMAGE_FORMAT = Literal["exr-half", "exr-float", "png8", "png16"]
EXR_COMPRESSION = Literal["zip", "zip-fast"]


class OutputConfig(Strict):
    resolution: int | tuple[int, int] = Field(1024, description="texels, N or [width, height]")
    data_format: IMAGE_FORMAT = "exr-half"
    color_format: IMAGE_FORMAT = "exr-half"
    padding_px: int = Field(8, ge=0, le=256, description="chart padding beyond borders, texels")
    exr_compression: EXR_COMPRESSION = Field(
        "zip", description="lossless compression of every EXR output: zip "
                           "(OpenEXR's default level) or zip-fast (level 1: faster to write, slightly larger files)")
    power_of_two: bool = Field(False, description="require power-of-two output resolution")

    @field_validator("resolution", mode="before")
    @classmethod
    def _not_bool(cls, v):  # (true would be taken as the integer 1)
        if isinstance(v, bool) or (isinstance(v, (list, tuple)) and any(isinstance(d, bool) for d in v)):
            raise ValueError(f"expected an integer or a list of 2 integers, got {v!r}")
        if isinstance(v, list) and len(v) == 2 and all(isinstance(d, int) for d in v):
            return tuple(v)  # (after this hook, strict mode takes a tuple only; others keep their form)
        return v

    @field_validator("resolution")
    @classmethod
    def _positive(cls, v):
        dims = (v, v) if isinstance(v, int) else v
        if any(d < 1 or d > 16384 for d in dims):
            raise ValueError(f"each dimension must be 1..16384, got {list(v) if isinstance(v, tuple) else v}")
        return v

    @property
    def size(self) -> tuple[int, int]:
        """(width, height)."""
        return (self.resolution, self.resolution) if isinstance(self.resolution, int) else tuple(self.resolution)


def is_power_of_two(n: int) -> bool:
    return n > 0 and (n & (n - 1)) == 0


class LightConfig(Strict):
    role: Literal["key", "fill", "rim", "back"] = "key"
    direction: tuple[float, float, float] = Field((0.0, 0.0, 1.0), description="direction towards the light, world space")
    intensity: float = Field(1.0, ge=0)
    shadows: bool = False
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)


class SceneConfig(Strict):
    effects: list[Literal[ALL_EFFECTS]] = Field(default_factory=list)  # type: ignore[valid-type]
    lights: list[LightConfig] = Field(default_factory=list)
    camera_distance_mm: float | None = Field(None, gt=0, description="closest camera distance to the face")
    environment: bool = Field(False, description="image-based / environment lighting")
    diffusion: Literal["preintegrated", "texture_space", "both"] = "preintegrated"
    detail_distance_mm: float = Field(1500.0, gt=0, description="detail normals matter closer than this")
    displacement_distance_mm: float = Field(600.0, gt=0, description="displaced silhouettes matter closer than this")


class ProfileConfig(BaseModel):
    """``[profile]``: the diffusion profile. Model-specific keys are checked by
    :func:`skinbake.profiles.validate_profile_config` (when available)."""

    model_config = ConfigDict(extra="allow", frozen=True)
    model: str = "sum_of_gaussians"
    preset: str | None = None


@dataclass(frozen=True)
class CharacterConfig:
    """A validated config. ``root`` is the character folder; paths resolve against it."""

    file: Path
    root: Path
    name: str
    mesh: MeshConfig
    textures: TexturesConfig
    output: OutputConfig
    scene: SceneConfig
    profile: ProfileConfig
    sections: dict[str, Any]
    raw: dict[str, Any]

    def path(self, rel: str) -> Path:
        return Path(os.path.normpath(self.root / rel))

    def texture_config(self, key: str) -> TextureConfig | None:
        return getattr(self.textures, key, None)

    def texture_path(self, key: str) -> Path | None:
        tc = self.texture_config(key)
        return None if tc is None else self.path(tc.path)

    def section(self, name: str) -> Any:
        return self.sections.get(name)

    def input_paths(self) -> dict[str, Path]:
        """Every file the config references, by input key (``mesh``, ``albedo``, ...; a ``.gltf``'s
        external buffers as ``mesh.buffer0``, ...: :func:`skinbake.io.meshes.mesh_companions`).
        Worked out once per config (a bake asks per pass; a ``.gltf`` is parsed for its buffers)."""
        return dict(self._input_paths)

    @functools.cached_property
    def _input_paths(self) -> dict[str, Path]:
        from skinbake.io.meshes import mesh_companions

        out = {"mesh": self.path(self.mesh.path)}
        for i, extra in enumerate(mesh_companions(out["mesh"])):
            out[f"mesh.buffer{i}"] = extra
        for key in TexturesConfig.model_fields:
            tc = self.texture_config(key)
            if tc is not None:
                out[key] = self.path(tc.path)
                mask = getattr(tc, "mask", None)
                if mask:
                    out[f"{key}.mask"] = self.path(mask)
        return out


#: What a value of a plain type should be, for messages ("expected an integer").
_TYPE_PHRASES = {int: ("an integer", "integers"), float: ("a number", "numbers"), str: ("a string", "strings"),
                 bool: ("true or false", "booleans")}

#: Pydantic error types whose message is just "expected <the field's type>".
_TYPE_ERRORS = {"int_parsing", "int_type", "int_from_float", "float_parsing", "float_type", "string_type",
                "bool_parsing", "bool_type", "tuple_type", "list_type"}


def _type_phrase(annotation: Any) -> str:
    """``int | tuple[int, int]`` -> "an integer or a list of 2 integers"."""
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_phrase(a) for a in args if a is not type(None))
    if origin in (tuple, list) and args:
        item = _TYPE_PHRASES.get(args[0], (None, f"{getattr(args[0], '__name__', args[0])} values"))[1]
        fixed = origin is tuple and Ellipsis not in args
        return f"a list of {len(args)} {item}" if fixed else f"a list of {item}"
    if origin is Literal:
        return " or ".join(repr(a) for a in args)
    return _TYPE_PHRASES.get(annotation, (getattr(annotation, "__name__", str(annotation)),))[0]


def _resolve_loc(model: type[BaseModel], loc: tuple[Any, ...]) -> tuple[tuple[Any, ...], Any]:
    """(the key path of ``loc``, the annotation of the field it ends at, or None).

    Pydantic locates an error inside a union by the member's type (``('output', 'resolution',
    'tuple[int, int]', 1)``); such a tag names no key of the file, so the path stops at the union's
    field, and its annotation is the union's.
    """
    out: list[Any] = []
    cur: Any = model
    for part in loc:
        origin, args = typing.get_origin(cur), typing.get_args(cur)
        if origin in (typing.Union, types.UnionType):
            break  # a member's tag: the error is the union field's
        out.append(part)
        if isinstance(part, int):  # a list / tuple index
            fixed = origin is tuple and Ellipsis not in args
            cur = (args[part] if part < len(args) else None) if fixed else (args[0] if args else None)
        elif isinstance(cur, type) and issubclass(cur, BaseModel):
            field = cur.model_fields.get(part)
            cur = None if field is None else field.annotation
            args = typing.get_args(cur)  # X | None: the model X
            if typing.get_origin(cur) in (typing.Union, types.UnionType) and len(args) == 2 and type(None) in args:
                cur = next(a for a in args if a is not type(None))
        else:  # below a leaf (the config schema has no dict fields)
            cur = None
    return tuple(out), cur


def schema_errors(exc: ValidationError, model: type[BaseModel]) -> list[dict[str, Any]]:
    """The errors of ``exc`` (raised by ``model``), at most one per key of the file, each located by
    its key path (:func:`_resolve_loc`) and saying what the key expects: a value that fits no
    member of a union ("expected an integer or a list of 2 integers", one error, not one per
    member), a list of the wrong length (its key, not the missing item's index), a wrong type."""
    merged: dict[tuple[Any, ...], dict[str, Any]] = {}
    for err in exc.errors():
        raw = tuple(err["loc"])
        kind = err["type"]
        if kind == "missing" and raw and isinstance(raw[-1], int):  # an item of a too-short tuple
            raw, kind = raw[:-1], "too_short"
        loc, annotation = _resolve_loc(model, raw)
        e = {**err, "loc": loc, "type": kind}
        if len(loc) < len(raw):  # stopped at a union (_resolve_loc)
            e["type"] = "union"
        if e["type"] == "union" or kind in _TYPE_ERRORS or kind in ("too_short", "too_long"):
            if annotation is not None:
                e["msg"] = f"expected {_type_phrase(annotation)}"
        elif kind == "value_error":  # the validators' messages name the value
            e["msg"] = err["msg"].removeprefix("Value error, ")
            e["names_value"] = True
        if loc in merged:
            if merged[loc]["msg"] != e["msg"] and annotation is not None:
                merged[loc] = {**merged[loc], "type": "union", "msg": f"expected {_type_phrase(annotation)}"}
            continue
        merged[loc] = e
    return list(merged.values())


def key_path(loc: tuple[Any, ...]) -> str:
    """``('scene', 'lights', 0, 'role')`` -> ``scene.lights[0].role``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def error_message(err: dict[str, Any]) -> str:
    """What one :func:`schema_errors` error says about its key, without the key (``expected a number > 0,
    got -1``): for callers that name the key their own way (a command-line option, a finding's location)."""
    kind = err["type"]
    got = err.get("input")
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required value is missing"
    msg = err["msg"]
    ctx = err.get("ctx") or {}
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        bound = next(iter(ctx.values()), "")
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}[kind]
        if isinstance(bound, float) and bound.is_integer():
            bound = int(bound)
        msg = f"expected a number {op} {bound}"
    elif kind == "literal_error":
        msg = f"expected {ctx.get('expected', msg)}"
    elif kind == "finite_number":  # (every schema float: an inf or nan would reach the bake's numbers)
        msg = "expected a finite number"
    got_s = "" if isinstance(got, dict) or err.get("names_value") else f", got {got!r}"
    return f"{msg}{got_s}"


def _describe_error(err: dict[str, Any]) -> str:
    return f"key '{key_path(tuple(err['loc']))}': {error_message(err)}"


def _schema(registry) -> type[BaseModel]:
    fields: dict[str, Any] = {
        "name": (str | None, None),
        "mesh": (MeshConfig, ...),
        "textures": (TexturesConfig, TexturesConfig()),
        "output": (OutputConfig, OutputConfig()),
        "scene": (SceneConfig, SceneConfig()),
        "profile": (ProfileConfig, ProfileConfig()),
    }
    seen: set[str] = set()
    for p in registry or ():
        if p.settings is not None and p.section_name not in seen and p.section_name not in fields:
            fields[p.section_name] = (p.settings, p.settings())
            seen.add(p.section_name)
    return create_model("SkinbakeConfig", __config__=ConfigDict(extra="forbid"), **fields)


#: Public name (the validator reports every schema error, not just the first).
schema_model = _schema


def leaves_folder(root: Path, rel: str) -> bool:
    """Whether the relative path ``rel`` names something outside ``root``, lexically (``..``): a
    symlink inside the folder is the user's deliberate choice (a studio's shared texture library),
    so it is not resolved. The bake and validate both use this rule."""
    target = os.path.normpath(os.path.join(str(root), rel))
    return not (target == str(root) or target.startswith(str(root).rstrip(os.sep) + os.sep))


def _check_inside(root: Path, file: Path, key: str, rel: str) -> None:
    if Path(rel).is_absolute():
        raise ConfigError(f"{file}: key '{key}': path {rel!r} must be relative to the character folder",
                          file=file, key=key)
    if leaves_folder(root, rel):
        raise ConfigError(f"{file}: key '{key}': path {rel!r} leaves the character folder", file=file,
                          key=key) from None


def validate_strict(model: type[BaseModel], raw: dict[str, Any]) -> BaseModel:
    """``raw`` (parsed TOML) validated against ``model`` without type coercion: ``true`` or ``"8"``
    is not a number, nor ``1`` a boolean (pydantic's lax mode took ``size = [true, "8"]`` as 1x8).
    It goes through JSON, where strict mode still takes a TOML array for a tuple; a TOML date
    becomes a string, which no field takes."""
    import json

    return model.model_validate_json(json.dumps(raw, default=str), strict=True)


def _file_kind(p: Path) -> str:
    """``"a mesh file"`` / ``"an image file"`` for the suffixes a character folder holds, else ``""``."""
    from skinbake.io.images import READABLE_SUFFIXES
    from skinbake.io.meshes import MESH_SUFFIXES

    suffix = p.suffix.lower()
    if suffix in MESH_SUFFIXES:
        return "a mesh file"
    if suffix in READABLE_SUFFIXES:
        return "an image file"
    return ""


#: A light direction's length must lie in this range (it is normalised; a length of 1e-320 or one
#: that overflows to inf is a typo, and normalising it gives NaN or zero).
MIN_DIRECTION_LENGTH: float = 1e-6
MAX_DIRECTION_LENGTH: float = 1e6


def load_config(folder_or_file: Path, registry=None) -> CharacterConfig:
    """Read and validate a character's ``skinbake.toml``.

    ``registry`` (default: the built-in passes) contributes the pass sections.
    Raises :class:`ConfigError` for a missing file, bad TOML, unknown keys,
    wrong types, missing required values, and paths leaving the folder or
    pointing at missing files.
    """
    if registry is None:
        from skinbake.passes import default_registry

        registry = default_registry()
    p = Path(folder_or_file)
    file = p / CONFIG_NAME if p.is_dir() else p
    if p.is_file() and p.suffix.lower() != ".toml":
        # (a mesh or texture given instead of its folder read as TOML and failed with a parse error)
        what = _file_kind(p)
        raise ConfigError(f"{p}: expected a character folder or its {CONFIG_NAME} (a .toml file)"
                          + (f"; this is {what}: pass its folder {p.parent}" if what else ""), file=p)
    if not file.is_file():
        where = p if p.exists() else p
        raise ConfigError(f"{file}: config file not found" + ("" if p.exists() else f" (no folder {where})"),
                          file=file)
    try:
        raw = tomllib.loads(file.read_text(encoding="utf-8-sig"))  # (a BOM: Notepad)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file}: not valid TOML: {exc}", file=file) from None
    except UnicodeDecodeError:
        raise ConfigError(f"{file}: not UTF-8 text", file=file) from None
    model = _schema(registry)
    try:
        parsed = validate_strict(model, raw)
    except ValidationError as exc:
        errors = schema_errors(exc, model)
        first = errors[0]
        more = len(errors) - 1
        tail = f" (and {more} more error{'s' if more > 1 else ''})" if more else ""
        raise ConfigError(f"{file}: {_describe_error(first)}{tail}", file=file,
                          key=key_path(tuple(first["loc"]))) from None
    root = file.parent.resolve()
    _check_inside(root, file, "mesh.path", parsed.mesh.path)
    for i, light in enumerate(parsed.scene.lights):
        d = light.direction
        length = math.hypot(*d) if all(math.isfinite(c) for c in d) else math.nan
        if not MIN_DIRECTION_LENGTH <= length <= MAX_DIRECTION_LENGTH:  # (NaN fails both)
            raise ConfigError(f"{file}: key 'scene.lights[{i}].direction': light direction {list(d)} has no "
                              f"usable direction (length {length:.3g}); give a vector towards the light of length "
                              f"{MIN_DIRECTION_LENGTH:g} to {MAX_DIRECTION_LENGTH:g}",
                              file=file, key=f"scene.lights[{i}].direction")
    w, h = parsed.output.size
    if parsed.output.power_of_two and not (is_power_of_two(w) and is_power_of_two(h)):
        raise ConfigError(f"{file}: key 'output.resolution': {w}x{h} is not a power of two "
                          "(output.power_of_two = true)", file=file, key="output.resolution")
    for key in TexturesConfig.model_fields:
        tc = getattr(parsed.textures, key)
        if tc is None:
            continue
        _check_inside(root, file, f"textures.{key}.path", tc.path)
        mask = getattr(tc, "mask", None)
        if mask:
            _check_inside(root, file, f"textures.{key}.mask", mask)
    try:
        from skinbake.profiles import validate_profile_config
    except ImportError:  # profiles package not built yet
        validate_profile_config = None
    if validate_profile_config is not None:
        try:
            validate_profile_config(parsed.profile.model_dump())
        except Exception as exc:  # noqa: BLE001 - re-raised as a config error naming the key
            sub = re.match(r"([A-Za-z_][A-Za-z0-9_]*): (.*)", str(exc), re.S)  # "preset: unknown ..."
            key, what = (f"profile.{sub.group(1)}", sub.group(2)) if sub else ("profile", str(exc))
            raise ConfigError(f"{file}: key '{key}': {what}", file=file, key=key) from None
    sections = {
        name: getattr(parsed, name)
        for name in type(parsed).model_fields
        if name not in {"name", "mesh", "textures", "output", "scene", "profile"}
    }
    cfg = CharacterConfig(
        file=file,
        root=root,
        name=parsed.name or root.name,
        mesh=parsed.mesh,
        textures=parsed.textures,
        output=parsed.output,
        scene=parsed.scene,
        profile=parsed.profile,
        sections=sections,
        raw=raw,
    )
    for key, path in cfg.input_paths().items():
        if key.startswith("mesh.") and leaves_folder(root, str(path)):  # (a .gltf's buffer: lexically, as paths)
            raise ConfigError(f"{file}: key 'mesh.path': a buffer the glTF file {cfg.path(cfg.mesh.path).name} "
                              f"refers to leaves the character folder: {os.path.normpath(path)} (a character "
                              "folder holds every input, as config paths must; put the buffer beside the .gltf "
                              "or embed it)", file=file, key="mesh.path")
        if not path.is_file():
            cfg_key = "mesh.path" if key.startswith("mesh") else (
                f"textures.{key.split('.')[0]}.mask" if key.endswith(".mask") else f"textures.{key}.path")
            what = "is a folder, not a file" if path.is_dir() else "file not found"
            if key.startswith("mesh."):
                what = f"a buffer the glTF file {cfg.path(cfg.mesh.path).name} refers to: {what}"
            raise ConfigError(f"{file}: key '{cfg_key}': {what}: {path}", file=file, key=cfg_key)
    return cfg
