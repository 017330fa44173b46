"""Caching, atomicity and the manifest, on fake passes (fast)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from skinbake.errors import InputError, OutputError
from skinbake.io.images import read_metadata, write_image
from skinbake.pipeline.runner import bake

from tests.pipeline.fake_passes import make_character, registry

ALL = "effects = ['texture_space_diffusion', 'preintegrated_skin', 'detail_normals', 'translucency']\n"


def mtimes(folder):
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_manifest_lists_every_output_with_provenance(tmp_path):
    root = make_character(tmp_path / "c", scene=ALL)
    res = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    names = {o["name"] for o in man["outputs"]}
    assert names == {"half_albedo", "mesh_stats", "combined", "boom_a", "boom_b"}
    assert man["character"] == "tiny" and man["skinbake_version"]
    half = next(o for o in man["outputs"] if o["name"] == "half_albedo")
    assert half["pass"] == "half" and half["encoding"] == "linear" and half["data"] == {"scale": 0.5}
    assert (tmp_path / "out" / half["path"]).is_file() and len(half["hash"]) == 32
    meta = read_metadata(tmp_path / "out" / half["path"])
    assert meta["pass"] == "half" and meta["data"] == {"scale": 0.5}
    assert sorted(res.baked) == sorted(["half", "mesh_stats", "combine", "boom"])
    stats = json.loads((tmp_path / "out" / "mesh_stats.json").read_text())
    assert stats["height_mm"] == pytest.approx(100.0)  # 10 units * 10 mm/unit


def test_noop_rebake_rewrites_nothing(tmp_path):
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    before = mtimes(out)
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert res.baked == [] and not res.manifest_written
    assert mtimes(out) == before


def test_partial_bake_keeps_the_other_passes_outputs_and_cache(tmp_path):
    """``only`` rebakes the passes asked for (and what they need); every other pass keeps its files,
    manifest entries and warnings (it used to lose them all: the runner removed them as stale), so
    the next full bake is a no-op."""
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    full = bake(root, out, registry=registry(), echo=lambda s: None)
    files = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != "manifest.json"}
    res = bake(root, out, registry=registry(), only=["half"], force=True, echo=lambda s: None)
    assert res.baked == ["half"]
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != "manifest.json"} == files
    man = json.loads((out / "manifest.json").read_text())
    assert sorted(o["name"] for o in man["outputs"]) == sorted(o["name"] for o in full.manifest["outputs"])
    assert set(man["passes"]) == set(full.manifest["passes"])
    assert man["warnings"] == full.manifest["warnings"]
    assert sorted(p["pass"] for p in man["plan"]) == sorted(p["pass"] for p in full.manifest["plan"])
    again = bake(root, out, registry=registry(), echo=lambda s: None)
    assert again.baked == []


def test_implausible_unit_scale_warns_in_the_bake_as_validate_errs(tmp_path):
    """mesh.mm_per_unit 10x too small: every length of the bake would be off 10x, silently; the bake
    warns (once, kept through a cached rebake) with validate's SB-MSH-015 words and the unit to use."""
    root = make_character(tmp_path / "c", scene=ALL)
    res = bake(root, tmp_path / "ok", registry=registry(), echo=lambda s: None)
    assert not [w for w in res.manifest["warnings"] if "mm_per_unit" in w["message"]]
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace("mm_per_unit = 10.0", "mm_per_unit = 1.0"))
    lines: list[str] = []
    res = bake(root, tmp_path / "out", registry=registry(), echo=lines.append)
    want = (f"{toml}: key 'mesh.mm_per_unit': the head is 10 mm across its largest extent with mm_per_unit = 1; "
            "a head is 100-600 mm; the mesh looks like it is in inch (mm_per_unit = 25.4): every length the bake uses "
            "(blur widths, curvature, thickness) is scaled by it (validate: SB-MSH-015)")
    assert res.manifest["warnings"] == [{"pass": "mesh", "message": want}]
    assert lines == [f"skinbake: warning: mesh: {want}"]
    again = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    assert again.baked == [] and again.manifest["warnings"] == res.manifest["warnings"]


def test_a_second_bake_of_the_same_folder_waits_for_the_first(tmp_path):
    """While one bake holds the output folder, another waits (and says so) instead of removing the first
    one's staged files as a killed process's leftovers: two concurrent bakes of the sample character
    into one folder ended with 'internal error: FileNotFoundError: .skinbake-tmp-....exr'."""
    import threading

    from skinbake.io.atomic import folder_lock

    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    out.mkdir()
    staged = out / ".skinbake-tmp-inflight.exr"  # the holder's staged output
    lines: list[str] = []
    done: list[object] = []
    with folder_lock(out):
        staged.write_bytes(b"x")
        worker = threading.Thread(target=lambda: done.append(bake(root, out, registry=registry(),
                                                                  echo=lines.append)))
        worker.start()
        worker.join(timeout=1.5)
        assert worker.is_alive() and not done  # waiting for the lock
        assert staged.exists()  # not swept as a leftover while its bake runs
        staged.unlink()
    worker.join(timeout=60)
    assert not worker.is_alive() and done and sorted(done[0].baked) == ["boom", "combine", "half", "mesh_stats"]
    assert lines[0] == f"skinbake: waiting: {out} is being baked by another skinbake process"


