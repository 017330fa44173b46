"""Mesh loading: units, wedge UVs kept, formats, xatlas fallback, clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from skinbake.errors import InputError
from skinbake.io.meshes import load_mesh, split_wedges


def test_real_head_units_and_seams(lee_perry_smith):
    m = load_mesh(lee_perry_smith / "LeePerrySmith.glb", 50.35)
    assert m.positions_mm.shape == (9279, 3) and m.faces.shape == (17684, 3)
    extent = np.ptp(m.positions_mm, axis=0)
    assert extent == pytest.approx(np.array([8.55, 7.95, 5.18]) * 50.35, rel=0.01)  # README's bounding box
    assert m.uv is not None and m.normals is not None
    assert len(m.weld(1e-3).positions_mm) == 8844  # README: merged by position


def test_bunny_obj_with_negative_indices(bunny_obj, tmp_path):
    # The file lists all 5051 v and 6451 vt before its faces, so index -k is count + 1 - k for
    # every face: written out with absolute indices it must load to the very same mesh.
    import re

    text = bunny_obj.read_text()
    n_v = len(re.findall(r"^v ", text, flags=re.M))
    n_vt = len(re.findall(r"^vt ", text, flags=re.M))

    def absolute(match):
        return f"{n_v + 1 + int(match[1])}/{n_vt + 1 + int(match[2])}"

    (tmp_path / "abs.obj").write_text(re.sub(r"(-\d+)/(-\d+)", absolute, text))
    m = load_mesh(bunny_obj, 1.0)
    ref = load_mesh(tmp_path / "abs.obj", 1.0)
    assert len(m.faces) == 9999 and m.uv is not None and not m.uv_generated
    assert len(m.weld().positions_mm) == 5051  # pymeshlab's own vertex count
    np.testing.assert_array_equal(m.corner_positions_mm, ref.corner_positions_mm)
    np.testing.assert_array_equal(m.corner_uv, ref.corner_uv)
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(bunny_obj))  # pymeshlab resolves relative v indices right (not vt)
    np.testing.assert_allclose(m.weld().positions_mm[m.weld().faces],
                               ms.current_mesh().vertex_matrix()[ms.current_mesh().face_matrix()], atol=1e-6)


def _latlong_sphere(n_lat: int = 6, n_lon: int = 8):
    """(positions (V, 3), uv (V, 2), faces (F, 3)) of a lat-long sphere split along its UV seam."""
    j, i = np.mgrid[0:n_lat + 1, 0:n_lon + 1]
    th, ph = np.pi * j / n_lat, 2 * np.pi * i / n_lon
    pos = np.stack([np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)], -1).reshape(-1, 3)
    uv = np.stack([i / n_lon, 1 - j / n_lat], -1).reshape(-1, 2)
    k = (lambda a, b: b * (n_lon + 1) + a)
    faces = [t for b in range(n_lat) for a in range(n_lon) for t in
             ([[k(a, b), k(a + 1, b), k(a, b + 1)]] if b else [])
             + ([[k(a + 1, b), k(a + 1, b + 1), k(a, b + 1)]] if b < n_lat - 1 else [])]
    return pos, uv, np.array(faces)


def test_obj_relative_indices_between_vertices_are_resolved_per_line(tmp_path):
    # OBJ: a negative index counts back from the last element defined *before the face line*.
    # Each face follows the v/vt lines of its highest corner, indexed relatively (v, vt and vn).
    pos, uv, faces = _latlong_sphere()
    pos, uv = pos.tolist(), uv.tolist()  # Python floats: repr gives the shortest exact digits
    order = np.argsort(faces.max(axis=1), kind="stable")
    faces = faces[order]
    rel, absolute = [], []
    done = 0
    for k in range(len(pos)):
        for text in (rel, absolute):
            text += ["v %r %r %r" % tuple(pos[k]), "vt %r %r" % tuple(uv[k]), "vn %r %r %r" % tuple(pos[k])]
        while done < len(faces) and faces[done].max() == k:
            r = faces[done] - (k + 1)
            rel.append("f " + " ".join(f"{a}/{a}/{a}" for a in r))
            absolute.append("f " + " ".join(f"{a + 1}/{a + 1}/{a + 1}" for a in faces[done]))
            done += 1
    (tmp_path / "rel.obj").write_text("\n".join(rel) + "\n")
    (tmp_path / "abs.obj").write_text("\n".join(absolute) + "\n")
    m, ref = load_mesh(tmp_path / "rel.obj", 1.0), load_mesh(tmp_path / "abs.obj", 1.0)
    assert not m.uv_generated and len(m.faces) == len(faces)
    np.testing.assert_array_equal(m.positions_mm, ref.positions_mm)
    np.testing.assert_array_equal(m.faces, ref.faces)
    np.testing.assert_array_equal(m.uv, ref.uv)
    np.testing.assert_array_equal(m.corner_positions_mm, np.array(pos)[faces])
    np.testing.assert_array_equal(m.corner_uv, np.array(uv)[faces])


@pytest.mark.parametrize("face, pattern", [
    ("f -4 -2 -1", r"line 5: relative v index -4 refers to before the first v \(3 defined"),
    ("f 1 2 0", "line 5: .*v index 0"),
    ("f 1 2 4", "line 5: face refers to v 4, the file defines 3"),
    ("f 1/1 2/2 3/x", "line 5: .*non-integer vt index"),
])
def test_obj_bad_face_indices_name_the_line(tmp_path, face, pattern):
    p = tmp_path / "bad.obj"
    p.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n{face}\n")
    with pytest.raises(InputError, match=pattern) as info:
        load_mesh(p, 1.0)
    assert "bad.obj" in str(info.value)


def test_mm_per_unit_scales_positions(tmp_path):
    tm = trimesh.creation.box(extents=(1, 2, 3))
    tm.export(tmp_path / "b.ply")
    m = load_mesh(tmp_path / "b.ply", 25.0)
    assert np.ptp(m.positions_mm, axis=0) == pytest.approx([25, 50, 75])


def test_mesh_without_uvs_is_unwrapped(tmp_path):
    trimesh.creation.icosphere(2).export(tmp_path / "s.ply")
    m = load_mesh(tmp_path / "s.ply", 1.0)
    assert m.uv_generated and m.uv.shape == (len(m.positions_mm), 2)
    assert (m.uv >= 0).all() and (m.uv <= 1).all()
    assert load_mesh(tmp_path / "s.ply", 1.0, unwrap=False).uv is None


def test_a_crash_of_the_unwrap_is_an_input_error_naming_the_mesh(tmp_path, monkeypatch):
    """The unwrap's child process dies of SIGSEGV (as xatlas does on some meshes): the bake gets a clear error."""
    import subprocess
    import sys

    import skinbake.io.meshes as meshes

    real_run = subprocess.run

    def crashing_run(argv, **kw):
        assert argv[1:4] == ["-m", "skinbake.io.mesh_worker", "xatlas"]
        return real_run([sys.executable, "-c", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)"], **kw)

    monkeypatch.setattr(meshes.subprocess, "run", crashing_run)
    trimesh.creation.icosphere(2).export(tmp_path / "s.ply")
    with pytest.raises(InputError) as info:
        load_mesh(tmp_path / "s.ply", 1.0)
    msg = str(info.value)
    assert "s.ply" in msg and "SIGSEGV" in msg and "320 faces" in msg and "own UVs" in msg


def test_a_failing_unwrap_names_its_last_stderr_line(tmp_path, monkeypatch):
    import subprocess
    import sys

    import skinbake.io.meshes as meshes

    real_run = subprocess.run
    monkeypatch.setattr(meshes.subprocess, "run", lambda argv, **kw: real_run(
        [sys.executable, "-c", "raise RuntimeError('no charts')"], **kw))
    trimesh.creation.icosphere(1).export(tmp_path / "s.ply")
    with pytest.raises(InputError, match=r"exit status 1, RuntimeError: no charts"):
        load_mesh(tmp_path / "s.ply", 1.0)


def test_an_icosphere_xatlas_crashes_on_does_not_take_the_process_down(tmp_path):
    """xatlas 0.0.11 segfaults on this 81,920-face icosphere (2026-12). Run in-process, the crash would end
    the test run; in the child it is an input error (or, with a fixed xatlas, an unwrap)."""
    trimesh.creation.icosphere(6).export(tmp_path / "ico.ply")
    try:
        m = load_mesh(tmp_path / "ico.ply", 1.0)
    except InputError as e:
        assert "ico.ply" in str(e) and "xatlas" in str(e)
    else:
        assert m.uv_generated and np.isfinite(m.uv).all()


def test_split_wedges_keeps_corner_uvs():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    wedge = np.array([[[0, 0], [1, 0], [0, 1]], [[0.5, 0], [1, 1], [0, 1]]], float)  # vertex 1 split
    p, f, uv = split_wedges(pos, faces, wedge)
    assert len(p) == 5
    assert np.allclose(uv[f], wedge) and np.allclose(p[f], pos[faces])


@pytest.mark.parametrize("content, suffix, pattern", [
    ("", ".obj", "empty"),
    ("garbage garbage\n", ".obj", "no triangle|cannot parse"),
    ("v 0 0 0\n", ".obj", "triangle|cannot parse"),
    ("x", ".fbx", "unsupported mesh format"),
])
def test_bad_meshes(tmp_path, content, suffix, pattern):
    p = tmp_path / f"m{suffix}"
    p.write_text(content)
    with pytest.raises(InputError, match=pattern) as info:
        load_mesh(p, 1.0)
    assert p.name in str(info.value)


def test_non_finite_vertex(tmp_path):
    p = tmp_path / "n.obj"
    p.write_text("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(InputError, match="vertex 1 has a non-finite"):
        load_mesh(p, 1.0)


@pytest.mark.parametrize("content, mm_per_unit, pattern", [
    ("v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n", 1e10, "mm_per_unit = 1e\\+10 overflows"),
    ("v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", 1.0, "every vertex is at one point"),
    ("v 0 0 0\nv 1e-10 0 0\nv 0 1e-10 0\nf 1 2 3\n", 1e-320, "zero extent at mesh.mm_per_unit"),
])
def test_a_mesh_scaled_to_no_size_or_to_overflow_is_an_error_naming_the_file(tmp_path, content, mm_per_unit,
                                                                              pattern):
    p = tmp_path / "s.obj"
    p.write_text(content)
    with pytest.raises(InputError, match=pattern) as info:
        load_mesh(p, mm_per_unit)
    assert "s.obj" in str(info.value)


def test_obj_with_separate_position_and_uv_indices_keeps_seam_uvs(tmp_path):
    p = tmp_path / "sep.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                 "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0.5\n"
                 "f 1/1 2/2 3/3\nf 2/5 4/4 3/3\n")
    m = load_mesh(p, 1.0)
    assert len(m.positions_mm) == 5  # position 2 is split by its two UVs
    expect = np.array([[[0, 0], [1, 0], [0, 1]], [[0.5, 0.5], [1, 1], [0, 1]]])
    assert np.allclose(m.corner_uv, expect)
    assert len(m.weld().positions_mm) == 4


def test_gltf_tangents_are_detected(tmp_path):
    from skinbake.geometry.mesh_export import build_export_mesh, write_glb

    s = trimesh.creation.icosphere(1)
    uv = np.random.default_rng(0).random((len(s.faces), 3, 2))
    write_glb(tmp_path / "t.glb", build_export_mesh(s.vertices, s.faces, uv, with_tangents=True))
    write_glb(tmp_path / "n.glb", build_export_mesh(s.vertices, s.faces, uv, with_tangents=False))
    assert load_mesh(tmp_path / "t.glb", 1.0).extras.get("had_tangents") is True
    assert "had_tangents" not in load_mesh(tmp_path / "n.glb", 1.0).extras


def _signed_volume(pos, faces):
    a, b, c = pos[faces[:, 0]], pos[faces[:, 1]], pos[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


@pytest.mark.parametrize("mirror", [np.diag([-1.0, 1, 1, 1]), np.diag([2.0, -1, 3, 1])])
def test_mirrored_gltf_node_keeps_the_surface_facing_out(tmp_path, mirror):
    # glTF 2.0, "Meshes" / "Instantiation": a node transform with a negative determinant reverses the winding.
    sphere = trimesh.creation.icosphere(2, 100.0)
    sphere.visual = trimesh.visual.TextureVisuals(uv=np.random.default_rng(1).random((len(sphere.vertices), 2)))
    _ = sphere.vertex_normals  # cached: exported as NORMAL
    scene = trimesh.Scene()
    scene.add_geometry(sphere, transform=mirror)
    scene.export(tmp_path / "m.glb")
    m = load_mesh(tmp_path / "m.glb", 1.0)
    expected = abs(np.linalg.det(mirror[:3, :3])) * sphere.volume
    assert _signed_volume(m.positions_mm, m.faces) == pytest.approx(expected, rel=1e-6)
    assert _signed_volume(m.positions_mm, m.faces) == pytest.approx(scene.to_geometry().volume, rel=1e-6)
    # normals stay outward, and each corner keeps its UV
    assert m.normals is not None and (np.einsum("ij,ij->i", m.normals, m.positions_mm) > 0).all()
    src = sphere.vertices @ mirror[:3, :3].T
    np.testing.assert_allclose(m.positions_mm, src, atol=1e-4)  # float32 in the file
    np.testing.assert_allclose(m.corner_uv, sphere.visual.uv[m.faces], atol=1e-6)
    np.testing.assert_array_equal(np.sort(m.faces, axis=1), np.sort(sphere.faces, axis=1))


def test_gltf_part_without_uvs_next_to_parts_with_uvs_is_an_error(tmp_path):
    face = trimesh.creation.icosphere(1)
    face.visual = trimesh.visual.TextureVisuals(uv=np.random.default_rng(0).random((len(face.vertices), 2)))
    scene = trimesh.Scene()
    scene.add_geometry(face, geom_name="face", node_name="face_node")
    scene.add_geometry(trimesh.creation.box(), geom_name="eyes", node_name="eyes_node")
    scene.export(tmp_path / "mixed.glb")
    with pytest.raises(InputError, match=r"mixed.glb: node 'eyes_node' \(mesh 'eyes'\) has no UVs .*"
                                         r"but node 'face_node' \(mesh 'face'\) has") as info:
        load_mesh(tmp_path / "mixed.glb", 1.0)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("faces, pattern", [
    ("f 1/1 2/2 3/3\nf 2 4 3\n", r"line 10: face has no UV \(vt\) index but other faces have UVs \(e.g. line 9\)"),
    ("f 1/1 2/2 3/3\nf 2/2 4/4 3\n", "line 10: face has no UV"),
    ("usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 2 4 3\n", "line 12: face has no UV"),
    ("f 1/1 2/2 3/3\nf 2/2 4/9 3/3\n", "line 10: face refers to vt 9, the file defines 4"),
    ("f 1/1 2/2 3/3\nf 2/2 4/-5 3/3\n", "line 10: relative vt index -5"),
])
def test_obj_faces_without_their_uvs_are_an_error_naming_the_line(tmp_path, faces, pattern):
    p = tmp_path / "mixed.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n" + faces)
    with pytest.raises(InputError, match=pattern) as info:
        load_mesh(p, 1.0)
    assert str(info.value).startswith(str(p))


def test_obj_without_any_uvs_is_still_unwrapped(tmp_path):
    p = tmp_path / "bare.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nf 1 2 3\nf 2 4 3\n")  # a stray vt, unused
    m = load_mesh(p, 1.0)
    assert m.uv_generated and m.uv.shape == (len(m.positions_mm), 2)


