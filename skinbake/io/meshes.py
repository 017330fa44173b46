"""Mesh loading (trimesh) into :class:`skinbake.geometry.skinmesh.SkinMesh`.

OBJ, glTF/GLB and PLY are read with ``process=False`` so that vertices stay
split as stored and per-corner UVs survive. A mesh without UVs is unwrapped
with xatlas; the caller is told (``uv_generated``) so it can warn and record it.
"""

from __future__ import annotations

import io
import re
import signal
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from skinbake.errors import InputError
from skinbake.geometry.skinmesh import SkinMesh
from skinbake.geometry.unique_rows import unique_rows

MESH_SUFFIXES = {".obj", ".gltf", ".glb", ".ply"}


class _Part(NamedTuple):
    """One triangle mesh of a file, in world space (vertex arrays row-aligned)."""

    name: str  # for messages: "" for a file that is one mesh, else node and mesh names
    positions: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64
    uv: np.ndarray | None  # (V, 2) float64
    normals: np.ndarray | None  # (V, 3) float64, unit length


def _scene_parts(loaded, path: Path, warnings_out: list[str] | None = None) -> list[_Part]:
    """Every triangle mesh of a loaded file, in world space.

    An instance whose node transform is singular (scale 0 along some axis: a common way to hide a
    part) is left out with a warning in ``warnings_out``: it is a flat copy whose UVs would overlap
    the real ones' (and whose normals have no inverse transform).

    A node transform with a negative determinant (a mirror) reverses the
    winding of what it places (glTF 2.0 specification, "Meshes",
    "Instantiation": "When a mesh primitive uses any triangle-based topology,
    the determinant of the node's global transform defines the winding order
    of that primitive. If the determinant is a positive value, the winding
    order triangle faces is counterclockwise; in the opposite case, the winding
    order is clockwise."), so such a part's faces are re-ordered to keep the
    surface facing out. Normals transform by the inverse transpose (a mirror
    mirrors them too).
    """
    import trimesh

    if isinstance(loaded, trimesh.Trimesh):
        items = [(np.eye(4), loaded, "")]
    elif isinstance(loaded, trimesh.Scene):
        items = []
        for node in loaded.graph.nodes_geometry:
            transform, geom_name = loaded.graph[node]
            g = loaded.geometry.get(geom_name)
            if isinstance(g, trimesh.Trimesh):
                items.append((np.asarray(transform, dtype=np.float64), g, f"node {node!r} (mesh {geom_name!r})"))
    else:
        raise InputError(f"{path}: not a triangle mesh (got {type(loaded).__name__})")
    if not items:
        raise InputError(f"{path}: contains no triangle mesh")
    parts = []
    hidden = []
    for transform, g, name in items:
        linear = transform[:3, :3]
        scale = float(np.abs(linear).max())
        if scale == 0.0 or abs(np.linalg.det(linear)) <= 1e-12 * scale**3:
            hidden.append(name or "the mesh")
            continue
        pos = np.asarray(g.vertices, dtype=np.float64)
        with np.errstate(invalid="ignore", over="ignore"):  # (a non-finite vertex: refused by name below)
            pos = pos @ linear.T + transform[:3, 3]
        faces = np.asarray(g.faces, dtype=np.int64)
        if np.linalg.det(linear) < 0:
            faces = faces[:, [0, 2, 1]]  # same corners and per-vertex attributes, opposite winding
        uv = getattr(g.visual, "uv", None)
        uv = None if uv is None or len(uv) != len(pos) else np.asarray(uv, dtype=np.float64)
        nrm = g._cache.cache.get("vertex_normals")
        if nrm is not None and len(nrm) == len(pos):
            nrm = np.asarray(nrm, dtype=np.float64) @ np.linalg.inv(linear)  # (M^-T n^T)^T
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
        else:
            nrm = None
        parts.append(_Part(name, pos, faces, uv, nrm))
    if hidden and not parts:
        raise InputError(f"{path}: every instance of a mesh has a zero scale ({', '.join(hidden)})")
    if hidden and warnings_out is not None:
        warnings_out.append(f"{path}: {len(hidden)} instance(s) with a zero scale are left out: "
                            + ", ".join(hidden))
    return parts