def test_a_manifest_never_makes_the_bake_touch_files_outside_its_folder(tmp_path):
    """The runner deletes the files of stale manifest entries; entries whose path leaves the output
    folder ('../x', an absolute path, a link out) are dropped when the manifest is read, so a
    tampered or foreign manifest.json cannot make a bake delete another file (it did)."""
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    victims = [tmp_path / "victim_rel.txt", tmp_path / "victim_abs.txt", tmp_path / "victim_link.txt"]
    for f in victims:
        f.write_text("precious")
    (out / "link.txt").symlink_to(victims[2])
    man = json.loads((out / "manifest.json").read_text())
    for name, path in [("a", "../victim_rel.txt"), ("b", str(victims[1])), ("c", "link.txt")]:
        man["outputs"].append({"name": name, "path": path, "pass": "half", "hash": "0" * 32})
    (out / "manifest.json").write_text(json.dumps(man))
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert [f.read_text() for f in victims] == ["precious"] * 3
    assert {o["name"] for o in res.manifest["outputs"]} == {"half_albedo", "mesh_stats", "combined", "boom_a", "boom_b"}
    from skinbake.pipeline.manifest import output_path

    assert output_path(out, "half_albedo.exr") == out.resolve() / "half_albedo.exr"
    assert [output_path(out, p) for p in ("../x", "/etc/passwd", "link.txt", "", None, ".")] == [None] * 6


def test_changing_one_texture_reruns_only_passes_that_read_it(tmp_path):
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    before = mtimes(out)
    nrm = np.zeros((8, 8, 3), np.float32)
    nrm[..., 2] = 1.0
    nrm[..., 0] = 0.6
    nrm[..., 1] = 0.5
    write_image(root / "normal.png", nrm, fmt="png8")
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert res.baked == ["combine"]
    after = mtimes(out)
    assert after[out / "half_albedo.exr"] == before[out / "half_albedo.exr"]
    assert after[out / "combined.exr"] != before[out / "combined.exr"]
    # the albedo feeds half and (through it) combine
    write_image(root / "albedo.png", np.full((8, 8, 3), 0.3, np.float32), fmt="png8", encoding="srgb")
    assert sorted(bake(root, out, registry=registry(), echo=lambda s: None).baked) == ["combine", "half"]


def test_touching_a_file_without_changing_content_reruns_nothing(tmp_path):
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    os.utime(root / "albedo.png", ns=(1, 1))
    assert bake(root, out, registry=registry(), echo=lambda s: None).baked == []


def test_changing_a_parameter_reruns_that_pass(tmp_path):
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    text = (root / "skinbake.toml").read_text()
    (root / "skinbake.toml").write_text(text.replace("[output]", "[output]\npadding_px = 2"))
    # output settings are part of every key: everything reruns
    assert len(bake(root, out, registry=registry(), echo=lambda s: None).baked) == 4


def test_deleted_or_corrupted_output_is_rebaked(tmp_path):
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    (out / "combined.exr").write_bytes(b"junk")
    assert bake(root, out, registry=registry(), echo=lambda s: None).baked == ["combine"]
    (out / "mesh_stats.json").unlink()
    assert bake(root, out, registry=registry(), echo=lambda s: None).baked == ["mesh_stats"]


def test_failing_pass_leaves_previous_outputs_intact_and_no_temporaries(tmp_path):
    root = make_character(tmp_path / "c", scene="effects = ['translucency']\n")
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    good_a = (out / "boom_a.exr").read_bytes()
    good_manifest = (out / "manifest.json").read_text()
    text = (root / "skinbake.toml").read_text()
    (root / "skinbake.toml").write_text(text + "\n[boom]\nvalue = 5\n")
    with pytest.raises(InputError, match="simulated failure"):
        bake(root, out, registry=registry(), echo=lambda s: None)
    assert (out / "boom_a.exr").read_bytes() == good_a  # staged copy discarded, old one kept
    assert not [p for p in out.rglob("*") if ".skinbake-tmp-" in p.name]
    man = json.loads((out / "manifest.json").read_text())
    assert man == json.loads(good_manifest)