TETRA_OBJ = ("v 0 0 0\nv 20 0 0\nv 0 20 0\nv 0 0 20\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
             "f 1/1 3/3 2/2\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 2/2 3/3 4/4\n")


@pytest.mark.parametrize("variant", [
    "face_comment",   # the last face line ends in "# ...": trimesh failed, then pymeshlab crashed (SIGSEGV)
    "bom",            # a UTF-8 byte-order mark hid the first v line ("face refers to v 4, the file defines 3")
    "cr_only",        # old Mac line ends: "mesh has no triangles"
    "tabs",           # f\t1/1\t...: "not a triangle mesh (got PointCloud)"
])
def test_obj_text_variants_load_as_the_plain_file(tmp_path, variant):
    text = {
        "face_comment": TETRA_OBJ.replace("f 2/2 3/3 4/4\n", "f 2/2 3/3 4/4 # last face\n"),
        "bom": "\ufeff" + TETRA_OBJ,
        "cr_only": TETRA_OBJ.replace("\n", "\r"),
        "tabs": TETRA_OBJ.replace("v 0 0 0", "v\t0 0 0").replace("f 1/1 3/3 2/2", "f\t1/1\t3/3\t2/2"),
    }[variant]
    (tmp_path / "plain.obj").write_text(TETRA_OBJ)
    (tmp_path / "odd.obj").write_bytes(text.encode("utf-8"))
    want, got = load_mesh(tmp_path / "plain.obj", 1.0), load_mesh(tmp_path / "odd.obj", 1.0)
    assert not got.uv_generated
    np.testing.assert_array_equal(got.positions_mm, want.positions_mm)
    np.testing.assert_array_equal(got.faces, want.faces)
    np.testing.assert_array_equal(got.uv, want.uv)


