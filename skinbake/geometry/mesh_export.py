"""Writing the crack-free mesh as OBJ and GLB.

Layout
------
The mesh is kept as *positions* (one per welded position, with one normal and
one curvature value each) plus *wedges* (distinct (position, UV) pairs). A
seam is where one position has several wedges.

- OBJ indexes positions, UVs and normals separately (``f v/vt/vn``), so the
  file stores every position exactly once: a crack cannot be written.
- glTF has a single index per vertex, so a GLB vertex is a wedge; the
  position and normal of all wedges of one position come from the same row,
  and are therefore bit-identical float32 values on both sides of a seam.

Attributes
----------
- UVs: OBJ ``vt`` in the file's convention (v = 0 at the bottom); glTF
  ``TEXCOORD_0`` with v flipped (glTF's origin is the top-left corner, glTF
  2.0 specification section 3.7.2.1).
- Normals: one per position (the normals of the final, displaced surface).
- Tangents (only when the input had them): glTF ``TANGENT`` (xyz + handedness
  w = +-1) computed per wedge from the UV gradient, E. Lengyel, "Computing
  Tangent Space Basis Vectors for an Arbitrary Mesh", Terathon, 2001. OBJ has
  no tangent record; they are in the GLB only.
- Curvature (1/mm, one value per position): glTF custom attribute
  ``_CURVATURE`` (SCALAR float; the glTF 2.0 specification section 3.7.2.1
  reserves names starting with an underscore for application-specific
  attributes). OBJ has no per-vertex scalar, so skinbake uses a comment
  convention that every OBJ reader ignores: right after the ``v`` block, one
  line ``#_CURVATURE <value>`` per ``v`` line, in the same order. The header
  comment of the file states this.

Lengths are written in the *source mesh's* units (``unit_per_mm`` =
1 / mm_per_unit) so the result is a drop-in replacement for the input mesh.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from skinbake.errors import OutputError, ParameterError
from skinbake.geometry.displacement import position_normals, wedges

CURVATURE_ATTRIBUTE = "_CURVATURE"
OBJ_CURVATURE_PREFIX = "#_CURVATURE"


@dataclass(frozen=True)
class ExportMesh:
    """A mesh ready to write.

    positions_mm : (P, 3) float64; normals : (P, 3) unit
    faces : (F, 3) int64 into positions; corner_wedge : (F, 3) int64 into wedges
    wedge_position : (W,) int64; wedge_uv : (W, 2) float64 (v = 0 at the bottom)
    curvature_per_mm : (P,) float64 or None
    wedge_tangents : (W, 4) float64 or None (xyz unit, w = +-1 handedness)
    """

    positions_mm: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    corner_wedge: np.ndarray
    wedge_position: np.ndarray
    wedge_uv: np.ndarray
    curvature_per_mm: np.ndarray | None = None
    wedge_tangents: np.ndarray | None = None


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    ok = n[:, 0] > 1e-20
    out = np.array(fallback, dtype=np.float64, copy=True)
    out[ok] = v[ok] / n[ok]
    return out


def wedge_tangents_lengyel(
    positions_mm: np.ndarray, normals: np.ndarray, faces: np.ndarray,
    corner_wedge: np.ndarray, wedge_position: np.ndarray, wedge_uv: np.ndarray,
) -> np.ndarray:
    """(W, 4) tangent per wedge: Lengyel 2001, with Gram-Schmidt and handedness.

    Per face, with edges e1 = p1 - p0, e2 = p2 - p0 and UV deltas (s1, t1),
    (s2, t2): T = (t2 e1 - t1 e2) / r, B = (s1 e2 - s2 e1) / r, r = s1 t2 - s2 t1
    (Lengyel 2001, the 2x2 inverse of the UV Jacobian). Accumulated per wedge,
    made orthogonal to the normal (T - n (n.T)), w = sign((n x T) . B).
    Faces with collapsed UVs (r = 0) contribute nothing; a wedge left without a
    tangent gets any unit vector perpendicular to its normal, w = +1.
    """
    p = positions_mm[faces]
    uv = wedge_uv[corner_wedge]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    r = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(r) > 1e-20
    inv = np.divide(1.0, r, out=np.zeros_like(r), where=ok)
    t = (d2[:, 1, None] * e1 - d1[:, 1, None] * e2) * inv[:, None]  # Lengyel 2001, sdir
    b = (d1[:, 0, None] * e2 - d2[:, 0, None] * e1) * inv[:, None]  # Lengyel 2001, tdir
    n_w = len(wedge_position)
    tan = np.zeros((n_w, 3))
    bit = np.zeros((n_w, 3))
    for k in range(3):
        idx = corner_wedge[:, k]
        for axis in range(3):
            tan[:, axis] += np.bincount(idx, weights=t[:, axis], minlength=n_w)
            bit[:, axis] += np.bincount(idx, weights=b[:, axis], minlength=n_w)
    n = normals[wedge_position]
    tan = tan - n * np.sum(n * tan, axis=1, keepdims=True)  # Gram-Schmidt against the normal
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    fallback = _unit(np.cross(n, helper), np.tile([1.0, 0.0, 0.0], (n_w, 1)))
    tan = _unit(tan, fallback)
    w = np.where(np.sum(np.cross(n, tan) * bit, axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([tan, w[:, None]], axis=1)


def build_export_mesh(
    positions_mm: np.ndarray,
    faces: np.ndarray,
    corner_uv: np.ndarray,
    *,
    curvature_per_mm: np.ndarray | None = None,
    with_tangents: bool = False,
) -> ExportMesh:
    """Assemble an :class:`ExportMesh` from a welded (displaced) mesh.

    positions_mm : (P, 3); faces : (F, 3) into positions; corner_uv : (F, 3, 2)
    curvature_per_mm : (P,) per position or None
    Normals are :func:`skinbake.geometry.displacement.position_normals` of the
    given surface (one per position). Positions no face uses (a dropped
    zero-area face's, or the input's own unreferenced vertices) are left out,
    with the faces renumbered: the file holds the surface only.
    """
    pos = np.asarray(positions_mm, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if curvature_per_mm is not None:
        curvature_per_mm = np.asarray(curvature_per_mm, dtype=np.float64).reshape(-1)
        if len(curvature_per_mm) != len(pos):
            raise ParameterError(f"curvature_per_mm must have one value per position ({len(pos)}); "
                                 f"got {len(curvature_per_mm)}")
    used = np.zeros(len(pos), dtype=bool)
    used[f.reshape(-1)] = True
    if not used.all():
        f = (np.cumsum(used) - 1)[f]
        pos = pos[used]
        if curvature_per_mm is not None:
            curvature_per_mm = curvature_per_mm[used]
    if not np.isfinite(pos).all():
        raise OutputError("mesh to export has a non-finite position")
    if curvature_per_mm is not None and not np.isfinite(curvature_per_mm).all():
        raise OutputError("curvature attribute has a non-finite value")
    nrm = position_normals(pos, f)
    w_pos, w_uv, corner_wedge = wedges(f, corner_uv)
    tangents = None
    if with_tangents:
        tangents = wedge_tangents_lengyel(pos, nrm, f, corner_wedge, w_pos, w_uv)
    return ExportMesh(pos, nrm, f, corner_wedge, w_pos, w_uv, curvature_per_mm, tangents)


def _format_rows(fmt: str, rows: np.ndarray) -> str:
    """``fmt`` applied to every row of ``rows`` (fast %-formatting of one big string)."""
    if len(rows) == 0:
        return ""
    return (fmt * len(rows)) % tuple(rows.reshape(-1).tolist())


def write_obj(path: Path, mesh: ExportMesh, *, unit_per_mm: float = 1.0, comment: str = "") -> None:
    """Write ``mesh`` as a Wavefront OBJ (see the module docstring for the layout)."""
    pos = mesh.positions_mm * float(unit_per_mm)
    lines = ["# skinbake crack-free mesh (mesh_fix)"]
    if comment:
        lines += [f"# {c}" for c in comment.splitlines()]
    lines.append(f"# lengths: source mesh units ({unit_per_mm:.9g} per mm); "
                 f"{len(pos)} positions, {len(mesh.wedge_uv)} uvs, {len(mesh.faces)} faces")
    if mesh.curvature_per_mm is not None:
        lines.append(f"# per-vertex attribute {CURVATURE_ATTRIBUTE} (curvature, 1/mm): one "
                     f"'{OBJ_CURVATURE_PREFIX} <value>' line per 'v' line, in 'v' order, after the v block")
    header = "\n".join(lines) + "\n"
    f1 = mesh.faces + 1
    w1 = mesh.corner_wedge + 1
    face_idx = np.stack([f1[:, 0], w1[:, 0], f1[:, 0], f1[:, 1], w1[:, 1], f1[:, 1],
                         f1[:, 2], w1[:, 2], f1[:, 2]], axis=1)
    with open(path, "w", encoding="ascii", newline="\n") as fh:
        fh.write(header)
        fh.write(_format_rows("v %.9g %.9g %.9g\n", pos))
        if mesh.curvature_per_mm is not None:
            fh.write(_format_rows(OBJ_CURVATURE_PREFIX + " %.7g\n", mesh.curvature_per_mm[:, None]))
        fh.write(_format_rows("vt %.9g %.9g\n", mesh.wedge_uv))
        fh.write(_format_rows("vn %.7g %.7g %.7g\n", mesh.normals))
        fh.write(_format_rows("f %d/%d/%d %d/%d/%d %d/%d/%d\n", face_idx))


def read_obj_curvature(path: Path) -> np.ndarray:
    """(P,) the ``#_CURVATURE`` values of an OBJ written by :func:`write_obj`, in ``v`` order."""
    values = []
    with open(path, encoding="ascii") as fh:
        for line in fh:
            if line.startswith(OBJ_CURVATURE_PREFIX + " "):
                values.append(float(line.split()[1]))
    return np.asarray(values, dtype=np.float64)