def test_temporary_cleanup_does_not_follow_symlinked_folders(tmp_path):
    """The cleanup of a killed bake's temporaries walks the output folder only: a link inside it to
    another folder (or to the folder itself) is not followed, so nothing outside is deleted and a
    loop does not hang the bake."""
    root = make_character(tmp_path / "c", scene="effects = ['translucency']\n")
    out = tmp_path / "out"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    victim = elsewhere / ".skinbake-tmp-not-ours.exr"
    victim.write_bytes(b"someone else's file")
    out.mkdir()
    (out / "link").symlink_to(elsewhere, target_is_directory=True)
    (out / "loop").symlink_to(out, target_is_directory=True)
    (out / ".skinbake-tmp-left-over.exr").write_bytes(b"partial")
    bake(root, out, registry=registry(), echo=lambda s: None)
    assert victim.read_bytes() == b"someone else's file"
    assert not (out / ".skinbake-tmp-left-over.exr").exists()


@pytest.mark.parametrize("below", ["", "sub/deeper"])
def test_output_folder_where_a_file_is_names_the_file(tmp_path, below):
    root = make_character(tmp_path / "c", scene=ALL)
    clash = tmp_path / "taken"
    clash.write_text("not a folder")
    out = clash / below if below else clash
    with pytest.raises(OutputError, match=f"cannot create output folder: {clash} is a file, not a folder"):
        bake(root, out, registry=registry(), echo=lambda s: None)
    assert clash.read_text() == "not a folder"


def test_the_character_folder_is_not_an_output_folder(tmp_path):
    # `skinbake bake CHAR -o CHAR` wrote the manifest and every output among the inputs
    root = make_character(tmp_path / "c", scene=ALL)
    before = sorted(p.name for p in root.iterdir())
    with pytest.raises(OutputError, match="the output folder is the character folder itself"):
        bake(root, root / "sub" / "..", registry=registry(), echo=lambda s: None)
    assert sorted(p.name for p in root.iterdir()) == before
    bake(root, root / "build", registry=registry(), echo=lambda s: None)  # a folder inside it is fine
    assert (root / "build" / "manifest.json").is_file()


def test_depfile_lists_inputs(tmp_path):
    from skinbake.pipeline.runner import write_depfile

    root = make_character(tmp_path / "c", scene=ALL)
    res = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    dep = tmp_path / "bake.d"
    assert write_depfile(dep, tmp_path / "out" / "manifest.json", res.inputs_read)
    text = dep.read_text()
    for name in ("skinbake.toml", "mesh.obj", "albedo.png", "normal.png"):
        assert name in text
    assert text.splitlines()[0].endswith(": \\")
    # gcc -MP: an empty rule per input, so that make does not stop at an input the config no longer names
    for d in res.inputs_read:
        assert f"\n{str(d).replace(' ', chr(92) + ' ')}:\n" in text
    assert not write_depfile(dep, tmp_path / "out" / "manifest.json", res.inputs_read)


def test_depfile_escapes_colons_and_names_inputs_absolutely_for_make(tmp_path, monkeypatch):
    """A folder named ``a:b $c #d`` given relative: GNU make reads every input back (a ':' was written
    unescaped, which make takes as a rule separator) and the config is named by its absolute path
    (it was written as typed, unlike the other inputs)."""
    import shutil
    import subprocess

    from skinbake.pipeline.runner import write_depfile

    if shutil.which("make") is None:
        pytest.fail("GNU make is required (installed by .ci/run)")
    root = make_character(tmp_path / "a:b $c #d", scene=ALL)
    monkeypatch.chdir(tmp_path)
    res = bake(Path(root.name), Path("out"), registry=registry(), echo=lambda s: None)
    assert write_depfile(tmp_path / "bake.d", Path("stamp"), res.inputs_read)
    text = (tmp_path / "bake.d").read_text()
    assert f"  {tmp_path}/a\\:b\\ $$c\\ \\#d/skinbake.toml" in text
    (tmp_path / "Makefile").write_text("stamp:\n\ttouch stamp\ninclude bake.d\n")
    (tmp_path / "stamp").write_text("")
    future = (tmp_path / "stamp").stat().st_mtime + 100
    assert subprocess.run(["make", "-q", "stamp"], cwd=tmp_path).returncode == 0  # up to date
    for dep in res.inputs_read:  # each input, made newer than the stamp, makes it out of date
        old = dep.stat().st_mtime
        os.utime(dep, (future, future))
        assert subprocess.run(["make", "-q", "stamp"], cwd=tmp_path).returncode == 1, dep
        os.utime(dep, (old, old))


