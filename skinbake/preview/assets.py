"""Everything the preview shades with, gathered from a bake output folder.

The character (mesh, albedo, base normal map, specular mask) comes from the
config the manifest names; the baked assets from the manifest's outputs. Any
asset may be absent: the preview then shades without it and says so in
``notes``. This module does the file access; shading is in :mod:`skinbake.shading`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from skinbake.diffusion.packing import MAPS, PACKED_NAMES, unpack_blurs
from skinbake.errors import ConfigError, InputError, SkinbakeError
from skinbake.geometry.skinmesh import SkinMesh
from skinbake.report.bake_folder import BakeFolder
from skinbake.shading.lut_mapping import LutMapping
from skinbake.shading.texture_space import normalized_weights

#: Contract default LUT range (contracts.md, LUT section): radii 100 mm to 1 mm.
DEFAULT_CURVATURE_RANGE_PER_MM = (0.01, 1.0)
DIFFUSE_BLUR_NAMES = tuple(f"diffuse_blur_{i}" for i in range(1, 7))
BLURRED_NORMAL_NAMES = ("blurred_normals_r", "blurred_normals_g", "blurred_normals_b")


@dataclass
class NormalMap:
    """A tangent-space normal map: pixels (H, W, C), ``packed`` ([0,1] storage) and green convention."""

    pixels: np.ndarray
    packed: bool = True
    green: str = "opengl"
    #: taps (N, C) -> unit normals (N, 3) (OpenGL), applied to each texel a bilinear lookup gathers
    #: before it blends them (:func:`decoded_normal_map`); None: ``pixels`` are sampled as they are
    decode_taps: Callable[[np.ndarray], np.ndarray] | None = None


@dataclass
class PreviewAssets:
    """Arrays and constants the preview needs (any optional part may be None)."""

    mesh: SkinMesh
    albedo: np.ndarray | None = None
    base_normal: NormalMap | None = None
    specular_mask: np.ndarray | None = None
    detail_normal: NormalMap | None = None
    blurred_normals: list[NormalMap] | None = None
    diffuse_blurs: list[np.ndarray] | None = None
    diffuse_weights: np.ndarray | None = None  # (6, 3) normalised per channel
    lut: np.ndarray | None = None
    lut_storage: str = "direct"
    mapping: LutMapping | None = None
    curvature_map: np.ndarray | None = None
    curvature_mapping: str = "magnitude"  # how a signed curvature indexes the LUT (curvature_lut_mapping)
    curvature_vertex: np.ndarray | None = None
    thickness_map: np.ndarray | None = None
    thickness_vertex: np.ndarray | None = None
    variances_mm2: np.ndarray | None = None
    profile_weights: np.ndarray | None = None
    config_lights: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _first_range(data: dict[str, Any], *keys: str) -> tuple[float, float] | None:
    for k in keys:
        v = data.get(k)
        if isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
            return float(v[0]), float(v[1])
    return None


def lut_curvature_range(folder: BakeFolder) -> tuple[tuple[float, float], str]:
    """The curvature LUT's declared range in 1/mm and where it was found."""
    for source, data in (("lut_curvature data", folder.data("lut_curvature")),
                         ("lut_curvature params", folder.params("lut_curvature")),
                         ("curvature_lut_map data", folder.data("curvature_lut_map")),
                         ("lut pass params", folder.passes.get("lut_curvature", {}).get("params") or {})):
        r = _first_range(data, "curvature_range_per_mm", "curvature_per_mm_range", "v_range_per_mm")
        if r is None and isinstance(data.get("axes"), dict):
            r = _first_range(data["axes"].get("v", {}) if isinstance(data["axes"].get("v"), dict) else {},
                             "range", "range_per_mm")
        if r is not None:
            return r, source
    return DEFAULT_CURVATURE_RANGE_PER_MM, "contract default (not recorded in the manifest)"