def _concatenate(parts: list[_Part], path: Path):
    """(positions, faces, uv|None, normals|None) of all parts as one mesh.

    UVs are all or nothing: a file whose parts all lack UVs is unwrapped later,
    but one that has UVs on some parts only is refused (unwrapping it would
    throw the authored UVs away).
    """
    with_uv = [p for p in parts if p.uv is not None]
    if with_uv and len(with_uv) < len(parts):
        bare = next(p for p in parts if p.uv is None)
        what = "UVs (TEXCOORD_0)" if path.suffix.lower() in {".glb", ".gltf"} else "UVs"
        raise InputError(f"{path}: {bare.name} has no {what} but {with_uv[0].name} has; "
                         "give every mesh of the file UVs, or remove the part without them")
    offset = 0
    faces = []
    for p in parts:
        faces.append(p.faces + offset)
        offset += len(p.positions)
    uv = np.concatenate([p.uv for p in parts]) if with_uv else None
    nrm = np.concatenate([p.normals for p in parts]) if all(p.normals is not None for p in parts) else None
    return np.concatenate([p.positions for p in parts]), np.concatenate(faces), uv, nrm


_OBJ_INDEX_KINDS = ("v", "vt", "vn")
#: A face line with a UV index (``v/vt``).
_OBJ_FACE_WITH_UV = re.compile(r"^[ \t]*f[ \t][^\n#]*\d/\d", re.M)
_PLAIN_FACE_BYTES = np.zeros(256, dtype=bool)
_PLAIN_FACE_BYTES[np.frombuffer(b"0123456789/ \t\r\n", dtype=np.uint8)] = True
_DIGIT_BYTES = np.zeros(256, dtype=bool)
_DIGIT_BYTES[np.frombuffer(b"0123456789", dtype=np.uint8)] = True


#: An element line's trailing comment (``f 1 2 3 # last face``): trimesh does not take it.
_OBJ_ELEMENT_COMMENT = re.compile(r"(?m)^([ ]*(?:v|vt|vn|vp|f|l|p)[ ][^#\n]*)#[^\n]*")


def clean_obj_text(text: str) -> str:
    """An OBJ's text in the form trimesh reads, with the same lines: no UTF-8 byte-order mark (it hid
    the first ``v`` line), LF line ends (CR-only files read as no triangles), spaces for tabs
    (``f\t1/1\t...`` read as a point cloud) and no trailing comments on element lines (a face line
    ending in ``# ...`` failed trimesh, and pymeshlab then crashed on it). Each step runs only when
    the text has the character it removes."""
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    if "\t" in text:
        text = text.replace("\t", " ")
    if "#" in text:
        text = _OBJ_ELEMENT_COMMENT.sub(r"\1", text)
    return text


class _ObjLines(NamedTuple):
    """An OBJ's bytes and its lines' first three bytes, for the byte-wise scans below (one pass to
    find the lines, shared by them)."""

    b: np.ndarray  # the file's bytes, uint8
    starts: np.ndarray  # each line's first byte
    first: np.ndarray
    second: np.ndarray
    third: np.ndarray

    def bytes_of(self, lines: np.ndarray) -> np.ndarray:
        """Per byte: whether it is on one of ``lines`` (bool per line)."""
        return np.repeat(lines, np.diff(self.starts, append=len(self.b)))


def _obj_lines(raw: bytes) -> _ObjLines:
    b = np.frombuffer(raw, dtype=np.uint8)
    starts = np.concatenate([[0], np.flatnonzero(b[:-1] == 10) + 1]) if len(b) else np.zeros(0, np.int64)
    last = max(len(b) - 1, 0)
    at = [b[np.minimum(starts + k, last)] if len(b) else np.zeros(0, np.uint8) for k in range(3)]
    return _ObjLines(b, starts, *at)


def _obj_faces_need_scan(raw: bytes, lines: _ObjLines) -> bool:
    """Whether an OBJ's face lines hold anything but positive indices, so that the full
    :func:`obj_absolute_indices` scan must read them: a minus sign (a relative index), an index 0,
    any other character (a comment, a typo), a continued or an indented line.

    Byte-wise with numpy: on a 327 k-face, 24 MB OBJ with UVs it took 0.21 s against trimesh's
    0.79 s load (0.27x), the full scan 1.41 s (1.8x; best of 3, Dec 17 2026), so the common file,
    plain positive indices, skips the scan.
    """
    if b"\\\n" in raw or b"\\\r\n" in raw:
        return True
    b, starts, first, second = lines.b, lines.starts, lines.first, lines.second
    if len(b) < 2:
        return False
    if np.any((first == 32) | (first == 9)):
        return True
    face = (first == ord("f")) & ((second == 32) | (second == 9))
    if not face.any():
        return False
    in_face = lines.bytes_of(face)  # per byte: on a face line
    in_face[starts[face]] = False  # the "f" itself
    if np.any(in_face & ~_PLAIN_FACE_BYTES[b]):
        return True
    zero = in_face & (b == ord("0"))
    zero[1:] &= ~_DIGIT_BYTES[b[:-1]]  # a 0 that starts a number
    return bool(zero.any())


