"""Detail normal blending: seven published methods behind one entry function.

| name | method | exact for |
| --- | --- | --- |
| ``linear`` | ``normalize(n1 + n2)`` | |
| ``overlay`` | overlay of the packed values | |
| ``partial_derivative`` | sum of height-field slopes | height-field truth |
| ``whiteout`` | ``normalize(n1.xy + n2.xy, n1.z n2.z)`` | |
| ``udn`` | ``normalize(n1.xy + n2.xy, n1.z)`` | |
| ``unity_basis`` | detail in a basis built from n1 | |
| ``rnm`` | reoriented normal mapping | rotation truth |

Source for all: Barre-Brisebois and Hill 2012, "Blending in Detail"
(REFERENCE.md section 4). Adding a method is one module defining its ``texel``
formula and ``METHOD``, one line in :data:`BLEND_METHODS` and one branch in
:mod:`skinbake.normals.blend._kernel` (the single compiled kernel).
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError, check_choice
from skinbake.normals.blend import (
    linear,
    overlay,
    partial_derivative,
    rnm,
    udn,
    unity_basis,
    whiteout,
)
from skinbake.normals.blend._kernel import KERNEL_ORDER, blend_kernel
from skinbake.normals.blend._method import BlendMethod

BLEND_METHODS: dict[str, BlendMethod] = {
    m.METHOD.name: m.METHOD
    for m in (linear, overlay, partial_derivative, whiteout, udn, unity_basis, rnm)
}

DEFAULT_METHOD = "rnm"

if tuple(BLEND_METHODS) != KERNEL_ORDER:  # pragma: no cover - a registration mistake
    raise ImportError(f"blend registry {tuple(BLEND_METHODS)} and kernel order {KERNEL_ORDER} differ")


def _first_bad(arr: np.ndarray) -> tuple[int, ...]:
    return tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])


def blend_normals(
    base: np.ndarray,
    detail: np.ndarray,
    method: str = DEFAULT_METHOD,
    *,
    strength: float = 1.0,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """Blend a detail normal map onto a base normal map.

    Parameters
    ----------
    base : ``(..., 3)`` tangent-space normals (OpenGL convention, unpacked to [-1, 1]).
        Need not be unit length; zero-length texels count as flat ``(0, 0, 1)``.
    detail : ``(..., 3)``, same shape as ``base`` (tile it first, see
        :func:`skinbake.normals.tiling.tile_detail`). Texels below the horizon are
        clamped to it (``z >= 0``).
    method : a name in :data:`BLEND_METHODS` (default ``"rnm"``).
    strength : detail strength >= 0, a scale of the detail's tangent-plane slope
        (0 flat, 1 as authored); results stay on the unit sphere.
    mask : optional ``base.shape[:-1]`` weights in [0, 1] (clipped): 0 keeps the base
        exactly, 1 the full blend, in between normalised interpolation.

    Returns
    -------
    ``(..., 3)`` float32 unit normals, finite for every finite input (including base
    ``z <= 0`` and RNM's singular ``z = -1``).

    Raises :class:`ParameterError` for an unknown method, mismatched shapes, a bad
    strength, or non-finite input values (naming the first bad element).
    """
    check_choice("normal blend method", method, BLEND_METHODS)
    b = np.asarray(base)
    d = np.asarray(detail)
    if b.ndim < 1 or b.shape[-1] != 3:
        raise ParameterError(f"base normals must have shape (..., 3); got {b.shape}")
    if d.shape != b.shape:
        raise ParameterError(f"detail normals must have the base's shape {b.shape}; got {d.shape}")
    if not (np.isfinite(strength) and strength >= 0.0):
        raise ParameterError(f"detail strength must be a finite number >= 0; got {strength!r}")
    b = np.ascontiguousarray(b, dtype=np.float32).reshape(-1, 3)
    d = np.ascontiguousarray(d, dtype=np.float32).reshape(-1, 3)
    if mask is None:
        m = np.ones(1, dtype=np.float32)
    else:
        m = np.asarray(mask, dtype=np.float32)
        if m.shape != np.shape(base)[:-1]:
            raise ParameterError(f"mask must have shape {np.shape(base)[:-1]}; got {m.shape}")
        m = np.ascontiguousarray(np.clip(m, 0.0, 1.0)).reshape(-1)
    out = np.empty_like(b)
    if b.shape[0]:
        bad = blend_kernel(KERNEL_ORDER.index(method), b, d, float(strength), m, out)
        if bad:  # the kernel counted them in the same pass; name the first for the message
            for what, arr in (("base normals contain", b), ("detail normals contain", d), ("mask contains", m)):
                if not np.isfinite(arr).all():
                    raise ParameterError(
                        f"{what} a non-finite value at flat index {_first_bad(arr)} ({bad} texel(s) in all)")
    return out.reshape(np.shape(base))


def detail_at_strength(detail: np.ndarray, strength: float) -> np.ndarray:
    """The detail normals ``(..., 3)`` as every blend kernel sees them at ``strength``:
    normalised, clamped to the horizon, tangent-plane slope scaled by ``strength``
    (see :func:`skinbake.normals.blend._texel.detail_with_strength`). float32 unit vectors."""
    from skinbake.normals.codec import normalize

    if not (np.isfinite(strength) and strength >= 0.0):
        raise ParameterError(f"detail strength must be a finite number >= 0; got {strength!r}")
    d = normalize(np.asarray(detail, dtype=np.float32))
    d[..., 2] = np.maximum(d[..., 2], 0.0)
    if strength > 1.0:  # the same direction as (s x, s y, z), without float32 overflow
        d[..., 2] = (d[..., 2].astype(np.float64) / strength).astype(np.float32)
    else:
        d[..., :2] *= np.float32(strength)
    return normalize(d)


__all__ = ["BLEND_METHODS", "DEFAULT_METHOD", "BlendMethod", "blend_normals", "detail_at_strength"]
