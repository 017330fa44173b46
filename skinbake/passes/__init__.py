"""The built-in bake passes. Adding a pass: one new module defining
``PASS = BakePass(...)`` plus one line in :data:`PASS_MODULES`."""

from __future__ import annotations

import importlib

from skinbake.pipeline.pass_api import Registry

#: Registration: one line per pass module, in a sensible default order.
PASS_MODULES: list[str] = [
    "skinbake.passes.profile",
    "skinbake.passes.lut_curvature",
    "skinbake.passes.lut_penumbra",
    "skinbake.passes.stretch",
    "skinbake.passes.diffuse_blur",
    "skinbake.passes.curvature",
    "skinbake.passes.curvature_map",
    "skinbake.passes.thickness",
    "skinbake.passes.mesh_fix",
    "skinbake.passes.detail_normals",
    "skinbake.passes.blurred_normals",
]


def default_registry() -> Registry:
    """A registry of every built-in pass (imports are cheap: heavy libraries load in ``run``)."""
    reg = Registry()
    for mod in PASS_MODULES:
        reg.register(importlib.import_module(mod).PASS)
    return reg
