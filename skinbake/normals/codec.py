"""Packing and unpacking tangent-space normal maps, and telling a normal map from a photo.

A packed normal map stores a unit vector ``n`` in ``[-1, 1]^3`` as ``N = n/2 + 1/2``
in ``[0, 1]^3`` (integers ``k`` of a ``b``-bit file as ``N = k / (2^b - 1)``).

Conventions
-----------
- Green: OpenGL/glTF maps store ``+Y`` up (green up); DirectX maps store ``-Y``
  (green down). :func:`unpack_normals` returns OpenGL vectors whatever the input
  convention; :func:`pack_normals` writes either.
- Two-channel (BC5-style) maps store only ``x, y``; ``z = sqrt(1 - x^2 - y^2)``
  is reconstructed, with ``(x, y)`` first clamped into the unit disc (a
  compressed or quantised ``(x, y)`` may lie just outside it).
- A three-channel map whose blue channel is empty everywhere (at most one
  8-bit step) is a BC5 map saved as RGB; ``reconstruct_z=None`` (auto) treats it
  as two-channel. Left as stored, it would mean ``z = -1`` everywhere, RNM's
  singularity (REFERENCE.md section 4).
- All-zero (black) texels carry no normal (they are the unpainted background of
  many maps, and would unpack to ``(-1,-1,-1)/sqrt 3``, pointing into the
  surface); they unpack to the flat normal ``(0, 0, 1)``, as do texels of zero length.
- Every unpacked normal is unit length.

Quantisation: an 8-bit channel cannot store 0 exactly (``127/255`` unpacks to
``-0.0039``), and an 8-bit unit vector has length ``1 +- 0.0065``
(REFERENCE.md section 4), so lengths are always renormalised after unpacking.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from skinbake.errors import InputError, ParameterError, check_choice

Green = Literal["opengl", "directx"]
GREEN_CONVENTIONS: tuple[str, ...] = ("opengl", "directx")

#: Lengths below this are "no normal" and become the flat normal (0, 0, 1).
ZERO_LENGTH = 1e-6
#: A blue channel at most this high everywhere is empty (one 8-bit step).
EMPTY_BLUE = 1.0 / 255.0
#: Channel counts of a packed normal map: 2 (x, y: BC5-style, z rebuilt), 3 (x, y, z) or 4 (x, y, z, ignored).
PACKED_CHANNELS: tuple[int, ...] = (2, 3, 4)


def _as_packed_float(packed: np.ndarray) -> np.ndarray:
    """``packed`` as float32 in [0, 1]: uint8 / uint16 integers are scaled by 2^b - 1."""
    arr = np.asarray(packed)
    if arr.dtype == np.uint8:
        return arr.astype(np.float32) / np.float32(255.0)
    if arr.dtype == np.uint16:
        return arr.astype(np.float32) / np.float32(65535.0)
    if not np.issubdtype(arr.dtype, np.floating):
        raise ParameterError(f"packed normal map dtype must be float, uint8 or uint16; got {arr.dtype}")
    return arr.astype(np.float32, copy=False)


def rebuilds_z(packed: np.ndarray) -> bool:
    """Whether ``z`` is rebuilt from ``x, y`` (``reconstruct_z=None``, auto): the map has two
    channels, or its blue channel is empty everywhere (at most :data:`EMPTY_BLUE`).

    packed : ``(H, W, C)``, as :func:`unpack_normals` takes it.
    """
    p = _as_packed_float(packed)
    return p.shape[-1] == 2 or bool(p[..., 2].max() <= EMPTY_BLUE)


def normalize(vectors: np.ndarray, *, fallback: tuple[float, float, float] = (0.0, 0.0, 1.0)) -> np.ndarray:
    """Unit vectors ``(..., 3)`` float32; vectors shorter than :data:`ZERO_LENGTH` become ``fallback``."""
    v = np.asarray(vectors, dtype=np.float32)
    with np.errstate(over="ignore"):
        length = np.sqrt(np.einsum("...i,...i->...", v, v, dtype=np.float32))
    huge = np.isinf(length)
    if huge.any():  # (the finite test only then: .all over a last axis of 3 took 0.25 s at 4096^2)
        huge &= np.isfinite(v).all(axis=-1)
    if huge.any():  # |v|^2 beyond float32: scale by the largest component first
        v = v.copy()
        v[huge] /= np.abs(v[huge]).max(axis=-1, keepdims=True)
        length = np.sqrt(np.einsum("...i,...i->...", v, v, dtype=np.float32))
    ok = length > ZERO_LENGTH
    out = v / np.where(ok, length, np.float32(1.0))[..., None]
    if not ok.all():
        out[~ok] = np.asarray(fallback, dtype=np.float32)
    return out


def quantize_packed(packed: np.ndarray, bits: int) -> np.ndarray:
    """Round packed values in [0, 1] to the nearest ``bits``-bit code, as a file stores them.

    Returns float32 on the grid ``k / (2^bits - 1)``.
    """
    if bits not in (8, 16):
        raise ParameterError(f"bits must be 8 or 16; got {bits!r}")
    scale = np.float32(2**bits - 1)
    p = np.clip(np.asarray(packed, dtype=np.float32), 0.0, 1.0)
    return np.round(p * scale) / scale


def unpack_normals(
    packed: np.ndarray,
    *,
    green: Green = "opengl",
    reconstruct_z: bool | None = None,
) -> np.ndarray:
    """Unit tangent-space normals ``(H, W, 3)`` float32 (OpenGL, +Y up) from a packed map.

    Parameters
    ----------
    packed : ``(H, W, C)`` with C = 2 (x, y), 3 or 4 (x, y, z[, ignored]); float in
        [0, 1] (out-of-range values are clamped) or uint8 / uint16 codes.
    green : the map's convention, ``"opengl"`` (green up) or ``"directx"`` (green down).
    reconstruct_z : ``True`` rebuilds ``z`` from ``x, y`` (BC5-style); ``False`` uses the
        stored blue; ``None`` (auto) rebuilds for two channels or an empty blue channel.
    """
    check_choice("green convention", green, GREEN_CONVENTIONS)
    p = _as_packed_float(packed)
    if p.ndim != 3 or p.shape[2] not in PACKED_CHANNELS:
        raise ParameterError(f"packed normal map must have shape (H, W, {'|'.join(map(str, PACKED_CHANNELS))}); "
                             f"got {p.shape}")
    p = np.clip(p, 0.0, 1.0)
    if reconstruct_z is None:
        reconstruct_z = rebuilds_z(p)
    if not reconstruct_z and p.shape[2] < 3:
        raise ParameterError("reconstruct_z=False needs a blue channel; the map has 2 channels")
    empty = ~np.any(p[..., :3] > 0.0, axis=-1) if p.shape[2] >= 3 else np.zeros(p.shape[:2], bool)
    xy = p[..., :2] * np.float32(2.0) - np.float32(1.0)
    if green == "directx":
        xy[..., 1] = -xy[..., 1]
    if reconstruct_z:
        r2 = np.einsum("...i,...i->...", xy, xy, dtype=np.float32)
        # Clamp (x, y) into the unit disc, then z = sqrt(1 - x^2 - y^2) >= 0.
        scale = np.where(r2 > 1.0, 1.0 / np.sqrt(np.maximum(r2, 1.0)), 1.0).astype(np.float32)
        xy *= scale[..., None]
        z = np.sqrt(np.maximum(np.float32(0.0), np.float32(1.0) - np.minimum(r2, np.float32(1.0))))
        n = np.concatenate([xy, z[..., None]], axis=-1)
    else:
        n = np.concatenate([xy, p[..., 2:3] * np.float32(2.0) - np.float32(1.0)], axis=-1)
    n[empty] = 0.0
    return normalize(n)


def pack_normals(normals: np.ndarray, *, green: Green = "opengl") -> np.ndarray:
    """Packed ``(H, W, 3)`` float32 in [0, 1] from OpenGL-convention normals ``(H, W, 3)``.

    The vectors are normalised first (zero-length ones become ``(0, 0, 1)``), so every
    stored normal is unit length before encoding.
    """
    check_choice("green convention", green, GREEN_CONVENTIONS)
    n = normalize(normals)
    if green == "directx":
        n[..., 1] = -n[..., 1]
    return np.clip(n * np.float32(0.5) + np.float32(0.5), 0.0, 1.0)


# --- is this a normal map at all? ------------------------------------------------------------

#: Verdict thresholds. A tangent-space normal map has unit-length texels (8-bit
#: quantisation and JPEG keep lengths within a few per cent) pointing mostly up.
#: A colour photo (skin: linear RGB about (0.5, 0.3, 0.2)) unpacks to short vectors
#: lying near the tangent plane.
LENGTH_TOLERANCE = 0.1  #: |length - 1| beyond this counts as off the unit sphere
ERROR_OFF_UNIT_FRACTION = 0.5  #: more than half the texels off the sphere: not a normal map
ERROR_MEAN_Z = 0.3  #: mean direction further than ~73 deg from +Z: not a tangent-space map
WARN_OFF_UNIT_FRACTION = 0.1
WARN_MEAN_Z = 0.7  #: mean direction further than ~45 deg from +Z
WARN_BELOW_HORIZON_FRACTION = 0.05


@dataclass(frozen=True)
class NormalMapDiagnosis:
    """What :func:`diagnose_normal_map` measured on the raw (unnormalised) unpacked texels.

    mean_z : z of the normalised mean vector (1 = straight up)
    off_unit_fraction : texels with ``|length - 1| > LENGTH_TOLERANCE``
    below_horizon_fraction : texels with ``z < 0``
    empty_fraction : all-zero texels (treated as flat)
    two_channel : z was (or will be) reconstructed from x, y
    verdict : ``"ok"``, ``"suspect"`` (warn) or ``"not_a_normal_map"`` (error)
    problems : human-readable reasons for the verdict
    """

    mean_z: float
    off_unit_fraction: float
    below_horizon_fraction: float
    empty_fraction: float
    two_channel: bool
    verdict: str
    problems: tuple[str, ...] = field(default_factory=tuple)

    def summary(self) -> str:
        return "; ".join(self.problems) if self.problems else "looks like a tangent-space normal map"


def diagnose_normal_map(
    packed: np.ndarray, *, green: Green = "opengl", max_texels: int = 1 << 18
) -> NormalMapDiagnosis:
    """Judge whether ``packed`` (``(H, W, C)``, as :func:`unpack_normals` takes) is a normal map.

    Looks at up to ``max_texels`` texels on a regular subsample. Lengths are only
    tested for three-channel maps (a two-channel map has no stored length).
    """
    check_choice("green convention", green, GREEN_CONVENTIONS)
    p = _as_packed_float(packed)
    if p.ndim != 3 or p.shape[2] not in PACKED_CHANNELS:
        raise ParameterError(f"packed normal map must have shape (H, W, {'|'.join(map(str, PACKED_CHANNELS))}); "
                             f"got {p.shape}")
    two_channel = rebuilds_z(p)  # on every texel, as unpack_normals decides (not on the subsample)
    step = max(1, int(np.ceil(np.sqrt(p.shape[0] * p.shape[1] / max_texels))))
    p = np.clip(p[::step, ::step], 0.0, 1.0)
    problems: list[str] = []
    if two_channel:
        n = unpack_normals(p, green=green, reconstruct_z=True).reshape(-1, 3)
        empty_fraction = 0.0
        off_unit = 0.0
        if p.shape[2] > 2:
            problems.append("blue channel is empty: treated as a two-channel (BC5-style) map, z reconstructed")
    else:
        flat = p[..., :3].reshape(-1, 3)
        empty = ~np.any(flat > 0.0, axis=-1)
        empty_fraction = float(empty.mean())
        raw = flat[~empty] * 2.0 - 1.0
        if raw.shape[0] == 0:
            return NormalMapDiagnosis(1.0, 0.0, 0.0, 1.0, False, "suspect", ("every texel is black (empty)",))
        length = np.linalg.norm(raw, axis=-1)
        off_unit = float(np.mean(np.abs(length - 1.0) > LENGTH_TOLERANCE))
        n = raw
    mean = n.mean(axis=0)
    mean_len = float(np.linalg.norm(mean))
    mean_z = float(mean[2] / mean_len) if mean_len > ZERO_LENGTH else 0.0
    below = float(np.mean(n[:, 2] < 0.0))
    verdict = "ok"
    if off_unit > ERROR_OFF_UNIT_FRACTION or mean_z < ERROR_MEAN_Z:
        verdict = "not_a_normal_map"
    elif off_unit > WARN_OFF_UNIT_FRACTION or mean_z < WARN_MEAN_Z or below > WARN_BELOW_HORIZON_FRACTION:
        verdict = "suspect"
    if off_unit > WARN_OFF_UNIT_FRACTION:
        problems.append(f"{off_unit:.0%} of texels are not unit vectors (|length - 1| > {LENGTH_TOLERANCE})")
    if mean_z < WARN_MEAN_Z:
        angle = float(np.degrees(np.arccos(np.clip(mean_z, -1.0, 1.0))))
        problems.append(f"mean direction is {angle:.0f} deg from straight up (mean z {mean_z:.2f})")
    if below > WARN_BELOW_HORIZON_FRACTION:
        problems.append(f"{below:.0%} of texels point below the surface (z < 0)")
    if empty_fraction > 0.0:
        problems.append(f"{empty_fraction:.1%} of texels are black (empty), treated as flat")
    if verdict != "ok" and not two_channel:
        problems.append("is it a colour image, or a normal map declared encoding = 'srgb' (normal maps are linear)?")
    return NormalMapDiagnosis(mean_z, off_unit, below, empty_fraction, two_channel, verdict, tuple(problems))


def require_packed_channels(packed: np.ndarray, what: str) -> None:
    """InputError naming ``what`` unless ``packed (H, W, C)`` has a normal map's channel count
    (:data:`PACKED_CHANNELS`)."""
    nc = packed.shape[2]
    if nc not in PACKED_CHANNELS:
        raise InputError(f"{what}: a normal map needs {min(PACKED_CHANNELS)}-{max(PACKED_CHANNELS)} channels; "
                         f"this image has {nc}" + (" (a height or bump map?)" if nc == 1 else ""))


def require_normal_map(packed: np.ndarray, *, what: str, green: Green = "opengl") -> NormalMapDiagnosis:
    """:func:`diagnose_normal_map`, raising :class:`InputError` naming ``what`` when the
    image is clearly not a normal map. A ``"suspect"`` verdict is returned for the caller to warn."""
    diag = diagnose_normal_map(packed, green=green)
    if diag.verdict == "not_a_normal_map":
        raise InputError(f"{what}: does not look like a tangent-space normal map: {diag.summary()}")
    return diag