#: Bytes of a v / vt / vn line's numbers (and nan / inf, which the finiteness check names).
_NUMBER_BYTES = np.zeros(256, dtype=bool)
_NUMBER_BYTES[np.frombuffer(b"0123456789.+-eE naifNAIF\t\r\n", dtype=np.uint8)] = True
_OBJ_ELEMENT_FIELDS = {"v": 3, "vt": 1, "vn": 3}


def check_obj_elements(raw: bytes, text: str, source: str, lines: _ObjLines) -> None:
    """Refuse, naming the line, an OBJ whose ``v`` / ``vt`` / ``vn`` line holds something that is not a
    number (trimesh dropped the line and every later index then pointed at the wrong vertex: a garbled
    mesh, or a bake that failed minutes later on non-manifold edges) and one whose last line is cut off
    (no final newline, and a face corner ending in ``/`` or too few fields: a truncated download or
    export, which trimesh read as a mesh missing its last faces and baked with exit 0).

    Byte-wise with numpy (the file's element lines are scanned in Python only when a byte is not a number's).
    """
    b, starts, first, second, third = lines
    if len(b) >= 3:
        blank = (second == 32) | (second == 9)
        element = (first == ord("v")) & (blank | (((second == ord("t")) | (second == ord("n")))
                                                  & ((third == 32) | (third == 9))))
        if element.any():
            on = lines.bytes_of(element)
            keep = starts[element]
            on[keep] = False
            on[np.minimum(keep + 1, len(b) - 1)] &= blank[element]  # the t / n of vt / vn
            if np.any(on & ~_NUMBER_BYTES[b]):
                for lineno, line in enumerate(text.split("\n"), 1):
                    body = line.split("#", 1)[0].split()
                    if body and body[0] in _OBJ_ELEMENT_FIELDS and not line.rstrip().endswith("\\"):
                        for field in body[1:]:
                            try:
                                float(field)
                            except ValueError:
                                raise InputError(f"{source}: line {lineno}: {body[0]} value {field!r} is not a "
                                                 f"number") from None
    if raw and not raw.endswith(b"\n"):
        rows = text.rstrip("\r").split("\n")
        body, lineno = rows[-1].split(), len(rows)
        if body and (body[0] == "f" and (len(body) < 4 or body[-1].endswith("/"))
                     or body[0] in _OBJ_ELEMENT_FIELDS and len(body) - 1 < _OBJ_ELEMENT_FIELDS[body[0]]):
            raise InputError(f"{source}: line {lineno}: the last line is cut off ({rows[-1].strip()!r}): the file "
                             "looks truncated (an interrupted download, copy or export); export it again")


