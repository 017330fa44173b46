"""``skinbake compare-normals [CHARACTER_DIR] [--size N] [-o DIR]``: measure the detail-blend methods.

Prints the comparison table (mean, p99 and max angular error of every method
against the height-field truth and the rotation truth, how far a flat detail map
moves the base, ms per megapixel) and writes ``normal_comparison.json`` and
``normal_comparison_sheet.png`` into DIR. With a character folder it uses that
character's normal and detail normal maps (detail tiled and at its strength, as
the bake does); without one, synthetic height fields with analytic gradients.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from skinbake.commands import path_arg

NAME = "compare-normals"
HELP = "compare the detail normal blending methods against two ground truths (table, JSON, sheet)"

#: ``--size`` bounds (texels per side).
SIZE_PX = (8, 8192)
#: ``--crop`` bounds (texels), those of the detail_normals pass's ``sheet_crop_px``.
CROP_PX = (16, 1024)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("character", nargs="?", type=path_arg, help="character folder (default: synthetic height fields)")
    p.add_argument("--size", type=int, default=None,
                   help="texels per side (default: 512 synthetic; the config's output resolution, at most 1024)")
    p.add_argument("-o", "--output", type=path_arg, default=Path("."), help="folder for the JSON and the sheet")
    p.add_argument("--crop", type=int, default=128,
                   help=f"crop size in the sheet, {CROP_PX[0]}..{CROP_PX[1]} texels (as [normals] sheet_crop_px)")
    p.add_argument("--repeats", type=int, default=3, help="timing: best of this many runs per method (>= 1)")


def _character_maps(folder: Path, size: int | None):
    """(base, detail at strength, source, extra JSON) for a character, as the detail_normals pass prepares them."""
    from skinbake.errors import InputError
    from skinbake.io.images import read_image
    from skinbake.normals.blend import detail_at_strength
    from skinbake.normals.codec import require_normal_map, unpack_normals
    from skinbake.normals.tiling import resample_normals, tile_detail
    from skinbake.pipeline.config import load_config

    config = load_config(folder)
    maps = {}
    diagnoses = {}
    for key in ("normal", "detail_normal"):
        tc = config.texture_config(key)
        if tc is None:
            raise InputError(f"{config.file}: compare-normals needs textures.{key}, which the config does not declare")
        what = f"textures.{key} ({tc.path})"
        packed = read_image(config.path(tc.path), encoding=tc.encoding, channels=(2, 3, 4), what=what)
        diag = require_normal_map(packed, what=what, green=tc.green)
        diagnoses[key] = {"verdict": diag.verdict, "problems": list(diag.problems)}
        maps[key] = unpack_normals(packed, green=tc.green)
    w, h = config.output.size
    if size is not None:
        w = h = size
    elif max(w, h) > 1024:
        scale = 1024 / max(w, h)
        w, h = max(1, round(w * scale)), max(1, round(h * scale))
    dcfg = config.textures.detail_normal
    base = resample_normals(maps["normal"], (w, h))
    detail = detail_at_strength(tile_detail(maps["detail_normal"], dcfg.tiling, (w, h)), dcfg.strength)
    extra = {"character": config.name, "tiling": dcfg.tiling, "strength": dcfg.strength, "inputs": diagnoses}
    return base, detail, f"{config.name}'s normal maps", extra


def run(args: argparse.Namespace) -> int:
    from skinbake.errors import check_number
    from skinbake.io.atomic import atomic_path, make_folder
    from skinbake.io.images import write_image
    from skinbake.normals.compare import compare_methods, compare_synthetic, render_comparison_sheet

    # every option is checked before any work: a bad one never costs the timings, nor leaves an output
    if args.size is not None:
        check_number("--size", args.size, minimum=SIZE_PX[0], maximum=SIZE_PX[1], integer=True, unit="texels")
    check_number("--crop", args.crop, minimum=CROP_PX[0], maximum=CROP_PX[1], integer=True, unit="texels")
    check_number("--repeats", args.repeats, minimum=1, integer=True)
    # the output folder is made once the inputs are read and before the timings: a bad -o fails at once
    if args.character is None:
        out = make_folder(args.output, "output folder")
        cmp = compare_synthetic(args.size or 512, repeats=args.repeats)
        extra = {}
    else:
        base, detail, source, extra = _character_maps(args.character, args.size)
        out = make_folder(args.output, "output folder")
        cmp = compare_methods(base, detail, source=source, repeats=args.repeats)
    print(cmp.table())
    report = cmp.to_json()
    report.update(extra)
    text = json.dumps(report, indent=2, allow_nan=False) + "\n"
    sheet = render_comparison_sheet(cmp, crop_px=args.crop)
    # both outputs are computed; both are staged, and renamed into place only once both are written
    # (a failure leaves neither, and keeps the previous pair)
    json_path, sheet_path = out / "normal_comparison.json", out / "normal_comparison_sheet.png"
    with atomic_path(json_path) as json_tmp, atomic_path(sheet_path) as sheet_tmp:
        json_tmp.write_text(text, encoding="utf-8")
        write_image(sheet_tmp, sheet, fmt="png8", encoding="srgb", metadata={"source": cmp.source})
    print(f"wrote {json_path} and {sheet_path}")
    return 0
