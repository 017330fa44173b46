"""The HTML bake report: ``<out>/report.html`` with its images in ``<out>/report_files/``.

Built only from the output folder (``manifest.json`` and the files it lists),
so ``skinbake report OUT`` can rebuild it at any time. Sections: pass timings
(when each pass was last baked: the manifest records an output's provenance, not which passes
the latest run found up to date, which the bake prints and its ``--json`` lists), warnings, every output (thumbnail, size, encoding, range,
parameters, data), the LUTs with labelled axes, the profile and its fit, the
curvature distribution against the LUT range, the normal-blend comparison,
the seam-fix verification, accuracy-versus-time tables found in the outputs'
data, the generated shaders and a preview render. A section whose outputs are
absent says so instead of failing; a figure that cannot be drawn becomes a
note in the report (the report never hides a problem, and never crashes the
bake for a cosmetic reason).
"""

from __future__ import annotations

import html
import json
import re
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from skinbake.io.atomic import atomic_path, file_hash
from skinbake.report import figures
from skinbake.report.bake_folder import MANIFEST_NAME, BakeFolder
from skinbake.shaders.generate import SHADERS_DIR

REPORT_NAME = "report.html"
FILES_DIR = "report_files"
#: ``<meta>`` of report.html naming the hash of the manifest it was built from (:func:`is_current`).
MANIFEST_META = "skinbake-manifest"
_META_RE = re.compile(r"<meta name='" + MANIFEST_META + r"' content='([0-9a-f]+)'>")
THUMB_PX = 192
#: Above this fraction of curvature values outside the LUT range, the report flags it.
CLAMP_WARN_FRACTION = 0.10
TIME_KEY = re.compile(r"(^|_)(seconds|time|time_s|wall_s|ms|ms_per_megapixel|ms_per_mpix|s)$|seconds|_ms$")
ERROR_KEY = re.compile(r"err|rms|max_abs|deviation")
NOT_ERROR_KEY = re.compile(r"texels|count|samples|valid|size")

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:24px;color:#222;background:#fafafa}
h1{margin-bottom:4px} h2{border-bottom:1px solid #ccc;padding-bottom:4px;margin-top:32px}
table{border-collapse:collapse;margin:8px 0;font-size:13px;background:#fff}
td,th{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f0f0f0} td.num{text-align:right;font-variant-numeric:tabular-nums}
.grid{display:flex;flex-wrap:wrap;gap:12px}
.card{background:#fff;border:1px solid #ddd;border-radius:6px;padding:8px;width:300px;font-size:12px}
.card img{width:192px;max-width:100%;image-rendering:pixelated;background:#333;display:block;margin:0 auto 6px}
.card .name{font-weight:600;font-size:14px}
.warn{background:#fff4e5;border-left:4px solid #f0a020;padding:6px 10px;margin:4px 0}
.note{color:#666;font-style:italic}
pre{background:#f4f4f4;padding:6px;overflow:auto;max-height:240px;font-size:11px}
img.fig{max-width:100%;background:#fff;border:1px solid #ddd}
.scroll{overflow-x:auto;max-width:100%}
.ok{color:#1a7f37;font-weight:600} .bad{color:#c62828;font-weight:600}
"""


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _fmt(x: Any) -> str:
    if x is None:  # (a JSON null: "not applicable" or "not measured", never the word None)
        return "—"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.4g}"
    if isinstance(x, (list, tuple)) and len(x) <= 6 and all(isinstance(v, (int, float)) for v in x):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    s = json.dumps(x, default=str) if isinstance(x, (list, dict, tuple)) else str(x)
    return s if len(s) <= 160 else s[:157] + "..."


def _short_json(obj: Any, max_list: int = 8) -> Any:
    """A copy with long lists shortened (for showing parameters and data)."""
    if isinstance(obj, dict):
        return {k: _short_json(v, max_list) for k, v in obj.items()}
    if isinstance(obj, list):
        if len(obj) > max_list:
            return [_short_json(v, max_list) for v in obj[:max_list]] + [f"... {len(obj) - max_list} more"]
        return [_short_json(v, max_list) for v in obj]
    return obj


def _flatten(row: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in row.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and len(v) <= 12:
            out.update(_flatten(v, key + " "))
        else:
            out[key] = v
    return out


def _table(rows: list[dict[str, Any]], columns: list[str] | None = None) -> str:
    flat = [_flatten(r) for r in rows]
    cols = columns or list(dict.fromkeys(k for r in flat for k in r))
    head = "".join(f"<th>{_e(c)}</th>" for c in cols)
    body = []
    for r in flat:
        cells = []
        for c in cols:
            v = r.get(c, "")
            cls = ' class="num"' if isinstance(v, (int, float)) and not isinstance(v, bool) else ""
            cells.append(f"<td{cls}>{_e(_fmt(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<div class='scroll'><table><tr>{head}</tr>{''.join(body)}</table></div>"


def _kv_table(d: dict[str, Any]) -> str:
    rows = "".join(f"<tr><th>{_e(k)}</th><td>{_e(_fmt(v))}</td></tr>" for k, v in _flatten(d).items())
    return f"<table>{rows}</table>"


class _Report:
    """Accumulates HTML and figure files; every figure goes through :meth:`figure`."""

    def __init__(self, folder: BakeFolder):
        self.folder = folder
        self.files = folder.root / FILES_DIR
        self.parts: list[str] = []
        self.notes: list[str] = []
        self.images: list[str] = []

    def add(self, text: str) -> None:
        self.parts.append(text)

    def img(self, rel: str, alt: str, cls: str = "fig") -> str:
        self.images.append(rel)
        return f'<img class="{cls}" src="{_e(rel)}" alt="{_e(alt)}">'

    def figure(self, name: str, draw: Callable[[Path], None], alt: str) -> str:
        """Draw ``name`` into report_files/ and return its <img>, or a note if drawing failed."""
        path = self.files / name
        try:
            draw(path)
        except Exception as exc:  # noqa: BLE001 - a figure must not break the report; the note says why
            msg = f"figure {name} could not be drawn: {type(exc).__name__}: {exc}"
            self.notes.append(msg)
            return f'<p class="note">{_e(msg)}</p>'
        return self.img(f"{FILES_DIR}/{name}", alt)


# --------------------------------------------------------------------------- outputs


def _is_colour(out: dict[str, Any]) -> bool:
    """Outputs holding linear colour (shown sRGB-encoded, as a viewer would): albedo blurs, LUTs, sRGB files."""
    name = str(out.get("name", ""))
    units = str(out.get("units", "")).lower()
    return (out.get("encoding") == "srgb" or name.startswith(("diffuse_blur", "lut_"))
            or any(w in units for w in ("reflectance", "irradiance", "shadow")))


def _display_thumbnail(arr: np.ndarray, colour: bool) -> tuple[np.ndarray, str]:
    """A displayable RGB [0, 1] thumbnail of an image (H, W, C) and how it was made.

    Values already in [0, 1] are shown as stored (sRGB-encoded when written, for ``colour``
    outputs); others are normalised to their 0.5-99.5 percentiles over the image's channels.
    Non-finite values are shown as 0. The normalised, clipped image is box-filtered to at most
    :data:`THUMB_PX` (each thumbnail texel the mean of a ``step x step`` block). One channel is
    shown grey, two with a zero blue channel. float32 throughout: the float64 version took
    1.5-1.9 s for the 19 image cards of the scanned head's 2048^2 bake, this one 0.31-0.33 s (one
    process, alternating, three rounds, Dec 25 2026).
    """
    a = np.asarray(arr, dtype=np.float32)
    if not np.isfinite(a).all():
        a = np.where(np.isfinite(a), a, np.float32(0.0))
    a = a[..., :3]
    lo, hi = float(a.min()), float(a.max())
    if lo >= -1e-6 and hi <= 1.0 + 1e-6:
        how = "sRGB-encoded for display" if colour else "stored values"
        a = np.clip(a, 0.0, 1.0)
    else:
        plo, phi = (float(x) for x in np.percentile(a, [0.5, 99.5]))
        if not phi > plo:
            plo, phi = lo, (hi if hi > lo else lo + 1.0)
        how = f"normalised {plo:.4g}..{phi:.4g} (0.5-99.5 percentile)"
        a = (a - np.float32(plo)) * np.float32(1.0 / (phi - plo))
        np.clip(a, 0.0, 1.0, out=a)
    h, w, c = a.shape
    step = max(1, int(np.ceil(max(h, w) / THUMB_PX)))
    sy, sx = (step if n >= step else 1 for n in (h, w))  # (a side shorter than the step keeps its texels:
    # 16384 x 1 gave 0 rows)
    if step > 1:  # box filter: sums along each axis in turn (a mean over both axes at once took 7x longer)
        hh, ww = (h // sy) * sy, (w // sx) * sx
        a = a[:hh, :ww].reshape(hh // sy, sy, ww // sx, sx, c).sum(axis=1).sum(axis=2) / np.float32(sy * sx)
    if c == 1:
        a = np.repeat(a, 3, axis=2)
    elif c == 2:
        a = np.concatenate([a, np.zeros(a.shape[:2] + (1,), np.float32)], axis=2)
    return a, how


def _output_card(rep: _Report, out: dict[str, Any]) -> str:
    from skinbake.io.images import write_image

    folder = rep.folder
    name = out.get("name", "?")
    path = folder.root / out.get("path", "")
    rows: dict[str, Any] = {"what": out.get("description") or None,
                            "pass": out.get("pass"), "file": out.get("path"), "kind": out.get("kind"),
                            "format": out.get("format"), "encoding": out.get("encoding"), "units": out.get("units")}
    thumb = ""
    if not path.exists():
        rep.notes.append(f"output {name}: file {out.get('path')} listed in the manifest is missing")
        rows["status"] = "MISSING"
    else:
        rows["bytes"] = path.stat().st_size
        kind = out.get("kind")
        try:
            if kind == "image":
                arr = folder.load(name)
                rows["size"] = f"{arr.shape[1]} x {arr.shape[0]} x {arr.shape[2]}"
                rows["range"] = "; ".join(f"{float(arr[..., c].min()):.4g}..{float(arr[..., c].max()):.4g}"
                                          for c in range(arr.shape[2]))
                colour = _is_colour(out)
                thumb_px, how = _display_thumbnail(arr, colour)
                rows["thumbnail"] = how
                rel = f"{FILES_DIR}/thumb_{name}.png"
                write_image(folder.root / rel, thumb_px, fmt="png8", encoding="srgb" if colour else "linear")
                thumb = rep.img(rel, f"thumbnail of {name}", cls="thumb")
            elif kind == "array":
                arr = np.asarray(folder.load(name))
                rows["size"] = f"shape {arr.shape}, {arr.dtype}"
                if arr.size and np.issubdtype(arr.dtype, np.number):
                    fin = arr[np.isfinite(arr)]
                    rows["range"] = f"{float(fin.min()):.4g}..{float(fin.max()):.4g}" if fin.size else "no finite"
                    rows["median"] = float(np.median(fin)) if fin.size else None
                    rows["non-finite"] = int(arr.size - fin.size)
            elif kind == "json":
                obj = folder.load(name)
                rows["keys"] = ", ".join(list(obj)[:12]) if isinstance(obj, dict) else type(obj).__name__
        except Exception as exc:  # noqa: BLE001 - a broken output is reported, not fatal
            rows["status"] = f"unreadable: {type(exc).__name__}: {exc}"
            rep.notes.append(f"output {name}: {rows['status']}")
    for k in ("width", "height", "channels"):
        if k in out and "size" not in rows:
            rows[k] = out[k]
    details = ""
    for label in ("params", "data"):
        if out.get(label):
            details += (f"<details><summary>{label}</summary><pre>"
                        f"{_e(json.dumps(_short_json(out[label]), indent=1, default=str))}</pre></details>")
    body = "".join(f"<tr><th>{_e(k)}</th><td>{_e(_fmt(v))}</td></tr>" for k, v in rows.items() if v is not None)
    return (f'<div class="card" id="out-{_e(name)}"><div class="name">{_e(name)}</div>{thumb}'
            f"<table>{body}</table>{details}</div>")


# --------------------------------------------------------------------------- sections


def _section_passes(rep: _Report) -> None:
    m = rep.folder.manifest
    passes = rep.folder.passes
    reasons = {p.get("pass"): p.get("reason", "") for p in m.get("plan") or []}
    rows, names, secs, cached = [], [], [], []
    for name, p in passes.items():
        status = p.get("status", "?")
        rows.append({"pass": name, "status": status, "seconds": float(p.get("seconds") or 0.0),
                     "version": p.get("version"), "outputs": len(p.get("outputs") or []),
                     "reason": reasons.get(name, ""), "key": str(p.get("key", ""))[:12]})
        names.append(name)
        secs.append(float(p.get("seconds") or 0.0))
        cached.append(status == "cached")
    rep.add("<h2 id='timings'>Passes: timings</h2>")
    rep.add(f"<p>{len(rows)} passes, {sum(secs):.3g} s in all, each as long as it took when it was last baked: "
            "a pass a later bake found up to date keeps its outputs, and its time, from then (which passes a "
            "bake reran it prints, and lists in <code>skinbake bake --json</code>).</p>")
    if rows:
        rep.add(_table(rows))
        rep.add(rep.figure("timings.png", lambda p: figures.timings_figure(p, names, secs, cached),
                           "seconds per pass"))
    skipped = [s for s in m.get("skipped") or [] if isinstance(s, dict)]
    if skipped:  # effects the scene implies that the bake could not make, with the reason (skinbake plan)
        rep.add(f"<p>{len(skipped)} effect(s) skipped:</p>")
        rep.add(_table([{"effect": s.get("effect"), "reason": s.get("reason")} for s in skipped]))


def _section_warnings(rep: _Report) -> None:
    warns = rep.folder.warnings
    rep.add(f"<h2 id='warnings'>Validation warnings ({len(warns)})</h2>")
    if not warns:
        rep.add("<p class='ok'>No warnings.</p>")
    for w in warns:
        rep.add(f"<div class='warn'><b>{_e(w.get('pass', ''))}</b>: {_e(w.get('message', w))}</div>")


def _section_outputs(rep: _Report) -> None:
    outs = rep.folder.outputs
    rep.add(f"<h2 id='outputs'>Outputs ({len(outs)})</h2><div class='grid'>")
    for out in outs:
        rep.add(_output_card(rep, out))
    rep.add("</div>")


def _section_luts(rep: _Report) -> None:
    from skinbake.preview.assets import lut_curvature_range

    folder = rep.folder
    rep.add("<h2 id='luts'>Lookup tables</h2>")
    if not (folder.has("lut_curvature") or folder.has("lut_penumbra")):
        rep.add("<p class='note'>No LUT outputs in this bake.</p>")
        return
    if folder.has("lut_curvature"):
        rng, source = lut_curvature_range(folder)
        lut = folder.load("lut_curvature")
        rep.add(f"<h3>Curvature LUT (Penner and Borshukov 2011)</h3><p>x: N.L = 2u - 1 at texel centres; "
                f"y: curvature {rng[0]:g}..{rng[1]:g} 1/mm (radius {1 / rng[1]:.3g}..{1 / max(rng[0], 1e-9):.3g}"
                f" mm), from {_e(source)}. v = 0 is the bottom row.</p>")
        rep.add(rep.figure("lut_curvature.png", lambda p: figures.lut_figure(
            p, lut, x_label="N.L", y_label="curvature (1/mm)", x_range=(-1.0, 1.0), y_range=rng,
            title="curvature LUT"), "curvature LUT with axes"))
    if folder.has("lut_penumbra"):
        data = folder.data("lut_penumbra")
        ranges = [(k, v) for k, v in data.items() if isinstance(v, (list, tuple)) and len(v) == 2
                  and all(isinstance(x, (int, float)) for x in v)]
        # the v axis may be named by the pass ("v_axis": "inverse_width" -> "inverse_width_range_per_mm")
        v_axis = str(data.get("v_axis", "width"))
        x_name, x_rng = next(((k, v) for k, v in ranges if "position" in k or "shadow" in k),
                             ("penumbra position (u)", (0.0, 1.0)))
        y_name, y_rng = next(((k, v) for k, v in ranges if k.startswith(v_axis)),
                             next(((k, v) for k, v in ranges if "width" in k), ("penumbra width (v)", (0.0, 1.0))))
        lut = folder.load("lut_penumbra")
        rep.add(f"<h3>Shadow-penumbra LUT</h3><p>axes from its manifest data: x = {_e(x_name)} "
                f"{_fmt(list(x_rng))}, y = {_e(y_name)} {_fmt(list(y_rng))}.</p>")
        rep.add(rep.figure("lut_penumbra.png", lambda p: figures.lut_figure(
            p, lut, x_label=PENUMBRA_AXIS_LABELS.get(x_name, x_name.replace("_", " ")),
            y_label=PENUMBRA_AXIS_LABELS.get(y_name, y_name.replace("_", " ")),
            x_range=tuple(x_rng), y_range=tuple(y_rng), title="penumbra LUT"), "penumbra LUT with axes"))


#: Axis labels of the penumbra LUT's figure, by the manifest key of the axis' range
#: (:func:`skinbake.passes.lut_penumbra.penumbra_data`).
PENUMBRA_AXIS_LABELS = {
    "shadow_range": "unscattered shadow value u",
    "width_range_mm": "penumbra width (mm)",
    "inverse_width_range_per_mm": "1 / penumbra width (1/mm)",
}


def _section_profile(rep: _Report) -> None:
    from skinbake.preview.assets import profile_data

    rep.add("<h2 id='profile'>Diffusion profile and its sum-of-Gaussians fit</h2>")
    prof = profile_data(rep.folder)
    if prof is None:
        rep.add("<p class='note'>No profile output in this bake.</p>")
        return
    facts = {k: prof.get(k) for k in ("model", "total_reflectance_rgb", "fit_relative_error_rgb") if k in prof}
    rep.add(_kv_table(facts))
    if "variances_mm2" in prof and "weights_rgb" in prof:
        rows = [{"i": i + 1, "variance_mm2 (r,g,b)": v, "weight (r,g,b)": w}
                for i, (v, w) in enumerate(zip(prof["variances_mm2"], prof["weights_rgb"]))]
        rep.add(_table(rows))
    if "radial_mm" in prof and "profile_rgb" in prof:
        rep.add(rep.figure("profile.png", lambda p: figures.profile_figure(
            p, prof["radial_mm"], np.asarray(prof["profile_rgb"]), np.asarray(prof["fit_rgb"]) if "fit_rgb" in prof
            else None, f"{prof.get('model', 'profile')}"), "profile radial curves with the fit"))
    else:
        rep.add("<p class='note'>The profile JSON has no radial samples (radial_mm, profile_rgb).</p>")


def _section_curvature(rep: _Report) -> None:
    from skinbake.preview.assets import curvature_lut_mapping, lut_curvature_range
    from skinbake.shading.lut_mapping import curvature_for_lut

    folder = rep.folder
    rep.add("<h2 id='curvature'>Curvature against the LUT range</h2>")
    values, what = None, ""
    if folder.has("curvature_vertex"):
        values, what = np.asarray(folder.load("curvature_vertex"), dtype=np.float64).reshape(-1), "per vertex"
    elif folder.has("curvature_map"):
        k = folder.load("curvature_map")[..., 0]
        mask = folder.load("chart_mask")[..., 0] > 0.5 if folder.has("chart_mask") else np.ones(k.shape, bool)
        if mask.shape != k.shape:
            mask = np.ones(k.shape, bool)
        values, what = k[mask].astype(np.float64), "per texel inside charts"
    if values is None:
        rep.add("<p class='note'>No curvature output in this bake.</p>")
        return
    rng, source = lut_curvature_range(folder)
    mapping = curvature_lut_mapping(folder)
    made_for = folder.data("curvature_lut_map").get("curvature_range_per_mm") if folder.has("curvature_lut_map") \
        else None
    if made_for is not None and folder.has("lut_curvature") and not np.allclose(made_for, rng, rtol=1e-9, atol=0):
        rep.add(f"<div class='warn'>curvature_lut_map was made for the LUT range {made_for[0]:g}..{made_for[1]:g} "
                f"1/mm, but lut_curvature covers {rng[0]:g}..{rng[1]:g} 1/mm (a partial rebake?): its rows point "
                "at the wrong curvatures; bake the curvature_map pass again (validate: SB-OUT-006).</div>")
    fin = values[np.isfinite(values)]
    mag = np.abs(fin)
    n = max(len(mag), 1)
    on_axis = curvature_for_lut(fin, mapping)  # what indexes the LUT: |k| or max(k, 0)
    below = float((on_axis < rng[0]).sum()) / n
    above = float((on_axis > rng[1]).sum()) / n
    facts = {"values": f"{len(values)} ({what})", "non-finite": int(len(values) - len(fin)),
             "median |k| (1/mm)": float(np.median(mag)) if len(mag) else None,
             "median radius (mm)": float(1.0 / np.median(mag)) if len(mag) and np.median(mag) > 0 else None,
             "negative (concave) fraction": float((fin < 0).sum()) / n,
             "LUT range (1/mm)": list(rng), "range source": source,
             "LUT axis": "|k| (lut_mapping magnitude)" if mapping == "magnitude" else
             "max(k, 0) (lut_mapping convex: concave reads flat)",
             "clamped below (flatter than LUT)": f"{100 * below:.2f} %",
             "clamped above (sharper than LUT)": f"{100 * above:.2f} %"}
    rep.add(_kv_table(facts))
    if below + above > CLAMP_WARN_FRACTION:
        rep.add(f"<div class='warn'>{100 * (below + above):.1f} % of the curvature values ({what}) lie outside "
                f"the LUT range {rng[0]:g}..{rng[1]:g} 1/mm and are clamped: consider widening "
                "<code>[lut] curvature_range_per_mm</code> (or check <code>mesh.mm_per_unit</code>).</div>")
    rep.add(rep.figure("curvature_hist.png", lambda p: figures.curvature_histogram(
        p, fin, rng, f"|curvature| {what}; {100 * (below + above):.2f} % outside the LUT range (clamped)"),
        "curvature histogram with the LUT range"))


def _section_normals(rep: _Report) -> None:
    folder = rep.folder
    rep.add("<h2 id='normals'>Normal blending comparison</h2>")
    if not folder.has("normal_comparison"):
        rep.add("<p class='note'>No normal_comparison output in this bake.</p>")
        return
    obj = folder.load("normal_comparison")
    if isinstance(obj, dict):
        for key in ("source", "truth", "chosen_method"):
            if key in obj:
                rep.add(f"<p><b>{_e(key)}</b>: {_e(obj[key])}</p>")
        truths = obj.get("truths")
        if isinstance(truths, dict):
            rep.add(_table([{"truth": k, **(v if isinstance(v, dict) else {"definition": v})}
                            for k, v in truths.items()]))
        rows = obj.get("methods") or obj.get("rows")
        if isinstance(rows, list) and rows and isinstance(rows[0], dict):
            rep.add(_table(rows))
        for note in obj.get("notes") or []:
            rep.add(f"<p class='note'>{_e(note)}</p>")
    if folder.has("normal_comparison_sheet"):
        rep.add(f"<p>Comparison sheet:</p>{rep.img(folder.output('normal_comparison_sheet')['path'], 'sheet')}")


def _section_seams(rep: _Report) -> None:
    folder = rep.folder
    rep.add("<h2 id='seams'>Seam fix (crack-free mesh) verification</h2>")
    found = False
    for name in ("mesh_obj", "mesh_glb"):
        data = folder.data(name)
        if not data:
            continue
        found = True
        ver = data.get("verification") if isinstance(data.get("verification"), dict) else None
        gap = (ver or data).get("seam_gap_mm", (ver or data).get("max_seam_gap_mm"))
        verdict = ("" if gap is None else
                   f" <span class='{'ok' if float(gap) == 0.0 else 'bad'}'>seam gap {float(gap):g} mm</span>")
        rep.add(f"<h3>{_e(name)} ({_e(folder.output(name).get('path'))}){verdict}</h3>")
        rep.add(_kv_table({k: v for k, v in data.items() if k != "verification"}))
        if ver:
            rep.add("<p>verification:</p>" + _kv_table(ver))
    if not found:
        rep.add("<p class='note'>No mesh_fix outputs in this bake.</p>")


def _find_tables(obj: Any, path: str, depth: int = 0) -> list[tuple[str, list[dict[str, Any]]]]:
    """Lists of dict rows (>= 2) with a time-like column, anywhere in ``obj`` (depth <= 4)."""
    found: list[tuple[str, list[dict[str, Any]]]] = []
    if depth > 4:
        return found
    if isinstance(obj, list) and len(obj) >= 2 and all(isinstance(r, dict) for r in obj):
        keys = set().union(*(r.keys() for r in obj))
        if any(TIME_KEY.search(k) for k in keys):
            found.append((path, obj))
            return found
    if isinstance(obj, dict):
        for k, v in obj.items():
            found += _find_tables(v, f"{path}.{k}" if path else str(k), depth + 1)
    return found


def _section_accuracy(rep: _Report) -> None:
    folder = rep.folder
    rep.add("<h2 id='accuracy'>Accuracy versus time</h2>")
    tables: list[tuple[str, list[dict[str, Any]]]] = []
    for out in folder.outputs:
        tables += _find_tables(out.get("data") or {}, f"{out.get('name')} data")
    for name, p in folder.passes.items():
        tables += _find_tables({k: v for k, v in p.items() if k not in ("inputs", "outputs")}, f"pass {name}")
    for name in ("normal_comparison",):
        if folder.has(name):
            obj = folder.load(name)
            tables += [(f"{name}.json {p}", t) for p, t in _find_tables(obj, "")]
    if not tables:
        rep.add("<p class='note'>No pass recorded accuracy/time tables in its manifest data "
                "(run <code>skinbake bench TOPIC</code> for the full tables).</p>")
        return
    for i, (where, rows) in enumerate(tables):
        rep.add(f"<h3>{_e(where)}</h3>")
        rep.add(_table(rows))
        flat = [_flatten(r) for r in rows]
        keys = list(dict.fromkeys(k for r in flat for k in r))
        numeric = [k for k in keys if all(isinstance(r.get(k), (int, float)) and not isinstance(r.get(k), bool)
                                          for r in flat)]
        tkey = next((k for k in numeric if TIME_KEY.search(k)), None)
        ekeys = [k for k in numeric if ERROR_KEY.search(k) and not NOT_ERROR_KEY.search(k) and k != tkey]
        means = [k for k in ekeys if "mean" in k or "rms" in k]
        ekeys = (means or ekeys)[:3]
        label = next((k for k in keys if k in ("level", "quality", "method", "name")), None)
        if tkey and ekeys:
            rep.add(rep.figure(f"accuracy_{i}.png", lambda p, flat=flat, tkey=tkey, ekeys=ekeys, label=label,
                               where=where: figures.accuracy_time_figure(p, flat, tkey, ekeys, label, where),
                               f"error against time for {where}"))


def _section_shaders(rep: _Report) -> None:
    from skinbake.shaders.generate import shader_constants, write_shader_files

    rep.add("<h2 id='shaders'>Reference shaders and generated constants</h2>")
    try:
        rep.folder.require_complete("the shader constants were not regenerated (their SKIN_HAS_* flags "
                                    "would switch those assets off)")
        written = write_shader_files(rep.folder.root)
        consts = shader_constants(rep.folder)
    except Exception as exc:  # noqa: BLE001 - reported in the page
        msg = f"shader files could not be generated: {type(exc).__name__}: {exc}"
        rep.notes.append(msg)
        rep.add(f"<p class='bad'>{_e(msg)}</p>")
        return
    links = " ".join(f'<a href="shaders/{_e(p.name)}">{_e(p.name)}</a>' for p in written)
    rep.add(f"<p>Written to <code>shaders/</code>: {links}. Constants generated from this manifest:</p>")
    rep.add(_kv_table({**consts["scalars"], **consts["defines"], **{f"source: {k}": v
                                                                  for k, v in consts["sources"].items()}}))
    packed = consts["defines"].get("SKIN_DIFFUSE_BLURS_PACKED")
    rows = [{"map": f"map {i + 1} (packed)" if packed else f"diffuse_blur_{i + 1}", "weight (r,g,b)": list(map(float, w))}
            for i, w in enumerate(consts["vectors"]["SKIN_DIFFUSE_WEIGHTS"])]
    rep.add(_table(rows))


def _section_preview(rep: _Report, render_preview: bool) -> None:
    rep.add("<h2 id='preview'>Preview</h2>")
    existing = rep.folder.root / "preview.png"
    if render_preview:
        try:
            from skinbake.commands.preview import render_to_file

            render_to_file(rep.folder, rep.files / "preview.png", size=320)  # (its kept loads: build_report)
            rep.add("<p>Left: plain Lambert. Middle: the skin model with the baked assets. Right: 4 |skin - "
                    "Lambert|, where the assets change the image. Key and back light from the config "
                    "(or the default key light); rebuild larger with <code>skinbake preview OUT</code>.</p>")
            rep.add(rep.img(f"{FILES_DIR}/preview.png", "preview render"))
            return
        except Exception as exc:  # noqa: BLE001 - shown in the report
            msg = f"preview render failed: {type(exc).__name__}: {exc}"
            rep.notes.append(msg)
            rep.add(f"<p class='bad'>{_e(msg)}</p>")
    if existing.exists():
        rep.add(rep.img("preview.png", "preview render"))
    elif not render_preview:
        rep.add("<p class='note'>Run <code>skinbake preview OUT -o OUT/preview.png</code> for a render.</p>")


def build_report(out_dir: Path | str, *, render_preview: bool = True,
                 on_note: Callable[[str], None] | None = None) -> Path:
    """Write ``<out_dir>/report.html`` (and ``report_files/``, ``shaders/``); returns the report's path.

    Raises :class:`~skinbake.errors.InputError` when the folder has no valid
    manifest; everything else that goes wrong becomes a note in the report, and each note is also
    passed to ``on_note`` (the bake command prints it as a warning: a preview that failed on a
    broken specular map was visible only inside report.html).
    """
    folder = BakeFolder.open(out_dir)
    if render_preview:  # the preview reads many of the images the output cards read first
        from skinbake.preview.assets import PREVIEW_OUTPUTS

        folder.keep_loaded(PREVIEW_OUTPUTS)
    built_from = file_hash(folder.root / MANIFEST_NAME)
    rep = _Report(folder)
    if rep.files.exists():
        shutil.rmtree(rep.files)
    rep.files.mkdir()
    m = folder.manifest
    started = time.perf_counter()
    for section in (_section_passes, _section_warnings, _section_outputs, _section_luts, _section_profile,
                    _section_curvature, _section_normals, _section_seams, _section_accuracy, _section_shaders):
        try:
            section(rep)
        except Exception as exc:  # noqa: BLE001 - one broken section must not hide the others
            msg = f"section {section.__name__[9:]} failed: {type(exc).__name__}: {exc}"
            rep.notes.append(msg)
            rep.add(f"<p class='bad'>{_e(msg)}</p>")
    _section_preview(rep, render_preview)
    toc = " | ".join(f'<a href="#{a}">{t}</a>' for a, t in (
        ("timings", "timings"), ("warnings", "warnings"), ("outputs", "outputs"), ("luts", "LUTs"),
        ("profile", "profile"), ("curvature", "curvature"), ("normals", "normals"), ("seams", "seam fix"),
        ("accuracy", "accuracy/time"), ("shaders", "shaders"), ("preview", "preview")))
    notes = "".join(f"<div class='warn'>report: {_e(n)}</div>" for n in rep.notes)
    for n in rep.notes if on_note is not None else ():
        on_note(n)
    head = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><meta name='{MANIFEST_META}' content='{built_from}'>"
            f"<title>skinbake report: {_e(m.get('character'))}"
            f"</title><style>{CSS}</style></head><body>"
            f"<h1>skinbake bake report: {_e(m.get('character', ''))}</h1>"
            f"<p>config <code>{_e(m.get('config', ''))}</code> (hash {_e(str(m.get('config_hash', ''))[:12])}); "
            f"skinbake {_e(m.get('skinbake_version', ''))}; manifest format {_e(m.get('format_version', ''))}; "
            f"report built in {time.perf_counter() - started:.2f} s.</p><p>{toc}</p>{notes}")
    page = head + "\n".join(rep.parts) + "</body></html>\n"
    path = folder.root / REPORT_NAME
    with atomic_path(path) as tmp:  # (last: a report killed before this point is not current)
        Path(tmp).write_text(page, encoding="utf-8")
    return path


def own_files(out_dir: Path | str) -> set[Path]:
    """The files of ``<out_dir>`` that the report writes and the manifest does not list: report.html,
    everything in ``report_files/`` (rebuilt whole each time) and the generated or shipped files of
    ``shaders/`` (:func:`skinbake.shaders.generate.write_shader_files`), as resolved paths. Any other
    file there (a stale shader of an older version, say) is not the report's."""
    from skinbake.shaders.generate import shader_file_names

    root = Path(out_dir)
    found = {(root / REPORT_NAME).resolve(), *((root / SHADERS_DIR / n).resolve() for n in shader_file_names())}
    files = root / FILES_DIR
    if files.is_dir():
        found.update(p.resolve() for p in files.rglob("*") if p.is_file())
    return found


def is_current(out_dir: Path | str) -> bool:
    """Whether ``<out_dir>/report.html`` (with ``report_files/`` and ``shaders/``) was built from the
    manifest now in the folder: its ``<meta>`` names the manifest's hash. A bake that bakes no pass
    still rebuilds a report that is not (one skipped with ``--no-report``, killed half-way, or from
    before a change that only rewrote the manifest: an effect dropped, a light moved)."""
    root = Path(out_dir)
    try:
        with open(root / REPORT_NAME, encoding="utf-8", errors="replace") as fh:
            head = fh.read(4096)
        manifest_hash = file_hash(root / MANIFEST_NAME)
    except OSError:
        return False
    found = _META_RE.search(head)
    return (found is not None and found.group(1) == manifest_hash and (root / FILES_DIR).is_dir()
            and (root / SHADERS_DIR).is_dir())