def obj_absolute_indices(text: str, source: str) -> str | None:
    """Check an OBJ file's face indices; return the text with relative indices made absolute.

    OBJ face corners are ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn``. A negative
    index is relative: "-1 references the last vertex defined" before the face
    (Wavefront OBJ specification, Appendix B1 of the Advanced Visualizer
    manual, "Referencing vertex data"), for each of ``v``, ``vt`` and ``vn``
    separately. trimesh resolves a negative index against the *whole* file's
    count, which is right only when every element precedes every face.

    Returns the rewritten text (the same lines, relative indices replaced by
    1-based absolute ones) or None when the file has no relative index.
    Raises :class:`InputError` naming ``source`` and the line for an index
    that is 0, unreadable or refers to no element, and for a file in which some
    faces have UV (``vt``) indices and others do not: a reader would drop every
    UV of such a file.
    """
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    count = dict.fromkeys(_OBJ_INDEX_KINDS, 0)
    largest: dict[str, tuple[int, int]] = {}  # kind -> (largest absolute index, its line)
    first_with_uv = first_without_uv = 0
    changed = False
    out: list[str] = []
    i = 0
    while i < len(lines):
        lineno = i + 1
        line = lines[i]
        while line.endswith("\\") and i + 1 < len(lines):  # continuation: one logical line
            i += 1
            line = line[:-1] + " " + lines[i]
        i += 1
        body = line.split("#", 1)[0].split()
        if not body:
            out.append(line)
            continue
        if body[0] in count:
            count[body[0]] += 1
            out.append(line)
            continue
        if body[0] != "f":
            out.append(line)
            continue
        corners = []
        has_uv = None
        for token in body[1:]:
            fields = token.split("/")
            if len(fields) > 3 or not fields[0]:
                raise InputError(f"{source}: line {lineno}: face corner {token!r} is not v, v/vt, v//vn or v/vt/vn")
            resolved = []
            for kind, field in zip(_OBJ_INDEX_KINDS, fields):
                if not field:
                    resolved.append("")
                    continue
                try:
                    k = int(field)
                except ValueError:
                    raise InputError(f"{source}: line {lineno}: face corner {token!r} has a non-integer "
                                     f"{kind} index") from None
                if k == 0:
                    raise InputError(f"{source}: line {lineno}: face corner {token!r} has {kind} index 0 "
                                     "(OBJ indices start at 1, or are negative for relative ones)")
                if k < 0:
                    if -k > count[kind]:
                        raise InputError(f"{source}: line {lineno}: relative {kind} index {k} refers to "
                                         f"before the first {kind} ({count[kind]} defined above the face)")
                    k = count[kind] + 1 + k
                    changed = True
                elif k > largest.get(kind, (0, 0))[0]:
                    largest[kind] = (k, lineno)
                resolved.append(str(k))
            corner_has_uv = len(fields) > 1 and bool(fields[1])
            has_uv = corner_has_uv if has_uv is None else (has_uv and corner_has_uv)
            corners.append("/".join(resolved))
        if has_uv:
            first_with_uv = first_with_uv or lineno
        else:
            first_without_uv = first_without_uv or lineno
        out.append("f " + " ".join(corners))
    for kind, (k, lineno) in largest.items():
        if k > count[kind]:
            raise InputError(f"{source}: line {lineno}: face refers to {kind} {k}, the file defines "
                             f"{count[kind]}")
    if first_with_uv and first_without_uv:
        raise InputError(f"{source}: line {first_without_uv}: face has no UV (vt) index but other faces have "
                         f"UVs (e.g. line {first_with_uv}); give every face a vt index, or remove all of them "
                         "to have the mesh unwrapped")
    return "\n".join(out) if changed else None


def unwrap_xatlas(positions: np.ndarray, faces: np.ndarray, normals: np.ndarray | None = None,
                  source: str = "the mesh"):
    """UV-unwrap with xatlas; returns (positions, faces, uv, normals, vmapping).

    xatlas runs in a child process (:mod:`skinbake.io.mesh_worker`): it crashes
    with a segmentation fault on some meshes, which would otherwise end the
    bake with no message. A crash or a failure there is an :class:`InputError`
    naming ``source``. The child adds about 0.18 s (its start and the numpy and
    xatlas imports: 0.21 s against 0.03 s in-process for a 320-face sphere;
    a 20 k-face sphere's unwrap takes 2.6 s).
    """
    with tempfile.TemporaryDirectory(prefix="skinbake-xatlas-") as tmp:
        src, dst = Path(tmp) / "in.npz", Path(tmp) / "out.npz"
        np.savez(src, positions=np.ascontiguousarray(positions, dtype=np.float32),
                 faces=np.ascontiguousarray(faces, dtype=np.uint32))
        run = _run_worker("xatlas", str(src), str(dst))
        if run.returncode != 0 or not dst.is_file():
            raise InputError(f"{source}: the automatic UV unwrap (xatlas) failed on this mesh "
                             f"({len(faces)} faces): {_child_failure(run, 'xatlas')}; give the mesh its own "
                             "UVs (unwrap it in a modelling tool) and bake again")
        with np.load(dst) as data:
            vmapping = data["vmapping"].astype(np.int64)
            new_faces = data["faces"].astype(np.int64)
            uvs = data["uv"].astype(np.float64)
    return (
        positions[vmapping],
        new_faces,
        uvs,
        None if normals is None else normals[vmapping],
        vmapping,
    )


