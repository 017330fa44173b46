"""``skinbake preview OUT``: render the character with its baked assets beside plain Lambert."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

from skinbake.commands import path_arg
from typing import TYPE_CHECKING

from skinbake.errors import UsageError, check_number

if TYPE_CHECKING:
    from skinbake.report.bake_folder import BakeFolder

NAME = "preview"
HELP = "render the bake (skin shading with the baked assets) beside plain Lambert, to a PNG"

#: Key light when neither the command line nor the config gives one: upper right, in front.
DEFAULT_KEY_LIGHT = (0.55, 0.35, 0.75)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("out", type=path_arg, help="bake output folder (holds manifest.json)")
    p.add_argument("-o", "--output", type=path_arg, default=None, help="PNG to write (default OUT/preview.png)")
    p.add_argument("--light", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help="direction towards the key light, world space (default: the config's key light)")
    p.add_argument("--back-light", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help="direction towards an optional back light (shows translucency through thin parts); "
                        "default: the config's back light, if any")
    p.add_argument("--no-back-light", action="store_true",
                   help="ignore the config's back light (not with --back-light)")
    p.add_argument("--light-intensity", type=float, default=None,
                   help="key light intensity, >= 0 (default: the config's key light, intensity x color; else 1)")
    p.add_argument("--back-intensity", type=float, default=None,
                   help="back light intensity, >= 0 (default: the config's back light, intensity x color; "
                        "else 1.5)")
    p.add_argument("--camera", type=float, nargs=3, metavar=("X", "Y", "Z"), default=(0.0, 0.0, 1.0),
                   help="direction from the mesh centre towards the camera (default +Z, the glTF front)")
    p.add_argument("--target", type=float, nargs=3, metavar=("X", "Y", "Z"), default=None,
                   help="point to look at, mm in world space (default: the mesh's bounding-box centre)")
    p.add_argument("--up", type=float, nargs=3, metavar=("X", "Y", "Z"), default=(0.0, 1.0, 0.0))
    p.add_argument("--fov", type=float, default=30.0, help="vertical field of view, degrees in (0, 180)")
    p.add_argument("--zoom", type=float, default=1.0, help="> 1 moves the camera closer (> 0)")
    p.add_argument("--size", type=int, default=512, help="height (and width) of each view in pixels, 8..8192")
    p.add_argument("--exposure", type=float, default=1.0, help="multiplies the light before tone mapping, > 0")
    p.add_argument("--ambient", type=float, default=0.03, help="uniform ambient light (both views), >= 0")
    p.add_argument("--no-difference", action="store_true", help="omit the third panel, 4 |skin - Lambert|")


#: Light intensities when neither the command line nor the config gives one.
DEFAULT_INTENSITY = {"key": 1.0, "back": 1.5}


def _config_light(config_lights: list[dict], role: str) -> dict | None:
    """The config's first ``[[scene.lights]]`` entry with ``role``, or None."""
    for light in config_lights:
        if light.get("role", "key") == role:
            return light
    return None


def _light(config_lights: list[dict], role: str, direction: Sequence[float] | None,
           intensity: float | None, default_direction: Sequence[float] | None):
    """The preview's ``role`` light: each of its direction and RGB intensity from the command line if
    given, else from the config's light of that role (``direction``; ``intensity`` x ``color``, as the
    schema's defaults 1 and white fill in), else the defaults; None when there is no direction."""
    from skinbake.shading.skin_model import Light

    cfg = _config_light(config_lights, role) or {}
    if direction is None:
        direction = cfg.get("direction", default_direction if not cfg else (0.0, 0.0, 1.0))
    if direction is None:
        return None
    if intensity is not None:
        rgb = (float(intensity),) * 3
    elif cfg:
        rgb = tuple(float(cfg.get("intensity", 1.0)) * float(c) for c in cfg.get("color", (1.0, 1.0, 1.0)))
    else:
        rgb = (DEFAULT_INTENSITY[role],) * 3
    return Light(tuple(direction), rgb)


def _check_vector(option: str, value: Sequence[float] | None, *, nonzero: bool = True) -> None:
    """``value`` (3 floats or None) must be finite, and not the zero vector where it is a direction."""
    if value is None:
        return
    v = [float(x) for x in value]
    if not all(math.isfinite(x) for x in v) or (nonzero and not any(v)):
        what = "a finite, non-zero direction" if nonzero else "a finite point"
        raise UsageError(f"{option}: expected {what} X Y Z, got {' '.join(f'{x:g}' for x in v)}")


