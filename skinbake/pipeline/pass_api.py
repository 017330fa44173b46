"""How a bake pass is declared. A new pass is one module plus one registration.

A pass module defines a module-level ``PASS = BakePass(...)`` and is listed in
:data:`skinbake.passes.PASS_MODULES`. Everything the planner and the cache
need is in that one declaration:

- ``effects``: the scene effects it serves directly (see :mod:`skinbake.pipeline.effects`);
- ``reads``: config inputs it reads (``"mesh"`` or a texture key such as
  ``"albedo"``); ``optional_reads`` are used when present;
- ``needs``: passes whose outputs it loads (run first, rerun it when they change);
- ``outputs``: what it writes (a tuple, or a function of the config);
- ``params``: a function of the config returning the JSON-able parameters
  that affect its result (hashed into the cache key);
- ``settings``: optional pydantic model of the pass's own config section
  ``[<section>]`` (``section`` defaults to the pass name);
- ``output_keys``: the ``[output]`` keys it reads besides the image formats of
  its outputs (only those enter its cache key; None: the whole section);
- ``version``: bump it when the pass's code changes its results;
- ``run(ctx)``: computes and writes outputs through ``ctx`` only.

``run`` receives a :class:`PassContext`; it must write every declared output
through ``ctx.write_*`` (writes are staged and committed atomically when
``run`` returns; if it raises, nothing of this pass is replaced).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    from pydantic import BaseModel

    from skinbake.geometry.skinmesh import SkinMesh
    from skinbake.pipeline.config import CharacterConfig

OutputKind = Literal["image", "array", "json", "file"]


@dataclass(frozen=True)
class Output:
    """One file a pass writes.

    name : unique output name across all passes (``"lut_curvature"``)
    filename : path relative to the output folder. For ``kind="image"`` give
        it without extension; the extension follows ``format``.
    kind : ``image`` (written with OpenImageIO), ``array`` (.npy), ``json``, or
        ``file`` (anything written by a callback, e.g. meshes).
    encoding : ``linear`` | ``srgb`` | ``none`` (non-image data).
    units : physical units of the values (``"1/mm"``, ``"mm"``, ``"reflectance"``, ...)
    format : image format (``exr-half``, ``exr-float``, ``png8``, ``png16``);
        None uses the config's ``output.data_format``.
    """

    name: str
    filename: str
    kind: OutputKind = "image"
    encoding: str = "linear"
    units: str = ""
    description: str = ""
    format: str | None = None


@dataclass(frozen=True)
class BakePass:
    name: str
    version: int
    description: str
    run: Callable[["PassContext"], None]
    outputs: tuple[Output, ...] | Callable[["CharacterConfig"], tuple[Output, ...]]
    effects: frozenset[str] = frozenset()
    reads: tuple[str, ...] = ()
    optional_reads: tuple[str, ...] = ()
    #: Per effect, the optional reads that effect needs when the scene requests it explicitly
    #: (``mesh_fix`` serves ``displacement`` without a map only as a subdivided mesh: an explicit
    #: ``displacement`` without ``textures.displacement`` is a config error, as any missing input is)
    effect_reads: dict[str, tuple[str, ...]] = field(default_factory=dict)
    needs: tuple[str, ...] = ()
    params: Callable[["CharacterConfig"], dict[str, Any]] = lambda config: {}
    settings: type["BaseModel"] | None = None
    section: str | None = None
    #: Raises :class:`~skinbake.errors.ConfigError` naming the key when the config cannot give the pass
    #: what it needs; the planner calls it for every planned pass, so the bake fails before it starts.
    check: Callable[["CharacterConfig"], None] | None = None
    #: The ``[output]`` keys (:data:`OUTPUT_KEYS`) its ``params``, ``outputs`` and ``run`` read, besides
    #: the formats the runner writes its images in (:meth:`output_material` adds those). Only these
    #: enter its cache key, so that a new resolution does not rebake the LUTs or the mesh. None: the
    #: whole section. A pass that reads a key it does not list fails (:func:`config_for_pass`).
    output_keys: frozenset[str] | None = None
    #: The input keys a run of it actually reads, for a given config (its cache key and depfile
    #: hold those only); None: ``reads`` and the ``optional_reads`` the config declares. For a pass
    #: that picks one of several inputs (``diffuse_blur``: the irradiance map if declared, else the
    #: albedo), so a change to the input it does not use rebakes nothing.
    reads_for: Callable[["CharacterConfig"], tuple[str, ...]] | None = None
    #: Peak memory per output texel above a bake's base (measured; :mod:`skinbake.pipeline.memory`):
    #: the runner refuses to start the pass where that will not fit. 0: not a texture-sized pass.
    memory_bytes_per_texel: float = 0.0
    #: The figure for a given config where it depends on the pass's settings (a quality level whose
    #: peak differs); None: :attr:`memory_bytes_per_texel` for every config. Read through
    #: :meth:`memory_per_texel`.
    memory_for: Callable[["CharacterConfig"], float] | None = None

    @property
    def section_name(self) -> str:
        return self.section or self.name

    def memory_per_texel(self, config: "CharacterConfig") -> float:
        """Peak bytes per output texel of a run with ``config`` (:attr:`memory_for`, else
        :attr:`memory_bytes_per_texel`)."""
        if self.memory_for is not None:
            return float(self.memory_for(config))
        return float(self.memory_bytes_per_texel)

    def input_keys(self, config: "CharacterConfig") -> tuple[str, ...]:
        """The input keys (``mesh``, texture keys) a run with ``config`` reads (:attr:`reads_for`)."""
        if self.reads_for is not None:
            return tuple(self.reads_for(config))
        return tuple(self.reads) + tuple(self.optional_reads)

    def outputs_for(self, config: "CharacterConfig") -> tuple[Output, ...]:
        outs = self.outputs(config) if callable(self.outputs) else self.outputs
        return tuple(outs)

    def output_key_set(self, config: "CharacterConfig") -> frozenset[str] | None:
        """:attr:`output_keys` and the format key of each image output written in the config's format
        (``data_format``, or ``color_format`` for sRGB images); None for the whole section."""
        if self.output_keys is None:
            return None
        unknown = set(self.output_keys) - set(OUTPUT_KEYS)
        if unknown:
            raise ValueError(f"pass {self.name!r}: output_keys {sorted(unknown)} are not [output] keys "
                             f"({', '.join(OUTPUT_KEYS)})")
        images = [o for o in self.outputs_for(config) if o.kind == "image"]
        formats = {("color_format" if o.encoding == "srgb" else "data_format") for o in images if o.format is None}
        if any(image_format(o, config).startswith("exr") for o in images):
            formats.add("exr_compression")
        return frozenset(self.output_keys) | formats

    def output_material(self, config: "CharacterConfig") -> dict[str, Any]:
        """The part of ``[output]`` this pass's results depend on (for its cache key)."""
        dump = config.output.model_dump(mode="json")
        keys = self.output_key_set(config)
        return dump if keys is None else {k: dump[k] for k in sorted(keys)}