def test_mesh_without_uvs_is_unwrapped_with_a_warning_recorded_in_the_manifest(tmp_path):
    import trimesh

    root = make_character(tmp_path / "c", scene="effects = ['preintegrated_skin']\n")
    trimesh.creation.icosphere(1).export(root / "ball.ply")
    text = (root / "skinbake.toml").read_text().replace('path = "mesh.obj"', 'path = "ball.ply"')
    (root / "skinbake.toml").write_text(text)
    lines = []
    res = bake(root, tmp_path / "out", registry=registry(), echo=lines.append)
    assert any("no UVs" in ln and "xatlas" in ln for ln in lines)
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert man["mesh"]["uv_generated"] is True
    assert any("xatlas" in w["message"] for w in man["warnings"])
    assert res.baked == ["mesh_stats"]


def test_a_fixed_mesh_scale_drops_the_mesh_warning(tmp_path):
    """The mesh's warnings of a cached pass are carried only while the mesh is not loaded again: with
    mm_per_unit fixed, the mesh passes rebake without the warning (it used to stay in the manifest)."""
    root = make_character(tmp_path / "c", scene=ALL)
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace("mm_per_unit = 10.0", "mm_per_unit = 1.0"))
    out = tmp_path / "out"
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert [w for w in res.manifest["warnings"] if w["pass"] == "mesh"]
    toml.write_text(toml.read_text().replace("mm_per_unit = 1.0", "mm_per_unit = 10.0"))
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert "mesh_stats" in res.baked
    assert res.manifest["warnings"] == [] and res.warnings == []
    assert json.loads((out / "manifest.json").read_text())["warnings"] == []


def test_an_interrupted_bake_keeps_the_passes_it_did_not_reach(tmp_path):
    """The manifest written after each pass keeps the previous entries of the passes not reached yet:
    a bake stopped there (Ctrl-C) used to drop them, and their files became orphans no later bake
    removed."""
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    full = bake(root, out, registry=registry(), echo=lambda s: None)

    def stop(name):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        bake(root, out, registry=registry(), force=True, echo=lambda s: None, after_pass=stop)
    man = json.loads((out / "manifest.json").read_text())
    assert sorted(o["name"] for o in man["outputs"]) == sorted(o["name"] for o in full.manifest["outputs"])
    assert all((out / o["path"]).is_file() for o in man["outputs"])
    # the scene drops an effect: its pass's files go, as after an uninterrupted bake
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace(", 'translucency'", ""))
    bake(root, out, registry=registry(), echo=lambda s: None)
    assert not (out / "boom_a.exr").exists() and not (out / "boom_b.exr").exists()


def test_a_renamed_input_of_the_same_content_is_cached_under_its_new_name(tmp_path):
    """The cached pass's entry records the input's current path (validate's freshness check reads it:
    it used to name the old file, which no rebake fixed)."""
    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    bake(root, out, registry=registry(), echo=lambda s: None)
    (root / "albedo.png").rename(root / "albedo_v2.png")
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace('"albedo.png"', '"albedo_v2.png"'))
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert res.baked == []
    man = json.loads((out / "manifest.json").read_text())
    assert man["passes"]["half"]["inputs"]["albedo"]["path"] == "albedo_v2.png"


def test_the_manifest_names_the_config_by_its_absolute_path(tmp_path, monkeypatch):
    """preview and report find the config from any folder (a relative path was relative to where the
    bake ran)."""
    root = make_character(tmp_path / "c", scene=ALL)
    monkeypatch.chdir(tmp_path)
    bake("c", tmp_path / "out", registry=registry(), echo=lambda s: None)
    man = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert man["config"] == str((root / "skinbake.toml").resolve())


def test_a_gltf_buffer_is_an_input_of_the_mesh_passes(tmp_path):
    """A .gltf's external .bin holds its geometry: an edit rebakes the mesh passes (they were cached)
    and the depfile lists it; a missing buffer is a config error naming it."""
    import trimesh

    from skinbake.errors import ConfigError
    from skinbake.pipeline.runner import write_depfile

    root = make_character(tmp_path / "c", scene=ALL)
    mesh = trimesh.load(root / "mesh.obj", process=False)
    files = trimesh.exchange.gltf.export_gltf(trimesh.Scene(mesh))
    for name, data in files.items():
        (root / name).write_bytes(data)
    buffers = [n for n in files if n.endswith(".bin")]
    assert buffers
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace('"mesh.obj"', '"model.gltf"'))
    out = tmp_path / "out"
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert "mesh_stats" in res.baked
    dep = tmp_path / "bake.d"
    write_depfile(dep, out / "manifest.json", res.inputs_read)
    assert all(str(root / b) in dep.read_text() for b in buffers)
    verts = np.asarray(mesh.vertices, dtype=np.float32).tobytes()
    positions = next(b for b in buffers if (root / b).read_bytes() == verts)
    raw = np.frombuffer((root / positions).read_bytes(), dtype=np.float32) * 1.5
    (root / positions).write_bytes(raw.astype(np.float32).tobytes())
    res = bake(root, out, registry=registry(), echo=lambda s: None)
    assert "mesh_stats" in res.baked and "half" not in res.baked
    (root / positions).unlink()
    with pytest.raises(ConfigError, match=f"key 'mesh.path': a buffer the glTF file model.gltf refers to: "
                                          f"file not found: .*{positions}"):
        bake(root, out, registry=registry(), echo=lambda s: None)


