"""glTF accessors the mesh reader (trimesh) would misread, rewritten as plain float ones.

trimesh reads an accessor's stored numbers as they are: it does not dequantize integer
attributes (KHR_mesh_quantization, which gltfpack writes by default: UVs read 0..65535), does not
apply sparse substitutions, and ignores KHR_texture_transform (where gltfpack puts the UV
dequantization). :func:`gltf_rewrite_plan` finds, from the JSON alone, the triangle primitives
that need more than that; :func:`gltf_plain_float` then gives a document and one binary buffer
(a GLB's BIN chunk, see :func:`glb_bytes`) in which those primitives' POSITION, NORMAL,
TEXCOORD_0 and indices are plain, non-sparse FLOAT (indices UNSIGNED_INT) accessors, the UVs
transformed. Nothing is read or rewritten for a file that needs none of it.

References: the glTF 2.0 specification, sections "Accessors" ("Accessor Data Types", "Sparse
Accessors", "Data Alignment"), "Buffers and Buffer Views", "Animations" (its table of normalized
integer to float conversions, which "Accessors" refers to) and "GLB File Format Specification";
the KHR_mesh_quantization and KHR_texture_transform extension READMEs (KhronosGroup/glTF,
extensions/2.0/Khronos/).
"""

from __future__ import annotations

import base64
import binascii
import copy
import json
import struct
from pathlib import Path
from typing import NamedTuple
from urllib.parse import unquote, unquote_to_bytes

import numpy as np

from skinbake.errors import InputError