def test_a_crash_of_the_fallback_reader_is_an_input_error(tmp_path, monkeypatch):
    """pymeshlab (the reader of files trimesh cannot parse) runs in a child process: its crash is
    a one-line error naming the mesh, not the end of the bake."""
    import subprocess
    import sys

    import skinbake.io.meshes as meshes

    def crashing(*args):
        assert args[0] == "pymeshlab"
        return subprocess.run([sys.executable, "-c", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    monkeypatch.setattr(meshes, "_run_worker", crashing)
    (tmp_path / "m.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nnot a property\nend_header\n")
    with pytest.raises(InputError, match=r"m.ply: cannot parse mesh: .*; pymeshlab: pymeshlab crashed \(SIGSEGV\)"):
        load_mesh(tmp_path / "m.ply", 1.0)


def test_an_unreadable_file_is_a_one_line_error(tmp_path):
    """OBJ text named .ply: pymeshlab's five-line message is one line."""
    (tmp_path / "m.ply").write_text(TETRA_OBJ)
    with pytest.raises(InputError) as info:
        load_mesh(tmp_path / "m.ply", 1.0)
    msg = str(info.value)
    assert "\n" not in msg and "m.ply: cannot parse mesh:" in msg and "Header not found" in msg


def _glb(path, *, material=True, uv_type="float", mode=None, sparse=False, weights=None, required=None,
         nodes=None, extra_lines=False):
    """A GLB of a closed tetrahedron (one triangle primitive), with the variation asked for."""
    import json
    import struct

    pos = np.array([[0, 0, 0], [20, 0, 0], [0, 20, 0], [0, 0, 20]], np.float32)
    uv = np.array([[0.1, 0.1], [0.9, 0.1], [0.1, 0.9], [0.9, 0.9]], np.float32)
    idx = np.array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3], np.uint32)
    uv_bytes = (uv * 65535).round().astype(np.uint16).tobytes() if uv_type == "uint16" else uv.tobytes()
    blobs = [pos.tobytes(), uv_bytes, idx.tobytes()]
    views, offset = [], 0
    for b in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(b)})
        offset += len(b) + (-len(b) % 4)
    binary = b"".join(b + b"\0" * (-len(b) % 4) for b in blobs)
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
         "min": pos.min(0).tolist(), "max": pos.max(0).tolist()},
        {"bufferView": 1, "componentType": 5123 if uv_type == "uint16" else 5126, "count": 4, "type": "VEC2",
         **({"normalized": True} if uv_type == "uint16" else {})},
        {"bufferView": 2, "componentType": 5125, "count": 12, "type": "SCALAR"},
    ]
    if sparse:
        accessors[0]["sparse"] = {"count": 1, "indices": {"bufferView": 2, "componentType": 5125},
                                  "values": {"bufferView": 0}}
    prim = {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2}
    if material:
        prim["material"] = 0
    if mode is not None:
        prim["mode"] = mode
    mesh = {"primitives": [prim]}
    if extra_lines:
        mesh["primitives"].append({"attributes": {"POSITION": 0}, "indices": 2, "mode": 1})
    if weights is not None:
        prim["targets"] = [{"POSITION": 0}]
        mesh["weights"] = weights
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": list(range(len(nodes or [{}])))}],
           "nodes": [dict(n, mesh=0) for n in (nodes or [{}])], "meshes": [mesh],
           "materials": [{"name": "skin"}] if material else [],
           "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(binary)}]}
    if required:
        doc["extensionsRequired"] = doc["extensionsUsed"] = required
    body = json.dumps(doc).encode()
    body += b" " * (-len(body) % 4)
    out = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(body) + 8 + len(binary))
    out += struct.pack("<I4s", len(body), b"JSON") + body + struct.pack("<I4s", len(binary), b"BIN\0") + binary
    path.write_bytes(out)
    return path


