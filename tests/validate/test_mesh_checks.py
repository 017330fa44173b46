"""validate's mesh checks on what the loader leaves out (mirrors skinbake/validate/mesh_checks.py)."""

from __future__ import annotations

from skinbake.pipeline.pass_api import Registry
from skinbake.validate import Severity, validate_character
from tests.io.test_meshes import _glb


def test_parts_of_a_gltf_the_bake_leaves_out_are_a_warning(tmp_path):
    """The bake warns of line primitives and zero-scale instances it does not read; validate says the
    same (SB-MSH-020), so a CI run sees what a bake would drop."""
    _glb(tmp_path / "m.glb", extra_lines=True, nodes=[{}, {"scale": [0.0, 0.0, 0.0]}])
    (tmp_path / "skinbake.toml").write_text('name = "g"\n[mesh]\npath = "m.glb"\nmm_per_unit = 1.0\n')
    report = validate_character(tmp_path, registry=Registry())
    found = report.by_code("SB-MSH-020")
    assert len(found) == 2 and all(f.severity == Severity.WARNING for f in found)
    assert {f.message.split(" ")[1] for f in found} == {"LINES", "instance(s)"}
    assert all(f.file == "m.glb" for f in found)