def test_an_inward_wound_mesh_is_flipped_for_the_passes_with_a_warning(tmp_path):
    """A closed mesh wound inward (negative signed volume) would bake thickness, displacement and
    normals pointing into the head, silently (only validate said so): the passes get it flipped, and
    the bake warns; an outward mesh is left as it is."""
    from skinbake.geometry.orientation import signed_volume
    from skinbake.pipeline import effects as fx
    from skinbake.pipeline.pass_api import BakePass, Output

    def volume(ctx):
        m = ctx.mesh()
        ctx.write_json("volume", {"mm3": signed_volume(m.positions_mm, m.faces)})

    reg = registry(BakePass("volume", 1, "signed volume", volume, (Output("volume", "volume.json", "json"),),
                            effects=frozenset({fx.PREINTEGRATED_SKIN}), reads=("mesh",)))
    root = make_character(tmp_path / "c", scene="effects = ['preintegrated_skin']\n")
    res = bake(root, tmp_path / "out", registry=reg, echo=lambda s: None)
    outward = json.loads((tmp_path / "out" / "volume.json").read_text())["mm3"]
    assert outward > 0 and not res.warnings
    obj = root / "mesh.obj"
    obj.write_text(obj.read_text().replace("f 1/1 3/3 2/2\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 2/2 3/3 4/4\n",
                                           "f 2/2 3/3 1/1\nf 4/4 2/2 1/1\nf 3/3 4/4 1/1\nf 4/4 3/3 2/2\n"))
    res = bake(root, tmp_path / "out", registry=reg, echo=lambda s: None)
    assert json.loads((tmp_path / "out" / "volume.json").read_text())["mm3"] == pytest.approx(outward)
    assert [w["pass"] for w in res.warnings] == ["mesh"] and "wound inward" in res.warnings[0]["message"]
    obj.write_text(obj.read_text().replace("f 2/2 3/3 1/1\nf 4/4 2/2 1/1", "f 1/1 3/3 2/2\nf 4/4 2/2 1/1"))
    res = bake(root, tmp_path / "out", registry=reg, echo=lambda s: None)
    assert any("wound oppositely" in w["message"] for w in res.warnings)


def test_a_non_finite_texel_of_any_texture_names_the_file_the_key_and_the_texel(tmp_path):
    """The runner's texture loader checks every texture (a NaN in a float normal map reached the
    normal checks, which said "mean direction is 90 deg from straight up")."""
    import OpenImageIO as oiio

    root = make_character(tmp_path / "c", scene="effects = ['texture_space_diffusion', 'detail_normals']\n")
    nrm = np.zeros((8, 8, 3), np.float32)
    nrm[..., :2], nrm[..., 2] = 0.5, 1.0
    nrm[5, 3, 1] = np.nan
    out = oiio.ImageOutput.create(str(root / "normal.exr"))
    assert out.open(str(root / "normal.exr"), oiio.ImageSpec(8, 8, 3, "float")) and out.write_image(nrm)
    out.close()
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace('path = "normal.png"', 'path = "normal.exr"'))
    with pytest.raises(InputError) as info:
        bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    assert str(info.value) == (f"{(root / 'normal.exr').resolve()}: textures.normal has a non-finite value at "
                               "texel (x=3, y=5) channel 1")


@pytest.mark.parametrize("damage, key", [
    (lambda m: m.update(warnings="w"), "warnings"),
    (lambda m: m.update(mesh=[1]), "mesh"),
    (lambda m: m.update(plan=5), "plan"),
    (lambda m: m["outputs"][0].update(data="x"), "outputs[0].data"),
    (lambda m: m["outputs"][1].pop("pass"), "outputs[1]"),
    (lambda m: m["warnings"].append("loose"), "warnings[0]"),
])
def test_a_structurally_damaged_manifest_is_rebaked_and_named_by_validate(tmp_path, damage, key):
    """A hand-edited manifest of the wrong shape crashed the next bake (exit 3, AttributeError or
    TypeError) and validate (SB-VAL-001, or nothing at all for "mesh": [1]); the bake now starts
    afresh and validate names the key (SB-OUT-002)."""
    from skinbake.validate import validate_character

    root = make_character(tmp_path / "c", scene=ALL)
    out = tmp_path / "out"
    first = bake(root, out, registry=registry(), echo=lambda s: None)
    man = json.loads((out / "manifest.json").read_text())
    damage(man)
    (out / "manifest.json").write_text(json.dumps(man))
    found = validate_character(root, out, registry=registry()).by_code("SB-OUT-002")
    assert [f.location.value for f in found] == [key]
    again = bake(root, out, registry=registry(), echo=lambda s: None)
    assert sorted(again.baked) == sorted(first.baked)  # nothing trusted from the damaged manifest
    assert not validate_character(root, out, registry=registry()).by_code("SB-OUT-002")


