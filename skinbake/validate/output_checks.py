"""Checks of a bake output folder against its ``manifest.json``.

The manifest format is the runner's (:mod:`skinbake.pipeline.manifest`). The
folder is complete when every pass the current plan needs is in it with every
declared output; consistent when every listed file exists and hashes to its
recorded content hash (BLAKE2b, :func:`skinbake.io.atomic.file_hash`); up to
date when every input a pass read still hashes as recorded and the pass's
version and parameters are those of the code now; compatible when its
``skinbake_version`` has this skinbake's major version (and, before 1.0, its
minor version).

Content checks: images decode at the recorded size, hold finite values and
carry provenance metadata (output, pass, skinbake version, encoding) that
agrees with their manifest entry;
LUTs are within [0, 1] and non-decreasing along N.L (x, the axis convention
of the LUT contract); the profile's blur weights sum, per channel, to its
total reflectance (the recombined diffuse of a white albedo then equals the
profile's 2D integral: d'Eon, Luebke & Enderton 2007, "Efficient rendering of
human skin", EGSR, section 5); the seam-fixed mesh welds exactly (bit-identical
positions), with no boundary edges that a 1 micrometre weld would close.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from skinbake.errors import SkinbakeError
from skinbake.geometry.unique_rows import unique_rows
from skinbake.passes.profile import MIN_FIT_ENERGY
from skinbake.pipeline.manifest import MANIFEST_NAME, structure_problem
from skinbake.validate.context import Validation
from skinbake.validate.findings import Severity, at_key, at_output, at_pixel, at_vertex

SUPPORTED_FORMAT_VERSIONS = (1,)
#: Half floats near 1 are spaced ~5e-4 apart: LUT tolerance for range and monotonicity.
LUT_TOLERANCE = 2e-3
#: A blurred map's recorded weights and variances must match the profile's to this relative error.
WEIGHT_RTOL = 1e-3
#: The profile pass fits the *normalised* profile (each channel integrates to 1; the albedo map carries
#: the colour), so a channel's weights sum to 1 less the energy the fit misses: up to 10 % for the
#: built-in presets with the six published variances (normalized_diffusion:skin2 red 0.899, measured
#: Dec 17 2026), or a little more than 1 (NNLS: +0.3 %; +1.3 % with free variances). Beyond this
#: tolerance the weights are not a fit of that profile.
WEIGHT_SUM_TOL = 1.0 - MIN_FIT_ENERGY  # (0.2: the profile pass warns below the same bound)
#: Positions closer than this (mm) but not identical are a crack.
CRACK_WELD_MM = 1e-3
#: LUT outputs checked for range and monotonicity along x, and the data key holding their y-axis range.
#: (Encoded variants such as ``lut_curvature_delta8`` are not monotone by design and are left out.)
LUT_OUTPUTS: dict[str, str | None] = {
    "lut_curvature": "curvature_range_per_mm",
    "lut_curvature_png16": "curvature_range_per_mm",
    "lut_penumbra": None,
    "lut_penumbra_png16": None,
}


def _parse_version(text: str) -> tuple[int, ...] | None:
    try:
        return tuple(int(p) for p in str(text).split("+")[0].split(".")[:3])
    except ValueError:
        return None


def check_manifest(v: Validation) -> None:
    out = v.output_dir
    path = out / MANIFEST_NAME
    if not out.is_dir():
        v.add("SB-OUT-001", f"output folder {out} is a file, not a folder" if out.exists()
              else f"output folder {out} does not exist (not baked yet?)", file=str(out))
        return
    if not path.is_file():
        v.add("SB-OUT-001", f"no {MANIFEST_NAME} in {out}: not a skinbake output folder, or the bake never finished",
              file=path)
        return
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        v.add("SB-OUT-002", f"cannot read the manifest: {exc}", file=path)
        return
    if not isinstance(manifest, dict) or manifest.get("format") != "skinbake-manifest":
        v.add("SB-OUT-002", "not a skinbake manifest (\"format\" is not \"skinbake-manifest\")", file=path,
              location=at_key("format"))
        return
    if manifest.get("format_version") not in SUPPORTED_FORMAT_VERSIONS:
        v.add("SB-OUT-002", f"format_version {manifest.get('format_version')!r} is not supported "
              f"(this skinbake reads {', '.join(map(str, SUPPORTED_FORMAT_VERSIONS))})", file=path,
              location=at_key("format_version"))
        return
    problem = structure_problem(manifest)
    if problem is not None:
        key, what = problem
        v.add("SB-OUT-002", f"{key} {what}" if not what.startswith('"') else what, file=path,
              location=at_key(key))
        return
    v.manifest = manifest


def check_version(v: Validation) -> None:
    from skinbake import __version__

    path = v.output_dir / MANIFEST_NAME
    made = v.manifest.get("skinbake_version")
    theirs, ours = _parse_version(made), _parse_version(__version__)
    if theirs is None or ours is None or len(theirs) < 2:
        v.add("SB-OUT-003", f"skinbake_version {made!r} is not a version", file=path,
              location=at_key("skinbake_version"))
        return
    if theirs[0] != ours[0] or (ours[0] == 0 and theirs[1] != ours[1]):
        v.add("SB-OUT-003", f"baked by skinbake {made}; this is {__version__} (a different "
              f"{'major' if theirs[0] != ours[0] else 'pre-1.0 minor'} version): rebake", file=path,
              location=at_key("skinbake_version"))
    elif theirs > ours:
        v.add("SB-OUT-003", f"baked by a newer skinbake ({made} > {__version__})", file=path,
              location=at_key("skinbake_version"), severity=Severity.WARNING)
    cfg = v.config
    if cfg is not None and v.manifest.get("character") not in (None, cfg.name):
        v.add("SB-OUT-015", f"manifest is for character {v.manifest.get('character')!r}, not {cfg.name!r}",
              file=path, location=at_key("character"))


def _output_path(v: Validation, entry: dict[str, Any]) -> Path | None:
    """The entry's file, or None when its path leaves the output folder (the bake's own rule)."""
    from skinbake.pipeline.manifest import output_path

    p = output_path(v.output_dir, entry.get("path"))
    return None if p is None else p.resolve()


def check_files(v: Validation) -> None:
    """Every listed output exists, hashes as recorded, decodes and is finite."""
    from skinbake.io.atomic import file_hash

    mpath = v.output_dir / MANIFEST_NAME
    v.output_ok = {}
    for i, entry in enumerate(v.manifest["outputs"]):
        name = entry.get("name", f"outputs[{i}]")
        path = _output_path(v, entry)
        if path is None:
            v.add("SB-OUT-002", f"output {name!r} has no valid path (must be inside the output folder)",
                  file=mpath, location=at_key(f"outputs[{i}].path"))
            continue
        if not path.is_file():
            v.add("SB-OUT-004", f"output {name!r} is listed but {entry.get('path')} is missing", file=path,
                  location=at_output(name))
            continue
        if file_hash(path) != entry.get("hash"):
            v.add("SB-OUT-005", f"output {name!r} changed since the bake (hash differs from the manifest)",
                  file=path, location=at_output(name))
            continue
        v.output_ok[name] = (entry, path)
        v.run(f"outputs.content[{name}]", path, _check_content, entry, path)


def _check_content(v: Validation, entry: dict[str, Any], path: Path) -> None:
    name = entry.get("name")
    kind = entry.get("kind")
    if kind == "image":
        from skinbake.io.images import read_image, read_info

        try:
            info = read_info(path)
            pixels = read_image(path, encoding="linear", what=f"output {name}")
        except SkinbakeError as exc:
            v.add("SB-OUT-010", f"output {name!r} does not decode: {str(exc).split(': ', 1)[-1]}", file=path,
                  location=at_output(name))
            return
        want = (entry.get("width"), entry.get("height"), entry.get("channels"))
        got = (info.width, info.height, info.channels)
        if all(x is not None for x in want) and tuple(want) != got:
            v.add("SB-OUT-010", f"output {name!r} is {got[0]}x{got[1]}x{got[2]}, the manifest says "
                  f"{want[0]}x{want[1]}x{want[2]}", file=path, location=at_output(name))
        bad = ~np.isfinite(pixels)
        if bad.any():
            y, x, c = np.argwhere(bad)[0]
            v.add("SB-OUT-011", f"output {name!r} has {int(bad.any(axis=2).sum())} non-finite texel(s)", file=path,
                  location=at_pixel(x, y, c), count=int(bad.any(axis=2).sum()))
        elif str(entry.get("units", "")).startswith(PACKED_NORMAL_UNITS) and pixels.shape[2] >= 3:
            _check_unit_normals(v, name, pixels, path)
        _check_provenance(v, entry, path)
    elif kind == "array":
        try:
            arr = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as exc:  # (an empty file: EOFError)
            v.add("SB-OUT-010", f"output {name!r} is not a readable .npy: {exc or type(exc).__name__}", file=path,
                  location=at_output(name))
            return
        if arr.dtype.kind in "fc" and not np.isfinite(arr).all():
            v.add("SB-OUT-011", f"output {name!r} has {int((~np.isfinite(arr)).sum())} non-finite value(s)",
                  file=path, location=at_output(name), count=int((~np.isfinite(arr)).sum()))
        per = (entry.get("data") or {}).get("per")
        mesh = v.mesh
        if (str(per).startswith("source vertex") or name.endswith("_vertex")) and mesh is not None \
                and mesh.uv is not None:
            if arr.shape != (len(mesh.positions_mm),):
                v.add("SB-OUT-017", f"output {name!r} has shape {arr.shape}; the mesh as loaded has "
                      f"{len(mesh.positions_mm)} vertices (one value per source vertex: shape "
                      f"({len(mesh.positions_mm)},))", file=path, location=at_output(name))
    elif kind == "json":
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            v.add("SB-OUT-010", f"output {name!r} is not valid JSON: {exc}", file=path, location=at_output(name))
            return
        if not isinstance(doc, dict):
            v.add("SB-OUT-010", f"output {name!r} holds a JSON {type(doc).__name__}; skinbake writes an object",
                  file=path, location=at_output(name))
        elif name == "profile" and not {"weights_rgb", "variances_mm2"} <= set(doc):
            v.add("SB-OUT-010", f"output {name!r} lacks {sorted({'weights_rgb', 'variances_mm2'} - set(doc))}",
                  file=path, location=at_output(name))


#: The ``units`` of a packed normal map output (detail and blurred normals).
PACKED_NORMAL_UNITS = "packed tangent-space normal"

#: A decoded output normal's length must be within this of 1 (float16 storage: 5e-4; 8-bit: 0.0065).
NORMAL_LENGTH_TOL = 0.02


def _check_unit_normals(v: Validation, name: str, pixels: np.ndarray, path: Path) -> None:
    """Every texel of a packed normal map (``n / 2 + 1/2``) decodes to a unit vector."""
    length = np.linalg.norm(pixels[..., :3] * 2.0 - 1.0, axis=-1)
    bad = np.abs(length - 1.0) > NORMAL_LENGTH_TOL
    if bad.any():
        y, x = np.argwhere(bad)[0]
        v.add("SB-OUT-010", f"output {name!r} has {int(bad.sum())} texel(s) that do not decode to a unit normal "
              f"(first: length {length[y, x]:.4g}; expected 1 within {NORMAL_LENGTH_TOL:g})", file=path,
              location=at_pixel(x, y), count=int(bad.sum()))


def _check_provenance(v: Validation, entry: dict[str, Any], path: Path) -> None:
    """The ``skinbake:*`` attributes the runner writes into each image agree with its manifest entry."""
    from skinbake.io.images import read_metadata

    meta = read_metadata(path)
    name = entry.get("name")
    if "output" not in meta:
        v.add("SB-OUT-016", f"output {name!r} carries no skinbake provenance metadata", file=path,
              location=at_output(name), severity=Severity.WARNING)
        return
    want = {"output": name, "pass": entry.get("pass"), "skinbake_version": v.manifest.get("skinbake_version")}
    if entry.get("encoding") in ("linear", "srgb"):
        want["encoding"] = entry["encoding"]
    wrong = {k: (meta.get(k), w) for k, w in want.items() if w is not None and meta.get(k) != w}
    if wrong:
        detail = ", ".join(f"{k} = {got!r} (manifest: {w!r})" for k, (got, w) in wrong.items())
        v.add("SB-OUT-016", f"output {name!r} metadata says {detail}", file=path, location=at_output(name))


def check_freshness(v: Validation) -> None:
    """Inputs, parameters and pass versions unchanged since the bake; nothing the plan needs is missing."""
    from skinbake.io.atomic import file_hash

    mpath = v.output_dir / MANIFEST_NAME
    passes: dict[str, Any] = v.manifest["passes"]
    hashes: dict[Path, str] = {}

    def hash_of(path: Path) -> str:  # each input hashed once (several passes read it; so do the keys)
        if path not in hashes:
            hashes[path] = file_hash(path)
        return hashes[path]

    flagged: set[str] = set()  # passes already reported stale
    for pname, pentry in passes.items():
        for key, rec in (pentry.get("inputs") or {}).items():
            src = (v.root / str(rec.get("path", ""))).resolve()
            if not src.is_file():
                flagged.add(pname)
                v.add("SB-OUT-006", f"pass {pname!r} read input {key!r} ({rec.get('path')}), which no longer exists",
                      file=mpath, location=at_key(f"passes.{pname}.inputs.{key}"))
            elif hash_of(src) != rec.get("hash"):
                flagged.add(pname)
                v.add("SB-OUT-006", f"input {key!r} ({rec.get('path')}) changed since pass {pname!r} baked: rebake",
                      file=mpath, location=at_key(f"passes.{pname}.inputs.{key}"))
    cfg = v.config
    if cfg is not None and v.manifest.get("config_hash") not in (None, file_hash(cfg.file)):
        v.add("SB-OUT-007", "skinbake.toml changed since the bake", file=mpath, location=at_key("config_hash"))
    if cfg is None or v.registry is None:
        return
    from skinbake.pipeline.runner import pass_keys, to_jsonable

    for p in v.registry:
        if p.name not in passes:
            continue
        recorded = passes[p.name]
        if recorded.get("version") != p.version:
            flagged.add(p.name)
            v.add("SB-OUT-009", f"pass {p.name!r} baked by its version {recorded.get('version')}, the code is "
                  f"version {p.version}: rebake", file=mpath, location=at_key(f"passes.{p.name}.version"))
        try:
            params = to_jsonable(p.params(cfg))
        except Exception:  # noqa: BLE001 - a pass that cannot compute params is not this check's concern
            continue
        if "params" in recorded and recorded.get("params") != params:
            flagged.add(p.name)
            v.add("SB-OUT-006", f"parameters of pass {p.name!r} changed since the bake: rebake",
                  file=mpath, location=at_key(f"passes.{p.name}.params"))
    if v.plan is None:
        return
    # the cache key the next bake computes (runner.pass_keys: settings, [output], the inputs' config,
    # the passes needed) against the recorded one: a pass whose key differs is rebaked by the next
    # bake, so the folder is stale even where its parameters and inputs are not
    keys = pass_keys(cfg, v.plan, lambda path: hash_of(path.resolve()))
    for pp in v.plan.passes:
        recorded = passes.get(pp.name)
        if recorded is None or pp.name in flagged or pp.name not in keys or recorded.get("key") == keys[pp.name]:
            continue
        settings = cfg.section(pp.bake_pass.section_name)
        now = settings.model_dump(mode="json") if settings is not None else None
        stale_needs = [d for d in pp.bake_pass.needs if passes.get(d, {}).get("key") != keys.get(d)]
        if "settings" in recorded and recorded["settings"] != now:
            what = f"its settings ([{pp.bake_pass.section_name}])"
        elif stale_needs:
            what = f"a pass it needs ({', '.join(stale_needs)})"
        else:
            what = "the [output] section or the settings of an input it reads"
        v.add("SB-OUT-006", f"pass {pp.name!r} is out of date: {what} changed since the bake; the next bake "
              "rebakes it", file=mpath, location=at_key(f"passes.{pp.name}.key"))
    listed = {o.get("name") for o in v.manifest["outputs"]}
    for pp in v.plan.passes:
        if pp.name not in passes:
            v.add("SB-OUT-008", f"pass {pp.name!r} ({pp.reason}) has not been baked", file=mpath,
                  location=at_key(f"passes.{pp.name}"))
            continue
        for o in pp.bake_pass.outputs_for(cfg):
            if o.name not in listed:
                v.add("SB-OUT-008", f"output {o.name!r} of pass {pp.name!r} is not in the manifest", file=mpath,
                      location=at_output(o.name))


def check_leftovers(v: Validation) -> None:
    from skinbake.io.atomic import LOCK_NAME, TMP_PREFIX
    from skinbake.report.build import own_files

    listed = {(v.output_dir / str(o.get("path", ""))).resolve() for o in v.manifest["outputs"]}
    listed |= own_files(v.output_dir)  # report.html, report_files/, shaders/: built from the manifest
    temps, unlisted = [], []
    for p in sorted(v.output_dir.rglob("*")):
        if not p.is_file() or p.name == MANIFEST_NAME or p == v.output_dir / LOCK_NAME:  # (the bake's own files)
            continue
        if p.name.startswith(TMP_PREFIX):
            temps.append(p)
        elif p.resolve() not in listed:
            unlisted.append(p)
    if temps:
        v.add("SB-OUT-012", f"{len(temps)} temporary file(s) of an interrupted bake (the next bake removes them)",
              file=temps[0], count=len(temps))
    if unlisted:
        v.add("SB-OUT-013", f"{len(unlisted)} file(s) not listed in the manifest nor the report's own (stale files?; "
              f"first: {v.rel(unlisted[0])})", file=unlisted[0], count=len(unlisted))
    for w in v.manifest.get("warnings") or []:
        v.add("SB-OUT-014", f"pass {w.get('pass')!r}: {w.get('message')}", file=v.output_dir / MANIFEST_NAME)


# ------------------------------------------------------------------ content checks


def check_lut(v: Validation, name: str) -> None:
    from skinbake.io.images import read_image

    entry, path = v.output_ok[name]
    lut = read_image(path, encoding="linear", what=name)[..., :3]
    bad = ~np.isfinite(lut)
    if bad.any():
        y, x, c = np.argwhere(bad)[0]
        v.add("SB-LUT-001", f"{name} has {int(bad.sum())} non-finite value(s)", file=path,
              location=at_pixel(x, y, c), count=int(bad.sum()))
        lut = np.where(bad, 0.0, lut)
    out = (lut < -LUT_TOLERANCE) | (lut > 1 + LUT_TOLERANCE)
    if out.any():
        y, x, c = np.argwhere(out)[0]
        v.add("SB-LUT-002", f"{name} has {int(out.sum())} value(s) outside [0, 1] (first {float(lut[y, x, c]):.4g})",
              file=path, location=at_pixel(x, y, c), count=int(out.sum()))
    data = entry.get("data") or {}
    if data.get("monotone_x", True):
        drop = np.diff(lut, axis=1) < -LUT_TOLERANCE  # column x <-> N.L = 2 (x + 0.5) / W - 1
        if drop.any():
            y, x, c = np.argwhere(drop)[0]
            axis = "N.L" if LUT_OUTPUTS.get(name) else "its x axis"
            v.add("SB-LUT-003", f"{name} decreases along {axis} in {int(drop.any(axis=(1, 2)).sum())} row(s) "
                  f"(first: {float(lut[y, x, c]):.4g} -> {float(lut[y, x + 1, c]):.4g})", file=path,
                  location=at_pixel(x + 1, y, c), count=int(drop.any(axis=(1, 2)).sum()))
    mpath = v.output_dir / MANIFEST_NAME
    size = data.get("size")
    if size is not None and list(size) != [lut.shape[1], lut.shape[0]]:
        v.add("SB-LUT-004", f"{name} is {lut.shape[1]}x{lut.shape[0]}, its manifest data says size {list(size)}",
              file=mpath, location=at_output(name))
    if LUT_OUTPUTS.get(name) == "curvature_range_per_mm":
        rng = data.get("curvature_range_per_mm")
        if not (isinstance(rng, (list, tuple)) and len(rng) == 2 and all(isinstance(r, (int, float)) for r in rng)
                and rng[0] < rng[1]):
            v.add("SB-LUT-004", f"{name} has no valid data.curvature_range_per_mm ([lo, hi], lo < hi); got {rng!r}",
                  file=mpath, location=at_output(name))
            return
        section = v.config.section("lut") if v.config is not None else None
        want = getattr(section, "curvature_range_per_mm", None)
        if want is not None and not np.allclose(rng, want, rtol=1e-6, atol=0):
            v.add("SB-LUT-004", f"{name} was baked for curvature {list(rng)} 1/mm; the config asks for "
                  f"{list(want)}", file=mpath, location=at_output(name))
    elif not data:
        v.add("SB-LUT-004", f"{name} records no axis ranges in its manifest data", file=mpath, location=at_output(name))


def check_profile_weights(v: Validation) -> None:
    entry, path = v.output_ok["profile"]
    data = entry.get("data") or {}
    mpath = v.output_dir / MANIFEST_NAME
    try:
        weights = np.asarray(data["weights_rgb"], dtype=np.float64)
        total = np.asarray(data["total_reflectance_rgb"], dtype=np.float64)
        variances = np.asarray(data["variances_mm2"], dtype=np.float64)
    except (KeyError, TypeError, ValueError) as exc:
        v.add("SB-BLR-002", f"profile data lacks weights_rgb / total_reflectance_rgb / variances_mm2 ({exc})",
              file=mpath, location=at_output("profile"))
        return
    if (weights.ndim != 2 or weights.shape[1] != 3 or total.shape != (3,) or variances.shape != weights.shape
            or not (np.isfinite(weights).all() and np.isfinite(total).all() and np.isfinite(variances).all())):
        v.add("SB-BLR-002", f"profile weights {weights.shape}, variances {variances.shape} and total "
              f"{total.shape} must be finite (N, 3), (N, 3), (3,)", file=mpath, location=at_output("profile"))
        return
    if (weights < 0).any():
        i, c = np.argwhere(weights < 0)[0]
        v.add("SB-BLR-002", f"blur weight {i} channel {'rgb'[c]} is negative ({weights[i, c]:.4g})",
              file=mpath, location=at_output("profile"))
    if (np.diff(variances, axis=0) <= 0).any():
        v.add("SB-BLR-002", "profile variances are not strictly ascending", file=mpath, location=at_output("profile"))
    sums = weights.sum(axis=0)
    if (np.abs(sums - 1.0) > WEIGHT_SUM_TOL).any():
        v.add("SB-BLR-001", f"blur weights sum to {np.round(sums, 5).tolist()} per channel; a fit of the normalised "
              f"profile sums to 1 less the energy it misses (within {WEIGHT_SUM_TOL:g}; the albedo map, not the "
              f"weights, carries the profile's total reflectance {np.round(total, 5).tolist()})",
              file=mpath, location=at_output("profile"))
    from skinbake.shading.texture_space import normalized_weights

    shader_weights = normalized_weights(weights)  # what diffuse_blur records and the shader uses
    for blur in v.manifest["outputs"]:
        name = str(blur.get("name", ""))
        if not name.startswith("diffuse_blur_"):
            continue
        bdata = blur.get("data") or {}
        if name.startswith("diffuse_blur_packed_"):
            held = _check_packed_blur(v, name, blur, mpath)
            if held is None:
                continue
        else:
            held = [(int(bdata.get("index", name.rsplit("_", 1)[-1])), bdata)]
        for index, mdata in held:
            _check_blur_map(v, name, index, mdata, bdata, shader_weights, variances, mpath)


def _check_packed_blur(v: Validation, name: str, entry: dict, mpath: Path) -> list | None:
    """(map index, its data) per map a packed texture holds (:mod:`skinbake.diffusion.packing`), after
    checking its layout, channels and channel count; None (reported) where they are not skinbake's.

    The channel count is the manifest's: that the file has it is the output content check's (SB-OUT-010).
    """
    from skinbake.diffusion import packing

    data = entry.get("data") or {}
    layout = (data.get("packing") or {}).get("layout")
    if name not in packing.PACKED_NAMES or layout != packing.LAYOUT_NAME:
        v.add("SB-BLR-004", f"{name}: packing layout {layout!r}; skinbake packs {packing.LAYOUT_NAME!r} into "
              f"{', '.join(packing.PACKED_NAMES)}", file=mpath, location=at_output(name))
        return None
    k = packing.PACKED_NAMES.index(name)
    chans = packing.channel_names(k)
    if data.get("channels") != chans:
        v.add("SB-BLR-004", f"{name} records channels {data.get('channels')!r}; the layout puts {chans} there",
              file=mpath, location=at_output(name))
        return None
    nch = entry.get("channels")
    if nch is not None and nch != len(chans):
        v.add("SB-BLR-004", f"{name} has {nch} channels; the layout stores {len(chans)} ({', '.join(chans)})",
              file=mpath, location=at_output(name))
    maps = data.get("held_maps")
    held = packing.held_maps(k)
    got = [m.get("index") for m in maps] if isinstance(maps, list) and all(isinstance(m, dict) for m in maps) else None
    if got != held:
        v.add("SB-BLR-004", f"{name} records data for maps {got!r}; it holds maps {held}", file=mpath,
              location=at_output(name))
        return None
    return [(int(m["index"]), m) for m in maps]


def _check_blur_map(v: Validation, name: str, index: int, mdata: dict, bdata: dict, weights, variances,
                    mpath: Path) -> None:
    """Blurred map ``index`` (1-based; stored in output ``name``): its recorded weight and variance
    (``mdata``) and the weights table (``bdata``) against the profile's."""
    k = index - 1
    if not 0 <= k < len(weights):
        v.add("SB-BLR-003", f"{name} is blur {k + 1}; the profile has {len(weights)} Gaussians",
              file=mpath, location=at_output(name))
        return
    checks = (("weight", mdata.get("weight_rgb", mdata.get("weights_rgb")), weights[k]),
              ("variance", mdata.get("variance_mm2_rgb"), variances[k]),
              ("weights table", bdata.get("weights_rgb_all"), weights))
    label = name if mdata is bdata else f"{name} (map {index})"
    for what, recorded, want in checks:
        if recorded is None:
            continue
        got = np.asarray(recorded, dtype=np.float64)
        if got.shape != want.shape or not np.allclose(got, want, rtol=WEIGHT_RTOL, atol=1e-6):
            v.add("SB-BLR-003", f"{label} records {what} {np.round(got, 6).tolist()}, the profile's is "
                  f"{np.round(want, 6).tolist()}", file=mpath, location=at_output(name))


