"""Checks of the input textures a config declares.

Per texture: it opens and decodes; channel count fits its role (the counts
the passes reading it take: :data:`ROLES`); resolution within limits (and a
power of two where ``output.power_of_two`` asks); not enlarged more than the
bake warns of; no NaN/Inf; values in range for the role (an irradiance map may
be HDR); declared colour encoding plausible; normal maps are unit vectors, face
outwards and follow the declared green convention (a map whose z the bake
rebuilds, two-channel or with an empty blue channel, has no stored length or
z to check); a tiling detail map tiles; a displacement map has enough bits and
is not clipped.

Statistics are taken over the texels inside the mesh's UV charts when the mesh
loaded with UVs (the background beyond the chart padding is arbitrary in real
assets), else over the whole image. Tiling detail maps are always whole.

The green-convention test uses integrability (Frankot & Chellappa 1988, "A
method for enforcing integrability in shape from shading", IEEE PAMI 10(4)):
a tangent-space normal map is the slope field (h_x, h_y) of a height h, whose
curl h_xy - h_yx vanishes. With OpenGL convention (green = +v = up the image)
``n ~ (-h_x, +h_y, 1)`` in image axes (x right, y down); reading it with the
wrong green sign flips h_y and leaves a curl of 2 h_xy. The hypothesis with
the smaller mean squared curl is the map's convention.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from skinbake.errors import SkinbakeError
from skinbake.io.images import MAX_TEXTURE_SIDE
from skinbake.normals.codec import PACKED_CHANNELS
from skinbake.passes.diffuse_blur import GREY_CHANNELS, blur_source
from skinbake.pipeline.config import is_power_of_two
from skinbake.validate.config_checks import CONFIG_NAME
from skinbake.validate.context import Validation
from skinbake.validate.findings import at_key, at_pixel

#: Largest side a texture may have (the config schema's output limit too).
MAX_SIDE = MAX_TEXTURE_SIDE  # (skinbake.io.images: the bake refuses the same)
#: Smaller sides carry no useful detail.
MIN_USEFUL_SIDE = 16
#: A unit normal decoded from 8 bits is within ~0.01 of length 1; 0.1 means it is not normalised.
UNIT_TOLERANCE = 0.1
#: Above this fraction of off-unit texels the image is not a normal map at all.
NOT_A_NORMAL_MAP_FRACTION = 0.2
#: Fraction of texels that may break a rule before it is reported (noise, padding).
TOLERATED_FRACTION = 0.01
#: Linear green reflectance above this is brighter than measured skin
#: (light skin ~0.35-0.45 in linear sRGB primaries): the file is likely sRGB-encoded.
LINEAR_SKIN_GREEN_MAX = 0.5
#: The wrong green convention must give this many times the curl energy of the right one.
GREEN_DECISION_RATIO = 2.0
#: Fraction of texels at 0 or 1 above which a displacement map is clipped.
CLIPPED_FRACTION = 0.02


@dataclass(frozen=True)
class Role:
    """What the bake takes of a texture in one role.

    channels : the channel counts the passes reading it accept, (fewest, most); most = None:
        any more (the extra channels are ignored)
    kind : color (a reflectance, [0, 1]) | light (linear light, HDR: >= 0) | normal | height | scalar
    tiling : repeated across the UV square (statistics over the whole image, not the charts)
    """

    channels: tuple[int, int | None]
    kind: str
    tiling: bool = False

    def accepts(self, nc: int) -> bool:
        lo, hi = self.channels
        return nc >= lo and (hi is None or nc <= hi)

    def expected(self) -> str:
        lo, hi = self.channels
        return f"at least {lo}" if hi is None else str(lo) if lo == hi else f"{lo} to {hi}"


#: The blurred input (albedo or irradiance): a grey one (passes.diffuse_blur.GREY_CHANNELS) is
#: repeated to RGB, of more channels the first three are RGB (diffuse_blur._input_rgb).
_BLUR_INPUT_CHANNELS = (min(GREY_CHANNELS), None)
#: A normal map: what normals.codec.unpack_normals and passes.detail_normals.read_normal_map take.
_NORMAL_CHANNELS = (min(PACKED_CHANNELS), max(PACKED_CHANNELS))
#: Maps read through their first channel, with any number of channels (displacement:
#: geometry.displacement.displace; the detail mask: passes.detail_normals; specular: preview.assets).
_FIRST_CHANNEL = (1, None)

ROLES: dict[str, Role] = {
    "albedo": Role(_BLUR_INPUT_CHANNELS, "color"),
    "irradiance": Role(_BLUR_INPUT_CHANNELS, "light"),
    "normal": Role(_NORMAL_CHANNELS, "normal"),
    "detail_normal": Role(_NORMAL_CHANNELS, "normal", tiling=True),
    "displacement": Role(_FIRST_CHANNEL, "height"),
    "specular": Role(_FIRST_CHANNEL, "scalar"),
    "detail_normal.mask": Role(_FIRST_CHANNEL, "scalar"),
}


def used_channels(role: Role, nc: int) -> int:
    """How many leading channels of an ``nc``-channel texture in ``role`` the bake reads."""
    if role.kind in ("color", "light"):
        return 1 if nc in GREY_CHANNELS else 3
    if role.kind == "normal":
        return min(nc, 3)
    return 1


def resampled_keys(config) -> set[str]:
    """The texture keys a bake resizes to ``output.resolution``, warning when it enlarges one more
    than :data:`skinbake.texture.sampling.ENLARGE_WARN` times: the blurred input (``diffuse_blur``:
    :func:`~skinbake.passes.diffuse_blur.blur_source`) and the base normal map (``detail_normals``,
    ``blurred_normals``). The tiling detail map is tiled, the mask and the displacement map are
    resized or sampled without a warning."""
    return {blur_source(config), "normal"}


def chart_mask(v: Validation, width: int, height: int) -> np.ndarray | None:
    """(H, W) bool texels inside UV charts, or None without a mesh with UVs."""
    if v.mesh is None or v.mesh.uv is None:
        return None
    if (width, height) not in v.chart_masks:
        from skinbake.texture.raster import rasterize_uv

        mask = rasterize_uv(v.mesh.corner_uv, width, height).mask
        v.chart_masks[(width, height)] = mask if mask.any() else None
    return v.chart_masks[(width, height)]


def _first_pixel(bad: np.ndarray) -> tuple[int, int, int | None]:
    idx = np.argwhere(bad)[0]
    return int(idx[1]), int(idx[0]), (int(idx[2]) if len(idx) > 2 else None)


def _reason(exc: SkinbakeError, path: Path) -> str:
    """The message of an I/O error without its leading ``<path>: `` (the finding names the file)."""
    message, prefix = str(exc), f"{path}: "
    return message[len(prefix):] if message.startswith(prefix) else message


def check_texture(v: Validation, key: str) -> None:
    from skinbake.io.images import read_image, read_info
    from skinbake.texture.sampling import enlargement_warning

    cfg = v.config
    tex_key = key.split(".")[0]
    tc = cfg.texture_config(tex_key)
    path = cfg.path(tc.mask if key.endswith(".mask") else tc.path)
    role = ROLES[key]
    declared = "linear" if key.endswith(".mask") else tc.encoding
    what = key.replace("_", " ")
    try:
        info = read_info(path)
    except SkinbakeError as exc:  # ("image file not found", "cannot open as an image (...)")
        v.add("SB-TEX-001", f"{what}: {_reason(exc, path)}", file=path)
        return
    w, h, nc = info.width, info.height, info.channels
    if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE):
        v.add("SB-TEX-003", f"{what} is {w}x{h}; each side must be 1..{MAX_SIDE}", file=path)
        return
    if min(w, h) < MIN_USEFUL_SIDE:
        v.add("SB-TEX-004", f"{what} is only {w}x{h} texels", file=path)
    if cfg.output.power_of_two and not (is_power_of_two(w) and is_power_of_two(h)):
        # (a warning: output.power_of_two constrains the outputs, and the bake resamples any input size)
        v.add("SB-TEX-005", f"{what} is {w}x{h}, not a power of two (output.power_of_two = true; the bake "
              f"resamples it to {cfg.output.size[0]}x{cfg.output.size[1]})", file=path)
    if key in resampled_keys(cfg):
        note = enlargement_warning(key, (w, h), cfg.output.size)  # the bake's own warning
        if note:
            v.add("SB-TEX-019", note, file=path)
    if not role.accepts(nc):
        v.add("SB-TEX-002", f"{what} has {nc} channel(s); expected {role.expected()}", file=path)
        return
    is_float = info.pixel_type in ("half", "float", "double")
    file_encoding = str(info.attributes.get("skinbake:encoding", ""))
    if role.kind not in ("color", "light") and declared == "srgb":
        v.add("SB-TEX-014", f"{what} holds data, not colour: declare encoding = \"linear\"",
              file=CONFIG_NAME, location=at_key(f"textures.{tex_key}.encoding"))
    try:
        # Read as stored (linear): the checks below reason about stored values.
        pixels = read_image(path, encoding="linear", what=what)
    except SkinbakeError as exc:  # (its message names ``what``: "cannot decode albedo: ...")
        v.add("SB-TEX-001", _reason(exc, path), file=path)
        return
    bad = ~np.isfinite(pixels)
    if bad.any():
        x, y, c = _first_pixel(bad)
        v.add("SB-TEX-006", f"{what} has {int(bad.any(axis=2).sum())} texel(s) with NaN or Inf",
              file=path, location=at_pixel(x, y, c), count=int(bad.any(axis=2).sum()))
        pixels = np.where(bad, 0.0, pixels)
    mask = None if role.tiling else chart_mask(v, w, h)
    region = np.ones((h, w), bool) if mask is None else mask
    values = pixels[region]
    ncolor = used_channels(role, nc)
    if len(values) and values[:, :ncolor].std(axis=0).max() < 1e-4:
        v.add("SB-TEX-016", f"{what} is constant ({np.round(values[0, :ncolor], 4).tolist()})", file=path)
    if role.kind in ("color", "light"):
        _check_color(v, path, what, pixels[..., :ncolor], values[:, :ncolor], region, declared, is_float,
                     file_encoding, info.colorspace, hdr=role.kind == "light")
    elif role.kind == "normal":
        if declared == "srgb":  # the bake decodes it as declared, then judges the vectors (SB-TEX-014 says why not)
            try:
                pixels = read_image(path, encoding="srgb", what=what)
            except SkinbakeError as exc:
                v.add("SB-TEX-001", _reason(exc, path), file=path)
                return
        _check_normal(v, path, what, pixels, region, tex_key, role.tiling)
    elif role.kind == "scalar":
        _check_range(v, path, what, pixels[..., :1], region, 0.0, 1.0)
    elif role.kind == "height":
        _check_height(v, path, what, pixels[..., 0], region, info.pixel_type)


def _check_range(v: Validation, path: Path, what: str, pixels: np.ndarray, region: np.ndarray,
                 lo: float, hi: float, tol: float = 1e-3) -> None:
    """SB-TEX-007 for texels of ``pixels`` (H, W, C) inside ``region`` beyond [lo, hi] by more than ``tol``
    (``hi`` may be inf: only a lower bound)."""
    out = ((pixels < lo - tol) | (pixels > hi + tol)) & region[..., None]
    if out.any():
        x, y, c = _first_pixel(out)
        n = int(out.any(axis=2).sum())
        bounds = f"outside [{lo}, {hi}]" if np.isfinite(hi) else f"below {lo}"
        v.add("SB-TEX-007", f"{what} has {n} texel(s) {bounds} (first: {float(pixels[y, x, c]):.4g})",
              file=path, location=at_pixel(x, y, c), count=n)


def _check_png_range(v: Validation, path: Path, what: str, pixels: np.ndarray) -> None:
    """The bake's rule for the blurred input (:func:`skinbake.passes.diffuse_blur._input_rgb`): values
    above 1 cannot be stored in a PNG colour format, and the bake refuses rather than clip."""
    from skinbake.passes.diffuse_blur import ALBEDO_TOL

    fmt = v.config.output.color_format
    plan = getattr(v, "plan", None)
    if not fmt.startswith("png") or (plan is not None and "diffuse_blur" not in plan.names):
        return
    top = float(np.nanmax(pixels)) if pixels.size else 0.0
    if top > 1.0 + ALBEDO_TOL:
        v.add("SB-TEX-021", f"{what} has values up to {top:.4g}, but output.color_format = {fmt!r} stores [0, 1]: "
              "the bake refuses (the blurred maps would be clipped); use an EXR colour format", file=path)


def _check_color(v: Validation, path: Path, what: str, pixels: np.ndarray, values: np.ndarray,
                 region: np.ndarray, declared: str, is_float: bool, file_encoding: str, colorspace: str,
                 *, hdr: bool = False) -> None:
    """Range of the decoded colour and plausibility of the declared encoding (heuristics, warnings only).

    pixels : (H, W, C) the colour channels the bake reads (1: grey, or 3); values : (N, C) those in
    the region. ``hdr``: linear light (an irradiance map), any value >= 0, and its brightness says
    nothing of its encoding; else a reflectance in [0, 1].
    """
    hi = np.inf if hdr else 1.0
    if declared == "srgb":
        if is_float or file_encoding == "linear" or colorspace.startswith("lin"):
            why = ("it is a floating-point file" if is_float
                   else f"the file says it is linear ({colorspace or file_encoding})")
            v.add("SB-TEX-008", f"{what} is declared sRGB but {why}; declare encoding = \"linear\" if so",
                  file=path)
        if is_float:  # integer files decode into [0, 1] by construction
            from skinbake.io.images import read_image

            linear = read_image(path, encoding="srgb", what=what)[..., :pixels.shape[2]]
            _check_range(v, path, what, np.where(np.isfinite(linear), linear, 0.0), region, 0.0, hi)
            if hdr:  # (the bake decodes it as declared, then refuses values above 1 for a PNG format)
                _check_png_range(v, path, what, linear)
        return
    _check_range(v, path, what, pixels, region, 0.0, hi)
    if hdr:
        _check_png_range(v, path, what, pixels)
    green = min(1, pixels.shape[2] - 1)  # (a grey map's one channel)
    if file_encoding == "srgb" or (is_float and not file_encoding and colorspace.lower().startswith("srgb")):
        # (a float file's colour space is only ever written on purpose; OpenImageIO calls any PNG sRGB)
        v.add("SB-TEX-009", f"{what} is declared linear but the file says it is sRGB-encoded"
              + ("" if file_encoding else f" (oiio:ColorSpace {colorspace})"), file=path)
    elif (not hdr and not is_float and len(values)
          and float(np.median(values[:, green])) > LINEAR_SKIN_GREEN_MAX):
        v.add("SB-TEX-009", f"{what} is declared linear but its median {'green' if green else 'grey'} "
              f"{float(np.median(values[:, green])):.2f} is brighter than skin reflectance "
              f"(<= {LINEAR_SKIN_GREEN_MAX} linear): probably sRGB-encoded", file=path)


def green_curl_energies(normal: np.ndarray, region: np.ndarray) -> tuple[float, float, float]:
    """Mean squared curl of the slope field under the OpenGL and DirectX readings.

    normal : (H, W, 3) decoded vectors in [-1, 1]; region : (H, W) bool.
    Returns (E_opengl, E_directx, mean squared slope derivative) over interior texels
    (the 3x3 neighbourhood inside ``region``). See the module docstring.
    """
    from scipy import ndimage

    interior = ndimage.binary_erosion(region, np.ones((3, 3), bool), border_value=0)
    if not interior.any():  # (a map under 3 texels a side has none; np.gradient needs 2 a side)
        return 0.0, 0.0, 0.0
    nz = np.maximum(normal[..., 2], 0.05)
    gx = -normal[..., 0] / nz  # h_x (both conventions)
    gy_gl = normal[..., 1] / nz  # h_y (y down) if green is up (OpenGL)
    a = np.gradient(gy_gl, axis=1)  # d(gy_gl)/dx
    b = np.gradient(gx, axis=0)  # d(gx)/dy
    a, b = a[interior], b[interior]
    return float(np.mean((a - b) ** 2)), float(np.mean((a + b) ** 2)), float(np.mean(a * a + b * b))


def _check_normal(v: Validation, path: Path, what: str, pixels: np.ndarray, region: np.ndarray,
                  tex_key: str, tiling: bool) -> None:
    """Unit length, outward z, green convention and (detail maps) tiling of a tangent-space normal map.

    A map whose z the bake rebuilds from x, y (two channels, or an empty blue channel:
    :func:`skinbake.normals.codec.rebuilds_z`) has unit, outward normals by construction: only its
    green convention and tiling are checked.
    """
    from skinbake.normals.codec import diagnose_normal_map, rebuilds_z, unpack_normals

    if rebuilds_z(pixels):
        unit = unpack_normals(pixels, green="opengl", reconstruct_z=True)  # as stored (green read as up)
    else:
        n = pixels[..., :3] * 2.0 - 1.0
        length = np.linalg.norm(n, axis=2)
        off = (np.abs(length - 1.0) > UNIT_TOLERANCE) & region
        total = max(int(region.sum()), 1)
        frac = off.sum() / total
        if frac > TOLERATED_FRACTION:
            x, y, _ = _first_pixel(off)
            code = "SB-TEX-010" if frac > NOT_A_NORMAL_MAP_FRACTION else "SB-TEX-011"
            v.add(code, f"{100 * frac:.1f}% of {what} texels are not unit vectors "
                  f"(|n| = {float(length[y, x]):.3f} at the first; tolerance {UNIT_TOLERANCE}); "
                  "tangent-space normal maps store n * 0.5 + 0.5",
                  file=path, location=at_pixel(x, y), count=int(off.sum()))
            if code == "SB-TEX-010":
                return
        inward = (n[..., 2] < 0) & region
        if inward.sum() / total > TOLERATED_FRACTION:
            x, y, _ = _first_pixel(inward)
            v.add("SB-TEX-012", f"{100 * inward.sum() / total:.1f}% of {what} texels point into the surface "
                  "(z < 0)", file=path, location=at_pixel(x, y), count=int(inward.sum()))
        unit = n / np.maximum(length, 1e-6)[..., None]
    declared = v.config.texture_config(tex_key).green
    diag = diagnose_normal_map(pixels, green=declared)  # the bake's own test (codec.require_normal_map)
    if diag.verdict == "not_a_normal_map":  # (a map SB-TEX-010 found has returned above)
        v.add("SB-TEX-020", f"{what}: the bake refuses it: does not look like a tangent-space normal map: "
              f"{diag.summary()}", file=path)
        return
    e_gl, e_dx, signal = green_curl_energies(unit, region)
    if signal > 1e-8:
        if declared == "opengl" and e_gl > GREEN_DECISION_RATIO * e_dx:
            looks, other = "DirectX (green down)", "directx"
        elif declared == "directx" and e_dx > GREEN_DECISION_RATIO * e_gl:
            looks, other = "OpenGL (green up)", "opengl"
        else:
            looks = None
        if looks:
            v.add("SB-TEX-013", f"{what} is declared green = \"{declared}\" but its slopes integrate only as "
                  f"{looks} (curl energy {min(e_gl, e_dx):.3g} vs {max(e_gl, e_dx):.3g}); "
                  f"set green = \"{other}\" or flip the green channel",
                  file=path)
    if tiling and min(pixels.shape[:2]) >= 2:  # (a 1-texel side has no neighbours to compare)
        img = pixels[..., :3]
        inner_x = np.abs(np.diff(img, axis=1)).mean()
        inner_y = np.abs(np.diff(img, axis=0)).mean()
        seam_x = np.abs(img[:, 0] - img[:, -1]).mean()
        seam_y = np.abs(img[0, :] - img[-1, :]).mean()
        if seam_x > 3 * inner_x + 0.02 or seam_y > 3 * inner_y + 0.02:
            v.add("SB-TEX-015", f"{what} edges do not match (edge difference {max(seam_x, seam_y):.3f} vs "
                  f"{max(inner_x, inner_y):.3f} between neighbours): it will show seams every tile", file=path)


def _check_height(v: Validation, path: Path, what: str, height: np.ndarray, region: np.ndarray,
                  pixel_type: str) -> None:
    """Bit depth and clipping of a displacement map (integer files); its midlevel against its values in ``region``."""
    if pixel_type == "uint8":
        scale = v.config.textures.displacement.scale_mm
        v.add("SB-TEX-017", f"{what} is 8-bit: steps of {abs(scale) / 255:.4f} mm; use 16-bit or float", file=path)
    vals = height[region]
    if pixel_type in ("uint8", "uint16"):
        frac = float(((vals <= 0.0) | (vals >= 1.0)).mean()) if vals.size else 0.0
        if frac > CLIPPED_FRACTION:
            v.add("SB-TEX-018", f"{100 * frac:.1f}% of {what} texels are at 0 or 1: the relief is clipped", file=path)
    if vals.size:
        from skinbake.geometry.displacement import one_sided_note

        dc = v.config.textures.displacement
        note = one_sided_note(float(vals.min()), float(vals.max()), dc.midlevel, dc.scale_mm)
        if note:
            v.add("SB-TEX-022", f"{what}: {note}", file=path)


def texture_keys(v: Validation) -> list[str]:
    keys = []
    for key in ROLES:
        base = key.split(".")[0]
        tc = v.config.texture_config(base)
        if tc is None:
            continue
        if key.endswith(".mask") and not getattr(tc, "mask", None):
            continue
        keys.append(key)
    return keys


def check_textures(v: Validation) -> None:
    for key in texture_keys(v):
        base = key.split(".")[0]
        tc = v.config.texture_config(base)
        path: Path = v.config.path(tc.mask if key.endswith(".mask") else tc.path)
        v.run(f"textures.{key}", path, check_texture, key)