def test_a_gltf_primitive_without_a_material_keeps_its_uvs(tmp_path):
    """trimesh reads TEXCOORD_0 only with a material: such a valid file was unwrapped by xatlas
    ("has no UVs"), its textures no longer fitting."""
    with_mat = load_mesh(_glb(tmp_path / "a.glb"), 1.0)
    without = load_mesh(_glb(tmp_path / "b.glb", material=False), 1.0)
    assert not without.uv_generated
    np.testing.assert_allclose(without.uv, with_mat.uv)
    np.testing.assert_allclose(without.positions_mm, with_mat.positions_mm)


@pytest.mark.parametrize("kwargs, message", [
    ({"required": ["KHR_draco_mesh_compression"]}, "requires the glTF extension"),  # "zero extent"
    ({"required": ["EXT_meshopt_compression"]}, "requires the glTF extension"),
    ({"required": ["KHR_foo"]}, r"requires the glTF extension\(s\) KHR_foo"),       # baked, no word
    ({"mode": 6}, "mesh 0 primitive 0 is a TRIANGLE_FAN"),               # dropped silently
    ({"weights": [1.0]}, "morph targets with non-zero default weights"),  # the unmorphed shape
])
def test_gltf_features_the_reader_would_misread_are_errors(tmp_path, kwargs, message):
    with pytest.raises(InputError, match=message) as info:
        load_mesh(_glb(tmp_path / "m.glb", **kwargs), 1.0)
    assert "m.glb" in str(info.value)


def test_formerly_refused_uint16_uvs_and_sparse_positions_now_load(tmp_path):
    """Both were refused (trimesh read UVs 0..65535 and ignored the substitution); the sparse
    accessor of _glb substitutes vertex 0 by the first position, (0, 0, 0): a no-op."""
    plain = load_mesh(_glb(tmp_path / "a.glb"), 1.0)
    quantized = load_mesh(_glb(tmp_path / "b.glb", uv_type="uint16"), 1.0)
    np.testing.assert_allclose(quantized.uv, plain.uv, atol=0.5 / 65535 + 1e-7)
    sparse = load_mesh(_glb(tmp_path / "c.glb", sparse=True), 1.0)
    np.testing.assert_array_equal(sparse.positions_mm, plain.positions_mm)


# A small closed mesh (an octahedron) for the quantization, sparse and texture-transform tests.
_OCTA_POS = np.array([[1.5, 0.2, -0.7], [-1.1, 0.3, -0.6], [0.1, 1.9, -0.4], [0.2, -1.3, -0.5],
                      [0.3, 0.1, 1.2], [-0.1, 0.2, -2.3]])
_OCTA_FACES = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
_OCTA_UV = np.array([[0.21, 0.33], [0.64, 0.29], [0.47, 0.71], [0.30, 0.52], [0.58, 0.45], [0.26, 0.68]])


def _octa_normals():
    n = _OCTA_POS - _OCTA_POS.mean(0)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _gltf(path, arrays, accessors, *, attributes, indices=None, nodes=None, material=None, required=None,
          container="glb"):
    """A glTF of one triangle primitive: ``arrays`` (numpy arrays, or (array, byteStride)) become
    one bufferView each, in one buffer; ``accessors`` are written as given. ``container``: "glb",
    "bin" (a .gltf beside an external .bin) or "data" (a .gltf with a base64 data: URI)."""
    import base64
    import json
    import struct

    views, chunks, offset = [], [], 0
    for item in arrays:
        array, stride = item if isinstance(item, tuple) else (item, None)
        blob = np.ascontiguousarray(array).tobytes()
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(blob),
                      **({"byteStride": stride} if stride else {})})
        chunks.append(blob + b"\0" * (-len(blob) % 4))
        offset += len(chunks[-1])
    binary = b"".join(chunks)
    prim = {"attributes": attributes, "material": 0}
    if indices is not None:
        prim["indices"] = indices
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": list(range(len(nodes or [{}])))}],
           "nodes": [dict(n, mesh=0) for n in (nodes or [{}])], "meshes": [{"primitives": [prim]}],
           "materials": [material or {"name": "skin"}], "textures": [{}, {}],
           "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(binary)}]}
    if required:
        doc["extensionsRequired"] = doc["extensionsUsed"] = required
    if container == "bin":
        (path.parent / (path.stem + " data.bin")).write_bytes(binary)
        doc["buffers"][0]["uri"] = path.stem + "%20data.bin"  # percent-encoded, as a URI may be
    elif container == "data":
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(binary).decode()
    body = json.dumps(doc).encode()
    if container != "glb":
        path.write_bytes(body)
        return path
    body += b" " * (-len(body) % 4)
    out = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(body) + 8 + len(binary))
    out += struct.pack("<I4s", len(body), b"JSON") + body + struct.pack("<I4s", len(binary), b"BIN\0") + binary
    path.write_bytes(out)
    return path


