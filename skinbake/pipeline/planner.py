"""From the scene to the minimal ordered set of passes, each with its reason.

Rules that derive effects from the scene (documented in README.md):

| scene says | effect |
| --- | --- |
| ``effects = [...]`` | each listed effect (explicit: a missing input is an error) |
| any light, ``diffusion = "preintegrated"`` or ``"both"`` | preintegrated_skin |
| any light, ``diffusion = "texture_space"`` or ``"both"`` | texture_space_diffusion |
| a light with ``shadows = true`` | soft_shadows |
| a light with ``role = "back"`` or ``"rim"`` | translucency (light passes through thin parts) |
| ``camera_distance_mm <= detail_distance_mm`` (default 1500) | detail_normals |
| ``camera_distance_mm <= displacement_distance_mm`` (default 600) | displacement |
| ``environment = true`` | blurred_normals (diffuse ambient term) |

An effect implied by the scene whose pass lacks an input texture is skipped
with a reason (shown by ``skinbake plan``); an explicitly requested one is an
error. Passes needed by selected passes are added with the reason "needed by".
Order is topological, ties broken by registration order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from skinbake.errors import ConfigError, PipelineError, UsageError
from skinbake.pipeline import effects as fx
from skinbake.pipeline.config import CharacterConfig
from skinbake.pipeline.pass_api import BakePass, Registry


@dataclass(frozen=True)
class PlannedPass:
    bake_pass: BakePass
    reason: str

    @property
    def name(self) -> str:
        return self.bake_pass.name


@dataclass
class Plan:
    passes: list[PlannedPass]
    effects: dict[str, str]
    skipped: list[tuple[str, str]] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.passes]

    def as_json(self) -> dict:
        return {
            "effects": self.effects,
            "passes": [{"pass": p.name, "reason": p.reason} for p in self.passes],
            "skipped": [{"effect": e, "reason": r} for e, r in self.skipped],
        }


def scene_effects(config: CharacterConfig) -> tuple[dict[str, str], set[str]]:
    """Effects the scene calls for -> reason; plus the set requested explicitly."""
    scene = config.scene
    out: dict[str, str] = {}
    explicit = set(scene.effects)
    for e in scene.effects:
        out[e] = "requested in scene.effects"

    def add(effect: str, why: str) -> None:
        out.setdefault(effect, why)

    n = len(scene.lights)
    if n:
        lit = f"scene has {n} light{'s' if n > 1 else ''}"
        if scene.diffusion in ("preintegrated", "both"):
            add(fx.PREINTEGRATED_SKIN, f"{lit} and diffusion = {scene.diffusion!r}")
        if scene.diffusion in ("texture_space", "both"):
            add(fx.TEXTURE_SPACE_DIFFUSION, f"{lit} and diffusion = {scene.diffusion!r}")
    for i, light in enumerate(scene.lights):
        if light.shadows:
            add(fx.SOFT_SHADOWS, f"scene.lights[{i}] casts shadows")
        if light.role in ("back", "rim"):
            add(fx.TRANSLUCENCY, f"scene.lights[{i}] is a {light.role} light: light passes through thin parts")
    d = scene.camera_distance_mm
    if d is not None:
        if d <= scene.detail_distance_mm:
            add(fx.DETAIL_NORMALS, f"camera at {d:g} mm, within detail_distance_mm = {scene.detail_distance_mm:g}")
        if d <= scene.displacement_distance_mm:
            add(fx.DISPLACEMENT,
                f"camera at {d:g} mm, within displacement_distance_mm = {scene.displacement_distance_mm:g}")
    if scene.environment:
        add(fx.BLURRED_NORMALS, "environment lighting: the diffuse ambient term uses blurred normals")
    return out, explicit


def _missing_reads(p: BakePass, config: CharacterConfig, effect: str | None = None) -> list[str]:
    """The texture keys ``p`` reads (and, for an explicitly requested ``effect``, its
    :attr:`~skinbake.pipeline.pass_api.BakePass.effect_reads`) that ``config`` does not declare."""
    extra = p.effect_reads.get(effect, ()) if effect is not None else ()
    return [r for r in (*p.reads, *extra) if r != "mesh" and config.texture_config(r) is None]


def make_plan(config: CharacterConfig, registry: Registry, *, only: list[str] | None = None) -> Plan:
    """The minimal ordered pass list for the scene (or for ``only`` the named passes)."""
    effects, explicit = scene_effects(config)
    chosen: dict[str, str] = {}
    skipped: list[tuple[str, str]] = []
    if only:
        for name in only:
            if name not in registry:
                raise UsageError(f"--only: unknown pass {name!r}; valid: {', '.join(p.name for p in registry)}")
            chosen[name] = "requested with --only"
    else:
        for effect, why in effects.items():
            providers = [p for p in registry if effect in p.effects]
            if not providers:
                msg = f"no registered pass provides effect {effect!r}"
                if effect in explicit:
                    raise PipelineError(f"{config.file}: key 'scene.effects': {msg}", file=config.file,
                                        key="scene.effects")
                skipped.append((effect, msg))
                continue
            for p in providers:
                missing = _missing_reads(p, config, effect if effect in explicit else None)
                if missing:
                    msg = f"pass {p.name!r} needs textures.{missing[0]}, which the config does not declare"
                    if effect in explicit:
                        raise ConfigError(f"{config.file}: key 'scene.effects': effect {effect!r} requested but {msg}",
                                          file=config.file, key="scene.effects")
                    skipped.append((effect, msg))
                    continue
                chosen.setdefault(p.name, f"{effect}: {why}")
    # close over dependencies
    stack = list(chosen)
    while stack:
        name = stack.pop()
        for dep in registry[name].needs:
            if dep not in registry:
                raise PipelineError(f"pass {name!r} needs unknown pass {dep!r}")
            if dep not in chosen:
                chosen[dep] = f"needed by {name}"
                stack.append(dep)
            elif chosen[dep].startswith("needed by ") and name not in chosen[dep]:
                chosen[dep] += f", {name}"
    for name in chosen:
        missing = _missing_reads(registry[name], config)
        if missing:
            raise ConfigError(f"{config.file}: pass {name!r} ({chosen[name]}) needs textures.{missing[0]}",
                              file=config.file, key=f"textures.{missing[0]}")
        if registry[name].check is not None:  # what the config must give the pass: before anything bakes
            registry[name].check(config)
    # topological order, ties by registration order
    order = [p.name for p in registry]
    done: list[str] = []
    visiting: set[str] = set()

    def visit(n: str) -> None:
        if n in done:
            return
        if n in visiting:
            raise PipelineError(f"pass dependency cycle through {n!r}")
        visiting.add(n)
        for dep in sorted(registry[n].needs, key=order.index):
            visit(dep)
        visiting.discard(n)
        done.append(n)

    for n in sorted(chosen, key=order.index):
        visit(n)
    return Plan(passes=[PlannedPass(registry[n], chosen[n]) for n in done], effects=effects, skipped=skipped)
