"""Generate the shader constants header from a bake's manifest.

Nothing in the header is typed by hand: the LUT axis mapping (the function
``skinLutCoord``, pasted from the expressions of
:mod:`skinbake.shading.lut_mapping` that the preview renderer evaluates), the
curvature range, the six blur weights per channel (per map 1..6, however the
maps are stored), the profile Gaussians for translucency and the asset flags
(``SKIN_DIFFUSE_BLURS_PACKED``: the five packed textures of
:mod:`skinbake.diffusion.packing` instead of six maps) all come from
``manifest.json`` through the same readers the preview uses
(:mod:`skinbake.preview.assets`).

``write_shader_files(out_dir)`` writes ``<out>/shaders/``: the two generated
headers and copies of the reference shaders (``skin.glsl``, ``skin.hlsl``)
and examples, so the folder compiles on its own::

    glslangValidator -V -o /dev/null <out>/shaders/skin_example.frag
    glslangValidator -V -D -e main -S frag -o /dev/null <out>/shaders/skin_example.hlsl
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np

from skinbake.errors import check_choice
from skinbake.io.atomic import atomic_path
from skinbake.report.bake_folder import BakeFolder
from skinbake.shading import kelemen_szirmay_kalos as ks
from skinbake.shading.jimenez2010 import BACK_WRAP
from skinbake.shading.lut_mapping import (
    LUT_INPUTS,
    LUT_U_EXPRESSION,
    LUT_V_EXPRESSION,
    PENUMBRA_INPUTS,
    PENUMBRA_U_EXPRESSION,
    LutMapping,
    PenumbraMapping,
)

SHADER_DIR = Path(__file__).parent
LANGUAGES = ("glsl", "hlsl")
SHIPPED = ("skin.glsl", "skin.hlsl", "skin_example.frag", "skin_example.hlsl")
#: Assets a shader may branch on: SKIN_HAS_<NAME> is 1 when the bake produced them (and
#: SKIN_HAS_DIFFUSE_BLURS when it has the blurred maps, six or packed: preview.assets.blur_storage).
ASSET_FLAGS = {
    "CURVATURE_LUT": ("lut_curvature",),
    "PENUMBRA_LUT": ("lut_penumbra",),
    "CURVATURE_MAP": ("curvature_map",),
    "DETAIL_NORMALS": ("detail_normals",),
    "BLURRED_NORMALS": ("blurred_normals_r", "blurred_normals_g", "blurred_normals_b"),
    "THICKNESS": ("thickness_mm",),
}

#: The folder of a bake that :func:`write_shader_files` writes.
SHADERS_DIR = "shaders"


def _float(x: float) -> str:
    """A float literal valid in Python, GLSL and HLSL (always with a '.' or exponent)."""
    s = repr(float(x))
    if not np.isfinite(x):
        raise ValueError(f"shader constant must be finite; got {x}")
    return s if ("." in s or "e" in s) else s + ".0"


def shader_constants(folder: BakeFolder) -> dict[str, Any]:
    """Every constant as Python values (what the headers encode), with its source."""
    from skinbake.preview.assets import (blur_storage, curvature_lut_mapping, diffuse_weights, lut_curvature_range,
                                         lut_storage, profile_data)
    from skinbake.preview.render import DEON_VARIANCES_MM2, DEON_WEIGHTS_RGB
    from skinbake.shading.texture_space import normalized_weights

    rng, rng_source = lut_curvature_range(folder)
    mapping = LutMapping(rng)
    weights, w_source = diffuse_weights(folder)
    if weights is None:
        weights = np.zeros((6, 3))
        weights[0] = 1.0
        w_source = "none recorded: all weight on map 1"
    prof = profile_data(folder)
    if prof is not None and "variances_mm2" in prof and "weights_rgb" in prof:
        var = np.asarray(prof["variances_mm2"], dtype=np.float64)
        pw = normalized_weights(prof["weights_rgb"])
        p_source = "profile"
    else:
        var, pw, p_source = DEON_VARIANCES_MM2, normalized_weights(DEON_WEIGHTS_RGB), "d'Eon and Luebke 2007 default"
    if var.ndim == 1:
        var = np.repeat(var[:, None], 3, axis=1)
    flags = {f"SKIN_HAS_{k}": int(all(folder.has(n) for n in names)) for k, names in ASSET_FLAGS.items()}
    storage = blur_storage(folder)  # (the preview's choice: six maps, the packed five, or none)
    flags["SKIN_HAS_DIFFUSE_BLURS"] = int(storage is not None)
    flags["SKIN_DIFFUSE_BLURS_PACKED"] = int(storage == "packed")
    penumbra = PenumbraMapping.from_data(folder.data("lut_penumbra")) if folder.has("lut_penumbra") else None
    flags["SKIN_HAS_PENUMBRA_LUT"] = int(penumbra is not None)  # skinPenumbraCoord needs the recorded axes
    return {
        "penumbra": penumbra,
        "scalars": {**mapping.constants, **(penumbra.constants if penumbra else {}),
                    "SKIN_SPEC_ROUGHNESS": ks.SKIN_ROUGHNESS_M,
                    "SKIN_SPEC_RHO_S": ks.SKIN_RHO_S, "SKIN_SPEC_F0": ks.SKIN_F0, "SKIN_BACK_WRAP": BACK_WRAP},
        "defines": {"SKIN_LUT_STORAGE_DELTA": int(lut_storage(folder) == "faceworks_delta"),
                    "SKIN_CURVATURE_CONVEX": int(curvature_lut_mapping(folder) == "convex"),
                    "SKIN_PROFILE_TERMS": int(len(var)), **flags},
        "vectors": {"SKIN_DIFFUSE_WEIGHTS": weights, "SKIN_PROFILE_WEIGHTS": pw, "SKIN_PROFILE_VARIANCES_MM2": var},
        "sources": {"curvature range": rng_source, "diffuse weights": w_source, "profile": p_source},
    }


def generate_constants(folder: BakeFolder | Path | str, language: str) -> str:
    """The header text for ``language`` (``glsl`` or ``hlsl``)."""
    check_choice("shader language", language, LANGUAGES)
    if not isinstance(folder, BakeFolder):
        folder = BakeFolder.open(folder)
    c = shader_constants(folder)
    glsl = language == "glsl"
    vec = "vec3" if glsl else "float3"
    vec2 = "vec2" if glsl else "float2"
    const = "const float" if glsl else "static const float"
    guard = f"SKINBAKE_SHADER_CONSTANTS_{language.upper()}"
    lines = [
        f"// Generated by skinbake from {folder.root.name}/manifest.json "
        f"(character {folder.manifest.get('character')!r}). Do not edit: run `skinbake report` to regenerate.",
        "// Sources: " + "; ".join(f"{k}: {v}" for k, v in c["sources"].items()),
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "// Set to 1 if your engine puts texture coordinate v = 0 at the TOP row of images",
        "// (skinbake LUT rows follow the mesh-texture convention: v = 0 is the bottom row).",
        "#ifndef SKIN_LUT_FLIP_V",
        "#define SKIN_LUT_FLIP_V 0",
        "#endif",
    ]
    for name, value in c["defines"].items():
        lines.append(f"#define {name} {value}")
    lines.append("")
    for name, value in c["scalars"].items():
        lines.append(f"{const} {name} = {_float(value)};")
    lines.append("")
    for name, arr in c["vectors"].items():
        items = [f"{vec}({', '.join(_float(x) for x in row)})" for row in np.asarray(arr)]
        if glsl:
            lines.append(f"const {vec} {name}[{len(items)}] = {vec}[{len(items)}](\n    "
                         + ",\n    ".join(items) + ");")
        else:
            lines.append(f"static const {vec} {name}[{len(items)}] = {{\n    " + ",\n    ".join(items) + "};")
    a, b = LUT_INPUTS
    lines += [
        "",
        "// Curvature-LUT coordinates from N.L and curvature (1/mm); the same expressions as",
        "// skinbake.shading.lut_mapping (LUT_U_EXPRESSION, LUT_V_EXPRESSION).",
        f"{vec2} skinLutCoord(float {a}, float {b})",
        "{",
        f"    float u = {LUT_U_EXPRESSION};",
        f"    float v = {LUT_V_EXPRESSION};",
        "#if SKIN_LUT_FLIP_V",
        "    v = 1.0 - v;",
        "#endif",
        f"    return {vec2}(u, v);",
        "}",
    ]
    pen = c["penumbra"]
    if pen is not None:
        s_name, w_name = PENUMBRA_INPUTS
        lines += [
            "",
            f"// Shadow-penumbra LUT coordinates (v axis: {pen.v_axis}); same expressions as",
            "// skinbake.shading.lut_mapping.penumbra_coordinates.",
            f"{vec2} skinPenumbraCoord(float {s_name}, float {w_name})",
            "{",
            f"    float u = {PENUMBRA_U_EXPRESSION};",
            f"    float v = {pen.v_expression};",
            "#if SKIN_LUT_FLIP_V",
            "    v = 1.0 - v;",
            "#endif",
            f"    return {vec2}(u, v);",
            "}",
        ]
    lines += [
        "",
        f"#endif // {guard}",
        "",
    ]
    return "\n".join(lines)


def constants_name(lang: str) -> str:
    """The file name of the generated constants header for ``lang`` (in ``shaders/``)."""
    return f"shader_constants.{lang}"


def shader_file_names() -> list[str]:
    """Every file :func:`write_shader_files` writes into ``shaders/``, by name."""
    return [constants_name(lang) for lang in LANGUAGES] + list(SHIPPED)


def write_shader_files(out_dir: Path | str) -> list[Path]:
    """Write ``<out>/shaders/`` (generated headers + shipped shaders); returns the paths written."""
    folder = BakeFolder.open(out_dir)
    dest = folder.root / SHADERS_DIR
    dest.mkdir(exist_ok=True)
    written = []
    for lang in LANGUAGES:
        path = dest / constants_name(lang)
        with atomic_path(path) as tmp:
            Path(tmp).write_text(generate_constants(folder, lang), encoding="utf-8")
        written.append(path)
    for name in SHIPPED:
        with atomic_path(dest / name) as tmp:
            shutil.copyfile(SHADER_DIR / name, tmp)
        written.append(dest / name)
    return written