def test_parts_of_the_mesh_file_not_read_are_warned_about(tmp_path):
    from tests.io.test_meshes import _glb

    root = make_character(tmp_path / "c", scene=ALL)
    _glb(root / "m.glb", extra_lines=True)
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace('path = "mesh.obj"', 'path = "m.glb"'))
    res = bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    assert any(w["pass"] == "mesh" and "1 LINES primitive(s) are not surfaces" in w["message"]
               for w in res.manifest["warnings"])


def _bright(ctx) -> None:
    img = np.full((4, 4, 1), 0.5, np.float32)
    img[1, 2, 0] = 1.5
    img[3, 0, 0] = -0.25
    img[0, 0, 0] = 1.0 + 1e-6  # a rounding excess: not reported
    ctx.write_image("bright", img)


def test_an_image_a_format_clamps_is_a_bake_warning_naming_file_count_and_first_pixel(tmp_path):
    """A PNG stores [0, 1]: values beyond it were clamped silently, in every pass but diffuse_blur
    (which checks its own HDR case). The runner now warns, naming the file, the count, the first
    texel and the key that keeps them; an EXR output of the same values warns nothing."""
    from skinbake.pipeline import effects as fx
    from skinbake.pipeline.pass_api import BakePass, Output

    bright = BakePass("bright", 1, "values outside [0, 1]", _bright, (Output("bright", "bright"),),
                      effects=frozenset({fx.TRANSLUCENCY}))
    root = make_character(tmp_path / "c", scene="effects = ['translucency']\n")
    res = bake(root, tmp_path / "exr", registry=registry(bright), echo=lambda s: None)
    assert res.manifest["warnings"] == []
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace("[output]\n", '[output]\ndata_format = "png16"\n'))
    lines: list[str] = []
    res = bake(root, tmp_path / "png", registry=registry(bright), echo=lines.append)
    want = ("bright.png: 2 texel(s) outside [0, 1], which format png16 stores clamped "
            "(first: pixel (x=2, y=1) channel 0 = 1.5); output.data_format = \"exr-float\" keeps them")
    assert res.manifest["warnings"] == [{"pass": "bright", "message": want}]
    assert lines.count(f"skinbake: warning: bright: {want}") == 1


def _swallows_sigterm(ctx) -> None:
    """What trimesh's optional imports do: ``except BaseException`` around code a signal lands in."""
    import signal
    import time

    try:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.5)
    except BaseException:  # noqa: BLE001 - the library's, not ours
        pass
    ctx.write_image("swallow", np.zeros((4, 4, 1), np.float32))


def test_a_cancellation_a_library_swallowed_still_stops_the_bake(tmp_path):
    """SIGTERM landing in a library's ``except BaseException`` (trimesh's imports) let a cancelled
    bake run on to exit 0, or fail later with an unrelated error (exit 1). The signal is recorded
    (skinbake.signals): the bake stops before committing the pass, nothing of it is written."""
    from skinbake import signals
    from skinbake.pipeline import effects as fx
    from skinbake.pipeline.pass_api import BakePass, Output

    swallow = BakePass("swallow", 1, "swallows SIGTERM", _swallows_sigterm, (Output("swallow", "swallow"),),
                       effects=frozenset({fx.TRANSLUCENCY}))
    root = make_character(tmp_path / "c", scene="effects = ['translucency']\n")
    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated):
            bake(root, tmp_path / "out", registry=registry(swallow), echo=lambda s: None)
        assert signals.received() is not None
    finally:
        signals.restore(previous)
    assert not (tmp_path / "out" / "swallow.exr").exists()
    assert not [p for p in (tmp_path / "out").rglob("*") if ".skinbake-tmp" in p.name]
    assert signals.received() is None  # restore forgets it: the next bake of this process runs