def _run_worker(*args: str) -> subprocess.CompletedProcess:
    """:mod:`skinbake.io.mesh_worker` with ``args``, in a child process."""
    return subprocess.run([sys.executable, "-m", "skinbake.io.mesh_worker", *args],
                          stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _child_failure(run: subprocess.CompletedProcess, library: str) -> str:
    """What ended a worker child process, in words: its signal, or its last line of stderr."""
    if run.returncode < 0:
        try:
            name = signal.Signals(-run.returncode).name
        except ValueError:
            name = f"signal {-run.returncode}"
        return f"{library} crashed ({name})"
    lines = [ln for ln in run.stderr.decode("utf-8", "replace").splitlines() if ln.strip()]
    return f"exit status {run.returncode}" + (f", {lines[-1].strip()}" if lines else "")


def _one_line(message: str) -> str:
    """A library's message on one line (an error is one line on stderr)."""
    return " ".join(message.split())


def split_wedges(positions: np.ndarray, faces: np.ndarray, wedge_uv: np.ndarray):
    """Split vertices so that each (position, UV) pair is one vertex.

    wedge_uv : (F, 3, 2) per-corner UVs. Returns (positions, faces, uv).
    """
    corner_v = faces.reshape(-1)
    corner_uv = wedge_uv.reshape(-1, 2)
    key = np.concatenate([corner_v[:, None].astype(np.float64), corner_uv], axis=1)
    uniq, inverse = unique_rows(key, return_inverse=True)
    new_pos = positions[uniq[:, 0].astype(np.int64)]
    return new_pos, inverse.reshape(-1, 3).astype(np.int64), uniq[:, 1:].copy()


def _load_with_pymeshlab(path: Path, obj_text: str | None = None):
    """Fallback reader for files trimesh cannot parse, run in a child process
    (:mod:`skinbake.io.mesh_worker`: pymeshlab can crash on a file it cannot read).

    obj_text : the OBJ's text as trimesh was given it (cleaned, relative indices made absolute:
    :func:`clean_obj_text`, :func:`obj_absolute_indices`), read instead of the file when given.
    Raises RuntimeError with pymeshlab's message, on one line.
    """
    with tempfile.TemporaryDirectory(prefix="skinbake-pymeshlab-") as tmp:
        source = path
        if obj_text is not None:
            source = Path(tmp) / path.name
            source.write_bytes(obj_text.encode("utf-8", "surrogateescape"))
        dst = Path(tmp) / "out.npz"
        run = _run_worker("pymeshlab", str(source), str(dst))
        if run.returncode != 0 or not dst.is_file():
            raise RuntimeError(_child_failure(run, "pymeshlab"))
        with np.load(dst) as data:
            positions, faces = data["positions"], data["faces"]
            wedge = data["wedge_uv"] if "wedge_uv" in data else None
            uv = data["vertex_uv"] if "vertex_uv" in data else None
    if wedge is not None:
        positions, faces, uv = split_wedges(positions, faces, wedge)
    return positions, faces, uv


def _gltf_document(path: Path) -> dict | None:
    """The JSON document of a glTF or GLB file; None where it cannot be read (the loader then names
    the problem)."""
    try:
        return _gltf_json(Path(path).read_bytes())
    except OSError:
        return None


def _gltf_json(raw: bytes) -> dict | None:
    """The JSON document in a glTF or GLB file's bytes, or None."""
    import json
    import struct

    try:
        if raw[:4] == b"glTF":
            jlen = struct.unpack_from("<I", raw, 12)[0]
            doc = json.loads(raw[20:20 + jlen])
        else:
            doc = json.loads(raw)
    except (ValueError, struct.error):
        return None
    return doc if isinstance(doc, dict) else None


#: glTF extensions a file may require without changing what the bake reads (materials, lights).
GLTF_IGNORABLE_EXTENSION_PREFIXES = ("KHR_materials_", "KHR_lights_punctual", "KHR_xmp", "EXT_lights_")

#: glTF extensions a file may require that skinbake reads itself (:mod:`skinbake.io.gltf_plain`).
GLTF_READ_EXTENSIONS = ("KHR_mesh_quantization", "KHR_texture_transform")

#: glTF primitive modes (glTF 2.0, "mesh.primitive.mode"): 4 TRIANGLES and 5 TRIANGLE_STRIP are read.
GLTF_MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES",
                   5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}