#: accessor.componentType -> little-endian numpy type (glTF 2.0, "Accessor Data Types").
COMPONENT_TYPES = {5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
                   5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
_FLOAT, _UINT = 5126, 5125
_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

#: What each rewritten role may be stored as: the accessor type and the componentTypes allowed
#: (KHR_mesh_quantization, "Extending Mesh Attributes": POSITION and TEXCOORD_n any 8/16-bit
#: integer, normalized or not; NORMAL signed normalized only; core glTF's indices types).
_ROLES = {
    "POSITION": ("VEC3", {5120, 5121, 5122, 5123, _FLOAT}),
    "NORMAL": ("VEC3", {5120, 5122, _FLOAT}),
    "TEXCOORD_0": ("VEC2", {5120, 5121, 5122, 5123, _FLOAT}),
    "indices": ("SCALAR", {5121, 5123, _UINT}),
}

#: KHR_texture_transform's default offset, rotation, scale.
_IDENTITY = (0.0, 0.0, 0.0, 1.0, 1.0)


class Rewrite(NamedTuple):
    """One triangle primitive whose accessors need rewriting (see :func:`gltf_rewrite_plan`)."""

    mesh: int
    primitive: int
    roles: tuple[str, ...]  # of "POSITION", "NORMAL", "TEXCOORD_0", "indices"
    uv_matrix: np.ndarray | None  # (2, 3) KHR_texture_transform for TEXCOORD_0, None: identity


def _accessor_name(i, role: str, mi: int, pi: int) -> str:
    return f"accessor {i} (mesh {mi} primitive {pi} {role})"


def _texture_refs(node, found: list[dict]) -> None:
    """Every textureInfo of a material (``...Texture`` keys, core and KHR_materials_* alike)."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key.endswith("Texture") and isinstance(value, dict) and "index" in value:
                found.append(value)
            else:
                _texture_refs(value, found)
    elif isinstance(node, list):
        for value in node:
            _texture_refs(value, found)


def _transform_of(ref: dict, where: str) -> tuple[int, tuple[float, ...]]:
    """(texCoord used, (offset u, offset v, rotation, scale u, scale v)) of a textureInfo."""
    ext = (ref.get("extensions") or {}).get("KHR_texture_transform")
    tex_coord = ref.get("texCoord", 0)
    if not isinstance(ext, dict):
        return tex_coord, _IDENTITY
    tex_coord = ext.get("texCoord", tex_coord)  # "Overrides the textureInfo texCoord value if supplied."
    try:
        offset = [float(x) for x in ext.get("offset", [0.0, 0.0])]
        scale = [float(x) for x in ext.get("scale", [1.0, 1.0])]
        rotation = float(ext.get("rotation", 0.0))
    except (TypeError, ValueError):
        offset = scale = []
        rotation = 0.0
    values = (*offset, rotation, *scale)
    if len(offset) != 2 or len(scale) != 2 or not np.isfinite(values).all():
        raise InputError(f"{where}: KHR_texture_transform {json.dumps(ext)} is not an offset [u, v], a "
                         "rotation and a scale [u, v] of finite numbers")
    return tex_coord, values


def uv_transform(source, doc: dict, mi: int, pi: int, prim: dict) -> np.ndarray | None:
    """The KHR_texture_transform a primitive's TEXCOORD_0 is read with, as a (2, 3) matrix; None
    for none (or the identity).

    skinbake reads its textures from the character folder, not the glTF materials, so the transform
    that the material's texture references apply (gltfpack's UV dequantization) must be in the UVs
    themselves. KHR_texture_transform README, "Overview" and "glTF Schema Updates":
    ``uv' = T * R * S * uv`` with ``T = [[1, 0, ox], [0, 1, oy]]``, ``S = diag(sx, sy)`` and
    ``R = [[cos r, sin r], [-sin r, cos r]]`` (rows), "counter-clockwise" in glTF's V-down UV
    space: ``u' = sx u cos r + sy v sin r + ox``, ``v' = -sx u sin r + sy v cos r + oy``. That is the
    README's matrix read as rows, which its example (offset [0, 1], rotation pi/2, scale 0.5: "the
    lower left quadrant of the source image") and the implementations (Babylon.js, Blender,
    CesiumGS) follow; the GLSL listing's ``mat3`` is column-major and would rotate the other way
    (KhronosGroup/glTF issue #1563, "KHR_texture_transform has the wrong rotation matrix"). Its
    ``texCoord`` "overrides the textureInfo texCoord value if supplied".

    Which transform: the UV layout skinbake bakes in is the albedo's, so the material's
    ``baseColorTexture`` decides where it reads TEXCOORD_0 (a tiled detail normal map's own
    ``scale`` is then not applied to the mesh). Without one, every texture reference of the
    material that reads texCoord 0 must carry the same transform (an absent one is the identity:
    gltfpack writes its dequantization on all of them); references that differ are an
    :class:`InputError` naming the file, mesh and primitive (one UV set cannot serve both), and so
    is a transform that redirects the texCoord 0 reference it decides by to another set.
    """
    where = f"{source}: mesh {mi} primitive {pi}"
    materials = doc.get("materials") or []
    m = prim.get("material")
    if not (isinstance(m, int) and 0 <= m < len(materials) and isinstance(materials[m], dict)):
        return None
    refs: list[dict] = []
    _texture_refs(materials[m], refs)
    base = (materials[m].get("pbrMetallicRoughness") or {}).get("baseColorTexture")
    if isinstance(base, dict) and "index" in base and base.get("texCoord", 0) == 0:
        refs = [base]  # the albedo's layout decides (docstring)
    chosen = None
    for ref in refs:
        tex_coord, values = _transform_of(ref, f"{where} (material {m})")
        if tex_coord != 0:
            if ref.get("texCoord", 0) == 0:
                raise InputError(f"{where}: material {m}'s KHR_texture_transform redirects a texture from "
                                 f"TEXCOORD_0 to texCoord {tex_coord}; skinbake reads TEXCOORD_0 only")
            continue
        if chosen is None:
            chosen = values
        elif not np.allclose(values, chosen, rtol=1e-6, atol=1e-9):
            raise InputError(f"{where}: material {m}'s textures read TEXCOORD_0 with different "
                             f"KHR_texture_transforms (offset, rotation, scale {list(chosen)} and "
                             f"{list(values)}); skinbake needs one UV layout per primitive")
    if chosen is None or chosen == _IDENTITY:
        return None
    ox, oy, r, sx, sy = chosen
    c, s = np.cos(r), np.sin(r)
    t = np.array([[1.0, 0.0, ox], [0.0, 1.0, oy], [0.0, 0.0, 1.0]])
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return (t @ rot @ np.diag([sx, sy, 1.0]))[:2]


def gltf_rewrite_plan(source, doc: dict) -> list[Rewrite]:
    """The triangle primitives (modes 4 and 5) whose accessors trimesh would misread, from the JSON
    alone; empty for a file of plain float, non-sparse accessors without texture transforms.

    A role needs rewriting when its accessor is sparse or (POSITION, NORMAL, TEXCOORD_0) stored as
    integers, and TEXCOORD_0 also when :func:`uv_transform` gives a transform. An accessor of a
    type or componentType the role may not have is an :class:`InputError` naming it.
    """
    accessors = doc.get("accessors") or []
    plan = []
    for mi, mesh in enumerate(doc.get("meshes") or []):
        if not isinstance(mesh, dict):
            continue
        for pi, prim in enumerate(mesh.get("primitives") or []):
            if not isinstance(prim, dict) or prim.get("mode", 4) not in (4, 5):
                continue
            attrs = prim.get("attributes") or {}
            refs = {role: attrs.get(role) for role in ("POSITION", "NORMAL", "TEXCOORD_0")}
            refs["indices"] = prim.get("indices")
            roles = []
            for role, i in refs.items():
                if i is None:
                    continue
                name = _accessor_name(i, role, mi, pi)
                if not (isinstance(i, int) and 0 <= i < len(accessors) and isinstance(accessors[i], dict)):
                    raise InputError(f"{source}: {name} does not exist (the file has {len(accessors)} accessors)")
                acc = accessors[i]
                want_type, allowed = _ROLES[role]
                ctype = acc.get("componentType")
                if acc.get("type") != want_type or ctype not in allowed:
                    raise InputError(f"{source}: {name} is {acc.get('type')} of componentType {ctype}; {role} "
                                     f"must be {want_type} of componentType {sorted(allowed)}")
                if "sparse" in acc or (role != "indices" and ctype != _FLOAT):
                    roles.append(role)
            matrix = uv_transform(source, doc, mi, pi, prim) if "TEXCOORD_0" in attrs else None
            if matrix is not None and "TEXCOORD_0" not in roles:
                roles.append("TEXCOORD_0")
            if roles:
                plan.append(Rewrite(mi, pi, tuple(roles), matrix))
    return plan


def glb_bin(raw: bytes, source) -> bytes | None:
    """The BIN chunk's bytes of a GLB, or None without one (glTF 2.0, "GLB File Format
    Specification", "Chunks": a JSON chunk, then optionally one BIN chunk)."""
    try:
        jlen = struct.unpack_from("<I", raw, 12)[0]
        at = 20 + jlen + (-jlen % 4)
        if len(raw) < at + 8:
            return None
        blen, kind = struct.unpack_from("<I4s", raw, at)
    except struct.error:
        raise InputError(f"{source}: not a GLB file (its header is cut short)") from None
    if kind != b"BIN\0":
        return None
    if len(raw) < at + 8 + blen:
        raise InputError(f"{source}: the GLB's BIN chunk is cut short ({len(raw) - at - 8} of {blen} bytes)")
    return raw[at + 8:at + 8 + blen]


def buffer_file(path: Path, uri: str) -> Path:
    """The file a glTF's ``buffers[].uri`` names (not a ``data:`` URI): relative to the glTF's folder,
    percent-decoded (glTF 2.0, "URIs"). Both the reader and the bake's input hash resolve it here."""
    return Path(path).parent / unquote(uri)


def gltf_buffers(path: Path, raw: bytes, doc: dict) -> list[bytes]:
    """The bytes of every ``buffers[]`` entry of a glTF/GLB file (glTF 2.0, "Buffers and Buffer
    Views", "GLB-stored Buffer"): a GLB's first buffer without ``uri`` is its BIN chunk; a ``uri`` is
    a ``data:`` URI (base64) or a path relative to the file's folder (percent-encoded). A buffer
    that cannot be read is an :class:`InputError` naming the file and the buffer."""
    path = Path(path)
    out = []
    buffers = doc.get("buffers") or []
    for i, b in enumerate(buffers if isinstance(buffers, list) else []):
        uri = b.get("uri") if isinstance(b, dict) else None
        if uri is None:
            if i != 0 or raw[:4] != b"glTF":
                raise InputError(f"{path}: buffer {i} has no uri (only a GLB's first buffer, its BIN chunk, may "
                                 "omit it)")
            data = glb_bin(raw, path)
            if data is None:
                raise InputError(f"{path}: buffer 0 is the GLB's BIN chunk, but the file has none")
        elif not isinstance(uri, str):
            raise InputError(f"{path}: buffer {i}'s uri {uri!r} is not a string")
        elif uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep:
                raise InputError(f"{path}: buffer {i}'s data: URI has no ',' before its data")
            try:
                data = (base64.b64decode(payload, validate=True) if head.endswith(";base64")
                        else unquote_to_bytes(payload))
            except (binascii.Error, ValueError) as exc:
                raise InputError(f"{path}: buffer {i}'s data: URI is not valid base64 ({exc})") from None
        else:
            file = buffer_file(path, uri)
            try:
                data = file.read_bytes()
            except OSError as exc:
                raise InputError(f"{path}: buffer {i} ({uri}) cannot be read: {exc.strerror or exc}") from None
        out.append(data)
    return out


def _integer(value, minimum: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


class _Reader:
    """Reads accessors of one document for :func:`gltf_plain_float`, checking every offset."""

    def __init__(self, source, doc: dict, buffers: list[bytes]):
        self.source, self.doc, self.buffers = source, doc, buffers
        self.views = doc.get("bufferViews") or []

    def fail(self, name: str, what: str) -> InputError:
        return InputError(f"{self.source}: {name}: {what}")

    def view(self, v, name: str) -> tuple[memoryview, int | None]:
        """A bufferView's bytes and byteStride (glTF 2.0, "Buffers and Buffer Views")."""
        if not (_integer(v, 0) and v < len(self.views) and isinstance(self.views[v], dict)):
            raise self.fail(name, f"bufferView {v!r} does not exist (the file has {len(self.views)})")
        view = self.views[v]
        b, start, length = view.get("buffer"), view.get("byteOffset", 0), view.get("byteLength")
        stride = view.get("byteStride")
        if not (_integer(b, 0) and b < len(self.buffers)):
            raise self.fail(name, f"bufferView {v}'s buffer {b!r} does not exist (the file has {len(self.buffers)})")
        if not (_integer(start, 0) and _integer(length, 1)) or (stride is not None and not _integer(stride, 1)):
            raise self.fail(name, f"bufferView {v} has an invalid byteOffset, byteLength or byteStride")
        if start + length > len(self.buffers[b]):
            raise self.fail(name, f"bufferView {v} (bytes {start}..{start + length}) lies beyond the end of "
                                  f"buffer {b} ({len(self.buffers[b])} bytes; truncated?)")
        return memoryview(self.buffers[b])[start:start + length], stride

    def elements(self, v, offset, count: int, n: int, dtype: np.dtype, name: str, *, strided=True) -> np.ndarray:
        """``count`` elements of ``n`` components from bufferView ``v`` at ``offset`` (tightly packed
        unless the view's byteStride says otherwise; glTF 2.0, "Data Alignment")."""
        data, stride = self.view(v, name)
        if not _integer(offset, 0):
            raise self.fail(name, f"byteOffset {offset!r} is not a non-negative integer")
        size = n * dtype.itemsize
        stride = stride if strided and stride is not None else size
        if stride < size:
            raise self.fail(name, f"bufferView {v}'s byteStride {stride} is less than an element ({size} bytes)")
        need = offset + (count - 1) * stride + size
        if need > len(data):
            raise self.fail(name, f"{count} elements from byteOffset {offset} need {need} bytes of bufferView "
                                  f"{v}, which has {len(data)}")
        return np.ndarray((count, n), dtype=dtype, buffer=data, offset=offset, strides=(stride, dtype.itemsize))

    def stored(self, i: int, name: str) -> tuple[np.ndarray, dict]:
        """Accessor ``i``'s stored values (a view, no copy; zeros without a bufferView) and the
        accessor, every field checked: componentType, type, count, the bytes in range."""
        accessors = self.doc.get("accessors") or []
        acc = accessors[i] if _integer(i, 0) and i < len(accessors) else None
        if not isinstance(acc, dict):
            raise InputError(f"{self.source}: {name} does not exist (the file has {len(accessors)} accessors)")
        ctype, count, n = acc.get("componentType"), acc.get("count"), _COMPONENTS.get(acc.get("type"))
        if ctype not in COMPONENT_TYPES:
            raise self.fail(name, f"unknown componentType {ctype!r}")
        if n is None:
            raise self.fail(name, f"unknown type {acc.get('type')!r}")
        if not _integer(count, 1):
            raise self.fail(name, f"count {count!r} is not a positive integer")
        dtype = COMPONENT_TYPES[ctype]
        if "bufferView" in acc:
            return self.elements(acc["bufferView"], acc.get("byteOffset", 0), count, n, dtype, name), acc
        return np.zeros((count, n), dtype), acc

    def read(self, i: int, name: str, *, integers: bool = False) -> np.ndarray:
        """Accessor ``i`` as float64 (``integers``: int64, for indices),
        shape (count, components), sparse substitutions applied and normalized integers converted.

        glTF 2.0, "Sparse Accessors": the base values come from the accessor's bufferView, or are
        zeros when it has none; ``sparse.count`` values from ``sparse.values`` (tightly packed, the
        accessor's componentType and type) replace those at ``sparse.indices`` (5121, 5123 or
        5125; strictly increasing). "Accessors" / "Animations": a normalized integer c reads as
        max(c / 127, -1) (signed byte), c / 255 (unsigned byte), max(c / 32767, -1) (signed short),
        c / 65535 (unsigned short); integers that are not normalized read as their values
        (KHR_mesh_quantization: for POSITION the node transform then carries the dequantization).
        """
        values, acc = self.stored(i, name)
        ctype, (count, n), dtype = acc["componentType"], values.shape, values.dtype
        normalized = acc.get("normalized", False)
        if normalized and ctype in (_FLOAT, _UINT):
            raise self.fail(name, f"componentType {ctype} cannot be normalized")
        sparse = acc.get("sparse")
        if sparse is not None:
            values = self._substitute(values.copy(), sparse, count, n, dtype, name)
        if integers or not normalized:
            return values.astype(np.int64 if integers else np.float64)
        top = float(np.iinfo(dtype).max)
        out = values.astype(np.float64) / top
        return np.maximum(out, -1.0) if np.iinfo(dtype).min < 0 else out

    def _substitute(self, values, sparse, count: int, n: int, dtype, name: str) -> np.ndarray:
        name = f"{name} sparse"
        k = sparse.get("count") if isinstance(sparse, dict) else None
        indices, subs = (sparse.get("indices"), sparse.get("values")) if isinstance(sparse, dict) else (None, None)
        if not (_integer(k, 1) and k <= count and isinstance(indices, dict) and isinstance(subs, dict)):
            raise self.fail(name, f"needs a count of 1..{count} (the accessor's count), indices and values")
        itype = indices.get("componentType")
        if itype not in (5121, 5123, 5125):
            raise self.fail(name, f"indices componentType {itype!r} is not 5121, 5123 or 5125")
        at = self.elements(indices.get("bufferView"), indices.get("byteOffset", 0), k, 1, COMPONENT_TYPES[itype],
                           f"{name} indices", strided=False)[:, 0].astype(np.int64)
        if at[-1] >= count or (k > 1 and np.any(np.diff(at) <= 0)):
            raise self.fail(name, f"indices must increase strictly and stay below the count {count} "
                                  f"(got {at.min()}..{at.max()})")
        values[at] = self.elements(subs.get("bufferView"), subs.get("byteOffset", 0), k, n, dtype,
                                   f"{name} values", strided=False)
        return values


def check_accessors(source, doc: dict, buffers: list[bytes]) -> _Reader:
    """Check every accessor of ``doc`` (componentType, type, count, its bytes inside its bufferView
    and buffer; :meth:`_Reader.stored`); the first bad one is an :class:`InputError` naming the file
    and the accessor (by its first use by a triangle primitive and role, where it has one). Returns
    the reader. (trimesh reads every accessor, and fails on a bad one with an AssertionError or an
    IndexError that names nothing.)"""
    reader = _Reader(source, doc, buffers)
    names = {}  # accessor -> its first use by a triangle primitive, for messages
    for mi, mesh in enumerate(doc.get("meshes") or []):
        for pi, prim in enumerate((mesh.get("primitives") or []) if isinstance(mesh, dict) else []):
            if isinstance(prim, dict) and prim.get("mode", 4) in (4, 5):
                uses = dict(prim.get("attributes") or {}, indices=prim.get("indices"))
                for role, i in uses.items():
                    if _integer(i, 0):
                        names.setdefault(i, _accessor_name(i, role, mi, pi))
    for i in range(len(doc.get("accessors") or [])):
        reader.stored(i, names.get(i, f"accessor {i}"))
    return reader


def gltf_plain_float(source, doc: dict, buffers: list[bytes], plan: list[Rewrite]) -> tuple[dict, bytes]:
    """A copy of ``doc`` and its one binary buffer in which the ``plan``'s primitives read plain
    accessors: POSITION, NORMAL (VEC3) and TEXCOORD_0 (VEC2, its KHR_texture_transform applied) as
    FLOAT, indices as UNSIGNED_INT, none sparse (see :meth:`_Reader.read`).

    The binary buffer holds every buffer of ``buffers`` (4-byte aligned, the document's bufferViews
    moved onto it) followed by the new accessors' data; the document names it as its only buffer,
    a GLB's BIN chunk (:func:`glb_bytes`). The original accessors stay (other parts of the file may
    use them); the primitives name new ones, one per accessor and transform. Malformed input (a
    bufferView or buffer out of range, data beyond a buffer's end, a count that does not fit, an
    unknown componentType) is an :class:`InputError` naming the file and the accessor; every
    accessor is checked so (trimesh reads them all), the rewritten ones by their primitive and role.
    """
    reader = check_accessors(source, doc, buffers)
    doc = copy.deepcopy(doc)
    starts, pieces, at = [], [], 0
    for data in buffers:
        starts.append(at)
        pieces += [data, b"\0" * (-len(data) % 4)]
        at += len(data) + (-len(data) % 4)
    for view in doc.get("bufferViews") or []:
        b = view.get("buffer") if isinstance(view, dict) else None
        if _integer(b, 0) and b < len(starts) and _integer(view.get("byteOffset", 0), 0):
            view["buffer"], view["byteOffset"] = 0, starts[b] + view.get("byteOffset", 0)
    accessors, views = doc.setdefault("accessors", []), doc.setdefault("bufferViews", [])
    made: dict[tuple, int] = {}
    for item in plan:
        prim = doc["meshes"][item.mesh]["primitives"][item.primitive]
        for role in item.roles:
            i = prim["indices"] if role == "indices" else prim["attributes"][role]
            matrix = item.uv_matrix if role == "TEXCOORD_0" else None
            key = (i, role, None if matrix is None else matrix.tobytes())
            if key not in made:
                values = reader.read(i, _accessor_name(i, role, item.mesh, item.primitive), integers=role == "indices")
                if matrix is not None:
                    values = values @ matrix[:, :2].T + matrix[:, 2]
                if role == "indices":
                    if values.min() < 0 or values.max() > np.iinfo(np.uint32).max:
                        raise reader.fail(_accessor_name(i, role, item.mesh, item.primitive), "index out of range")
                    blob = values.astype("<u4").tobytes()
                    new = {"componentType": _UINT, "type": "SCALAR"}
                else:
                    stored = values.astype("<f4")
                    blob = stored.tobytes()
                    new = {"componentType": _FLOAT, "type": _ROLES[role][0]}
                    if role == "POSITION":
                        new["min"], new["max"] = stored.min(0).tolist(), stored.max(0).tolist()
                views.append({"buffer": 0, "byteOffset": at, "byteLength": len(blob)})
                new.update(bufferView=len(views) - 1, count=len(values))
                accessors.append(new)
                pieces += [blob, b"\0" * (-len(blob) % 4)]
                at += len(blob) + (-len(blob) % 4)
                made[key] = len(accessors) - 1
            if role == "indices":
                prim["indices"] = made[key]
            else:
                prim["attributes"][role] = made[key]
    doc["buffers"] = [{"byteLength": at}]
    return doc, b"".join(pieces)


def glb_bytes(doc: dict, binary: bytes | None) -> bytes:
    """A GLB of a JSON document and its BIN chunk (glTF 2.0, "GLB File Format Specification":
    chunks padded to 4 bytes, JSON with spaces, BIN with zeros)."""
    body = json.dumps(doc).encode("utf-8")
    body += b" " * (-len(body) % 4)
    out = struct.pack("<I4s", len(body), b"JSON") + body
    if binary is not None:
        binary += b"\0" * (-len(binary) % 4)
        out += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(out)) + out