def curvature_lut_mapping(folder: BakeFolder) -> str:
    """``magnitude`` or ``convex``: the ``[curvature] lut_mapping`` the bake's curvature maps were made
    with (:func:`skinbake.shading.lut_mapping.curvature_for_lut`); ``magnitude`` where none is recorded."""
    from skinbake.shading.lut_mapping import CURVATURE_MAPPINGS

    for name in ("curvature_map", "curvature_lut_map"):
        mapping = folder.data(name).get("lut_mapping") if folder.has(name) else None
        if mapping in CURVATURE_MAPPINGS:
            return str(mapping)
    for name in ("curvature_map", "curvature"):
        params = folder.passes.get(name, {}).get("params") or {}
        if params.get("lut_mapping") in CURVATURE_MAPPINGS:
            return str(params["lut_mapping"])
    return "magnitude"


def lut_storage(folder: BakeFolder) -> str:
    """``direct`` or ``faceworks_delta``, from the LUT's recorded data."""
    data = folder.data("lut_curvature")
    for key in ("storage", "lut_encoding", "value_encoding", "stored"):
        v = str(data.get(key, "")).lower()
        if "delta" in v:
            return "faceworks_delta"
    return "direct"


def _packed_weights(folder: BakeFolder) -> np.ndarray | None:
    """(6, 3) weights of the maps in the packed textures' data (:mod:`skinbake.diffusion.packing`), or None."""
    rows: dict[int, np.ndarray] = {}
    for name in PACKED_NAMES:
        for m in folder.data(name).get("held_maps") or []:
            w = np.asarray(m.get("weights_rgb", []), dtype=np.float64).reshape(-1) if isinstance(m, dict) else None
            if w is None or w.size != 3 or not isinstance(m.get("index"), int):
                return None
            rows[m["index"]] = w
    if sorted(rows) != list(range(1, MAPS + 1)):
        return None
    return np.stack([rows[i] for i in range(1, MAPS + 1)])


def blur_storage(folder: BakeFolder) -> str | None:
    """How the bake stores its blurred diffuse maps: ``"maps"`` (all six ``diffuse_blur_i``; they win
    when a folder somehow has both), ``"packed"`` (the five :data:`PACKED_NAMES`), or None."""
    if all(folder.has(n) for n in DIFFUSE_BLUR_NAMES):
        return "maps"
    return "packed" if all(folder.has(n) for n in PACKED_NAMES) else None


def diffuse_weights(folder: BakeFolder) -> tuple[np.ndarray | None, str]:
    """(6, 3) per-channel weights of the six blurred maps (normalised), and their source (the maps' data,
    the packed textures' data, or the profile's)."""
    if blur_storage(folder) == "packed":
        packed = _packed_weights(folder)
        if packed is not None:
            return normalized_weights(packed), "diffuse_blur_packed_* data"
    rows = []
    for i, name in enumerate(DIFFUSE_BLUR_NAMES):
        d = folder.data(name)
        w = next((d[k] for k in ("weight_rgb", "weights_rgb", "weight") if k in d), None)
        if w is None:
            rows = None
            break
        w = np.asarray(w, dtype=np.float64)
        if w.ndim == 2 and w.shape == (len(DIFFUSE_BLUR_NAMES), 3):  # the whole table repeated on each map
            w = w[i]
        w = w.reshape(-1)
        if w.size not in (1, 3):
            rows = None
            break
        rows.append(np.repeat(w, 3) if w.size == 1 else w)
    if rows:
        return normalized_weights(np.stack(rows)), "diffuse_blur_* data"
    prof = profile_data(folder)
    if prof is not None and "weights_rgb" in prof:
        return normalized_weights(prof["weights_rgb"]), "profile weights_rgb"
    return None, "none"


def profile_data(folder: BakeFolder) -> dict[str, Any] | None:
    """The profile JSON (full, with radial samples) or, without the file, its manifest data."""
    if folder.has("profile"):
        try:
            obj = folder.load("profile")
        except SkinbakeError:
            obj = None
        if isinstance(obj, dict) and "weights_rgb" in obj:
            return obj
    d = folder.data("profile")
    if "weights_rgb" in d and "variances_mm2" in d:
        return d
    return None


def _is_packed(pixels: np.ndarray, data: dict[str, Any]) -> bool:
    if "0.5" in str(data.get("packing", "")):  # "n * 0.5 + 0.5"
        return True
    for key in ("packed", "is_packed"):
        if key in data:
            return bool(data[key])
    enc = str(data.get("normal_encoding", data.get("storage", ""))).lower()
    if "unpacked" in enc or "signed" in enc:
        return False
    if "packed" in enc:
        return True
    return float(np.min(pixels)) >= -1e-3  # signed storage has negative values