def image_format(out: Output, config: "CharacterConfig") -> str:
    """The format an image output is written in: its own, else the config's ``data_format``
    (``color_format`` for sRGB images)."""
    if out.format:
        return out.format
    return config.output.color_format if out.encoding == "srgb" else config.output.data_format


#: The keys of ``[output]`` a pass may depend on (``power_of_two`` only checks the resolution).
OUTPUT_KEYS: tuple[str, ...] = ("resolution", "data_format", "color_format", "padding_px", "exr_compression")


class OutputView:
    """``config.output`` as a pass with :attr:`BakePass.output_keys` sees it: the keys it declared
    (and ``size``, with ``resolution``); reading another is a :class:`~skinbake.errors.PipelineError`,
    so a pass cannot depend on a key its cache key leaves out."""

    def __init__(self, section: Any, allowed: frozenset[str], pass_name: str):
        self._section, self._allowed, self._pass_name = section, allowed, pass_name

    def __getattr__(self, name: str) -> Any:
        key = "resolution" if name == "size" else name
        if key in OUTPUT_KEYS and key not in self._allowed:
            from skinbake.errors import PipelineError

            raise PipelineError(f"pass {self._pass_name!r} reads output.{key} but its output_keys do not list "
                                f"it (so its cache key would not hold it): add it to output_keys")
        if key not in OUTPUT_KEYS:
            raise AttributeError(f"output view of pass {self._pass_name!r} has no {name!r}")
        return getattr(self._section, name)