def test_a_separate_part_wound_inward_is_flipped_alone(tmp_path):
    """A second closed part wound inward (an eye beside a head): the whole mesh's signed volume
    stayed positive, so nothing was flipped and that part baked inside out (curvature -1/r,
    thickness saturated). It alone is flipped now, with a warning naming the part's faces."""
    from skinbake.geometry.orientation import signed_volume
    from skinbake.pipeline import effects as fx
    from skinbake.pipeline.pass_api import BakePass, Output

    def volumes(ctx):
        m = ctx.mesh()
        ctx.write_json("volumes", {"mm3": [signed_volume(m.positions_mm, m.faces[:4]),
                                           signed_volume(m.positions_mm, m.faces[4:])]})

    reg = registry(BakePass("volumes", 1, "signed volumes", volumes, (Output("volumes", "volumes.json", "json"),),
                            effects=frozenset({fx.PREINTEGRATED_SKIN}), reads=("mesh",)))
    root = make_character(tmp_path / "c", scene="effects = ['preintegrated_skin']\n")
    obj = root / "mesh.obj"
    # a larger tetrahedron outward, and a small one 30 units away wound inward
    obj.write_text("v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nv 30 0 0\nv 33 0 0\nv 30 3 0\nv 30 0 3\n"
                   "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
                   "f 1/1 3/3 2/2\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 2/2 3/3 4/4\n"
                   "f 6/2 7/3 5/1\nf 8/4 6/2 5/1\nf 7/3 8/4 5/1\nf 8/4 7/3 6/2\n")
    res = bake(root, tmp_path / "out", registry=reg, echo=lambda s: None)
    vols = json.loads((tmp_path / "out" / "volumes.json").read_text())["mm3"]
    assert vols[0] > 0 and vols[1] > 0
    assert [w["pass"] for w in res.warnings] == ["mesh"]
    assert "1 closed part(s) of the mesh (4 of 8 faces) are wound inward" in res.warnings[0]["message"]


def test_a_dropped_pass_leaves_no_empty_folder(tmp_path):
    """Its files were removed, its folder stayed (``thickness/``, empty: a README tester)."""
    from tests.passes.test_stretch_blur_passes import _character

    char = _character(tmp_path / "c")
    out = tmp_path / "out"
    bake(char, out, echo=lambda s: None)
    assert any((out / "diffusion").iterdir())
    (out / "diffusion" / "notes.txt").write_text("mine")  # a user's file keeps its folder
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace('effects = ["texture_space_diffusion"]', "effects = []"))
    bake(char, out, echo=lambda s: None)
    assert [p.name for p in (out / "diffusion").iterdir()] == ["notes.txt"]
    (out / "diffusion" / "notes.txt").unlink()
    toml.write_text(toml.read_text().replace("effects = []", 'effects = ["texture_space_diffusion"]'))
    bake(char, out, echo=lambda s: None)
    toml.write_text(toml.read_text().replace('effects = ["texture_space_diffusion"]', "effects = []"))
    bake(char, out, echo=lambda s: None)
    assert not (out / "diffusion").exists() and (out / "manifest.json").is_file()


def test_an_unusable_texture_fails_a_first_bake_before_any_pass_writes(tmp_path):
    """A NaN albedo used to fail in diffuse_blur, after profile and stretch had written their outputs and a
    manifest into the new folder."""
    from skinbake.errors import InputError
    from tests.passes.test_stretch_blur_passes import _character
    from tests.validate.make_corpus import _write_raw_exr

    albedo = np.random.default_rng(0).random((64, 64, 3)).astype(np.float32)
    albedo[5, 7, 1] = np.nan
    char = _character(tmp_path / "c")
    _write_raw_exr(char / "albedo.exr", albedo)  # (skinbake's own writer refuses a NaN)
    toml = char / "skinbake.toml"
    toml.write_text(toml.read_text().replace('path = "albedo.png"', 'path = "albedo.exr"\nencoding = "linear"'))
    out = tmp_path / "out"
    with pytest.raises(InputError, match=r"non-finite value at texel \(x=7, y=5\) channel 1") as info:
        bake(char, out, echo=lambda s: None)
    assert not [p for p in out.rglob("*") if p.is_file() and not p.name.startswith(".")], list(out.rglob("*"))
    # (--json reports the file and the config key, as for a corrupt texture)
    assert info.value.key == "textures.albedo.path" and info.value.file == str((char / "albedo.exr").resolve())