def gltf_preflight(path: Path, doc: dict) -> list[str]:
    """What of a glTF document the mesh reader (trimesh) would misread, checked on the JSON first.

    Raises :class:`InputError` naming the file for what would bake wrong geometry or UVs without a
    word: a required extension that is neither only about materials nor read by skinbake (Draco
    and meshopt compression, ...; KHR_mesh_quantization and KHR_texture_transform are read), a
    TRIANGLE_FAN primitive (trimesh skips it) and morph targets with non-zero default weights (not
    applied). Returns warnings for what it leaves out on purpose: point and line primitives.

    Sparse accessors, quantized (integer, ``normalized`` or not) POSITION, NORMAL and TEXCOORD_0
    and KHR_texture_transform on a material's textures are not refused here: trimesh reads none
    of them right, so :func:`skinbake.io.gltf_plain.gltf_plain_float` rewrites those primitives'
    accessors as plain floats first (it refuses, naming the file and the accessor, what it cannot
    read, and conflicting texture transforms, naming the primitive).
    """
    def refuse(what: str) -> InputError:
        return InputError(f"{path}: {what}; export the mesh without it (plain float triangles)")

    required = [e for e in doc.get("extensionsRequired", []) or []
                if isinstance(e, str) and not e.startswith(GLTF_IGNORABLE_EXTENSION_PREFIXES)
                and e not in GLTF_READ_EXTENSIONS]
    if required:
        raise refuse(f"requires the glTF extension(s) {', '.join(required)}, which skinbake does not read")

    warnings_: list[str] = []
    skipped: dict[str, int] = {}
    for mi, mesh in enumerate(doc.get("meshes", []) or []):
        if not isinstance(mesh, dict):
            continue
        weights = mesh.get("weights") or []
        if any(isinstance(w, (int, float)) and w != 0 for w in weights):
            raise refuse(f"mesh {mi} has morph targets with non-zero default weights {weights}, which skinbake "
                         "does not apply (it would bake the unmorphed shape)")
        for pi, prim in enumerate(mesh.get("primitives", []) or []):
            if not isinstance(prim, dict):
                continue
            mode = prim.get("mode", 4)
            if mode == 6:
                raise refuse(f"mesh {mi} primitive {pi} is a TRIANGLE_FAN, which the mesh reader skips")
            if mode not in (4, 5):
                kind = GLTF_MODE_NAMES.get(mode, f"mode {mode}")
                skipped[kind] = skipped.get(kind, 0) + 1
    for name, n in skipped.items():
        warnings_.append(f"{path}: {n} {name} primitive(s) are not surfaces and are not read")
    return warnings_


def _gltf_for_trimesh(path: Path, raw: bytes, doc: dict) -> tuple[io.BytesIO | None, str]:
    """What trimesh reads a glTF/GLB file from: (a file object, its type), or (None, "") for the
    file itself.

    A file whose triangle primitives are all plain float, non-sparse and untransformed is read as
    it is (only the JSON is looked at), or with materials added (:func:`_gltf_with_materials`).
    Otherwise its buffers are read and the primitives that need it get plain float accessors
    (:func:`skinbake.io.gltf_plain.gltf_plain_float`), in an in-memory GLB.
    """
    from skinbake.io import gltf_plain

    plan = gltf_plain.gltf_rewrite_plan(path, doc)
    if not plan:
        file = _gltf_with_materials(path, raw, doc)
        return file, path.suffix.lower()[1:] if file is not None else ""
    doc, binary = gltf_plain.gltf_plain_float(path, doc, gltf_plain.gltf_buffers(path, raw, doc), plan)
    _add_default_material(doc)
    return io.BytesIO(gltf_plain.glb_bytes(doc, binary)), "glb"


def _add_default_material(doc: dict) -> bool:
    """Give every triangle primitive of ``doc`` with a TEXCOORD_0 a material (one plain material
    added for them); False when all have one (``doc`` unchanged)."""
    lacking = [p for m in doc.get("meshes", []) or [] if isinstance(m, dict)
               for p in m.get("primitives", []) or []
               if isinstance(p, dict) and "material" not in p and "TEXCOORD_0" in (p.get("attributes") or {})]
    if not lacking:
        return False
    materials = doc.setdefault("materials", [])
    materials.append({"name": "skinbake-default"})
    for p in lacking:
        p["material"] = len(materials) - 1
    return True


def _gltf_with_materials(path: Path, raw: bytes, doc: dict):
    """A file object of the glTF/GLB bytes ``raw`` (``doc``: its JSON) in which every triangle
    primitive with a TEXCOORD_0 has a material, or None when all do.

    trimesh reads a primitive's TEXCOORD_0 only when the primitive names a material, so a valid
    glTF without materials lost its UVs (and was unwrapped by xatlas, its textures no longer fitting).
    The document gets one plain material for such primitives; a GLB's binary chunk is kept as is
    (:func:`skinbake.io.gltf_plain.glb_bytes`).
    """
    import copy
    import json

    from skinbake.io import gltf_plain

    doc = copy.deepcopy(doc)
    if not _add_default_material(doc):
        return None
    if raw[:4] != b"glTF":
        return io.BytesIO(json.dumps(doc).encode("utf-8"))
    return io.BytesIO(gltf_plain.glb_bytes(doc, gltf_plain.glb_bin(raw, path)))