def config_for_pass(config: "CharacterConfig", bake_pass: BakePass) -> "CharacterConfig":
    """``config`` with its ``output`` section seen through :class:`OutputView` when the pass lists its
    :attr:`BakePass.output_keys` (else ``config`` itself)."""
    import dataclasses

    keys = bake_pass.output_key_set(config)
    if keys is None:
        return config
    return dataclasses.replace(config, output=OutputView(config.output, keys, bake_pass.name))


class Progress(Protocol):
    def advance(self, n: int = 1) -> None: ...


class PassContext(Protocol):
    """What a pass's ``run`` may use. Implemented by :mod:`skinbake.pipeline.runner`."""

    config: "CharacterConfig"
    settings: Any  # validated pydantic model of this pass's section, or None
    params: dict[str, Any]
    out_dir: Path

    def mesh(self) -> "SkinMesh":
        """The character's mesh in millimetres (loaded once per bake)."""

    def has_texture(self, key: str) -> bool:
        """Whether the config declares texture ``key``."""

    def texture(self, key: str) -> "np.ndarray":
        """Texture ``key`` as linear float32 (H, W, C), decoded per its declared encoding."""

    def resolution(self) -> tuple[int, int]:
        """Output (width, height) in texels from ``output.resolution``."""

    def load(self, output_name: str) -> Any:
        """An upstream pass's output read back from disk: image -> float32 (H, W, C)
        array, array -> ndarray, json -> object, file -> Path."""

    def output_data(self, output_name: str) -> dict[str, Any]:
        """The shader data an upstream output recorded in the manifest."""

    def write_image(self, name: str, array: "np.ndarray", *, data: dict[str, Any] | None = None) -> None:
        """Stage image output ``name``; ``data`` goes to the manifest and image metadata."""

    def write_array(self, name: str, array: "np.ndarray", *, data: dict[str, Any] | None = None) -> None:
        """Stage .npy output ``name``."""

    def write_json(self, name: str, obj: Any, *, data: dict[str, Any] | None = None) -> None:
        """Stage JSON output ``name``."""

    def write_file(self, name: str, writer: Callable[[Path], None], *, data: dict[str, Any] | None = None) -> None:
        """Stage output ``name`` written by ``writer(tmp_path)`` (tmp_path keeps the suffix)."""

    def warn(self, message: str) -> None:
        """A warning shown to the user and recorded in the manifest."""

    def progress(self, total: int, description: str = "") -> Progress:
        """A progress counter (shown on stderr only when it is a terminal)."""


@dataclass
class Registry:
    """Passes by name, in registration order."""

    passes: dict[str, BakePass] = field(default_factory=dict)

    def register(self, bake_pass: BakePass) -> BakePass:
        if bake_pass.name in self.passes:
            raise ValueError(f"pass {bake_pass.name!r} registered twice")
        self.passes[bake_pass.name] = bake_pass
        return bake_pass

    def __getitem__(self, name: str) -> BakePass:
        return self.passes[name]

    def __iter__(self):
        return iter(self.passes.values())

    def __contains__(self, name: str) -> bool:
        return name in self.passes
