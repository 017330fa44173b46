"""Small, fast passes used to test the pipeline machinery itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict

from skinbake.errors import InputError
from skinbake.pipeline import effects as fx
from skinbake.pipeline.pass_api import BakePass, Output, Registry


def _half(ctx) -> None:
    ctx.write_image("half_albedo", ctx.texture("albedo") * 0.5, data={"scale": 0.5})


def _mesh_stats(ctx) -> None:
    m = ctx.mesh()
    ctx.write_json("mesh_stats", {"vertices": len(m.positions_mm), "height_mm": float(np.ptp(m.positions_mm[:, 1]))})


def _combine(ctx) -> None:
    half = ctx.load("half_albedo")
    n = ctx.texture("normal")
    ctx.write_image("combined", half[..., :3] + 0.1 * n[..., :3])


def _boom(ctx) -> None:
    ctx.write_image("boom_a", np.ones((4, 4, 1), np.float32) * float(ctx.params["value"]))
    if ctx.params["value"] > 1:
        raise InputError("boom: simulated failure after writing one output")
    ctx.write_image("boom_b", np.ones((4, 4, 1), np.float32))


HALF = BakePass("half", 1, "albedo times 0.5", _half, (Output("half_albedo", "half_albedo"),),
                effects=frozenset({fx.TEXTURE_SPACE_DIFFUSION}), reads=("albedo",))
MESH = BakePass("mesh_stats", 1, "mesh statistics", _mesh_stats, (Output("mesh_stats", "mesh_stats.json", "json"),),
                effects=frozenset({fx.PREINTEGRATED_SKIN}), reads=("mesh",))
COMBINE = BakePass("combine", 1, "half albedo + normal", _combine, (Output("combined", "combined"),),
                   effects=frozenset({fx.DETAIL_NORMALS}), reads=("normal",), needs=("half",))
class BoomSettings(BaseModel):
    model_config = ConfigDict(extra="forbid")
    value: float = 1.0


BOOM = BakePass("boom", 1, "fails when value > 1", _boom,
                (Output("boom_a", "boom_a"), Output("boom_b", "boom_b")),
                effects=frozenset({fx.TRANSLUCENCY}), settings=BoomSettings,
                params=lambda cfg: {"value": cfg.section("boom").value})


def registry(*passes: BakePass) -> Registry:
    reg = Registry()
    for p in passes or (HALF, MESH, COMBINE, BOOM):
        reg.register(p)
    return reg


def make_character(root: Path, *, scene: str = "", extra: str = "", textures: bool = True) -> Path:
    """A tiny character folder: a tetrahedron-ish OBJ and 8x8 textures."""
    from skinbake.io.images import write_image

    root.mkdir(parents=True, exist_ok=True)
    (root / "mesh.obj").write_text(
        "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\n"
        "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
        "f 1/1 3/3 2/2\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 2/2 3/3 4/4\n"
    )
    tex = ""
    if textures:
        rng = np.random.default_rng(0)
        write_image(root / "albedo.png", rng.random((8, 8, 3)).astype(np.float32), fmt="png8", encoding="srgb")
        nrm = np.zeros((8, 8, 3), np.float32)
        nrm[..., :2] = 0.5
        nrm[..., 2] = 1.0
        write_image(root / "normal.png", nrm, fmt="png8")
        tex = '[textures.albedo]\npath = "albedo.png"\n[textures.normal]\npath = "normal.png"\n'
    (root / "skinbake.toml").write_text(
        f'name = "tiny"\n{extra}\n[mesh]\npath = "mesh.obj"\nmm_per_unit = 10.0\n{tex}\n[output]\nresolution = 8\n'
        f"[scene]\n{scene}\n"
    )
    return root