def _float_octa(path, *, uv=_OCTA_UV, material=None, container="glb"):
    """The octahedron with FLOAT positions, normals and UVs."""
    return _gltf(path, [_OCTA_POS.astype(np.float32), _octa_normals().astype(np.float32), uv.astype(np.float32),
                        _OCTA_FACES.astype(np.uint16)],
                 [{"bufferView": 0, "componentType": 5126, "count": 6, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5126, "count": 6, "type": "VEC3"},
                  {"bufferView": 2, "componentType": 5126, "count": 6, "type": "VEC2"},
                  {"bufferView": 3, "componentType": 5123, "count": 24, "type": "SCALAR"}],
                 attributes={"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, indices=3, material=material,
                 container=container)


#: gltfpack-style quantization of the octahedron, computed here: positions int16 on a grid of
#: _STEP with the node's scale and translation undoing it, UVs unsigned-short normalized over
#: their bounding box with KHR_texture_transform (offset, scale) undoing it, normals int8 normalized.
_STEP = 1.0 / 4000
_ORIGIN = _OCTA_POS.min(0)
_UV_OFFSET = _OCTA_UV.min(0)
_UV_SCALE = np.ptp(_OCTA_UV, axis=0)


def _quantized_octa(path, *, transforms=None, container="glb", **changes):
    """The octahedron quantized (see _STEP); ``transforms``: the KHR_texture_transform of the
    material's baseColorTexture and normalTexture (default: the dequantization on both);
    ``changes``: accessor fields to override, by accessor index (e.g. ``{1: {"bufferView": 9}}``)."""
    q_pos = np.round((_OCTA_POS - _ORIGIN) / _STEP).astype(np.int16)
    q_uv = np.round((_OCTA_UV - _UV_OFFSET) / _UV_SCALE * 65535).astype(np.uint16)
    q_nrm = np.zeros((6, 4), np.int8)  # an int8 VEC3 is 4-byte aligned: byteStride 4
    q_nrm[:, :3] = np.round(_octa_normals() * 127)
    dequantize = {"offset": _UV_OFFSET.tolist(), "scale": _UV_SCALE.tolist()}
    base, normal = transforms or (dequantize, dequantize)
    material = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": {"index": 1}}
    for ref, t in ((material["pbrMetallicRoughness"]["baseColorTexture"], base), (material["normalTexture"], normal)):
        if t is not None:
            ref["extensions"] = {"KHR_texture_transform": t}
    accessors = [{"bufferView": 0, "componentType": 5122, "count": 6, "type": "VEC3"},
                 {"bufferView": 1, "componentType": 5123, "normalized": True, "count": 6, "type": "VEC2"},
                 {"bufferView": 2, "componentType": 5120, "normalized": True, "count": 6, "type": "VEC3"},
                 {"bufferView": 3, "componentType": 5121, "count": 24, "type": "SCALAR"}]
    for i, fields in changes.get("accessors", {}).items():
        accessors[i].update(fields)
    pad = np.zeros((6, 1), np.int16)  # int16 VEC3 positions padded to 8 bytes, as gltfpack writes them
    return _gltf(path, [(np.hstack([q_pos, pad]), 8), q_uv, (q_nrm, 4), _OCTA_FACES.astype(np.uint8)], accessors,
                 attributes={"POSITION": 0, "TEXCOORD_0": 1, "NORMAL": 2}, indices=3, material=material,
                 nodes=[{"translation": _ORIGIN.tolist(), "scale": [_STEP] * 3}],
                 required=["KHR_mesh_quantization", "KHR_texture_transform"], container=container)


@pytest.mark.parametrize("container", ["glb", "bin", "data"])
def test_a_quantized_gltf_loads_as_the_float_one(tmp_path, container):
    """KHR_mesh_quantization as gltfpack writes it: trimesh alone read the UVs as 0..65535 (no
    dequantization, no texture transform) and the int8 normals unscaled; the file was refused."""
    want = load_mesh(_float_octa(tmp_path / "float.glb"), 10.0)
    got = load_mesh(_quantized_octa(tmp_path / f"q.{'glb' if container == 'glb' else 'gltf'}",
                                    container=container), 10.0)
    assert not got.uv_generated and got.uv is not None and got.normals is not None
    np.testing.assert_array_equal(got.faces, want.faces)
    np.testing.assert_allclose(want.positions_mm, _OCTA_POS * 10.0, rtol=1e-6)  # the float file is the truth
    np.testing.assert_allclose(got.positions_mm, want.positions_mm, atol=10.0 * (_STEP / 2 + 1e-6))
    np.testing.assert_allclose(got.uv, want.uv, atol=0.5 * float(_UV_SCALE.max()) / 65535 + 1e-6)  # half a step
    np.testing.assert_allclose(got.normals, want.normals, atol=1.5 / 127)


@pytest.mark.parametrize("ctype, stored, expected", [
    # KHR_mesh_quantization, "Encoding Quantized Data": f = max(c / 127, -1), c / 255, max(c / 32767, -1), c / 65535
    (5120, [[-128, 0, 0], [127, 0, 0], [0, -127, 0], [0, 0, 64]], [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 0, 64 / 127]]),
    (5121, [[0, 0, 0], [255, 0, 0], [0, 51, 0], [0, 0, 1]], [[0, 0, 0], [1, 0, 0], [0, 0.2, 0], [0, 0, 1 / 255]]),
    (5122, [[-32768, 0, 0], [32767, 0, 0], [0, -1, 0], [0, 0, 16384]],
     [[-1, 0, 0], [1, 0, 0], [0, -1 / 32767, 0], [0, 0, 16384 / 32767]]),
    (5123, [[0, 0, 0], [65535, 0, 0], [0, 13107, 0], [0, 0, 1]], [[0, 0, 0], [1, 0, 0], [0, 0.2, 0], [0, 0, 1 / 65535]]),
])
def test_normalized_integer_positions_dequantize_as_the_spec_says(tmp_path, ctype, stored, expected):
    from skinbake.io.gltf_plain import COMPONENT_TYPES

    dtype = COMPONENT_TYPES[ctype]
    q = np.zeros((4, 4), dtype)  # VEC3 padded to 4 or 8 bytes (glTF 2.0, "Data Alignment")
    q[:, :3] = stored
    tetra = np.array([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3], np.uint8)
    path = _gltf(tmp_path / "n.glb", [(q, q.strides[0]), tetra],
                 [{"bufferView": 0, "componentType": ctype, "normalized": True, "count": 4, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5121, "count": 12, "type": "SCALAR"}],
                 attributes={"POSITION": 0}, indices=1, required=["KHR_mesh_quantization"])
    m = load_mesh(path, 1.0, unwrap=False)
    np.testing.assert_allclose(m.positions_mm, np.array(expected, float), rtol=1e-6, atol=1e-9)


