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


def test_a_degenerate_join_does_not_merge_uv_charts():
    """Two charts (a quad each, the second mirrored in U) joined only by a strip's degenerate faces:
    they were one chart, and the mirrored half counted as flipped (false SB-MSH-005)."""
    import numpy as np

    from skinbake.geometry.skinmesh import SkinMesh
    from skinbake.geometry.uv_charts import uv_charts

    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                    [5, 0, 0], [6, 0, 0], [6, 1, 0], [5, 1, 0]], float)
    uv = np.array([[0, 0], [0.4, 0], [0.4, 0.4], [0, 0.4],
                   [1, 0], [0.6, 0], [0.6, 0.4], [1, 0.4]], float)
    joins = [[1, 2, 2], [2, 2, 4], [2, 4, 4], [4, 4, 5]]  # as a strip's restart encodes them
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], *joins])
    label = uv_charts(SkinMesh(positions_mm=pos, faces=faces, uv=uv), np.arange(8))
    assert label[0] == label[1] and label[2] == label[3] and label[0] != label[2]