def gltf_declares_tangents(path: Path, doc: dict | None = None) -> bool:
    """Whether any primitive of a glTF/GLB file (``doc``: its JSON, when already read) carries a
    ``TANGENT`` attribute.

    trimesh does not load tangents; the mesh exporter regenerates them for the
    subdivided, displaced surface (input tangents would not match it anyway).
    """
    doc = (doc if doc is not None else _gltf_document(path)) or {}
    return any("TANGENT" in prim.get("attributes", {})
               for mesh in doc.get("meshes", []) for prim in mesh.get("primitives", []))


def mesh_companions(path: Path) -> list[Path]:
    """The other files a mesh file's geometry is read from: a ``.gltf``'s external buffers (its
    ``buffers[].uri`` that are not ``data:`` URIs, relative to its folder). A bake hashes them with
    the mesh, so an edited ``.bin`` rebakes (and a depfile lists it). Other formats: none (an OBJ's
    ``.mtl`` holds materials, which the bake does not read)."""
    from skinbake.io.gltf_plain import buffer_file

    path = Path(path)
    if path.suffix.lower() != ".gltf":
        return []
    doc = _gltf_document(path) or {}
    buffers = doc.get("buffers", [])
    out = []
    for b in buffers if isinstance(buffers, list) else []:
        uri = b.get("uri") if isinstance(b, dict) else None
        if isinstance(uri, str) and uri and not uri.startswith("data:"):
            out.append(buffer_file(path, uri))
    return out


