"""``skinbake lut``: bake one pre-integrated LUT to a file, without a character folder.

    skinbake lut --profile sum_of_gaussians -o lut.exr
    skinbake lut --profile dipole:skin1 --size 512 512 --curvature-range 0.01 1 --quality high -o lut.png
    skinbake lut --kind penumbra --profile normalized_diffusion:skin1 --width-range 8 100 -o shadow.exr
    skinbake lut --config character/skinbake.toml -o lut.exr     (the character's [profile])
    skinbake lut --config character/ --profile dipole:skin2 -o lut.exr   (its [lut] settings, another profile)

The format follows the extension (``.exr``: half float unless ``--format``,
``.png``: 16-bit unless ``--format png8``); axes, ranges and encoding are
written into the file's metadata (``skinbake:*`` attributes).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from skinbake.commands import path_arg

from skinbake.errors import ParameterError, UsageError

NAME = "lut"
HELP = "bake a pre-integrated skin LUT (curvature or shadow penumbra) from a diffusion profile"
DESCRIPTION = __doc__


def add_arguments(p: argparse.ArgumentParser) -> None:
    from skinbake.lut import QUALITY_LEVELS
    from skinbake.profiles import profile_names

    p.add_argument("--profile", default=None, metavar="NAME",
                   help="MODEL or MODEL:PRESET (default sum_of_gaussians, or the --config's [profile]; "
                        "given explicitly, it wins over the config's); one of: " + ", ".join(profile_names()))
    p.add_argument("--config", type=path_arg, default=None,
                   help="take [profile] (unless --profile is given) and [lut] / [penumbra] from this skinbake.toml")
    p.add_argument("--kind", choices=("curvature", "penumbra"), default="curvature")
    p.add_argument("--size", nargs=2, type=int, metavar=("W", "H"), default=None, help="texels (default 256 256)")
    p.add_argument("--curvature-range", nargs=2, type=float, metavar=("LO", "HI"), default=None,
                   help="curvature 1/mm at v = 0 and v = 1 (default 0.01 1.0 = radii 100 to 1 mm)")
    p.add_argument("--width-range", nargs=2, type=float, metavar=("LO", "HI"), default=None,
                   help="penumbra widths in mm (default 8 100)")
    p.add_argument("--sharpening", type=float, default=None, help="penumbra sharpening (default 10)")
    p.add_argument("--scattered-ends", action="store_true",
                   help="penumbra: keep the integral's values at the shadow values 0 and 1 (the profile's tail "
                        "leaks across the penumbra: a lit texel reads < 1) instead of mapping them to exactly 0 and 1")
    p.add_argument("--quality", choices=tuple(QUALITY_LEVELS), default=None, help="quadrature level (default: default)")
    p.add_argument("--format", choices=("exr-half", "exr-float", "png16", "png8"), default=None,
                   help="file format (default from the extension: exr-half or png16)")
    p.add_argument("--delta", action="store_true",
                   help="curvature only: store the FaceWorks delta encoding clamp(2 (D - sat(N.L)) + 0.5)")
    p.add_argument("-o", "--output", type=path_arg, required=True, help="output file (.exr or .png)")


def _format_for(path: Path, fmt: str | None) -> str:
    ext = path.suffix.lower()
    if fmt is None:
        if ext == ".exr":
            return "exr-half"
        if ext == ".png":
            return "png16"
        raise UsageError(f"-o {path}: unknown extension {ext or '(none)'!r}; valid: .exr, .png")
    if (ext == ".exr") != fmt.startswith("exr"):
        want = ".exr" if fmt.startswith("exr") else ".png"
        raise UsageError(f"-o {path}: format {fmt} needs the extension {want}")
    return fmt


def run(args: argparse.Namespace) -> int:
    from skinbake.io.images import write_image
    from skinbake.lut import curvature_lut, curvature_lut_axes, encode_delta, penumbra_lut
    from skinbake.passes.lut_curvature import LutSettings, lut_data
    from skinbake.passes.lut_penumbra import PenumbraSettings, penumbra_data
    from skinbake.profiles import DEFAULT_MODEL, make_profile, parse_profile_name

    fmt = _format_for(args.output, args.format)
    profile_cfg = None
    if args.profile is not None:  # given explicitly: it wins over the config's [profile]
        try:
            profile_cfg = parse_profile_name(args.profile)
        except ParameterError as exc:
            raise UsageError(f"--profile: {exc}") from None
    lut_s, pen_s = LutSettings(), PenumbraSettings()
    if args.config is not None:
        from skinbake.pipeline.config import load_config

        cfg = load_config(args.config)
        if profile_cfg is None:
            profile_cfg = cfg.profile.model_dump(mode="json")
        lut_s = cfg.section("lut") if isinstance(cfg.section("lut"), LutSettings) else lut_s
        pen_s = cfg.section("penumbra") if isinstance(cfg.section("penumbra"), PenumbraSettings) else pen_s
    if profile_cfg is None:
        profile_cfg = parse_profile_name(DEFAULT_MODEL)
    profile = make_profile(profile_cfg)
    if args.delta and args.kind != "curvature":
        raise UsageError("--delta: the FaceWorks delta encoding applies to the curvature LUT only")
    other = {"curvature": (("--width-range", args.width_range), ("--sharpening", args.sharpening),
                           ("--scattered-ends", args.scattered_ends or None)),
             "penumbra": (("--curvature-range", args.curvature_range),)}[args.kind]
    for option, value in other:  # an option of the other kind would be silently ignored
        if value is not None:
            kind = "penumbra" if args.kind == "curvature" else "curvature"
            raise UsageError(f"{option}: applies to --kind {kind} only (this is --kind {args.kind})")
    size = tuple(args.size) if args.size else None
    if args.kind == "curvature":
        krange = tuple(args.curvature_range) if args.curvature_range else None
        upd = {k: v for k, v in {"size": size, "quality": args.quality, "curvature_range_per_mm": krange}.items()
               if v is not None}
        s = _settings(LutSettings, lut_s, upd)
        lut = curvature_lut(profile, s.size, s.curvature_range_per_mm, quality=s.quality)
        data = lut_data(s, profile_cfg, profile.model)
        if args.delta:
            nl, _ = curvature_lut_axes(s.size, s.curvature_range_per_mm)
            lut, clipped = encode_delta(lut, nl)
            data.update(encoding_formula="E = clamp(2 (D - sat(N.L)) + 0.5, 0, 1); D = sat(N.L) + (E - 0.5) / 2",
                        clipped_fraction=clipped, storage="faceworks_delta")
    else:
        wrange = tuple(args.width_range) if args.width_range else None
        upd = {k: v for k, v in {"size": size, "quality": args.quality, "sharpening": args.sharpening,
                                  "width_range_mm": wrange,
                                  "exact_ends": False if args.scattered_ends else None}.items() if v is not None}
        s = _settings(PenumbraSettings, pen_s, upd)
        lut = penumbra_lut(profile, s.size, s.width_range_mm, v_axis=s.v_axis, sharpening=s.sharpening,
                           quality=s.quality, exact_ends=s.exact_ends)
        data = penumbra_data(s, profile_cfg, profile.model)
    write_image(args.output, lut, fmt=fmt, encoding="linear",
                metadata={"output": f"lut_{args.kind}", "data": data})
    print(f"wrote {args.output} ({s.size[0]}x{s.size[1]}, {fmt}, profile {profile.model}, quality {s.quality})")
    return 0


def _settings(model, base, updates: dict):
    """``base`` with ``updates`` applied and validated (errors name the command-line option)."""
    from pydantic import ValidationError

    options = {"size": "--size", "quality": "--quality", "curvature_range_per_mm": "--curvature-range",
               "width_range_mm": "--width-range", "sharpening": "--sharpening"}
    try:
        return model.model_validate({**base.model_dump(), **updates})
    except ValidationError as exc:
        from skinbake.pipeline.config import error_message, schema_errors

        err = schema_errors(exc, model)[0]
        key = str(err["loc"][0]) if err["loc"] else "?"
        error = UsageError if key in updates else ParameterError  # an option's value, or the config's
        raise error(f"{options.get(key, key)}: {error_message(err)}") from None
