"""A small synthetic bake folder: a UV sphere with every output the preview and report read.

For tests and for trying ``skinbake preview`` / ``skinbake report`` without a
full bake. Everything is computed here from first principles, independently of
the bake passes: the LUT is Penner's ring integral of the d'Eon six-Gaussian
profile evaluated by midpoint quadrature, the blurred maps are
``scipy.ndimage.gaussian_filter`` of the albedo, curvature is ``1/R``.
The manifest follows the contract (contracts.md).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from skinbake.preview.render import DEON_VARIANCES_MM2, DEON_WEIGHTS_RGB


def uv_sphere(radius_mm: float, n_lon: int = 48, n_lat: int = 24):
    """(positions (V,3), faces (F,3), uv (V,2), normals (V,3)) with a duplicated seam column; +Y up, v=0 south."""
    lon = np.linspace(0.0, 2 * np.pi, n_lon + 1)
    lat = np.linspace(0.0, np.pi, n_lat + 1)  # 0 = north pole
    th, ph = np.meshgrid(lat, lon, indexing="ij")
    nrm = np.stack([np.sin(th) * np.sin(ph), np.cos(th), np.sin(th) * np.cos(ph)], axis=-1).reshape(-1, 3)
    uv = np.stack([ph / (2 * np.pi), 1.0 - th / np.pi], axis=-1).reshape(-1, 2)
    idx = np.arange((n_lat + 1) * (n_lon + 1)).reshape(n_lat + 1, n_lon + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    faces = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    p = nrm * radius_mm
    area = np.linalg.norm(np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]), axis=1)
    faces = faces[area > 1e-12]
    used, faces = np.unique(faces, return_inverse=True)  # drop pole vertices no face references
    faces = faces.reshape(-1, 3)
    return p[used], faces, uv[used], nrm[used]


def write_obj(path: Path, positions, faces, uv, normals) -> None:
    # trimesh keeps OBJ texture coordinates (with maintain_order) only for faces with a material
    path = Path(path)
    path.with_suffix(".mtl").write_text("newmtl skin\nKd 1 1 1\n")
    lines = [f"mtllib {path.with_suffix('.mtl').name}", "usemtl skin"]
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in positions]
    lines += [f"vt {u:.6f} {v:.6f}" for u, v in uv]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in normals]
    lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in tri) for tri in faces]
    path.write_text("\n".join(lines) + "\n")


def ring_integral_lut(width: int, height: int, curvature_range_per_mm: tuple[float, float],
                      variances_mm2=DEON_VARIANCES_MM2, weights_rgb=DEON_WEIGHTS_RGB, steps: int = 720) -> np.ndarray:
    """Penner and Borshukov 2011 ring integral (REFERENCE.md 2), (H, W, 3), rows per the LUT contract.

    ``D = int sat(cos(theta + x)) R(2 r sin(x/2)) dx / int R(2 r sin(x/2)) dx``, midpoint rule
    over x in (-pi, pi), R the sum of 2D-normalised Gaussians.
    """
    lo, hi = curvature_range_per_mm
    ndl = 2.0 * (np.arange(width) + 0.5) / width - 1.0
    v = 1.0 - (np.arange(height) + 0.5) / height
    k = lo + v * (hi - lo)
    radius = 1.0 / np.maximum(k, 1e-9)
    x = -np.pi + (np.arange(steps) + 0.5) * (2 * np.pi / steps)
    theta = np.arccos(ndl)
    light = np.clip(np.cos(theta[:, None] + x[None, :]), 0.0, None)  # (W, S)
    dist2 = (2.0 * radius[:, None] * np.sin(x[None, :] / 2.0)) ** 2  # (H, S)
    vv = np.asarray(variances_mm2, dtype=np.float64)
    out = np.empty((height, width, 3))
    for c in range(3):
        prof = sum(w * np.exp(-dist2 / (2 * var)) / (2 * np.pi * var)
                   for w, var in zip(np.asarray(weights_rgb)[:, c], vv))
        out[..., c] = (prof @ light.T) / np.maximum(prof.sum(axis=1, keepdims=True), 1e-300)
    return out.astype(np.float32)


def _output(name, path, pass_name, kind, fmt, encoding, units, data=None, shape=None) -> dict[str, Any]:
    o = {"name": name, "path": path, "pass": pass_name, "kind": kind, "format": fmt, "encoding": encoding,
         "units": units, "hash": "synthetic", "params": {}, "data": data or {}}
    if shape is not None:
        o.update(width=shape[1], height=shape[0], channels=shape[2] if len(shape) > 2 else 1)
    return o


def write_synthetic_bake(root: Path, *, radius_mm: float = 10.0, texture_size: int = 128,
                         lut_size: int = 64, curvature_range_per_mm: tuple[float, float] = (0.01, 1.0),
                         thin_mm: float = 0.5, thick_mm: float = 30.0, packed_blurs: bool = False) -> Path:
    """Write ``root/character`` (sphere OBJ, albedo, skinbake.toml) and ``root/out`` (outputs + manifest).

    ``packed_blurs``: the six blurred diffuse maps as the five packed textures of
    ``[diffuse_blur] pack = "rgba"`` (:mod:`skinbake.diffusion.packing`) instead of six maps.

    Thickness is ``thin_mm`` on the upper half of the texture (v > 0.5) and
    ``thick_mm`` below, so a back light must brighten the upper hemisphere only.
    Returns the output folder.
    """
    from scipy import ndimage

    from skinbake.io.images import write_image

    root = Path(root)
    char = root / "character"
    out = root / "out"
    char.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    pos, faces, uv, nrm = uv_sphere(radius_mm)
    write_obj(char / "sphere.obj", pos, faces, uv, nrm)
    n = texture_size
    yy, xx = np.mgrid[0:n, 0:n]
    stripes = 0.5 + 0.5 * np.sign(np.sin(xx / n * 2 * np.pi * 8))
    albedo = np.stack([0.55 + 0.2 * stripes, 0.35 + 0.1 * stripes, 0.28 + 0.08 * stripes], -1).astype(np.float32)
    write_image(char / "albedo.png", albedo, fmt="png16", encoding="srgb")
    (char / "skinbake.toml").write_text(
        "name = \"synthetic_sphere\"\n[mesh]\npath = \"sphere.obj\"\nmm_per_unit = 1.0\n"
        "[textures.albedo]\npath = \"albedo.png\"\nencoding = \"srgb\"\n"
        "[[scene.lights]]\nrole = \"key\"\ndirection = [1.0, 0.3, 0.6]\n")
    outputs = []

    def image(name, arr, pass_name, units, fmt="exr-half", encoding="linear", data=None):
        ext = ".png" if fmt.startswith("png") else ".exr"
        rel = f"{name}{ext}"
        write_image(out / rel, arr, fmt=fmt, encoding=encoding)
        outputs.append(_output(name, rel, pass_name, "image", fmt, encoding, units, data, np.atleast_3d(arr).shape))

    profile = {
        "model": "sum_of_gaussians",
        "variances_mm2": [[v] * 3 for v in DEON_VARIANCES_MM2.tolist()],
        "weights_rgb": DEON_WEIGHTS_RGB.tolist(),
        "fit_relative_error_rgb": [0.0, 0.0, 0.0],
        "total_reflectance_rgb": DEON_WEIGHTS_RGB.sum(0).tolist(),
    }
    r = np.linspace(0.0, 8.0, 65)
    prof = np.stack([sum(w * np.exp(-r**2 / (2 * v)) / (2 * np.pi * v) for w, v in
                         zip(DEON_WEIGHTS_RGB[:, c], DEON_VARIANCES_MM2)) for c in range(3)], -1)
    profile.update(radial_mm=r.tolist(), profile_rgb=prof.tolist(), fit_rgb=(prof * 1.0).tolist())
    (out / "profile.json").write_text(json.dumps(profile))
    outputs.append(_output("profile", "profile.json", "profile", "json", None, "none", "",
                           {k: profile[k] for k in ("model", "variances_mm2", "weights_rgb",
                                                    "fit_relative_error_rgb", "total_reflectance_rgb")}))
    lut = ring_integral_lut(lut_size, lut_size, curvature_range_per_mm)
    image("lut_curvature", lut, "lut_curvature", "reflectance", fmt="exr-float",
          data={"curvature_range_per_mm": list(curvature_range_per_mm), "n_dot_l_range": [-1.0, 1.0]})
    pen = np.clip(np.linspace(0, 1, lut_size)[None, :, None] ** np.array([0.8, 1.0, 1.1]), 0, 1)
    image("lut_penumbra", np.repeat(pen, lut_size, 0).astype(np.float32), "lut_penumbra", "reflectance",
          data={"width_range_mm": [8.0, 100.0], "inverse_width_range_per_mm": [0.01, 0.125],
                "v_axis": "inverse_width", "shadow_range": [0.0, 1.0]})
    texel_mm = 2 * np.pi * radius_mm / n
    stretch = np.full((n, n, 2), texel_mm, np.float32)
    image("stretch", stretch, "stretch", "mm/texel")
    image("chart_mask", np.ones((n, n, 1), np.float32), "stretch", "")
    blurs = []
    for i, var in enumerate(DEON_VARIANCES_MM2):
        sig = np.sqrt(var) / texel_mm
        blurs.append(np.stack([ndimage.gaussian_filter(albedo[..., c], sig, mode="wrap")
                               for c in range(3)], -1).astype(np.float32))
        if not packed_blurs:
            image(f"diffuse_blur_{i + 1}", blurs[-1], "diffuse_blur", "reflectance",
                  data={"variance_mm2": [float(var)] * 3, "weight_rgb": DEON_WEIGHTS_RGB[i].tolist()})
    if packed_blurs:
        from skinbake.diffusion import packing

        record = packing.layout_record()
        for k, (name, tex) in enumerate(zip(packing.PACKED_NAMES, packing.pack_blurs(blurs))):
            maps = [{"index": m, "variance_mm2_rgb": [float(DEON_VARIANCES_MM2[m - 1])] * 3,
                     "weights_rgb": DEON_WEIGHTS_RGB[m - 1].tolist()} for m in packing.held_maps(k)]
            image(name, tex, "diffuse_blur", "reflectance",
                  data={"packing": record, "channels": packing.channel_names(k), "held_maps": maps,
                        "weights_rgb_all": DEON_WEIGHTS_RGB.tolist(),
                        "variances_mm2_all": [[float(v)] * 3 for v in DEON_VARIANCES_MM2]})
    curv = np.full((n, n, 1), 1.0 / radius_mm, np.float32)
    image("curvature_map", curv, "curvature", "1/mm", fmt="exr-float")
    lo, hi = curvature_range_per_mm
    image("curvature_lut_map", np.clip((curv - lo) / (hi - lo), 0, 1), "curvature", "")
    np.save(out / "curvature_vertex.npy", np.full(len(pos), 1.0 / radius_mm, np.float32))
    outputs.append(_output("curvature_vertex", "curvature_vertex.npy", "curvature", "array", None, "none", "1/mm"))
    thick = np.where((yy < n // 2)[..., None], thin_mm, thick_mm).astype(np.float32)
    image("thickness_mm", thick, "thickness", "mm", fmt="exr-float")
    image("thickness_map", 1.0 - thick / thick_mm, "thickness", "", data={"polarity": "bright_thin"})
    flat = np.tile(np.array([0.5, 0.5, 1.0], np.float32), (n, n, 1))
    image("detail_normals", flat, "detail_normals", "", fmt="png16", data={"green": "opengl", "method": "rnm"})
    for ch in "rgb":
        image(f"blurred_normals_{ch}", flat, "blurred_normals", "", fmt="png16", data={"channel": ch})
    methods = [{"method": m, "title": m, "errors": {"height": {"mean_deg": e, "p99_deg": 2 * e, "max_deg": 3 * e},
                                                    "rotation": {"mean_deg": e / 2, "p99_deg": e, "max_deg": 2 * e}},
                "seconds": t / 1000, "ms_per_megapixel": t}
               for m, e, t in (("rnm", 0.0, 12.0), ("whiteout", 1.2, 6.0), ("linear", 4.5, 3.0))]
    cmp = {"format": "skinbake-normal-comparison", "source": "synthetic", "methods": methods,
           "truths": {"height": {"definition": "gradients add"}, "rotation": {"definition": "rotate +Z to base"}}}
    (out / "normal_comparison.json").write_text(json.dumps(cmp))
    outputs.append(_output("normal_comparison", "normal_comparison.json", "detail_normals", "json", None, "none", "",
                           {"mean_error_deg": {m["method"]: m["errors"]["height"]["mean_deg"] for m in methods}}))
    image("normal_comparison_sheet", np.tile(np.linspace(0, 1, 64, dtype=np.float32)[None, :, None], (32, 1, 3)),
          "detail_normals", "", fmt="png8", encoding="srgb")
    write_obj(out / "mesh_fixed.obj", pos, faces, uv, nrm)
    outputs.append(_output("mesh_obj", "mesh_fixed.obj", "mesh_fix", "file", None, "none", "mm",
                           {"max_seam_gap_mm": 0.0, "faces_before": int(len(faces)), "faces_after": int(len(faces)),
                            "new_boundary_edges": 0}))
    passes = {}
    for o in outputs:
        p = passes.setdefault(o["pass"], {"version": 1, "key": "synthetic", "params": {}, "inputs": {},
                                          "needs": [], "outputs": [], "seconds": 0.01, "status": "baked"})
        p["outputs"].append(o["name"])
    passes["diffuse_blur"]["data"] = {}
    passes["lut_curvature"]["status"] = "cached"
    passes["lut_curvature"]["params"] = {"curvature_range_per_mm": list(curvature_range_per_mm)}
    # an accuracy-versus-time table as a pass may record it in an output's data
    outputs[[o["name"] for o in outputs].index("lut_curvature")]["data"]["quality_levels"] = [
        {"level": "draft", "seconds": 0.01, "max_error": 3e-3, "rms_error": 1e-3},
        {"level": "default", "seconds": 0.05, "max_error": 8e-5, "rms_error": 2e-5},
        {"level": "high", "seconds": 0.4, "max_error": 4e-6, "rms_error": 1e-6},
    ]
    from skinbake.io.atomic import file_hash

    for o in outputs:  # the content hashes a real bake records (BakeFolder.load checks them)
        o["hash"] = file_hash(out / o["path"])
    manifest = {
        "format": "skinbake-manifest", "format_version": 1, "skinbake_version": "synthetic",
        "character": "synthetic_sphere", "config": str((char / "skinbake.toml").resolve()),
        "config_hash": "synthetic", "plan": [{"pass": p, "reason": "synthetic"} for p in passes],
        "passes": passes, "outputs": outputs,
        "warnings": [{"pass": "curvature", "message": "2.0 % of texels are sharper than the LUT range (clamped)"}],
    }
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return out