def load_mesh(path: Path, mm_per_unit: float, *, unwrap: bool = True, flip_v: bool = False) -> SkinMesh:
    """Load a triangle mesh and scale it to millimetres.

    ``flip_v`` (``[mesh] flip_v``) reads the file's own UVs as ``v -> 1 - v``, for a file that
    breaks its format's convention (glTF: origin at the image's top left, which trimesh turns into
    OpenGL's bottom left; OBJ: bottom left). Generated UVs are not flipped.

    Raises :class:`InputError` naming the file when it is missing, cannot be
    parsed, has no faces, has non-finite coordinates, or has UVs on some parts
    (glTF meshes, OBJ faces) but not on others. A mesh without any UVs is
    unwrapped with xatlas (``uv_generated``) unless ``unwrap`` is False.

    glTF primitives with quantized (KHR_mesh_quantization) or sparse attributes, or with a
    KHR_texture_transform on their material's textures, are read through plain float accessors
    (:mod:`skinbake.io.gltf_plain`); the transform goes into the UVs.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: mesh file not found")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(f"{path}: unsupported mesh format {path.suffix!r}; expected one of {sorted(MESH_SUFFIXES)}")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: mesh file is empty (0 bytes)")
    import trimesh

    # OBJ: relative indices are resolved here (trimesh counts them from the end of the file, wrong
    # when faces and vertices interleave); bad indices and faces without UVs next to faces with UVs
    # are refused, naming the line (trimesh would misread them or drop every UV). The full scan
    # runs where a cheap search or the reader's result says it can matter.
    obj_text = text = None
    scanned = False
    load_warnings: list[str] = []
    gltf_raw = gltf_doc = None  # a glTF's bytes and JSON, read once for the checks, trimesh and tangents
    if path.suffix.lower() in {".glb", ".gltf"}:
        gltf_raw = path.read_bytes()
        gltf_doc = _gltf_json(gltf_raw)
        if gltf_doc is None and path.suffix.lower() == ".gltf":  # (trimesh's message was "FileNotFoundError: model.gltf")
            import json

            try:
                doc = json.loads(gltf_raw)
            except ValueError as err:
                raise InputError(f"{path}: not a glTF file: its JSON does not parse ({err})") from None
            raise InputError(f"{path}: not a glTF file: its JSON is a {type(doc).__name__}, not an object")
    if path.suffix.lower() == ".obj":
        raw = path.read_bytes()
        original = raw.decode("utf-8", "surrogateescape")
        text = clean_obj_text(original)
        lines = _obj_lines(raw)
        check_obj_elements(raw, text, str(path), lines)
        if _obj_faces_need_scan(raw, lines):
            obj_text, scanned = obj_absolute_indices(text, str(path)), True
        if obj_text is None and text != original:
            obj_text = text
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # maintain_order=False: trimesh then splits vertices per distinct (v, vt, vn)
            # index combination, which keeps every corner's UV when an OBJ indexes
            # positions and UVs separately (maintain_order=True loses seam UVs).
            gltf_file = None
            if gltf_doc is not None:
                load_warnings += gltf_preflight(path, gltf_doc)
                gltf_file, gltf_type = _gltf_for_trimesh(path, gltf_raw, gltf_doc)
            if gltf_file is not None:
                loaded = trimesh.load(gltf_file, file_type=gltf_type,
                                      resolver=trimesh.resolvers.FilePathResolver(str(path)),
                                      process=False, maintain_order=False)
            elif obj_text is None:
                loaded = trimesh.load(str(path), process=False, maintain_order=False)
            else:
                loaded = trimesh.load(io.BytesIO(obj_text.encode("utf-8", "surrogateescape")), file_type="obj",
                                      resolver=trimesh.resolvers.FilePathResolver(str(path)),
                                      process=False, maintain_order=False)
        parts = _scene_parts(loaded, path, load_warnings)
        if text is not None and any(p.uv is None for p in parts) and _OBJ_FACE_WITH_UV.search(text):
            if not scanned:
                obj_absolute_indices(text, str(path))  # names the face line that lost the UVs
            raise InputError(f"{path}: faces have UV (vt) indices but the UVs could not be read")
        positions, faces, uv, normals = _concatenate(parts, path)
    except InputError:
        raise
    except Exception as exc:  # trimesh raises many types for corrupt files
        if gltf_doc is not None:  # name the accessor that made trimesh fail, where one did
            from skinbake.io import gltf_plain

            gltf_plain.check_accessors(path, gltf_doc, gltf_plain.gltf_buffers(path, gltf_raw, gltf_doc))
        if path.suffix.lower() not in {".obj", ".ply"}:
            raise InputError(f"{path}: cannot parse mesh: {_one_line(f'{type(exc).__name__}: {exc}')}") from None
        if text is not None and not scanned:
            obj_absolute_indices(text, str(path))  # an index out of range: name its line
        try:
            positions, faces, uv = _load_with_pymeshlab(path, obj_text)
            normals = None
        except Exception as exc2:
            raise InputError(f"{path}: cannot parse mesh: {_one_line(f'{type(exc).__name__}: {exc}')}; "
                             f"pymeshlab: {_one_line(str(exc2))}") from None
    if len(faces) == 0 or len(positions) == 0:
        raise InputError(f"{path}: mesh has no triangles")
    if not np.isfinite(positions).all():
        bad = int(np.argwhere(~np.isfinite(positions).all(axis=1))[0, 0])
        raise InputError(f"{path}: vertex {bad} has a non-finite coordinate")
    if faces.min() < 0 or faces.max() >= len(positions):
        raise InputError(f"{path}: face indices out of range")
    with np.errstate(over="ignore", invalid="ignore"):
        scaled = positions * float(mm_per_unit)
        extent = float(np.ptp(scaled, axis=0).max())
    if not np.isfinite(extent):
        raise InputError(f"{path}: the mesh scaled by mesh.mm_per_unit = {mm_per_unit:g} overflows (its extent "
                         f"is not a finite number of millimetres): mm_per_unit is millimetres per mesh unit")
    if extent == 0.0:
        raise InputError(f"{path}: every vertex is at one point (the mesh has zero extent"
                         f"{'' if np.ptp(positions, axis=0).max() == 0 else f' at mesh.mm_per_unit = {mm_per_unit:g}'})")
    if uv is not None and not np.isfinite(uv).all():
        bad = int(np.argwhere(~np.isfinite(uv).all(axis=1))[0, 0])
        raise InputError(f"{path}: UV of vertex {bad} is not finite")
    if flip_v and uv is not None:
        uv = uv.copy()
        uv[:, 1] = 1.0 - uv[:, 1]
    uv_generated = False
    if uv is None and unwrap:
        positions, faces, uv, normals, _ = unwrap_xatlas(positions, faces, normals, source=str(path))
        uv_generated = True
    extras: dict = {"load_warnings": load_warnings} if load_warnings else {}
    if gltf_doc is not None and gltf_declares_tangents(path, gltf_doc):
        extras["had_tangents"] = True
    return SkinMesh(
        extras=extras,
        positions_mm=positions * float(mm_per_unit) if uv_generated else scaled,
        faces=faces,
        uv=uv,
        normals=normals,
        uv_generated=uv_generated,
        source=str(path),
    )