def test_a_gltf_buffer_outside_the_character_folder_is_refused_as_config_paths_are(tmp_path):
    """A .gltf whose buffer uri is '../shared.bin' read a file outside the folder (config paths may
    not; a farm copying the folder then fails or bakes another file): a config error naming the key
    and the resolved path, and validate's SB-CFG-006 at mesh.path. A missing buffer inside is SB-CFG-007."""
    import json as _json

    import trimesh

    from skinbake.errors import ConfigError
    from skinbake.validate import validate_character

    root = make_character(tmp_path / "c", scene=ALL)
    mesh = trimesh.load(root / "mesh.obj", process=False)
    files = trimesh.exchange.gltf.export_gltf(trimesh.Scene(mesh))
    doc = _json.loads(files["model.gltf"])
    names = [b["uri"] for b in doc["buffers"]]
    for name, data in files.items():
        (root / name).write_bytes(data)
    (tmp_path / "shared.bin").write_bytes(files[names[0]])
    doc["buffers"][0]["uri"] = "../shared.bin"
    (root / "model.gltf").write_text(_json.dumps(doc))
    toml = root / "skinbake.toml"
    toml.write_text(toml.read_text().replace('"mesh.obj"', '"model.gltf"'))
    with pytest.raises(ConfigError, match="key 'mesh.path': a buffer the glTF file model.gltf refers to leaves "
                                          f"the character folder: {tmp_path / 'shared.bin'}"):
        bake(root, tmp_path / "out", registry=registry(), echo=lambda s: None)
    assert not (tmp_path / "out" / "manifest.json").exists()
    found = validate_character(root, registry=registry()).by_code("SB-CFG-006")
    assert [f.message for f in found] == [f"a buffer model.gltf refers to leaves the character folder: "
                                          f"{tmp_path / 'shared.bin'}"]
    doc["buffers"][0]["uri"] = "gone.bin"
    (root / "model.gltf").write_text(_json.dumps(doc))
    found = validate_character(root, registry=registry()).by_code("SB-CFG-007")
    assert [f.message for f in found] == [f"a buffer model.gltf refers to: file not found: {root / 'gone.bin'}"]


@pytest.mark.parametrize("broken", ["one-channel normal map", "face past the last vertex", "truncated obj"])
def test_a_bad_normal_map_or_mesh_fails_a_first_bake_before_any_pass_writes(tmp_path, broken):
    """The inputs the planned passes read are checked before the first pass of a first bake: a
    normal map with a channel count no normal map has (it failed in detail_normals after nine passes
    had written 21 files), and a mesh that does not load (it failed in the first pass reading it,
    after the profile, the LUTs and a manifest were written)."""
    char = make_character(tmp_path / "c", scene=ALL)
    if broken == "one-channel normal map":
        write_image(char / "normal.png", np.full((8, 8), 0.5, np.float32), fmt="png8")
        match = r"textures\.normal \(normal\.png\): a normal map needs 2-4 channels; this image has 1"
    elif broken == "face past the last vertex":
        (char / "mesh.obj").write_text((char / "mesh.obj").read_text() + "f 1/1 2/2 9/4\n")
        match = r"mesh\.obj"
    else:
        text = (char / "mesh.obj").read_text()
        (char / "mesh.obj").write_text(text[: text.index("f 1/1 2/2 4/4") + 5])
        match = r"mesh\.obj"
    out = tmp_path / "out"
    with pytest.raises(InputError, match=match) as info:
        bake(char, out, registry=registry(), echo=lambda s: None)
    assert not [p for p in out.rglob("*") if p.is_file() and not p.name.startswith(".")], list(out.rglob("*"))
    # the file and the config key travel with the error (--json reports them)
    assert info.value.key == ("textures.normal.path" if broken == "one-channel normal map" else "mesh.path")
    assert info.value.file is not None


def test_a_texture_header_past_the_size_limit_fails_before_decoding_and_errors_carry_file_and_key(tmp_path):
    """A PNG whose header claims 40000 x 40000 texels (its data a few bytes) failed inside the decoder
    with MemoryError (exit 3); the header is now checked against validate's SB-TEX-003 limit first.
    Texture errors carry the file and the config key (``--json`` reports them)."""
    import struct
    import zlib

    char = make_character(tmp_path / "c", scene=ALL)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    # (5 MB of image data, so that the reader's own header plausibility test lets it through)
    data = zlib.compress(np.random.default_rng(0).bytes(5_000_000), 0)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 40000, 40000, 8, 2, 0, 0, 0)) \
        + chunk(b"IDAT", data) + chunk(b"IEND", b"")
    (char / "albedo.png").write_bytes(png)
    with pytest.raises(InputError, match=r"albedo\.png: textures\.albedo is 40000x40000; each side must be "
                                         r"1\.\.16384 \(validate: SB-TEX-003\)") as info:
        bake(char, tmp_path / "out", registry=registry(), echo=lambda s: None)
    assert info.value.key == "textures.albedo.path" and info.value.file == str((char / "albedo.png").resolve())
    (char / "albedo.png").write_bytes(png[:30])  # a truncated file: read_image's own message, file and key
    with pytest.raises(InputError, match=r"albedo") as info:
        bake(char, tmp_path / "out", registry=registry(), echo=lambda s: None)
    assert info.value.key == "textures.albedo.path" and info.value.file is not None
