"""Image I/O through OpenImageIO, with explicit colour encodings.

Arrays in skinbake are ``(H, W, C)`` float32 in *linear* values unless their
name says ``_srgb``. Row 0 is the top of the image; UV ``v = 0`` is the bottom
row (OBJ/OpenGL convention, which trimesh also uses for glTF after loading).

Reading decodes sRGB to linear through OpenImageIO's colour management when
the caller says the file is sRGB-encoded. Writing records the encoding in the
file (``oiio:ColorSpace``) and any provenance as ``skinbake:*`` attributes.
All writes are atomic (:mod:`skinbake.io.atomic`).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from skinbake.errors import InputError, OutputError, ParameterError
from skinbake.io.atomic import atomic_path

Encoding = Literal["srgb", "linear"]
ImageFormat = Literal["exr-half", "exr-float", "png8", "png16"]

IMAGE_FORMATS: dict[str, tuple[str, str]] = {
    # format name: (file extension, OpenImageIO pixel type name)
    "exr-half": (".exr", "half"),
    "exr-float": (".exr", "float"),
    "png8": (".png", "uint8"),
    "png16": (".png", "uint16"),
}

#: OpenImageIO colour-space names for the two encodings skinbake uses.
OIIO_COLORSPACE: dict[str, str] = {"srgb": "srgb_rec709_scene", "linear": "lin_rec709"}

READABLE_SUFFIXES = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr", ".hdr", ".tga", ".bmp"}


@dataclass
class ImageInfo:
    """What a file declares about itself, read without decoding pixels."""

    path: Path
    width: int
    height: int
    channels: int
    pixel_type: str
    colorspace: str
    attributes: dict[str, Any] = field(default_factory=dict)


def _oiio():
    import OpenImageIO as oiio  # imported lazily: keeps `skinbake plan` and no-op bakes fast

    return oiio


def image_format_extension(fmt: str) -> str:
    if fmt not in IMAGE_FORMATS:
        raise ParameterError(f"unknown image format {fmt!r}; valid: {', '.join(IMAGE_FORMATS)}")
    return IMAGE_FORMATS[fmt][0]


#: The largest image side :func:`read_image` decodes (validate's SB-TEX-003 limit; the config's
#: output limit too).
MAX_TEXTURE_SIDE = 16384


def read_info(path: Path) -> ImageInfo:
    """Header of an image: size, channels, pixel type, colour space, attributes."""
    oiio = _oiio()
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: image file not found")
    with _library_stderr():
        inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise InputError(f"{path}: cannot open as an image ({_first_line(oiio.geterror()) or 'unknown format'})")
    try:
        spec = inp.spec()
        attrs = {a.name: a.value for a in spec.extra_attribs}
        display = spec.full_width > 0 and spec.full_height > 0
        return ImageInfo(
            path=path,
            width=spec.full_width if display else spec.width,  # (the size read_image returns)
            height=spec.full_height if display else spec.height,
            channels=spec.nchannels,
            pixel_type=str(spec.format),
            colorspace=str(attrs.get("oiio:ColorSpace", "")),
            attributes=attrs,
        )
    finally:
        inp.close()


def read_image(
    path: Path,
    *,
    encoding: Encoding = "linear",
    channels: tuple[int, ...] | None = None,
    what: str = "image",
) -> np.ndarray:
    """Read an image as linear float32 ``(H, W, C)``.

    Parameters
    ----------
    path : the file (PNG, JPEG, TIFF, EXR, ...; 8/16-bit or float; 1-4 channels).
    encoding : how the *file* is encoded. ``"srgb"`` values are decoded to linear
        with OpenImageIO's colour management (IEC 61966-2-1 transfer function);
        ``"linear"`` values are returned as stored (integers scaled to [0, 1]).
    channels : acceptable channel counts, e.g. ``(3, 4)``; anything else is an error.
    what : the role of the image in messages ("albedo", "normal map", ...).

    Raises :class:`InputError` naming the file for missing, empty, truncated or
    corrupt files, non-finite pixels in integer files, and wrong channel counts; and, from the
    header before any decoding, for a side over :data:`MAX_TEXTURE_SIDE` (a small PNG claiming
    40000^2 texels failed in the decoder with MemoryError).
    """
    oiio = _oiio()
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: {what} file not found")
    if path.stat().st_size == 0:
        raise InputError(f"{path}: {what} file is empty (0 bytes)")
    if encoding not in OIIO_COLORSPACE:
        raise ParameterError(f"unknown encoding {encoding!r}; valid: srgb, linear")
    # Data maps carry a fourth channel that is not necessarily alpha: never let
    # the reader premultiply it (oiio:UnassociatedAlpha keeps stored values).
    cfg = oiio.ImageSpec()
    cfg.attribute("oiio:UnassociatedAlpha", 1)
    # ImageInput, not ImageBuf: ImageBuf.read drops the reader's error state, so a JPEG cut in half
    # ("Premature end of JPEG file", a libjpeg warning) read as ok, its lower half filled grey.
    with _library_stderr():
        inp = oiio.ImageInput.open(str(path), cfg)
        if inp is None:
            raise InputError(f"{path}: cannot decode {what}: {_first_line(oiio.geterror()) or 'unknown format'}")
        try:
            spec = inp.spec()
            if spec.width > MAX_TEXTURE_SIDE or spec.height > MAX_TEXTURE_SIDE:  # (before decoding a byte)
                raise InputError(f"{path}: {what} is {spec.width}x{spec.height}; each side must be "
                                 f"1..{MAX_TEXTURE_SIDE} (validate: SB-TEX-003)")
            raw = inp.read_image(oiio.FLOAT) if spec.width > 0 and spec.height > 0 else None
            failed = raw is None or inp.has_error
            error = _first_line(inp.geterror()) if failed else ""
        finally:
            inp.close()
    if spec.width <= 0 or spec.height <= 0:
        raise InputError(f"{path}: {what} has no pixels ({spec.width}x{spec.height})")
    if failed:
        raise InputError(f"{path}: cannot decode {what}: {error or 'unknown error'}")
    if channels is not None and spec.nchannels not in channels:
        raise InputError(
            f"{path}: {what} has {spec.nchannels} channel(s); expected {' or '.join(map(str, channels))}"
        )
    # OpenImageIO hands back a new float32 array of its own: copied only if it is not one (the copy
    # was 0.05-0.5 s of a 4096^2 RGB read, the upper figure with the system allocator's page faults)
    writable = isinstance(raw, np.ndarray) and raw.flags.writeable and raw.flags.c_contiguous
    pixels = raw if writable and raw.dtype == np.float32 else np.array(raw, dtype=np.float32, copy=True)
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    if pixels.shape[:2] != (spec.height, spec.width):
        raise InputError(f"{path}: {what} decoded to an unexpected shape {pixels.shape}")
    pixels = _in_display_window(pixels, spec)
    if encoding == "srgb":
        # Alpha is never colour-encoded; convert colour channels only (grey + alpha: the grey).
        ncolor = _colour_channels(pixels.shape[2])
        color = oiio.ImageBuf(np.ascontiguousarray(pixels[..., :ncolor]))
        conv = oiio.ImageBufAlgo.colorconvert(color, OIIO_COLORSPACE["srgb"], OIIO_COLORSPACE["linear"])
        if conv.has_error:
            raise InputError(f"{path}: sRGB decode of {what} failed: {conv.geterror().strip()}")
        conv_px = np.asarray(conv.get_pixels(oiio.FLOAT), dtype=np.float32)
        pixels[..., :ncolor] = conv_px.reshape(pixels.shape[:2] + (ncolor,))
    return pixels


def _colour_channels(nc: int) -> int:
    """How many leading channels of an ``nc``-channel image are colour: grey (+ alpha) 1, else 3."""
    return 1 if nc <= 2 else 3


def _in_display_window(pixels: np.ndarray, spec) -> np.ndarray:
    """The data window's pixels placed in the image's display window (OpenEXR's ``dataWindow`` and
    ``displayWindow``): the texture covers the display window, so a data window cropped to the
    non-zero region (as compositing tools write) is padded with 0, and data outside is cut off.
    Files without a separate display window are returned as they are."""
    fx, fy, fw, fh = spec.full_x, spec.full_y, spec.full_width, spec.full_height
    x, y, h, w = spec.x, spec.y, pixels.shape[0], pixels.shape[1]
    if (fx, fy, fw, fh) == (x, y, w, h) or fw <= 0 or fh <= 0:
        return pixels
    out = np.zeros((fh, fw, pixels.shape[2]), dtype=pixels.dtype)
    x0, y0 = max(x, fx), max(y, fy)
    x1, y1 = min(x + w, fx + fw), min(y + h, fy + fh)
    if x1 > x0 and y1 > y0:
        out[y0 - fy:y1 - fy, x0 - fx:x1 - fx] = pixels[y0 - y:y1 - y, x0 - x:x1 - x]
    return out


def _first_line(text: str) -> str:
    lines = [ln.strip() for ln in (text or "").splitlines() if ln.strip()]
    return lines[0] if lines else ""


#: :func:`_library_stderr`'s state: how many readers are inside it, and the saved descriptor.
_STDERR_LOCK = threading.Lock()
_stderr_state: dict[str, Any] = {"depth": 0, "saved": None}


@contextlib.contextmanager
def _library_stderr() -> Iterator[None]:
    """Swallow what the image libraries print on file descriptor 2 inside the block: libpng's
    "libpng error: ..." lines precede OpenImageIO's own error, which the caller reports, so an error
    is one line on stderr. What a read that worked prints is dropped too (libpng's warnings about a
    file's ICC profile, say): skinbake's own checks report what matters. Blocks of several threads
    share one redirection, counted, so the last one out restores the descriptor (each swapping it on
    its own left stderr on /dev/null when two overlapped). Other writers to stderr while any block
    is open are swallowed too."""
    with _STDERR_LOCK:
        if _stderr_state["depth"] == 0:
            try:
                saved = os.dup(2)
            except OSError:  # no stderr at all
                saved = None
            if saved is not None:
                sys.stderr.flush()
                null = os.open(os.devnull, os.O_WRONLY)
                os.dup2(null, 2)
                os.close(null)
            _stderr_state["saved"] = saved
        _stderr_state["depth"] += 1
    try:
        yield
    finally:
        with _STDERR_LOCK:
            _stderr_state["depth"] -= 1
            saved = _stderr_state["saved"]
            if _stderr_state["depth"] == 0 and saved is not None:
                os.dup2(saved, 2)
                os.close(saved)
                _stderr_state["saved"] = None


#: EXR compression names of :func:`write_image` -> OpenImageIO's ``compression`` attribute. Measured
#: on a 4096^2 RGB exr-half map of the scanned head's blurred albedo, float32 in as write_image passes
#: it (Dec 25 2026, 2-core machine, two runs, best of 2-3 each): zip 0.96-1.08 s and 22.1 MB, zip-fast
#: 0.58-0.82 s and 23.2 MB (no compression 0.51-0.52 s and 100.7 MB; piz 0.80 s, 25.4 MB; zlib level
#: 9 2.9 s, 21.0 MB; one run each).
EXR_COMPRESSIONS: dict[str, str] = {"zip": "zip", "zip-fast": "zip:1"}

#: Values stored by each format (the rest are clamped by :func:`write_image`); EXR float stores all.
FORMAT_RANGE: dict[str, tuple[float, float]] = {
    "png8": (0.0, 1.0), "png16": (0.0, 1.0), "exr-half": (-65504.0, 65504.0),
}

#: Clamping by less than this (a rounding excess, such as 1 + 1e-7) is not reported by :func:`clamped`.
CLAMP_TOLERANCE = 1e-4


def clamped(data: np.ndarray, fmt: str) -> str | None:
    """What :func:`write_image` would clamp of ``data`` (linear values) in format ``fmt``, or None.

    A description naming the count of texels beyond the format's range by more than
    :data:`CLAMP_TOLERANCE` and the first one, for the caller's warning (a PNG of a map with
    values above 1 is silently wrong otherwise). Non-finite values are not counted (refused).
    """
    lo, hi = FORMAT_RANGE.get(fmt, (-np.inf, np.inf))
    arr = np.asarray(data)
    if arr.ndim == 2:
        arr = arr[..., None]
    with np.errstate(invalid="ignore"):
        out = (arr < lo - CLAMP_TOLERANCE) | (arr > hi + CLAMP_TOLERANCE)
    if arr.ndim != 3 or not out.any():
        return None
    y, x, c = np.argwhere(out)[0]
    n = int(out.any(axis=2).sum())
    return (f"{n} texel(s) outside [{lo:g}, {hi:g}], which format {fmt} stores clamped "
            f"(first: pixel (x={x}, y={y}) channel {c} = {float(arr[y, x, c]):.6g})")


def _encode_for(fmt: str, data: np.ndarray) -> np.ndarray:
    """``data`` clamped to what ``fmt`` stores (:data:`FORMAT_RANGE`; beyond half range an EXR half
    would hold Inf: the largest finite half instead)."""
    rng = FORMAT_RANGE.get(fmt)
    return data if rng is None else np.clip(data, *rng)


def write_image(
    path: Path,
    data: np.ndarray,
    *,
    fmt: str,
    encoding: Encoding = "linear",
    metadata: dict[str, Any] | None = None,
    compression: str = "zip",
) -> None:
    """Write ``data`` (linear float, ``(H, W)`` or ``(H, W, C)``) atomically.

    ``encoding="srgb"`` encodes linear values to sRGB before storing (for 8-bit
    colour previews); ``"linear"`` stores values as they are. PNG stores [0, 1]
    (values are clamped); EXR half clamps to the finite half range. Non-finite
    values are refused: no NaN or Inf ever reaches an output.
    ``metadata`` values are stored as ``skinbake:<key>`` attributes (non-string
    values as JSON). ``compression`` (EXR only, both lossless, :data:`EXR_COMPRESSIONS`): ``"zip"``
    (OpenEXR's default zlib level) or ``"zip-fast"`` (level 1).
    """
    oiio = _oiio()
    path = Path(path)
    ext, pixel_type = IMAGE_FORMATS.get(fmt, (None, None))
    if ext is None:
        raise ParameterError(f"unknown image format {fmt!r}; valid: {', '.join(IMAGE_FORMATS)}")
    if path.suffix.lower() != ext:
        raise OutputError(f"{path}: format {fmt} needs the extension {ext}")
    if compression not in EXR_COMPRESSIONS:
        raise ParameterError(f"unknown EXR compression {compression!r}; valid: {', '.join(EXR_COMPRESSIONS)}")
    arr = np.asarray(data, dtype=np.float32)
    if arr.ndim == 2:
        arr = arr[..., None]
    if arr.ndim != 3 or arr.shape[2] not in (1, 2, 3, 4) or arr.shape[0] == 0 or arr.shape[1] == 0:
        raise OutputError(f"{path}: cannot write an image of shape {arr.shape}; expected (H, W, 1-4)")
    bad = ~np.isfinite(arr)
    if bad.any():
        y, x, c = np.argwhere(bad)[0]
        raise OutputError(f"{path}: refusing to write non-finite value at pixel (x={x}, y={y}), channel {c}")
    arr = _encode_for(fmt, arr)
    h, w, nc = arr.shape
    if encoding == "srgb":
        ncolor = _colour_channels(nc)
        color = oiio.ImageBuf(np.ascontiguousarray(arr[..., :ncolor]))
        conv = oiio.ImageBufAlgo.colorconvert(color, OIIO_COLORSPACE["linear"], OIIO_COLORSPACE["srgb"])
        if conv.has_error:
            raise OutputError(f"{path}: sRGB encode failed: {conv.geterror().strip()}")
        arr = arr.copy()
        arr[..., :ncolor] = np.asarray(conv.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(h, w, ncolor)
        if fmt.startswith("png"):
            arr = np.clip(arr, 0.0, 1.0)
    spec = oiio.ImageSpec(w, h, nc, pixel_type)
    spec.attribute("oiio:ColorSpace", OIIO_COLORSPACE[encoding])
    spec.attribute("skinbake:encoding", encoding)
    spec.attribute("oiio:UnassociatedAlpha", 1)  # store channel values as given (no premultiplication)
    if fmt.startswith("exr"):
        spec.attribute("compression", EXR_COMPRESSIONS[compression])
        # No time stamp: the same pixels and metadata give the same bytes (reproducible bakes).
        spec.attribute("DateTime", "")
    for key, value in (metadata or {}).items():
        spec.attribute(f"skinbake:{key}", value if isinstance(value, str) else json.dumps(value, sort_keys=True))
    with atomic_path(path) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise OutputError(f"{path}: no image writer for {ext}")
        if not out.open(str(tmp), spec):
            raise OutputError(f"{path}: cannot open for writing: {out.geterror().strip()}")
        ok = out.write_image(np.ascontiguousarray(arr))
        out.close()
        if not ok:
            raise OutputError(f"{path}: write failed: {out.geterror().strip()}")


def read_metadata(path: Path) -> dict[str, Any]:
    """The ``skinbake:*`` attributes of an image written by :func:`write_image`."""
    info = read_info(path)
    meta: dict[str, Any] = {}
    for key, value in info.attributes.items():
        if key.startswith("skinbake:"):
            k = key.split(":", 1)[1]
            try:
                meta[k] = json.loads(value) if isinstance(value, str) and value[:1] in "[{0123456789-tfn\"" else value
            except (json.JSONDecodeError, TypeError):
                meta[k] = value
    return meta
