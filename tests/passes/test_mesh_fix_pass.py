"""The mesh_fix pass end to end through the runner, with a stand-in curvature pass."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from skinbake.bench.mesh import seam_ramp_map, uv_sphere
from skinbake.errors import ConfigError, InputError
from skinbake.geometry.crack_check import boundary_edges, boundary_loops
from skinbake.geometry.mesh_export import CURVATURE_ATTRIBUTE, read_glb_attributes, read_obj_curvature
from skinbake.geometry.seams import group_coincident
from skinbake.io.images import write_image
from skinbake.passes import mesh_fix
from skinbake.pipeline.pass_api import BakePass, Output, Registry
from skinbake.pipeline.runner import bake

RADIUS_MM = 10.0


def _fake_curvature(ctx) -> None:
    """Stand-in for the curvature pass: 1 / |p| per source vertex (1/r on a sphere), in 1/mm."""
    m = ctx.mesh()
    ctx.write_array("curvature_vertex", (1.0 / np.linalg.norm(m.positions_mm, axis=1)).astype(np.float32))


FAKE_CURVATURE = BakePass("curvature", 1, "1/|p| per vertex (test stand-in)", _fake_curvature,
                          (Output("curvature_vertex", "curvature_vertex.npy", "array", encoding="none",
                                  units="1/mm"),), reads=("mesh",))


def registry() -> Registry:
    reg = Registry()
    reg.register(FAKE_CURVATURE)
    reg.register(mesh_fix.PASS)
    return reg


def write_sphere_obj(path: Path, n_lat: int = 8, n_lon: int = 16) -> None:
    """The split UV sphere as an OBJ, one v and one vt per stored vertex (so loaders keep it split)."""
    pos, faces, uv = uv_sphere(n_lat, n_lon, RADIUS_MM)
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in pos] + [f"vt {u:.17g} {v:.17g}" for u, v in uv]
    lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def make_sphere_character(root: Path, *, displacement: bool = True, section: str = "") -> Path:
    root.mkdir(parents=True, exist_ok=True)
    write_sphere_obj(root / "sphere.obj")
    tex = ""
    if displacement:
        write_image(root / "disp.png", seam_ramp_map(64)[..., None], fmt="png16")
        tex = '[textures.displacement]\npath = "disp.png"\nscale_mm = 0.5\nmidlevel = 0.0\n'
    (root / "skinbake.toml").write_text(
        'name = "sphere"\n[mesh]\npath = "sphere.obj"\nmm_per_unit = 1.0\n' + tex
        + ('[scene]\neffects = ["displacement"]\n' if displacement else
           '[scene]\ncamera_distance_mm = 400\n')  # (explicit displacement needs its map: the planner)
        + section)
    return root


def manifest_output(out: Path, name: str) -> dict:
    man = json.loads((out / "manifest.json").read_text())
    return next(o for o in man["outputs"] if o["name"] == name)


def test_sphere_bake_is_crack_free(tmp_path):
    root = make_sphere_character(tmp_path / "c", section='[mesh_fix]\nscheme = "loop"\niterations = 2\n')
    out = tmp_path / "out"
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert res.baked == ["curvature", "mesh_fix"]
    entry = manifest_output(out, "mesh_glb")
    ver = entry["data"]["verification"]
    assert ver["ok"] and ver["seam_gap_mm"] == 0.0
    assert ver["faces_out"] == ver["faces_expected"] == (6 * 16 * 2 + 2 * 16) * 4 ** 2
    assert entry["data"]["weld"]["seam_splits"] == 7 + 2
    assert entry["data"]["displacement"]["seam_disagreement_mm"] > 0.45  # the map disagrees at the seam

    # GLB read back by our reader and by trimesh: no crack, curvature attribute present
    _, attrs = read_glb_attributes(out / entry["path"])
    pos = attrs["POSITION"].astype(np.float64)
    labels = group_coincident(pos, 1e-3)
    welded_faces = labels[attrs["indices"].astype(np.int64)]
    assert len(boundary_edges(welded_faces)) == 0 and boundary_loops(welded_faces) == 0
    first = np.zeros(labels.max() + 1, dtype=np.int64)
    first[labels[::-1]] = np.arange(len(labels))[::-1]
    np.testing.assert_array_equal(pos, pos[first[labels]])  # near-coincident means bit-identical
    # Loop shrinks the sphere a little and the fake curvature is 1/r of the input: ~0.1 / mm
    np.testing.assert_allclose(attrs[CURVATURE_ATTRIBUTE], 1.0 / RADIUS_MM, rtol=1e-5)
    import trimesh

    scene = trimesh.load(out / entry["path"], process=False)
    tm = next(iter(scene.geometry.values()))
    assert CURVATURE_ATTRIBUTE in tm.vertex_attributes and tm.visual.uv.shape == (len(pos), 2)

    # OBJ: positions once each, curvature comment lines one per v line
    obj = manifest_output(out, "mesh_obj")
    text = (out / obj["path"]).read_text()
    n_v = sum(1 for line in text.splitlines() if line.startswith("v "))
    assert n_v == entry["data"]["positions"]
    assert len(read_obj_curvature(out / obj["path"])) == n_v
    assert obj["data"]["verification"] == ver


def test_rebake_is_cached_and_settings_change_reruns(tmp_path):
    root = make_sphere_character(tmp_path / "c", section='[mesh_fix]\nquality = "draft"\n')
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    assert bake(root, out, registry=registry(), echo=lambda s: None).baked == []
    (root / "skinbake.toml").write_text((root / "skinbake.toml").read_text().replace('"draft"', '"default"'))
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert res.baked == ["mesh_fix"]
    assert manifest_output(out, "mesh_glb")["data"]["iterations"] == 2


def test_without_displacement_map_it_warns_and_subdivides(tmp_path):
    root = make_sphere_character(tmp_path / "c", displacement=False, section='[mesh_fix]\nscheme = "midpoint"\n'
                                 'iterations = 1\n')
    lines: list[str] = []
    res = bake(root, tmp_path / "out", registry=registry(), echo=lines.append)
    assert any("not displaced" in w["message"] for w in res.warnings)
    entry = manifest_output(tmp_path / "out", "mesh_glb")
    assert entry["data"]["displacement"] == {"displaced": False} and entry["data"]["verification"]["ok"]


def test_bad_settings_are_config_errors(tmp_path):
    root = make_sphere_character(tmp_path / "c", section='[mesh_fix]\nscheme = "catmull"\n')
    with pytest.raises(ConfigError, match="mesh_fix.scheme"):
        bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    root = make_sphere_character(tmp_path / "d", section='[mesh_fix]\nweld_tolerance_mm = -1\n')
    with pytest.raises(ConfigError, match="weld_tolerance_mm"):
        bake(root, tmp_path / "out2", registry=registry(), echo=lambda s: None)


def test_curvature_of_the_wrong_length_is_refused(tmp_path):
    def short(ctx):
        ctx.write_array("curvature_vertex", np.zeros(3, np.float32))

    reg = Registry()
    reg.register(BakePass("curvature", 1, "wrong", short, FAKE_CURVATURE.outputs, reads=("mesh",)))
    reg.register(mesh_fix.PASS)
    root = make_sphere_character(tmp_path / "c")
    with pytest.raises(InputError, match="curvature_vertex has 3 values"):
        bake(root, tmp_path / "out", registry=reg, echo=lambda s: None)


def _write_obj(path: Path, pos: np.ndarray, faces: np.ndarray, uv: np.ndarray) -> None:
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in pos] + [f"vt {u:.17g} {v:.17g}" for u, v in uv]
    lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def _plane_with_flap(n: int = 4):
    """An n x n grid at z = 5 mm plus a zero-area flap (b, a, m) on border edge a-b, m its midpoint."""
    j, i = np.mgrid[0:n + 1, 0:n + 1]
    pos = np.stack([i.ravel() * 2.0, j.ravel() * 2.0, np.full(i.size, 5.0)], axis=1)
    k = (lambda x, y: y * (n + 1) + x)
    faces = [t for y in range(n) for x in range(n)
             for t in ([k(x, y), k(x + 1, y), k(x + 1, y + 1)], [k(x, y), k(x + 1, y + 1), k(x, y + 1)])]
    a, b = k(1, 0), k(2, 0)  # border edge a -> b of face (k(1,0), k(2,0), k(2,1))
    pos = np.vstack([pos, 0.5 * (pos[a] + pos[b])])
    faces.append([b, a, len(pos) - 1])
    return pos, np.array(faces), pos[:, :2] / (2.0 * n)


@pytest.mark.parametrize("scheme", ["midpoint", "loop"])
def test_zero_area_flap_is_dropped_not_a_false_crack(tmp_path, scheme):
    # Subdividing the flap puts the midpoint of a-b exactly on m; the exact-weld crack check then
    # counted fewer boundary edges than expected ("318 ... expected 324").
    root = tmp_path / "c"
    root.mkdir()
    pos, faces, uv = _plane_with_flap()
    _write_obj(root / "plane.obj", pos, faces, uv)
    (root / "skinbake.toml").write_text(f'[mesh]\npath = "plane.obj"\nmm_per_unit = 1.0\n[scene]\n'
                                        f'camera_distance_mm = 400\n[mesh_fix]\nscheme = "{scheme}"\n'
                                        'iterations = 2\n')
    res = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    data = manifest_output(tmp_path / "out", "mesh_glb")["data"]
    # the flap is dropped and the face across a-b split at m: 33 faces, the file's 17 boundary edges
    # (the 16 of the grid with a-m, m-b in place of a-b), no edge opened
    assert data["weld"]["zero_area_faces"] == 1 and data["weld"]["faces"] == 33
    assert data["weld"]["opened_edges"] == 0
    v = data["verification"]
    assert v["ok"] and v["boundary_edges_in"] == 17 and v["boundary_edges_out"] == 17 * 4
    assert v["faces_out"] == 33 * 16
    assert any("1 face(s) have zero area" in w["message"] for w in res.warnings)


def test_isolated_collinear_triangle_is_dropped(tmp_path):
    from skinbake.bench.mesh import uv_sphere

    root = tmp_path / "c"
    root.mkdir()
    pos, faces, uv = uv_sphere(8, 16, RADIUS_MM)
    line = np.array([[20.0, 0, 0], [21.0, 0, 0], [22.0, 0, 0]])
    _write_obj(root / "sphere.obj", np.vstack([pos, line]), np.vstack([faces, len(pos) + np.arange(3)[None]]),
               np.vstack([uv, np.full((3, 2), 0.5) + [[0, 0], [0.1, 0], [0.2, 0]]]))
    (root / "skinbake.toml").write_text('[mesh]\npath = "sphere.obj"\nmm_per_unit = 1.0\n[scene]\n'
                                        'camera_distance_mm = 400\n[mesh_fix]\nscheme = "loop"\niterations = 1\n')
    bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    data = manifest_output(tmp_path / "out", "mesh_glb")["data"]
    assert data["weld"]["zero_area_faces"] == 1 and data["verification"]["ok"]
    assert data["verification"]["boundary_edges_in"] == 0 and data["verification"]["faces_in"] == len(faces)


def test_real_head_two_loop_iterations(tmp_path, lee_perry_smith):
    root = tmp_path / "head"
    root.mkdir()
    for name in ("LeePerrySmith.glb", "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"):
        shutil.copy(lee_perry_smith / name, root / name)  # into the test's temporary folder only
    (root / "skinbake.toml").write_text(
        '[mesh]\npath = "LeePerrySmith.glb"\nmm_per_unit = 50.35\nflip_v = true\n'
        '[textures.displacement]\npath = "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg"\nscale_mm = 2.0\n'
        '[scene]\neffects = ["displacement"]\n')
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    data = manifest_output(out, "mesh_glb")["data"]
    assert data["weld"]["seam_splits"] == 362 and data["weld"]["stray_duplicates"] == 52
    v = data["verification"]
    assert v["ok"] and v["seam_gap_mm"] == 0.0 and v["boundary_edges_out"] == 0 and v["boundary_loops_out"] == 0
    assert v["faces_out"] == 17684 * 16
    assert data["displacement"]["seam_disagreement_mm"] > 0.1  # the scan's map does disagree across seams


def test_with_the_registered_curvature_pass(tmp_path):
    from skinbake.passes import default_registry

    root = make_sphere_character(tmp_path / "c", section='[mesh_fix]\nquality = "draft"\n')
    out = tmp_path / "out"
    res = bake(root, out, registry=default_registry(), only=["mesh_fix"], echo=lambda s: None)
    assert "curvature" in res.baked and "mesh_fix" in res.baked
    entry = manifest_output(out, "mesh_glb")
    assert entry["data"]["verification"]["ok"]
    _, attrs = read_glb_attributes(out / entry["path"])
    # a sphere of radius 10 mm: curvature 1/r = 0.1 / mm wherever the estimator is accurate
    assert np.median(attrs[CURVATURE_ATTRIBUTE]) == pytest.approx(1.0 / RADIUS_MM, rel=0.1)


def test_a_displacement_map_declared_srgb_bakes_with_a_warning(tmp_path):
    """Decoded as declared (validate warns SB-TEX-014); the bake said nothing."""
    root = make_sphere_character(tmp_path / "c", section='[mesh_fix]\nscheme = "midpoint"\niterations = 1\n')
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace('path = "disp.png"\n', 'path = "disp.png"\nencoding = "srgb"\n'))
    res = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    got = [w["message"] for w in res.warnings if "textures.displacement is declared encoding = 'srgb'" in w["message"]]
    assert len(got) == 1 and "SB-TEX-014" in got[0]


def test_a_midlevel_no_map_value_reaches_bakes_with_a_warning_naming_the_key(tmp_path):
    """midlevel = 7 on a 0..1 map: every point moves inward; the bake said nothing (a helper's sweep).
    The sphere's own midlevel 0 (outward-only relief) gives no such warning."""
    root = make_sphere_character(tmp_path / "c", section='[mesh_fix]\nscheme = "midpoint"\niterations = 1\n')
    res = bake(root, tmp_path / "out0", registry=registry(), echo=lambda s: None)
    assert not [w for w in res.warnings if "textures.displacement.midlevel" in w["message"]]
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace("midlevel = 0.0", "midlevel = 7.0"))
    res = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    got = [w["message"] for w in res.warnings if "textures.displacement.midlevel = 7" in w["message"]]
    assert len(got) == 1 and "every point moves inward" in got[0], res.warnings
    disp = manifest_output(tmp_path / "out", "mesh_glb")["data"]["displacement"]
    assert disp["offset_max_mm"] < 0  # what the warning says: all inward