def _pad4(data: bytes, fill: bytes = b"\x00") -> bytes:
    return data + fill * ((4 - len(data) % 4) % 4)


def write_glb(path: Path, mesh: ExportMesh, *, unit_per_mm: float = 1.0, extras: dict | None = None) -> None:
    """Write ``mesh`` as a binary glTF 2.0 file (one mesh, one triangle primitive).

    Vertices are wedges; attributes POSITION, NORMAL, TEXCOORD_0, TANGENT
    (when present) and ``_CURVATURE`` (when present), indices uint32.
    """
    wp = mesh.wedge_position
    arrays: list[tuple[str, np.ndarray, str]] = [
        ("POSITION", (mesh.positions_mm * float(unit_per_mm))[wp].astype(np.float32), "VEC3"),
        ("NORMAL", mesh.normals[wp].astype(np.float32), "VEC3"),
        ("TEXCOORD_0", np.stack([mesh.wedge_uv[:, 0], 1.0 - mesh.wedge_uv[:, 1]], axis=1).astype(np.float32),
         "VEC2"),
    ]
    if mesh.wedge_tangents is not None:
        arrays.append(("TANGENT", mesh.wedge_tangents.astype(np.float32), "VEC4"))
    if mesh.curvature_per_mm is not None:
        arrays.append((CURVATURE_ATTRIBUTE, mesh.curvature_per_mm[wp].astype(np.float32), "SCALAR"))
    indices = np.ascontiguousarray(mesh.corner_wedge.reshape(-1), dtype=np.uint32)

    blob = bytearray()
    views, accessors, attributes = [], [], {}
    for name, arr, typ in arrays:
        data = np.ascontiguousarray(arr).tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": 34962})
        acc = {"bufferView": len(views) - 1, "componentType": 5126, "count": int(len(arr)), "type": typ}
        if name == "POSITION":  # required by the specification
            acc["min"] = arr.min(axis=0).astype(float).tolist()
            acc["max"] = arr.max(axis=0).astype(float).tolist()
        accessors.append(acc)
        attributes[name] = len(accessors) - 1
        blob += _pad4(data)
    data = indices.tobytes()
    views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": 34963})
    accessors.append({"bufferView": len(views) - 1, "componentType": 5125, "count": int(len(indices)),
                      "type": "SCALAR"})
    blob += _pad4(data)
    doc = {
        "asset": {"version": "2.0", "generator": "skinbake mesh_fix"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "skin"}],
        # A plain material: readers such as trimesh load TEXCOORD_0 only for a primitive with one.
        "materials": [{"name": "skin", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                                                                 "metallicFactor": 0.0, "roughnessFactor": 0.5}}],
        "meshes": [{"name": "skin", "primitives": [{"attributes": attributes, "indices": len(accessors) - 1,
                                                    "material": 0, "mode": 4}],
                    "extras": dict(extras or {}, unit_per_mm=float(unit_per_mm))}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    json_bytes = _pad4(json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8"), b" ")
    total = 12 + 8 + len(json_bytes) + 8 + len(blob)
    with open(path, "wb") as fh:
        fh.write(struct.pack("<III", 0x46546C67, 2, total))  # "glTF", version 2
        fh.write(struct.pack("<II", len(json_bytes), 0x4E4F534A))  # JSON chunk
        fh.write(json_bytes)
        fh.write(struct.pack("<II", len(blob), 0x004E4942))  # BIN chunk
        fh.write(bytes(blob))


def read_glb_attributes(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(json, {attribute: array}) of the first primitive of a GLB written by :func:`write_glb`.

    A minimal reader for verification (custom attributes included), plus
    ``"indices"`` in the dict.
    """
    raw = Path(path).read_bytes()
    magic, _, _ = struct.unpack_from("<III", raw, 0)
    if magic != 0x46546C67:
        raise OutputError(f"{path}: not a GLB file")
    jlen, _ = struct.unpack_from("<II", raw, 12)
    doc = json.loads(raw[20:20 + jlen])
    blen, _ = struct.unpack_from("<II", raw, 20 + jlen)
    blob = raw[28 + jlen:28 + jlen + blen]
    ncomp = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
    dtypes = {5126: np.float32, 5125: np.uint32}

    def accessor(i: int) -> np.ndarray:
        acc = doc["accessors"][i]
        view = doc["bufferViews"][acc["bufferView"]]
        arr = np.frombuffer(blob, dtype=dtypes[acc["componentType"]], count=acc["count"] * ncomp[acc["type"]],
                            offset=view["byteOffset"])
        return arr.reshape(acc["count"], -1) if ncomp[acc["type"]] > 1 else arr

    prim = doc["meshes"][0]["primitives"][0]
    out = {name: accessor(i) for name, i in prim["attributes"].items()}
    out["indices"] = accessor(prim["indices"]).reshape(-1, 3)
    return doc, out
