"""Pre-integrated diffuse: the curvature LUT sampled with N.L and curvature.

Penner and Borshukov 2011, "Pre-integrated skin shading" (GPU Pro 2, ch. 12):
the diffuse term of a skin point is ``D(N.L, 1/r)``, the ring integral of the
profile over a sphere of radius ``r`` (REFERENCE.md section 2), tabulated in
the curvature LUT. With per-channel blurred normals (same chapter, "normal
maps": the diffuse term of each colour channel uses a normal blurred by that
channel's profile width) channel ``c`` reads the LUT at its own N.L_c.

Storage: the LUT pass writes ``D`` directly (linear EXR); the FaceWorks 8-bit
delta encoding stores ``clamp(2 (D - sat(N.L)) + 0.5)``
(``GFSDK_FaceWorks_GenerateCurvatureLUT``), which :func:`decode_lut_value`
undoes.
"""

from __future__ import annotations

import numpy as np

from skinbake.errors import ParameterError, check_choice
from skinbake.shading.lut_mapping import LutMapping, lut_coordinates
from skinbake.texture.sampling import sample_bilinear

LUT_STORAGE = ("direct", "faceworks_delta")


def decode_lut_value(stored: np.ndarray, n_dot_l: np.ndarray, storage: str = "direct") -> np.ndarray:
    """``D`` from a stored LUT value. ``n_dot_l`` broadcastable to ``stored``.

    ``faceworks_delta``: inverse of ``stored = 2 (D - sat(N.L)) + 0.5``, i.e.
    ``D = sat(N.L) + (stored - 0.5) / 2``.
    """
    check_choice("LUT storage", storage, LUT_STORAGE)
    if storage == "direct":
        return stored
    return np.clip(n_dot_l, 0.0, 1.0) + (stored - 0.5) * 0.5


def preintegrated_diffuse(
    lut: np.ndarray,
    n_dot_l: np.ndarray,
    curvature_per_mm: np.ndarray,
    mapping: LutMapping,
    *,
    storage: str = "direct",
) -> np.ndarray:
    """Pre-integrated diffuse irradiance factor, (N, 3) float64 in [0, 1].

    lut : (H, W, C>=3) curvature LUT, linear, rows per the contract (v = 0 bottom).
    n_dot_l : (N,) one N.L for all channels, or (N, 3) one per channel
        (per-channel blurred normals).
    curvature_per_mm : (N,) curvature magnitude in 1/mm.
    mapping : the LUT's declared curvature range.

    Returns ``D_c`` per pixel and channel; with ``(N,)`` N.L all channels read the
    same texel. Bilinear sampling with clamp-to-edge, as the shader's sampler.
    """
    table = np.asarray(lut, dtype=np.float64)
    if table.ndim != 3 or table.shape[2] < 3:
        raise ParameterError(f"curvature LUT must be (H, W, 3 or 4); got shape {table.shape}")
    ndl = np.asarray(n_dot_l, dtype=np.float64)
    k = np.asarray(curvature_per_mm, dtype=np.float64).reshape(-1)
    if ndl.ndim == 1:
        ndl = np.repeat(ndl[:, None], 3, axis=1)
    if ndl.shape != (k.shape[0], 3):
        raise ParameterError(f"n_dot_l must be (N,) or (N, 3) matching curvature (N,)={k.shape}; got {ndl.shape}")
    out = np.empty((k.shape[0], 3), dtype=np.float64)
    for c in range(3):
        u, v = lut_coordinates(ndl[:, c], k, mapping)
        stored = sample_bilinear(table[..., c], np.stack([u, v], axis=1))
        out[:, c] = decode_lut_value(stored, ndl[:, c], storage)
    return np.clip(out, 0.0, None)