def decoded_normal_map(pixels: np.ndarray, green: str, what: str = "normal map") -> NormalMap:
    """A packed map decoded as the bake decodes it (:func:`skinbake.normals.codec.unpack_normals`: z
    rebuilt for two channels or an empty blue, black texels flat): the preview drew a BC5-in-RGB map's
    empty blue as z = -1, lit from behind. InputError (naming ``what``) for a channel count no
    normal map has (a one-channel map crashed the renderer: exit 3)."""
    from skinbake.normals.codec import rebuilds_z, require_packed_channels, unpack_normals

    px = np.asarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    require_packed_channels(px, what)
    # Decoded at the texels a lookup gathers, not over the whole map (the scanned head's report at
    # 2048^2 spent 0.73 s, under cProfile, decoding four whole maps for its 320-pixel preview); the
    # same values, since the decoding is per texel once the map-wide choice to rebuild z is made here.
    rebuild = rebuilds_z(px)

    def decode_taps(taps: np.ndarray) -> np.ndarray:
        return unpack_normals(taps[:, None, :], green=green, reconstruct_z=rebuild)[:, 0, :]

    return NormalMap(px, packed=False, green="opengl", decode_taps=decode_taps)


def _normal_map(folder: BakeFolder, name: str) -> NormalMap:
    px = folder.load(name)
    data = folder.data(name)
    green = str(data.get("green", "opengl")).lower()
    green = green if green in ("opengl", "directx") else "opengl"
    return decoded_normal_map(px, green) if _is_packed(px, data) else NormalMap(px, packed=False, green=green)


def _character(folder: BakeFolder) -> tuple[dict[str, Any], Path]:
    """The config as raw TOML (validated through load_config when possible) and its folder."""
    cfg_path = folder.config_path()
    if cfg_path is None or not cfg_path.exists():
        raise InputError(f"{folder.root / 'manifest.json'}: its config {folder.manifest.get('config')!r} is not found; "
                         "the preview needs the character's mesh and textures")
    if cfg_path.is_dir():
        cfg_path = cfg_path / "skinbake.toml"
    try:
        from skinbake.pipeline.config import load_config

        return load_config(cfg_path).raw, cfg_path.parent
    except ConfigError:
        raise
    except Exception:  # noqa: BLE001 - registry not importable yet: read the raw file
        return tomllib.loads(cfg_path.read_text(encoding="utf-8-sig")), cfg_path.parent