def test_a_plain_float_gltf_is_not_rewritten(tmp_path, monkeypatch):
    """The fast path: only the JSON is looked at."""
    from skinbake.io import gltf_plain

    def fail(*args, **kwargs):
        raise AssertionError("rewrote a plain float file")

    monkeypatch.setattr(gltf_plain, "gltf_plain_float", fail)
    monkeypatch.setattr(gltf_plain, "gltf_buffers", fail)
    m = load_mesh(_float_octa(tmp_path / "f.glb"), 1.0)
    np.testing.assert_allclose(m.positions_mm, _OCTA_POS, rtol=1e-6)


@pytest.mark.parametrize("base_view", [True, False])
def test_a_sparse_position_accessor_substitutes_its_vertices(tmp_path, base_view):
    """glTF 2.0, "Sparse Accessors": the base (the bufferView, or zeros without one) with
    sparse.count values put at sparse.indices. Here also sparse indices (faces 2 and 5 reversed)."""
    moved = np.array([[2.0, 2.5, 0.5], [-1.0, -2.0, 3.0]])
    where = np.array([1, 4], np.uint16)
    base = _OCTA_POS.copy() if base_view else np.zeros_like(_OCTA_POS)
    if not base_view:  # every vertex but 0 (which stays at the origin) comes from the substitution
        where = np.arange(1, 6, dtype=np.uint16)
        moved = _OCTA_POS[1:] + 0.25
    expected = base.copy()
    expected[where] = moved
    faces = _OCTA_FACES.copy()
    faces[[2, 5]] = faces[[2, 5], ::-1]  # stored; the sparse indices put back the order of _OCTA_FACES
    arrays = [_OCTA_POS.astype(np.float32), where, moved.astype(np.float32), faces.astype(np.uint16),
              np.array([6, 7, 8, 15, 16, 17], np.uint8), _OCTA_FACES[[2, 5]].astype(np.uint16)]
    position = {"componentType": 5126, "count": 6, "type": "VEC3",
                "sparse": {"count": len(where), "indices": {"bufferView": 1, "componentType": 5123},
                           "values": {"bufferView": 2}}}
    if base_view:
        position["bufferView"] = 0
    accessors = [position,
                 {"bufferView": 3, "componentType": 5123, "count": 24, "type": "SCALAR",
                  "sparse": {"count": 6, "indices": {"bufferView": 4, "componentType": 5121},
                             "values": {"bufferView": 5}}}]
    m = load_mesh(_gltf(tmp_path / "s.glb", arrays, accessors, attributes={"POSITION": 0}, indices=1), 1.0,
                  unwrap=False)
    np.testing.assert_allclose(m.positions_mm, expected, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(m.faces, _OCTA_FACES)


@pytest.mark.parametrize("transform, expected", [
    # rotation pi/2 alone: u' = v, v' = -u (glTF's V-down space); loaded as (u', 1 - v')
    ({"rotation": np.pi / 2}, lambda u, v: (v, 1.0 + u)),
    # the README's example, "the lower left quadrant of the source image, rotated clockwise 90 degrees":
    # u' = 0.5 v, v' = 1 - 0.5 u
    ({"offset": [0.0, 1.0], "rotation": np.pi / 2, "scale": [0.5, 0.5]}, lambda u, v: (0.5 * v, 0.5 * u)),
    # offset and non-uniform scale, with the texCoord override naming set 0 itself
    ({"offset": [0.25, -0.5], "scale": [2.0, 0.5], "texCoord": 0}, lambda u, v: (0.25 + 2 * u, 1.5 - 0.5 * v)),
])
def test_khr_texture_transform_transforms_the_uvs(tmp_path, transform, expected):
    """KHR_texture_transform: uv' = T R S uv, R = [[cos, sin], [-sin, cos]] in rows (README's example,
    KhronosGroup/glTF#1563). Expected values by hand from the stored (glTF, V-down) UVs."""
    ref = {"index": 0, "extensions": {"KHR_texture_transform": transform}}
    material = {"pbrMetallicRoughness": {"baseColorTexture": ref}, "emissiveTexture": ref}
    m = load_mesh(_float_octa(tmp_path / "t.glb", material=material), 1.0)
    u, v = _OCTA_UV[:, 0], _OCTA_UV[:, 1]
    np.testing.assert_allclose(m.uv, np.stack(expected(u, v), axis=1), atol=1e-6)


def test_the_albedos_transform_decides_not_a_tiled_detail_map(tmp_path):
    """The baseColorTexture's KHR_texture_transform is the layout skinbake bakes in: a normal map
    tiled 10x on the same UVs must not scale the mesh's UVs (float file), and a quantized file whose
    normal map tiles reads its UVs with the albedo's dequantization."""
    plain = load_mesh(_float_octa(tmp_path / "plain.glb"), 1.0)
    tiled = {"index": 1, "extensions": {"KHR_texture_transform": {"scale": [10.0, 10.0]}}}
    material = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": tiled}
    m = load_mesh(_float_octa(tmp_path / "tiled.glb", material=material), 1.0)
    np.testing.assert_array_equal(m.uv, plain.uv)
    want = load_mesh(_float_octa(tmp_path / "float.glb"), 10.0)
    dequantize = {"offset": _UV_OFFSET.tolist(), "scale": _UV_SCALE.tolist()}
    got = load_mesh(_quantized_octa(tmp_path / "q.glb", transforms=(dequantize, {"scale": [10.0, 10.0]})), 10.0)
    np.testing.assert_allclose(got.uv, want.uv, atol=0.5 * _UV_SCALE.max() / 65535 + 1e-7)


@pytest.mark.parametrize("transforms, message", [
    (({"offset": [0.1, 0.0]}, {"offset": [0.2, 0.0]}), "different KHR_texture_transforms"),
    (({"scale": [2.0, 2.0]}, None), "different KHR_texture_transforms"),  # one texture without it
])
def test_texture_transforms_one_uv_set_cannot_serve_are_errors(tmp_path, transforms, message):
    # without a baseColorTexture (which would decide), the texCoord 0 textures must agree
    material: dict = {"normalTexture": {"index": 0}, "occlusionTexture": {"index": 1}}
    for ref, t in zip((material["normalTexture"], material["occlusionTexture"]), transforms):
        if t is not None:
            ref["extensions"] = {"KHR_texture_transform": t}
    with pytest.raises(InputError, match=message) as info:
        load_mesh(_float_octa(tmp_path / "c.glb", material=material), 1.0)
    assert "c.glb: mesh 0 primitive 0" in str(info.value)


def test_an_albedo_transform_redirected_to_another_uv_set_is_an_error(tmp_path):
    with pytest.raises(InputError, match="redirects a texture from TEXCOORD_0 to texCoord 1") as info:
        load_mesh(_quantized_octa(tmp_path / "c.glb", transforms=({"texCoord": 1}, {"texCoord": 1})), 1.0)
    assert "c.glb: mesh 0 primitive 0" in str(info.value)


@pytest.mark.parametrize("changes, message", [
    ({0: {"count": 7}}, r"accessor 0 \(mesh 0 primitive 0 POSITION\): 7 elements .* need 84 bytes"),
    ({3: {"bufferView": 9}}, r"accessor 3 \(mesh 0 primitive 0 indices\): bufferView 9 does not exist"),
])
def test_a_malformed_plain_float_gltf_names_the_accessor(tmp_path, changes, message):
    """A plain float file goes to trimesh as it is; where trimesh then fails (an AssertionError or
    IndexError naming nothing), the error names the accessor instead."""
    path = _float_octa(tmp_path / "p.glb")
    raw = path.read_bytes()
    jlen = int.from_bytes(raw[12:16], "little")
    doc = json.loads(raw[20:20 + jlen])
    for i, fields in changes.items():
        doc["accessors"][i].update(fields)
    from skinbake.io.gltf_plain import glb_bin, glb_bytes

    path.write_bytes(glb_bytes(doc, glb_bin(raw, path)))
    with pytest.raises(InputError, match=message) as info:
        load_mesh(path, 1.0)
    assert "p.glb: accessor" in str(info.value)


@pytest.mark.parametrize("changes, message", [
    ({1: {"bufferView": 9}}, r"accessor 1 \(mesh 0 primitive 0 TEXCOORD_0\): bufferView 9 does not exist"),
    ({0: {"count": 7}}, r"accessor 0 \(mesh 0 primitive 0 POSITION\): 7 elements .* need 54 bytes"),
    ({2: {"byteOffset": 4000}}, r"accessor 2 \(mesh 0 primitive 0 NORMAL\): 6 elements from byteOffset 4000"),
    ({1: {"componentType": 5124}}, r"accessor 1 \(mesh 0 primitive 0 TEXCOORD_0\) is VEC2 of componentType 5124"),
    ({2: {"componentType": 5126}}, r"accessor 2 \(mesh 0 primitive 0 NORMAL\): bufferView 2's byteStride 4 is less "
                                   r"than an element \(12 bytes\)"),  # FLOAT: not rewritten, but trimesh reads it
    ({1: {"sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 7}}}},
     r"accessor 1 \(mesh 0 primitive 0 TEXCOORD_0\) sparse values: bufferView 7 does not exist"),
    ({1: {"sparse": {"count": 2, "indices": {"bufferView": 3, "componentType": 5121, "byteOffset": 2},
                     "values": {"bufferView": 1}}}}, r"TEXCOORD_0\) sparse: indices must increase strictly"),
])
def test_malformed_quantized_accessors_are_errors_naming_the_accessor(tmp_path, changes, message):
    """Not a traceback, nor a silent wrong read."""
    with pytest.raises(InputError, match=message) as info:
        load_mesh(_quantized_octa(tmp_path / "m.glb", accessors=changes), 1.0)
    assert "m.glb: accessor" in str(info.value)


def test_a_truncated_external_buffer_is_an_error_naming_the_accessor(tmp_path):
    path = _quantized_octa(tmp_path / "m.gltf", container="bin")
    bin_path = tmp_path / "m data.bin"
    bin_path.write_bytes(bin_path.read_bytes()[:84])  # positions (48 bytes), UVs (24) whole, the normals cut
    with pytest.raises(InputError, match=r"m.gltf: accessor 2 \(mesh 0 primitive 0 NORMAL\): bufferView 2 "
                                         r"\(bytes 72..96\) lies beyond the end of buffer 0 \(84 bytes"):
        load_mesh(path, 1.0)
    bin_path.unlink()
    with pytest.raises(InputError, match=r"m.gltf: buffer 0 \(m%20data.bin\) cannot be read"):
        load_mesh(path, 1.0)


def test_gltf_material_extensions_and_zero_morph_weights_are_fine(tmp_path):
    m = load_mesh(_glb(tmp_path / "m.glb", required=["KHR_materials_clearcoat"], weights=[0.0]), 1.0)
    assert len(m.faces) == 4 and not m.uv_generated


def test_gltf_line_primitives_and_zero_scale_instances_are_left_out_with_a_warning(tmp_path):
    """A zero-scale instance (a hidden copy) overlapped the real UVs (stretch 0 everywhere), or,
    with normals, failed as LinAlgError; line primitives were dropped without a word."""
    m = load_mesh(_glb(tmp_path / "m.glb", extra_lines=True,
                       nodes=[{}, {"scale": [0.0, 0.0, 0.0], "translation": [50, 0, 0]}]), 1.0)
    assert len(m.faces) == 4
    notes = m.extras["load_warnings"]
    assert any("1 LINES primitive(s) are not surfaces" in n for n in notes)
    assert any("1 instance(s) with a zero scale are left out" in n for n in notes)
    with pytest.raises(InputError, match="every instance of a mesh has a zero scale"):
        load_mesh(_glb(tmp_path / "z.glb", nodes=[{"scale": [1.0, 0.0, 1.0]}]), 1.0)


def test_flip_v_reads_the_files_uvs_upside_down(tmp_path):
    """[mesh] flip_v, for a file whose UVs break its format's origin convention."""
    plain = load_mesh(_glb(tmp_path / "m.glb"), 1.0)
    flipped = load_mesh(tmp_path / "m.glb", 1.0, flip_v=True)
    np.testing.assert_allclose(flipped.uv[:, 0], plain.uv[:, 0])
    np.testing.assert_allclose(flipped.uv[:, 1], 1.0 - plain.uv[:, 1])
    trimesh.creation.icosphere(1).export(tmp_path / "s.ply")  # generated UVs are not flipped
    assert load_mesh(tmp_path / "s.ply", 1.0, flip_v=True).uv_generated


def test_flip_v_registers_the_scanned_heads_textures(tmp_path):
    """The Lee Perry-Smith GLB's textures fit its UVs only read upside down (they were painted for
    OpenGL's origin; glTF's is the top left). Seam copies of a vertex sample the displacement map
    at their two UVs: a registered map agrees across seams (independent of skinbake's passes)."""
    from pathlib import Path

    from skinbake.io.images import read_image

    head = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "lee_perry_smith"
    if not (head / "LeePerrySmith.glb").is_file():
        pytest.skip(f"real head asset absent: {head}")
    disp = read_image(head / "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg")[..., 0]
    h, w = disp.shape

    def seam_disagreement(flip_v: bool) -> float:
        m = load_mesh(head / "LeePerrySmith.glb", 50.35, flip_v=flip_v)
        key = np.round(m.positions_mm, 4)
        _, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        order = np.argsort(inv, kind="stable")
        same = inv[order][1:] == inv[order][:-1]
        a, b = order[:-1][same], order[1:][same]
        split = np.abs(m.uv[a] - m.uv[b]).max(axis=1) > 1e-4
        a, b = a[split], b[split]

        def sample(uv):  # nearest texel, v = 0 at the bottom row
            x = np.clip((uv[:, 0] * w).astype(int), 0, w - 1)
            y = np.clip(((1.0 - uv[:, 1]) * h).astype(int), 0, h - 1)
            return disp[y, x]

        return float(np.abs(sample(m.uv[a]) - sample(m.uv[b])).mean())

    as_stored, flipped = seam_disagreement(False), seam_disagreement(True)
    assert flipped < 0.5 * as_stored, (as_stored, flipped)


_QUAD = "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"


@pytest.mark.parametrize("content, pattern", [
    # a vertex line that is not numbers: trimesh dropped it, so every later index was off by one (a garbled
    # mesh, which failed minutes into the bake on non-manifold edges, naming no line)
    ("v 0 0 0\nv 10 abc 0\nv 10 10 0\nv 0 10 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
     r"line 2: v value 'abc' is not a number"),
    ("v 0 0 0\nv 10 0 0\nv 10 10 0\nvt 0 0\nvt 1 x0\nvt 1 1\nf 1/1 2/2 3/3\n", r"line 5: vt value 'x0' is not a number"),
    # a file cut off mid-face (an interrupted download): trimesh read it without its last faces, exit 0
    (_QUAD + "f 1/1 2/2 3/3\nf 1/1 3/3 4/", r"line 10: the last line is cut off \('f 1/1 3/3 4/'\): the file "
     r"looks truncated"),
    (_QUAD + "f 1/1 2/2 3/3\nf 1/1 3/3", r"line 10: the last line is cut off"),
    ("v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10", r"line 4: the last line is cut off \('v 0 10'\)"),
])
def test_a_garbled_or_truncated_obj_names_the_line(tmp_path, content, pattern):
    p = tmp_path / "m.obj"
    p.write_text(content)
    with pytest.raises(InputError, match=pattern):
        load_mesh(p, 1.0)


def test_an_obj_without_a_final_newline_and_comments_on_element_lines_still_load(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text(_QUAD.replace("vt 1 1\n", "vt 1 1 # corner\n") + "f 1/1 2/2 3/3\nf 1/1 3/3 4/4")
    assert len(load_mesh(p, 1.0).faces) == 2


@pytest.mark.parametrize("value", ["inf", "nan", "-inf"])
def test_a_non_finite_vertex_is_refused_by_name_without_a_numpy_warning(tmp_path, value):
    # the error names the vertex; before, numpy's "invalid value encountered in matmul" (with its
    # source line) was printed first, from transforming the positions
    import warnings

    path = tmp_path / "m.obj"
    path.write_text(f"v 0 0 0\nv 1 0 0\nv {value} 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(InputError, match="m.obj: vertex 2 has a non-finite coordinate"):
            load_mesh(path, 1.0)


@pytest.mark.parametrize("text, message", [
    ('{"asset":{"version":"2.0"},"buffers":[', r"not a glTF file: its JSON does not parse \(Expecting value: line 1"),
    ("[1, 2]", r"not a glTF file: its JSON is a list, not an object"),
])
def test_a_gltf_whose_json_does_not_parse_says_so(tmp_path, text, message):
    """trimesh's message for a .gltf with broken JSON was "cannot parse mesh: FileNotFoundError: model.gltf"."""
    (tmp_path / "head.gltf").write_text(text)
    with pytest.raises(InputError, match=rf"head\.gltf: {message}"):
        load_mesh(tmp_path / "head.gltf", 1.0)


def test_the_loaded_vertex_order_is_the_files_for_gltf_and_ply(tmp_path):
    """Per-vertex outputs (curvature_vertex.npy) follow the mesh as loaded: for glTF / GLB and PLY that
    is the file's own vertex order (the glTF's accessor order; the PLY written in a scrambled order)."""
    perm = np.array([4, 0, 5, 2, 1, 3])
    pos, uv = _OCTA_POS[perm], _OCTA_UV[perm]
    faces = np.argsort(perm)[_OCTA_FACES]
    m = load_mesh(_float_octa(tmp_path / "octa.glb"), 10.0)
    np.testing.assert_allclose(m.positions_mm, _OCTA_POS.astype(np.float32) * 10.0, rtol=1e-6)
    mesh = trimesh.Trimesh(pos, faces, process=False,
                           visual=trimesh.visual.TextureVisuals(uv=uv))
    mesh.export(tmp_path / "octa.ply")
    m = load_mesh(tmp_path / "octa.ply", 10.0)
    np.testing.assert_allclose(m.positions_mm, pos * 10.0, rtol=1e-6)
    np.testing.assert_array_equal(m.faces, faces)


def test_an_objs_loaded_vertices_are_its_used_v_lines_split_by_corner_in_file_order(tmp_path):
    """An OBJ's loaded vertices: one per distinct v / vt / vn corner the faces use, grouped by v in
    the file's order (a v no face uses is left out); so a seam vertex has one loaded vertex per side.
    (What README says of curvature_vertex.npy.)"""
    text = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 9 9 9
v 2 0 0
v 2 1 0
vt 0 0
vt 0.5 0
vt 0.5 1
vt 0 1
vt 1 0
vt 1 1
vt 0.6 0
vt 0.6 1
vn 0 0 1
vn 0 0.1 1
f 6/5/1 7/6/1 3/8/1
f 6/5/1 3/8/1 2/7/1
f 1/1/1 2/2/2 3/3/1
f 1/1/1 3/3/2 4/4/1
"""
    (tmp_path / "seams.obj").write_text(text)
    v = np.array([[float(x) for x in line.split()[1:]] for line in text.splitlines() if line.startswith("v ")])
    m = load_mesh(tmp_path / "seams.obj", 1.0)
    which = [int(np.flatnonzero((v == p).all(axis=1))[0]) for p in m.positions_mm]
    assert which == sorted(which) and 4 not in which  # grouped by v in file order; v 5 unused
    corners = {(f, c) for face in text.splitlines() if face.startswith("f ")
               for f, c in [(int(t.split("/")[0]) - 1, t) for t in face.split()[1:]]}
    # v 2 is used with two vt, v 3 with vt 3 (two vn) and vt 8: one loaded vertex per distinct corner
    assert [which.count(i) for i in range(7)] == [len({c for f, c in corners if f == i}) for i in range(7)]
    assert [which.count(i) for i in range(7)] == [1, 2, 3, 1, 0, 1, 1]