def check_options(*, size: int, light: Sequence[float] | None, back_light: Sequence[float] | None,
                  light_intensity: float | None, back_intensity: float | None, camera: Sequence[float],
                  up: Sequence[float],
                  fov: float, zoom: float, exposure: float, ambient: float, target: Sequence[float] | None) -> None:
    """Raise :class:`UsageError` naming the first option out of range, before anything is read or
    rendered (a NaN exposure used to reach the PNG writer; a zero field of view, numpy's warnings)."""
    check_number("--size", size, minimum=8, maximum=8192, integer=True, unit="pixels")
    for option, vector in (("--light", light), ("--back-light", back_light), ("--camera", camera), ("--up", up)):
        _check_vector(option, vector)
    _check_vector("--target", target, nonzero=False)
    if light_intensity is not None:
        check_number("--light-intensity", light_intensity, minimum=0.0)
    if back_intensity is not None:
        check_number("--back-intensity", back_intensity, minimum=0.0)
    check_number("--fov", fov, above=0.0, below=180.0, unit="degrees")
    check_number("--zoom", zoom, above=0.0)
    check_number("--exposure", exposure, above=0.0)
    check_number("--ambient", ambient, minimum=0.0)


def render_to_file(out_dir: Path | BakeFolder, output: Path, *, size: int = 512, light=None, back_light=None,
                   light_intensity: float | None = None, back_intensity: float | None = None,
                   camera=(0.0, 0.0, 1.0),
                   up=(0.0, 1.0, 0.0), fov: float = 30.0, zoom: float = 1.0, exposure: float = 1.0,
                   ambient: float = 0.03, target=None, use_config_back_light: bool = True,
                   difference: bool = True) -> list[str]:
    """Render and write the side-by-side PNG; returns the notes (assets used or missing).

    Light directions and intensities not given come from the character's ``[[scene.lights]]``
    (roles ``key`` and ``back``; intensity x color), else the default key light (intensity 1) and
    no back light.
    """
    from skinbake.io.images import write_image
    from skinbake.preview.assets import load_preview_assets
    from skinbake.preview.camera import frame_mesh
    from skinbake.preview.render import compose_side_by_side, render_preview
    check_options(size=size, light=light, back_light=back_light, light_intensity=light_intensity,
                  back_intensity=back_intensity, camera=camera, up=up, fov=fov, zoom=zoom, exposure=exposure,
                  ambient=ambient, target=target)
    assets = load_preview_assets(out_dir)
    lights = [_light(assets.config_lights, "key", light, light_intensity, DEFAULT_KEY_LIGHT)]
    back_lights = assets.config_lights if use_config_back_light else []
    back = _light(back_lights, "back", back_light, back_intensity, None)
    if back is not None:
        lights.append(back)
    cam = frame_mesh(assets.mesh.positions_mm, view_direction=tuple(camera), up=tuple(up), fov_y_deg=fov, zoom=zoom,
                     target_mm=None if target is None else tuple(target))
    render = render_preview(assets, lights, size=(size, size), camera=cam, ambient=ambient)
    image = compose_side_by_side(render, exposure=exposure, difference=difference)
    write_image(Path(output), image, fmt="png8", encoding="srgb")
    return render.notes


def run(args: argparse.Namespace) -> int:
    if args.no_back_light and args.back_light is not None:
        raise UsageError("--no-back-light: cannot be combined with --back-light (which adds a back light)")
    if args.no_back_light and args.back_intensity is not None:
        raise UsageError("--no-back-light: cannot be combined with --back-intensity (there is no back light "
                             "to set it for)")
    output = args.output or (args.out / "preview.png")
    if output.suffix.lower() != ".png":
        raise UsageError(f"-o {output}: the preview is written as PNG; use a .png name")
    notes = render_to_file(args.out, output, size=args.size, light=args.light, back_light=args.back_light,
                           light_intensity=args.light_intensity, back_intensity=args.back_intensity,
                           camera=args.camera, up=args.up, fov=args.fov, zoom=args.zoom,
                           exposure=args.exposure, ambient=args.ambient, target=args.target,
                           use_config_back_light=not args.no_back_light, difference=not args.no_difference)
    for n in notes:
        print(f"  {n}")
    print(f"wrote {output}")
    return 0