def check_seam_mesh(v: Validation, name: str) -> None:
    from skinbake.io.meshes import load_mesh

    entry, path = v.output_ok[name]
    mm_per_unit = v.config.mesh.mm_per_unit if v.config is not None else 1.0
    try:
        mesh = load_mesh(path, mm_per_unit, unwrap=False)
    except SkinbakeError as exc:
        v.add("SB-SEAM-002", f"{name}: {str(exc).split(': ', 1)[-1]}", file=path, location=at_output(name))
        return
    verification = (entry.get("data") or {}).get("verification") or {}
    if verification.get("ok") is False:
        v.add("SB-SEAM-001", f"{name}: the bake's own verification failed: {verification}", file=path,
              location=at_output(name))
    from skinbake.geometry.crack_check import boundary_edges, exact_weld_faces

    exact = boundary_edges(exact_weld_faces(mesh.positions_mm, mesh.faces))
    loose_weld = mesh.weld(CRACK_WELD_MM)
    loose = boundary_edges(loose_weld.faces)
    if len(exact) > len(loose):
        # vertices on exact-weld boundaries that the loose weld merges with another copy
        bverts = np.unique(exact.reshape(-1))
        exact_ids = unique_rows(mesh.positions_mm, return_inverse=True)[1]
        first = int(np.flatnonzero(np.isin(exact_ids, bverts))[0]) if len(bverts) else 0
        v.add("SB-SEAM-001", f"{name}: {len(exact) - len(loose)} boundary edge(s) are cracks: their vertices lie "
              f"within {CRACK_WELD_MM:g} mm of another copy without being identical", file=path,
              location=at_vertex(first), count=len(exact) - len(loose))
    expected = verification.get("boundary_edges_expected")
    if isinstance(expected, int) and len(exact) != expected:
        v.add("SB-SEAM-001", f"{name}: {len(exact)} boundary edges, the bake verified {expected}", file=path,
              location=at_output(name))


def check_outputs(v: Validation) -> None:
    v.manifest = None
    v.run("outputs.manifest", v.output_dir / MANIFEST_NAME, check_manifest)
    if v.manifest is None:
        return
    mpath = v.output_dir / MANIFEST_NAME
    v.run("outputs.version", mpath, check_version)
    v.run("outputs.files", mpath, check_files)
    v.run("outputs.freshness", mpath, check_freshness)
    v.run("outputs.leftovers", v.output_dir, check_leftovers)
    for name in sorted(v.output_ok):
        entry, path = v.output_ok[name]
        if name in LUT_OUTPUTS and entry.get("kind") == "image":
            v.run(f"outputs.lut[{name}]", path, check_lut, name)
        elif name in ("mesh_obj", "mesh_glb"):
            v.run(f"outputs.seams[{name}]", path, check_seam_mesh, name)
    if "profile" in v.output_ok:
        v.run("outputs.blur_weights", v.output_dir / MANIFEST_NAME, check_profile_weights)