def _vertex_or_map(folder: BakeFolder, name: str) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(map (H, W), per-vertex (V,)) for an output that may be an image or an array."""
    if not folder.has(name):
        return None, None
    out = folder.output(name) or {}
    value = folder.load(name)
    if out.get("kind") == "array" or (isinstance(value, np.ndarray) and value.ndim == 1):
        return None, np.asarray(value, dtype=np.float64).reshape(-1)
    return np.asarray(value, dtype=np.float32)[..., 0], None


#: The outputs :func:`load_preview_assets` may load (the report keeps them once its cards loaded them:
#: :meth:`~skinbake.report.bake_folder.BakeFolder.keep_loaded`).
PREVIEW_OUTPUTS: tuple[str, ...] = (DIFFUSE_BLUR_NAMES + tuple(PACKED_NAMES) + BLURRED_NORMAL_NAMES
                                    + ("detail_normals", "lut_curvature", "curvature_map", "curvature_vertex",
                                       "thickness_mm", "thickness_map"))


def load_preview_assets(out_dir: Path | str | BakeFolder) -> PreviewAssets:
    """Gather the mesh, character textures and baked outputs of a bake folder (a path, or a folder
    already open, whose kept loads are reused)."""
    from skinbake.io.images import read_image
    from skinbake.io.meshes import load_mesh

    folder = out_dir if isinstance(out_dir, BakeFolder) else BakeFolder.open(out_dir)
    folder.require_complete("the preview would render without those assets")
    raw, root = _character(folder)
    mesh_cfg = raw.get("mesh") or {}
    if "path" not in mesh_cfg or "mm_per_unit" not in mesh_cfg:
        raise ConfigError(f"{root / 'skinbake.toml'}: key 'mesh': needs path and mm_per_unit",
                          file=root / "skinbake.toml", key="mesh")
    mesh = load_mesh(root / mesh_cfg["path"], float(mesh_cfg["mm_per_unit"]), flip_v=bool(mesh_cfg.get("flip_v")))
    assets = PreviewAssets(mesh=mesh)
    textures = raw.get("textures") or {}
    if "albedo" in textures:
        t = textures["albedo"]
        assets.albedo = read_image(root / t["path"], encoding=t.get("encoding", "srgb"), what="albedo")
    else:
        assets.notes.append("no albedo texture: shading a uniform skin tone")
    if "normal" in textures:
        t = textures["normal"]
        px = read_image(root / t["path"], encoding="linear", what="normal map")
        green = t.get("green", "opengl")
        assets.base_normal = decoded_normal_map(px, green if green in ("opengl", "directx") else "opengl",
                                                what=f"{root / t['path']}: textures.normal")
    if "specular" in textures:
        t = textures["specular"]
        assets.specular_mask = read_image(root / t["path"], encoding=t.get("encoding", "linear"),
                                          what="specular mask")[..., 0]
    assets.config_lights = list((raw.get("scene") or {}).get("lights") or [])

    if folder.has("detail_normals"):
        assets.detail_normal = _normal_map(folder, "detail_normals")
    if all(folder.has(n) for n in BLURRED_NORMAL_NAMES):
        assets.blurred_normals = [_normal_map(folder, n) for n in BLURRED_NORMAL_NAMES]
    storage = blur_storage(folder)
    if storage is not None:
        weights, source = diffuse_weights(folder)
        if weights is None:
            assets.notes.append("diffuse blur maps present but no weights recorded: not used")
        else:
            if storage == "maps":
                assets.diffuse_blurs = [folder.load(n)[..., :3] for n in DIFFUSE_BLUR_NAMES]
            else:
                assets.diffuse_blurs = unpack_blurs([folder.load(n) for n in PACKED_NAMES])
                assets.notes.append("blurred diffuse maps unpacked from diffuse_blur_packed_1..5")
            assets.diffuse_weights = weights
            assets.notes.append(f"texture-space diffusion weights from {source}")
    if folder.has("lut_curvature"):
        assets.lut = folder.load("lut_curvature")
        rng, source = lut_curvature_range(folder)
        assets.mapping = LutMapping(rng)
        assets.lut_storage = lut_storage(folder)
        assets.notes.append(f"LUT curvature range {rng[0]:g}..{rng[1]:g} 1/mm from {source}")
    cmap, cvert = _vertex_or_map(folder, "curvature_map")
    if cmap is None and cvert is None:
        cmap, cvert = _vertex_or_map(folder, "curvature_vertex")
    assets.curvature_map, assets.curvature_vertex = cmap, cvert
    assets.curvature_mapping = curvature_lut_mapping(folder)
    if assets.lut is not None and cmap is None and cvert is None:
        assets.notes.append("no curvature output in this bake: the curvature LUT is not applied (the skin "
                            "render's diffuse term is Lambert's); bake the curvature_map pass")
    if assets.curvature_vertex is not None and len(assets.curvature_vertex) != len(mesh.positions_mm):
        assets.notes.append("curvature_vertex length does not match the mesh: not used")
        assets.curvature_vertex = None
    for name in ("thickness_mm", "thickness_map"):
        units = str((folder.output(name) or {}).get("units", "")).lower()
        if folder.has(name) and units in ("mm", "millimetres", "millimeters"):
            assets.thickness_map, assets.thickness_vertex = _vertex_or_map(folder, name)
            break
    else:
        if folder.has("thickness_mm") or folder.has("thickness_map"):
            assets.notes.append("thickness outputs found but none in mm: translucency off")
    if assets.thickness_vertex is not None and len(assets.thickness_vertex) != len(mesh.positions_mm):
        assets.thickness_vertex = None
    prof = profile_data(folder)
    if prof is not None:
        try:
            assets.variances_mm2 = np.asarray(prof["variances_mm2"], dtype=np.float64)
            assets.profile_weights = normalized_weights(prof["weights_rgb"])
        except (KeyError, ValueError, SkinbakeError):
            assets.notes.append("profile data unreadable: translucency off")
    return assets
