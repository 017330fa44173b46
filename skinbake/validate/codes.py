"""The stable finding codes of ``skinbake validate``.

A code never changes meaning once published; a retired check keeps its code
reserved. ``SB-<TOPIC>-<NNN>``: CFG config, TEX input textures, MSH mesh and
UVs, OUT bake output folder, LUT lookup tables, BLR blur weights, SEAM the
seam-fixed mesh, VAL the validator itself. The severity here is the default;
a check may lower it only where its message says why.
"""

from __future__ import annotations

from dataclasses import dataclass

from skinbake.validate.findings import Severity

E, W, I = Severity.ERROR, Severity.WARNING, Severity.INFO


@dataclass(frozen=True)
class Code:
    code: str
    severity: Severity
    title: str


_TABLE: tuple[tuple[str, Severity, str], ...] = (
    # config (skinbake.toml)
    ("SB-CFG-001", E, "config file skinbake.toml not found"),
    ("SB-CFG-002", E, "config is not valid TOML / UTF-8"),
    ("SB-CFG-003", E, "unknown config key"),
    ("SB-CFG-004", E, "required config value missing"),
    ("SB-CFG-005", E, "config value has the wrong type or is out of range"),
    ("SB-CFG-006", E, "path is absolute or leaves the character folder"),
    ("SB-CFG-007", E, "referenced file not found"),
    ("SB-CFG-008", E, "diffusion profile parameters invalid"),
    ("SB-CFG-009", E, "output resolution is not a power of two but output.power_of_two requires it"),
    ("SB-CFG-010", E, "an effect requested explicitly cannot be baked (missing input or pass)"),
    ("SB-CFG-011", I, "an effect implied by the scene is skipped"),
    ("SB-CFG-012", W, "the scene calls for no effect: a bake produces nothing"),
    ("SB-CFG-013", E, "light direction has zero length"),
    ("SB-CFG-014", W, "displacement scale is zero or implausible"),
    ("SB-CFG-015", I, "plan summary"),
    ("SB-CFG-016", W, "detail normal tiling so high that a repeat spans under 2 output texels (the detail averages out)"),
    ("SB-CFG-017", W, "the bake's estimated peak memory exceeds what this machine has available (the bake refuses)"),
    # input textures
    ("SB-TEX-001", E, "texture cannot be opened or decoded (missing, empty, truncated, corrupt)"),
    ("SB-TEX-002", E, "texture has the wrong number of channels for its role"),
    ("SB-TEX-003", E, "texture resolution outside the limits (1..16384 per side)"),
    ("SB-TEX-004", W, "texture is very small (under 16 texels a side)"),
    ("SB-TEX-005", W, "input texture is not a power of two under output.power_of_two (the bake resamples it)"),
    ("SB-TEX-006", E, "texture has NaN or Inf pixels"),
    ("SB-TEX-007", E, "texture values outside the valid range for its role"),
    ("SB-TEX-008", W, "colour texture declared sRGB looks linear"),
    ("SB-TEX-009", W, "colour texture declared linear looks sRGB-encoded"),
    ("SB-TEX-010", E, "normal map is not made of unit vectors (not a normal map, or wrong encoding)"),
    ("SB-TEX-011", W, "normal map has texels that are not unit length"),
    ("SB-TEX-012", W, "tangent-space normal map has texels pointing into the surface (z < 0)"),
    ("SB-TEX-013", W, "normal map green channel looks opposite to the declared convention"),
    ("SB-TEX-014", W, "data texture (normal, displacement, specular, mask) declared sRGB"),
    ("SB-TEX-015", W, "tiling detail normal map does not tile (visible seam at its edges)"),
    ("SB-TEX-016", W, "texture is constant (a placeholder?)"),
    ("SB-TEX-017", W, "displacement map is 8-bit: visible steps"),
    ("SB-TEX-018", W, "displacement map is clipped (many texels at 0 or 1)"),
    ("SB-TEX-019", W, "texture enlarged more than 2x to the output resolution (the bake warns)"),
    ("SB-TEX-020", E, "normal map the bake refuses: it does not look like a tangent-space normal map"),
    ("SB-TEX-021", E, "blurred input with values above 1 while output.color_format is PNG (the bake refuses)"),
    ("SB-TEX-022", W, "displacement midlevel outside the map's values: every point moves the same way"),
    # mesh and UVs
    ("SB-MSH-001", E, "mesh cannot be loaded"),
    ("SB-MSH-002", W, "mesh has no UVs: an automatic (xatlas) unwrap will be used"),
    ("SB-MSH-003", E, "mesh has no UVs and mesh.unwrap_if_missing is false"),
    ("SB-MSH-004", E, "UVs outside the 0..1 tile"),
    ("SB-MSH-005", E, "flipped UV triangles (winding opposite to the rest of their chart)"),
    ("SB-MSH-006", W, "UV chart mirrored against the rest of the layout: tangent handedness flips"),
    ("SB-MSH-007", E, "zero-area UV triangles"),
    ("SB-MSH-008", E, "overlapping UV charts"),
    ("SB-MSH-009", E, "UV fold-over inside a chart (texels covered twice)"),
    ("SB-MSH-010", W, "degenerate faces (repeated vertex or zero area): the bake leaves them out"),
    ("SB-MSH-011", E, "non-manifold edges (shared by more than two faces)"),
    ("SB-MSH-012", W, "small holes: open boundaries that are not natural openings"),
    ("SB-MSH-013", W, "more open boundaries than a head's natural openings"),
    ("SB-MSH-014", W, "inconsistent face winding"),
    ("SB-MSH-015", E, "implausible head size: mesh.mm_per_unit is probably wrong"),
    ("SB-MSH-016", W, "duplicate faces"),
    ("SB-MSH-017", W, "unreferenced vertices"),
    ("SB-MSH-018", W, "faces wound inward (negative volume)"),
    ("SB-MSH-019", I, "mesh summary"),
    ("SB-MSH-020", W, "part of the mesh file is not read (point or line primitives, zero-scale instances)"),
    ("SB-MSH-021", W, "UV layout shears: U and V far from perpendicular on the surface (the blurs misshape diffusion)"),
    # bake output folder
    ("SB-OUT-001", E, "output folder or its manifest.json not found"),
    ("SB-OUT-002", E, "manifest unreadable or of an unsupported format"),
    ("SB-OUT-003", E, "output made by an incompatible skinbake version"),
    ("SB-OUT-004", E, "output listed in the manifest is missing"),
    ("SB-OUT-005", E, "output content does not match its manifest hash"),
    ("SB-OUT-006", E, "output is out of date: an input changed since the bake"),
    ("SB-OUT-007", W, "config changed since the bake"),
    ("SB-OUT-008", E, "bake incomplete: a pass or output the scene needs is missing"),
    ("SB-OUT-009", E, "output made by another version of its pass"),
    ("SB-OUT-010", E, "output does not decode or its size differs from the manifest"),
    ("SB-OUT-011", E, "output has NaN or Inf values"),
    ("SB-OUT-012", W, "temporary files left by an interrupted bake"),
    ("SB-OUT-013", I, "file in the output folder not listed in the manifest (nor one of the report's own)"),
    ("SB-OUT-014", W, "warning recorded by the bake"),
    ("SB-OUT-015", E, "manifest belongs to another character"),
    ("SB-OUT-016", E, "image provenance metadata disagrees with the manifest"),
    ("SB-OUT-017", E, "per-vertex output does not have one value per mesh vertex"),
    ("SB-LUT-001", E, "LUT has NaN or Inf values"),
    ("SB-LUT-002", E, "LUT values outside [0, 1]"),
    ("SB-LUT-003", E, "LUT not monotone in N.L"),
    ("SB-LUT-004", E, "LUT axis ranges or size missing from the manifest or different from the config/image"),
    ("SB-BLR-001", W, "blur weights of a channel do not sum to about 1 (the fit misses much of the profile)"),
    ("SB-BLR-002", E, "blur weights negative or non-finite, or variances not ascending"),
    ("SB-BLR-003", E, "blurred map's weight or variance differs from the profile's"),
    ("SB-BLR-004", E, "packed blur texture's layout or channels differ from skinbake's packing"),
    ("SB-SEAM-001", E, "seam-fixed mesh has cracks (near-coincident, unwelded boundary vertices)"),
    ("SB-SEAM-002", E, "seam-fixed mesh cannot be loaded"),
    # the validator itself
    ("SB-VAL-001", E, "a check could not run (validator failure)"),
)

CODES: dict[str, Code] = {c: Code(c, s, t) for c, s, t in _TABLE}


def code_info(code: str) -> Code:
    if code not in CODES:  # a programming error: every code must be in the table
        raise KeyError(f"unknown finding code {code!r}")
    return CODES[code]
